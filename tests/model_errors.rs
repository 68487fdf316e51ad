//! Bad input gives a clear error naming the file, joint, link or value; never a panic.

use hybrid_trajopt::io::{dynamics_report, StatesFile};
use hybrid_trajopt::model::sample::branched_tree_urdf;
use hybrid_trajopt::model::{LoopDescription, Model, ModelOptions};
use std::path::PathBuf;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hybrid_trajopt_errors_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn load_err(urdf: &str, name: &str) -> String {
    let p = tmp(name, urdf);
    Model::from_urdf(&p).unwrap_err().to_string()
}

#[test]
fn missing_file_names_the_file() {
    let e = Model::from_urdf("no/such/robot.urdf").unwrap_err().to_string();
    assert!(e.contains("no/such/robot.urdf") && e.contains("cannot read"), "{e}");
    let e = LoopDescription::from_file(std::path::Path::new("nope.loops.toml")).unwrap_err();
    assert!(e.to_string().contains("nope.loops.toml"), "{e}");
}

#[test]
fn malformed_xml_names_the_file() {
    let bad = branched_tree_urdf().replace("</robot>", "");
    let e = load_err(&bad, "malformed.urdf");
    assert!(e.contains("malformed.urdf") && e.contains("invalid URDF"), "{e}");
}

#[test]
fn a_link_with_two_parents_is_rejected_naming_link_and_joints() {
    let bad = branched_tree_urdf().replace("<child link=\"l6\"/>", "<child link=\"l4\"/>");
    let e = load_err(&bad, "two_parents.urdf");
    assert!(e.contains("`l4`") && e.contains("two parents") && e.contains("j6"), "{e}");
}

#[test]
fn negative_mass_and_non_positive_definite_inertia_are_rejected() {
    let bad = branched_tree_urdf().replace("<mass value=\"0.8\"/>", "<mass value=\"-0.8\"/>");
    let e = load_err(&bad, "negative_mass.urdf");
    assert!(e.contains("`l2`") && e.contains("-0.8"), "{e}");
    let bad = branched_tree_urdf().replace(
        "ixx=\"0.004\" ixy=\"0\" ixz=\"0.0005\" iyy=\"0.01\"",
        "ixx=\"-0.004\" ixy=\"0\" ixz=\"0.0005\" iyy=\"0.01\"",
    );
    let e = load_err(&bad, "not_pd.urdf");
    assert!(e.contains("`l2`") && e.contains("positive definite"), "{e}");
}

#[test]
fn mimic_joints_are_rejected_naming_the_joint() {
    let bad = branched_tree_urdf().replace(
        "<child link=\"l4\"/><axis xyz=\"1 0 0\"/>",
        "<child link=\"l4\"/><axis xyz=\"1 0 0\"/><mimic joint=\"j2\" multiplier=\"2\"/>",
    );
    let e = load_err(&bad, "mimic.urdf");
    assert!(e.contains("`j4`") && e.contains("mimic"), "{e}");
}

#[test]
fn a_joint_naming_an_undeclared_link_is_rejected() {
    let bad = branched_tree_urdf().replace("<parent link=\"l5\"/>", "<parent link=\"l55\"/>");
    let e = load_err(&bad, "undeclared.urdf");
    assert!(e.contains("`l55`") && e.contains("j6"), "{e}");
}

fn loops_err(loops: &str) -> String {
    let urdf = tmp("tree.urdf", branched_tree_urdf());
    let l = tmp("bad.loops.toml", loops);
    Model::from_files(&urdf, Some(&l), ModelOptions::default()).unwrap_err().to_string()
}

#[test]
fn a_loop_description_naming_an_unknown_joint_or_link_is_rejected() {
    let e = loops_err(
        "[[submechanism]]\nname = \"s\"\njoints = [\"j1\", \"j9\"]\nactive = [\"j1\"]\nindependent = [\"j1\"]\n",
    );
    assert!(e.contains("`j9`") && e.contains("bad.loops.toml"), "{e}");
    let e = loops_err(
        "[[submechanism]]\nname = \"s\"\njoints = [\"j1\"]\nactive = [\"j1\"]\nindependent = [\"j1\"]\n\
         [[submechanism.loop]]\nname = \"c\"\npoint_frame = \"tip\"\nreference_frame = \"l99\"\naxes = [\"x\"]\n",
    );
    assert!(e.contains("`l99`") && e.contains("link"), "{e}");
    // A fixed joint listed as active.
    let e = loops_err(
        "[[submechanism]]\nname = \"s\"\njoints = [\"j1\"]\nactive = [\"tool_mount\"]\nindependent = [\"j1\"]\n",
    );
    assert!(e.contains("`tool_mount`") && e.contains("fixed"), "{e}");
}

#[test]
fn a_states_file_with_an_unknown_joint_is_rejected_naming_it() {
    let model = Model::from_urdf(tmp("tree2.urdf", branched_tree_urdf())).unwrap();
    let s = tmp("states.json", r#"{"cases": [{"q": {"j1": 0.1, "elbow_typo": 0.2}}]}"#);
    let states = StatesFile::from_file(&s).unwrap();
    let e = dynamics_report(&model, &states, None).unwrap_err().to_string();
    assert!(e.contains("`elbow_typo`") && e.contains("unknown joint"), "{e}");
    let e = dynamics_report(&model, &StatesFile::from_file(&s).unwrap(), Some(&["nope".into()]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`nope`") && e.contains("frame"), "{e}");
    let s = tmp("states_bad.json", r#"{"cases": [{"q": {"j1": 0.1}, "w": {}}]}"#);
    let e = StatesFile::from_file(&s).unwrap_err().to_string();
    assert!(e.contains("states_bad.json") && e.contains("`w`"), "{e}");
}

#[test]
fn locking_unknown_or_fixed_joints_is_rejected() {
    let urdf = tmp("tree3.urdf", branched_tree_urdf());
    let mut options = ModelOptions::default();
    options.locked.insert("j77".into(), 0.0);
    let e = Model::from_files(&urdf, None, options).unwrap_err().to_string();
    assert!(e.contains("`j77`"), "{e}");
    let mut options = ModelOptions::default();
    options.locked.insert("tool_mount".into(), 0.0);
    let e = Model::from_files(&urdf, None, options).unwrap_err().to_string();
    assert!(e.contains("`tool_mount`") && e.contains("fixed"), "{e}");
}
