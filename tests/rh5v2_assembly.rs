//! RH5v2 loop assembly against the verified actuator-length table of
//! `../shared/models/rh5v2/NOTES.md` (these tests need the shared model and fail without it).

use hybrid_trajopt::algorithms::{assemble, AssemblySettings};
use hybrid_trajopt::model::{Model, ModelOptions};
use std::collections::BTreeMap;
use std::path::Path;

fn rh5() -> Model {
    let dir = Path::new("../shared/models/rh5v2");
    assert!(dir.exists(), "../shared/models/rh5v2 is missing: these tests need the RH5v2 model");
    Model::from_files(
        dir.join("RH5v2.urdf"),
        Some(&dir.join("submechanisms.yml")),
        ModelOptions::default(),
    )
    .unwrap()
}

/// Actuator length = prismatic joint value + URDF origin offset (NOTES.md).
fn offset(name: &str) -> f64 {
    if name.contains("ElbowAct") {
        0.29542
    } else if name.starts_with("BodyAct") {
        0.23999
    } else {
        0.13346
    }
}

#[test]
fn actuator_lengths_match_the_notes_table() {
    let model = rh5();
    let mut data = model.create_data();
    // (independent joint, value, [(actuator, length mm)]) from NOTES.md.
    let table: &[(&str, f64, &[(&str, f64)])] = &[
        ("ALElbow", 0.0, &[("ALElbowAct", 295.42)]),
        ("ALElbow", -1.0, &[("ALElbowAct", 244.28)]),
        ("ALElbow", -1.8, &[("ALElbowAct", 178.00)]),
        ("ALElbow", -1.8326, &[("ALElbowAct", 175.27)]),
        ("BodyPitch", 0.5236, &[("BodyActL", 282.80), ("BodyActR", 282.80)]),
        ("BodyPitch", -0.349, &[("BodyActL", 208.19), ("BodyActR", 208.19)]),
        ("BodyRoll", 0.445, &[("BodyActL", 267.12), ("BodyActR", 206.29)]),
        ("ALWristPitch", 0.741, &[("ALWristActL", 113.18), ("ALWristActR", 113.18)]),
        ("ALWristYaw", 0.593, &[("ALWristActL", 118.16), ("ALWristActR", 148.99)]),
    ];
    for (joint, value, expected) in table {
        let mut m = BTreeMap::new();
        m.insert(joint.to_string(), *value);
        let qi = model.independent_from_map(&m).unwrap();
        let a = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
        assert!(a.residual < 1e-12, "{joint}: residual {}", a.residual);
        for (act, mm) in *expected {
            let q = a.q[model.joint_index(act).unwrap()];
            let length = (q + offset(act)) * 1000.0;
            // The table is given to 0.01 mm; the acceptance tolerance is 0.05 mm.
            assert!((length - mm).abs() < 0.05, "{joint} = {value}: {act} {length:.3} vs {mm}");
        }
    }
}

#[test]
fn a_name_that_is_not_independent_is_rejected() {
    let model = rh5();
    let mut m = BTreeMap::new();
    m.insert("ALElbowAct".to_string(), 0.0);
    let e = model.independent_from_map(&m).unwrap_err().to_string();
    assert!(e.contains("`ALElbowAct`") && e.contains("not an independent joint"), "{e}");
}
