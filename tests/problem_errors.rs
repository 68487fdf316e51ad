//! Bad problem files give clear errors naming the key, joint, frame or mechanism; never a panic.

use hybrid_trajopt::{LiftProblem, ProblemFile, ProblemOptions};
use std::path::PathBuf;

/// Writes a variant of problems/hybrid_arm_lift.toml (with absolute model paths) and loads it.
fn load(edit: impl Fn(String) -> String) -> Result<LiftProblem, String> {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/problems/hybrid_arm_lift.toml")).unwrap();
    let text = text.replace("\"../models/", &format!("\"{root}/models/")).replace(
        "\"hybrid_arm_limits.toml\"",
        &format!("\"{root}/problems/hybrid_arm_limits.toml\""),
    );
    let dir = std::env::temp_dir().join(format!("problem_errors_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = std::sync::atomic::AtomicUsize::new(0);
    let path: PathBuf = dir.join(format!(
        "p{}_{}.toml",
        n.fetch_add(1, std::sync::atomic::Ordering::SeqCst),
        rand_tag(&text)
    ));
    std::fs::write(&path, edit(text)).unwrap();
    let file = ProblemFile::from_file(&path).map_err(|e| e.to_string())?;
    LiftProblem::from_file(&file, &ProblemOptions::default()).map_err(|e| e.to_string())
}

fn rand_tag(s: &str) -> u64 {
    s.bytes().fold(1469598103934665603u64, |h, b| (h ^ b as u64).wrapping_mul(1099511628211))
        ^ std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos()
            as u64
}

#[test]
fn the_unmodified_file_loads() {
    let p = load(|t| t).unwrap();
    assert_eq!(p.model().nv(), 14);
    assert_eq!(p.intervals(), 50);
}

#[test]
fn an_unknown_key_is_rejected_naming_it() {
    let e = load(|t| t.replace("duration = 1.0", "duration = 1.0\nduraton = 2.0")).unwrap_err();
    assert!(e.contains("duraton"), "{e}");
    let e = load(|t| t.replace("[cost.velocity]", "[cost.velocty]")).unwrap_err();
    assert!(e.contains("velocty"), "{e}");
}

#[test]
fn unknown_joints_and_frames_are_rejected_naming_them() {
    let e = load(|t| t.replace("elbow = -0.5", "elbw = -0.5")).unwrap_err();
    assert!(e.contains("`elbw`"), "{e}");
    let e = load(|t| {
        t.replace(
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }",
            "independent = { elbow_act = 0.01 }",
        )
    })
    .unwrap_err();
    assert!(e.contains("`elbow_act`") && e.contains("not an independent joint"), "{e}");
    let e = load(|t| t.replace("frame = \"hand\"\ntarget", "frame = \"hnd\"\ntarget")).unwrap_err();
    assert!(e.contains("`hnd`") && e.contains("frame"), "{e}");
    let e = load(|t| {
        t.replace("factors = { \"torso_*\" = 100.0 }", "factors = { \"torsoo*\" = 100.0 }")
    })
    .unwrap_err();
    assert!(e.contains("torsoo*"), "{e}");
    let e = load(|t| t.replace("[model]", "[model]\nlock = [\"Head*\"]")).unwrap_err();
    assert!(e.contains("Head*") && e.contains("matches no movable joint"), "{e}");
}

#[test]
fn a_start_outside_the_actuator_strokes_names_the_actuators() {
    // The torso can be assembled at large pitch and roll within the URDF's limits, but its
    // actuators cannot stroke that far.
    let e = load(|t| {
        t.replace(
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }",
            "independent = { torso_pitch = 0.52, torso_roll = 0.44 }",
        )
    })
    .unwrap_err();
    assert!(e.contains("start configuration violates") && e.contains("torso_act_"), "{e}");
}

#[test]
fn a_start_that_cannot_be_assembled_names_the_mechanism() {
    // RH5v2's left wrist has no assembly at this corner of its URDF range.
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/problems/rh5_lift_15kg.toml")).unwrap();
    let text = text
        .replace("\"rh5v2_limits.toml\"", &format!("\"{root}/problems/rh5v2_limits.toml\""))
        .replace("ALElbow = -0.35,", "ALElbow = -0.35, ALWristPitch = 1.37, ALWristYaw = -1.35,");
    let path = std::env::temp_dir().join(format!("rh5_bad_start_{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let file = ProblemFile::from_file(&path).unwrap();
    let options = ProblemOptions {
        model_dir: Some(PathBuf::from(format!("{root}/../shared/models/rh5v2"))),
        ..ProblemOptions::default()
    };
    let e = LiftProblem::from_file(&file, &options).unwrap_err().to_string();
    assert!(
        e.contains("cannot assemble submechanism `left_wrist_joint`") && e.contains("residual"),
        "{e}"
    );
}

#[test]
fn bad_numbers_and_missing_files_are_rejected() {
    let e = load(|t| t.replace("duration = 1.0", "duration = -1.0")).unwrap_err();
    assert!(e.contains("duration"), "{e}");
    let e = load(|t| t.replace("intervals = 50", "intervals = 0")).unwrap_err();
    assert!(e.contains("intervals"), "{e}");
    let e = load(|t| t.replace("running = 10.0", "running = -10.0")).unwrap_err();
    assert!(e.contains("running"), "{e}");
    let e = load(|t| t.replace("hybrid_arm_limits.toml", "no_such_limits.toml")).unwrap_err();
    assert!(e.contains("no_such_limits.toml"), "{e}");
    let e = load(|t| t.replace("urdf = ", "urdf = \"${NO_SUCH_ENV_VAR_FOR_TEST}/x.urdf\"\n#"))
        .unwrap_err();
    assert!(e.contains("NO_SUCH_ENV_VAR_FOR_TEST"), "{e}");
}

#[test]
fn a_target_out_of_reach_is_rejected_naming_the_frame() {
    let e = load(|t| t.replace("target = [0.50, 0.23, 0.45]", "target = [2.50, 0.23, 0.45]"))
        .unwrap_err();
    assert!(e.contains("`hand`") && e.contains("reaches at most"), "{e}");
    // The bound is an upper bound on the reach: the file's own target is accepted.
    assert!(load(|t| t).is_ok());
}

#[test]
fn a_start_velocity_beyond_the_speed_limits_names_the_actuator() {
    // 50 rad/s at the elbow needs the elbow actuator to move faster than its 0.25 m/s.
    let e = load(|t| {
        t.replace(
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }",
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }\nvelocity = { elbow = 50.0 }",
        )
    })
    .unwrap_err();
    assert!(e.contains("speed limits") && e.contains("elbow_act ="), "{e}");
    // A slow start is accepted.
    load(|t| {
        t.replace(
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }",
            "independent = { shoulder_pitch = -0.4, elbow = -0.5 }\nvelocity = { elbow = 0.1 }",
        )
    })
    .unwrap();
}
