//! The Rust closed forms of `tests/common/closed_form.rs` agree with an independent numerical
//! loop closure done with Pinocchio (`tests/data/ref/closed_forms.json`, written by
//! `python_ref/check_closed_forms.py --out`), to 1e-10.
//!
//! This guards the test helper itself (a typo in a constant or sign would fail here), so that the
//! crate's loop assembly can be compared with it.

#[path = "common/closed_form.rs"]
mod closed_form;

use closed_form as cf;
use serde_json::Value;

const TOL: f64 = 1e-10;

fn load() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ref/closed_forms.json");
    let text = std::fs::read_to_string(path).expect("read tests/data/ref/closed_forms.json");
    serde_json::from_str(&text).expect("parse closed_forms.json")
}

fn samples<'a>(v: &'a Value, model: &str) -> &'a Vec<Value> {
    let s = v["models"][model].as_array().expect("samples array");
    assert!(s.len() >= 20, "{model}: only {} samples", s.len());
    s
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

fn assert_close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= TOL,
        "{what}: closed form {got:e}, Pinocchio closure {want:e}, diff {:e}",
        (got - want).abs()
    );
}

#[test]
fn four_bar_closed_form_matches_pinocchio_closure() {
    let v = load();
    for s in samples(&v, "four_bar") {
        let crank = num(&s["independent"]["crank"]);
        let at = format!("four_bar at crank = {crank}");
        assert_close(
            &format!("{at}: rocker"),
            cf::four_bar_rocker_angle(crank),
            num(&s["joints"]["rocker"]),
        );
        assert_close(
            &format!("{at}: coupler"),
            cf::four_bar_coupler_angle(crank),
            num(&s["joints"]["coupler"]),
        );
    }
}

fn check_rrpr(
    model: &str,
    length: fn(f64) -> f64,
    lever: fn(f64) -> f64,
    slide: fn(f64) -> f64,
    base: fn(f64) -> f64,
) {
    let v = load();
    for s in samples(&v, model) {
        let elbow = num(&s["independent"]["elbow"]);
        let at = format!("{model} at elbow = {elbow}");
        assert_close(&format!("{at}: L"), length(elbow), num(&s["actuator_length"]));
        assert_close(&format!("{at}: dL/dq"), lever(elbow), num(&s["lever"]));
        assert_close(&format!("{at}: elbow_act"), slide(elbow), num(&s["joints"]["elbow_act"]));
        assert_close(
            &format!("{at}: elbow_act_base"),
            base(elbow),
            num(&s["joints"]["elbow_act_base"]),
        );
    }
}

#[test]
fn rrpr_arm_closed_form_matches_pinocchio_closure() {
    check_rrpr(
        "rrpr_arm",
        cf::rrpr_arm_actuator_length,
        cf::rrpr_arm_actuator_lever,
        cf::rrpr_arm_elbow_act,
        cf::rrpr_arm_elbow_act_base,
    );
}

#[test]
fn hybrid_arm_elbow_closed_form_matches_pinocchio_closure() {
    check_rrpr(
        "hybrid_arm",
        cf::hybrid_arm_elbow_actuator_length,
        cf::hybrid_arm_elbow_actuator_lever,
        cf::hybrid_arm_elbow_act,
        cf::hybrid_arm_elbow_act_base,
    );
}
