//! Small helpers shared by the SVG figures: escaping, number lists for `data-` attributes.

use std::fmt::Write;

/// `t` escaped for SVG text and attribute values.
pub fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Values separated by spaces, each in Rust's shortest round-trip form (`NaN`, `inf` as such).
pub fn number_list(values: &[f64]) -> String {
    let mut s = String::with_capacity(values.len() * 20);
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{v}");
    }
    s
}
