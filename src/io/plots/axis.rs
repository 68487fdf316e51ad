//! Round axis ticks: steps of 1, 2 or 5 times a power of ten, labels with just the decimals the
//! step needs, and decades on logarithmic axes.
//!
//! The entry point here is [`Ticks::linear`] (and [`Ticks::log10`]).

/// The ticks of one axis and the range they span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Tick positions in axis coordinates (the value itself, or its log10 on a log axis),
    /// increasing.
    pub values: Vec<f64>,
    /// Lower end of the axis (the first tick).
    pub lo: f64,
    /// Upper end of the axis (the last tick).
    pub hi: f64,
    /// Decimals of the labels (linear axes).
    decimals: usize,
    /// Logarithmic axis: positions are log10 of the values.
    log: bool,
}

/// The finest 1-2-5 step whose ticks (the multiples of the step enclosing `[lo, hi]`) make at most
/// `max` intervals.
fn step_125(lo: f64, hi: f64, max: usize) -> f64 {
    let raw = (hi - lo) / max.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let intervals = |s: f64| (hi / s - 1e-9).ceil() - (lo / s + 1e-9).floor();
    [1.0, 2.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|m| m * mag)
        .find(|&s| intervals(s) <= max.max(1) as f64)
        .unwrap_or(20.0 * mag)
}

impl Ticks {
    /// Ticks covering `[lo, hi]` with at most `max` intervals of the finest 1-2-5 step; the axis
    /// is widened outward to the neighbouring multiples of the step. A degenerate or empty range
    /// (`lo >= hi`, non-finite) is widened around its value first.
    pub fn linear(lo: f64, hi: f64, max: usize) -> Ticks {
        let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) if hi > lo => (lo, hi),
            (true, _) => widen(lo),
            (false, true) => widen(hi),
            _ => (0.0, 1.0),
        };
        let step = step_125(lo, hi, max);
        let first = (lo / step + 1e-9).floor();
        let last = (hi / step - 1e-9).ceil();
        let values: Vec<f64> =
            (0..=((last - first) as usize)).map(|i| (first + i as f64) * step).collect();
        Ticks { lo: first * step, hi: last * step, values, decimals: decimals(step), log: false }
    }

    /// Ticks inside `[lo, hi]` (the axis spans exactly `[lo, hi]`), at most `max` + 1 of them, at
    /// the multiples of the finest 1-2-5 step that gives at most `max` intervals over the range.
    pub fn inside(lo: f64, hi: f64, max: usize) -> Ticks {
        let enclosing = Ticks::linear(lo, hi, max);
        let (lo, hi) = if hi > lo { (lo, hi) } else { (enclosing.lo, enclosing.hi) };
        let values = enclosing
            .values
            .iter()
            .copied()
            .filter(|&v| v >= lo - 1e-12 && v <= hi + 1e-12)
            .collect();
        Ticks { lo, hi, values, ..enclosing }
    }

    /// Ticks of a log10 axis covering `[lo, hi]` (positive values): whole decades, every
    /// 1, 2 or 5 decades, at most `max` intervals.
    pub fn log10(lo: f64, hi: f64, max: usize) -> Ticks {
        let tiny = f64::MIN_POSITIVE;
        let (a, b) = (lo.max(tiny).log10(), hi.max(tiny).log10());
        let (a, b) = if b > a { (a.floor(), b.ceil()) } else { (a.floor() - 1.0, a.floor() + 1.0) };
        let step = step_125(a, b, max).max(1.0).round();
        let first = (a / step).floor() * step;
        let last = (b / step).ceil() * step;
        let values: Vec<f64> =
            (0..=(((last - first) / step) as usize)).map(|i| first + i as f64 * step).collect();
        Ticks { lo: first, hi: last, values, decimals: 0, log: true }
    }

    /// Axis coordinate of a data value (log10 on a log axis).
    pub fn coordinate(&self, value: f64) -> f64 {
        if self.log {
            value.abs().max(f64::MIN_POSITIVE).log10()
        } else {
            value
        }
    }

    /// The label of the tick at axis coordinate `v`: `0.25`, `-500`, `1e-12`.
    pub fn label(&self, v: f64) -> String {
        if self.log {
            return format!("1e{}", v.round() as i64);
        }
        let s = format!("{:.*}", self.decimals, v);
        // "-0", "-0.00" are 0.
        if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }
}

