//! The JSON outputs keep their contract: every key of `trajectory.json` and `summary.json` that
//! `sqp-solve solve problems/hybrid_arm_lift.toml` wrote at commit 216c287 (before the API
//! refactor of issue 14) is still written, with a value of the same JSON type. New keys may be
//! added. The list, `tests/data/output_keys_216c287.json`, maps each key path (`a.b`, `list[].c`
//! for the objects of a list) to the types seen (`number`, `string`, `array`, `object`, `bool`,
//! `null`, joined by `|`), for the full model and the tree abstraction (upper limit set).

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "bool",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

/// Every key path of `v` with the types of its values.
fn key_types(v: &Value, prefix: &str, out: &mut BTreeMap<String, BTreeSet<&'static str>>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                out.entry(path.clone()).or_default().insert(type_name(x));
                key_types(x, &path, out);
            }
        }
        Value::Array(items) => {
            for x in items.iter().filter(|x| x.is_object()) {
                key_types(x, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

fn solve(tag: &str, extra: &[&str]) -> std::path::PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("output_keys_{tag}_{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_sqp-solve"))
        .args(["solve", &format!("{root}/problems/hybrid_arm_lift.toml"), "--quiet", "--out"])
        .arg(&dir)
        .args(extra)
        .output()
        .expect("run sqp-solve");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir
}

#[test]
fn no_output_key_disappears_or_changes_type() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/tests/data/output_keys_216c287.json"))
        .expect("key list");
    let before: BTreeMap<String, BTreeMap<String, String>> = serde_json::from_str(&text).unwrap();
    let dirs = [
        ("full", solve("full", &[])),
        ("tree", solve("tree", &["--variant", "tree", "--tree-limits", "upper"])),
    ];
    let mut checked = 0;
    for (variant, dir) in &dirs {
        for file in ["summary.json", "trajectory.json"] {
            let expected = &before[&format!("{variant}/{file}")];
            let path = dir.join(file);
            let text = std::fs::read_to_string(&path).unwrap();
            let mut now = BTreeMap::new();
            key_types(&serde_json::from_str(&text).unwrap(), "", &mut now);
            for (key, types) in expected {
                let Some(got) = now.get(key) else {
                    panic!("{variant}/{file}: key `{key}` is gone");
                };
                let was: BTreeSet<&str> = types.split('|').filter(|t| *t != "null").collect();
                let is: BTreeSet<&str> = got.iter().copied().filter(|t| *t != "null").collect();
                assert!(
                    was.is_empty() || is.is_subset(&was),
                    "{variant}/{file}: `{key}` was {types}, is now {got:?}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 150, "{checked} keys checked");
}