/// Decimals that print every multiple of `step` exactly (steps are 1, 2 or 5 times a power of 10).
fn decimals(step: f64) -> usize {
    (-(step.log10() + 1e-9).floor()).max(0.0) as usize
}

fn widen(v: f64) -> (f64, f64) {
    let d = if v != 0.0 { 0.1 * v.abs() } else { 1.0 };
    (v - d, v + d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &Ticks) -> Vec<String> {
        t.values.iter().map(|&v| t.label(v)).collect()
    }

    #[test]
    fn linear_ticks_are_round() {
        // The examples: a 500.5 .. 1001 range and a 0.59 .. 0.89 s range.
        let t = Ticks::linear(500.5, 1001.0, 6);
        assert_eq!(labels(&t), ["500", "600", "700", "800", "900", "1000", "1100"]);
        let t = Ticks::linear(0.59, 0.89, 6);
        assert_eq!(labels(&t), ["0.5", "0.6", "0.7", "0.8", "0.9"]);
        let t = Ticks::linear(0.0, 1.2, 6);
        assert_eq!(labels(&t), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2"]);
        let t = Ticks::linear(-921.0, 921.0, 4);
        assert_eq!(labels(&t), ["-1000", "-500", "0", "500", "1000"]);
        let t = Ticks::linear(0.0021, 0.0069, 4);
        assert_eq!(labels(&t), ["0.002", "0.004", "0.006", "0.008"]);
        let t = Ticks::linear(-0.3, 0.05, 4);
        assert_eq!(
            (t.label(0.0), t.label(-0.0), t.label(-1e-17)),
            ("0.0".into(), "0.0".into(), "0.0".into())
        );
        assert!(t.lo <= -0.3 && t.hi >= 0.05);
    }

    #[test]
    fn inside_ticks_keep_the_range() {
        let t = Ticks::inside(-0.23, 0.67, 6);
        assert_eq!((t.lo, t.hi), (-0.23, 0.67));
        assert_eq!(labels(&t), ["-0.2", "0.0", "0.2", "0.4", "0.6"]);
    }

    #[test]
    fn every_step_is_one_two_or_five_times_a_power_of_ten() {
        for &(lo, hi) in &[(0.0, 1.0), (-3.3, 7.7), (1e-4, 3e-4), (12.0, 9876.0), (-0.05, 0.0)] {
            for target in 3..8 {
                let t = Ticks::linear(lo, hi, target);
                let step = t.values[1] - t.values[0];
                let mantissa = step / 10f64.powf(step.log10().floor());
                assert!(
                    [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6),
                    "{lo}..{hi}: step {step}"
                );
                assert!(t.lo <= lo && t.hi >= hi);
                assert!(t.values.len() - 1 <= target, "{lo}..{hi}: {:?}", t.values);
            }
        }
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let t = Ticks::linear(5.0, 5.0, 4);
        assert!(t.lo < 5.0 && t.hi > 5.0);
        let t = Ticks::linear(f64::NAN, f64::NAN, 4);
        assert_eq!((t.lo, t.hi), (0.0, 1.0));
    }

    #[test]
    fn log_ticks_are_decades() {
        let t = Ticks::log10(3e-13, 2e-9, 5);
        assert_eq!(labels(&t), ["1e-13", "1e-12", "1e-11", "1e-10", "1e-9", "1e-8"]);
        let t = Ticks::log10(1e-16, 1e-2, 5);
        assert!(t.values.windows(2).all(|w| (w[1] - w[0] - 5.0).abs() < 1e-12
            || (w[1] - w[0] - 2.0).abs() < 1e-12
            || (w[1] - w[0] - 1.0).abs() < 1e-12));
        assert!(t.lo <= -16.0 && t.hi >= -2.0);
    }
}
