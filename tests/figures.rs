//! The figures `sqp-solve` writes, read back as a reader would: every SVG parses as XML, the
//! poses figure shows the start, middle and end knots in two views with the targets, and the
//! elbow-force figure of `compare` shows, from its own `data-` attributes, the tree-upper plan
//! over the force limit and the full plan within it (checked against `compare.json` too).
//! Actuators are grouped by limb: torso, left arm, right arm on RH5v2.

use hybrid_trajopt::io::groups::actuator_groups;
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::io::problem_file::ProblemOptions;
use hybrid_trajopt::ocp::LiftProblem;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn rh5_dir() -> String {
    format!("{ROOT}/../shared/models/rh5v2")
}

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ht_figures_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs `sqp-solve COMMAND problems/rh5_lift_15kg.toml` into a fresh directory, returned.
fn run_rh5(command: &str) -> PathBuf {
    let dir = out_dir(command);
    let problem = format!("{ROOT}/problems/rh5_lift_15kg.toml");
    let args =
        [command, &problem, "--model-dir", &rh5_dir(), "--out", dir.to_str().unwrap(), "--quiet"];
    let out = Command::new(env!("CARGO_BIN_EXE_sqp-solve")).args(args).output().unwrap();
    assert!(out.status.success(), "sqp-solve {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    dir
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// Every `.svg` in `dir` parses as XML with an `<svg>` root; returns their names.
fn parse_all(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "svg") {
            let text = std::fs::read_to_string(&path).unwrap();
            let doc = roxmltree::Document::parse(&text)
                .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
            assert_eq!(doc.root_element().tag_name().name(), "svg", "{}", path.display());
            names.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    names.sort();
    names
}

fn load_rh5() -> LiftProblem {
    let f = ProblemFile::from_file(format!("{ROOT}/problems/rh5_lift_15kg.toml")).unwrap();
    let options = ProblemOptions { model_dir: Some(rh5_dir().into()), ..Default::default() };
    LiftProblem::from_file(&f, &options).unwrap()
}

#[test]
fn rh5_actuators_are_grouped_as_torso_left_arm_right_arm() {
    let problem = load_rh5();
    let model = problem.model();
    let groups = actuator_groups(model);
    let names: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["torso", "left", "right"]);
    let joint = |a: usize| model.joints()[model.active_joints()[a]].name.clone();
    let members: Vec<Vec<String>> =
        groups.iter().map(|g| g.actuators.iter().map(|&a| joint(a)).collect()).collect();
    assert_eq!(members[0], ["BodyActL", "BodyActR", "BodyYaw"]);
    assert_eq!(
        members[1],
        [
            "ALShoulder1",
            "ALShoulder2",
            "ALShoulder3",
            "ALElbowAct",
            "ALWristRoll",
            "ALWristActL",
            "ALWristActR"
        ]
    );
    assert!(members[2].iter().all(|n| n.starts_with("AR")) && members[2].len() == 7);
    // Every actuator in exactly one group.
    let mut all: Vec<usize> = groups.iter().flat_map(|g| g.actuators.clone()).collect();
    all.sort_unstable();
    assert_eq!(all, (0..model.active_joints().len()).collect::<Vec<_>>());
}

/// `solve` writes the time-series figures and `poses.svg`; the poses are the knots 0, N/2 and N in
/// a front and a side view, with the problem's targets as circles.
#[test]
fn solve_writes_figures_that_parse_with_poses_at_start_middle_end() {
    let dir = run_rh5("solve");
    let names = parse_all(&dir);
    for f in [
        "actuator_efforts.svg",
        "actuator_speeds.svg",
        "loop_residual.svg",
        "poses.svg",
        "tracking.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing: {names:?}");
    }
    let text = std::fs::read_to_string(dir.join("poses.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let mut panels: Vec<(String, usize)> = doc
        .descendants()
        .filter_map(|n| {
            Some((n.attribute("data-view")?.to_string(), n.attribute("data-knot")?.parse().ok()?))
        })
        .collect();
    panels.sort();
    let expected: Vec<(String, usize)> =
        ["front", "side"].iter().flat_map(|v| [0, 60, 120].map(|k| (v.to_string(), k))).collect();
    assert_eq!(panels, expected);
    let lp = load_rh5();
    let targets: Vec<Vec<f64>> =
        doc.descendants().filter_map(|n| n.attribute("data-target")).map(numbers).collect();
    assert_eq!(targets.len(), 6 * lp.frames().len());
    for (t, f) in targets.iter().zip(lp.frames().iter().cycle()) {
        assert!((0..3).all(|c| (t[c] - f.target[c]).abs() < 1e-12), "{t:?} vs {:?}", f.target);
    }
    // The efforts figure groups its panels in the torso, left and right columns.
    let text = std::fs::read_to_string(dir.join("actuator_efforts.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let column_of = |title: &str| {
        doc.descendants()
            .find(|n| n.attribute("data-title") == Some(title))
            .and_then(|n| n.attribute("data-column"))
            .map(str::to_string)
    };
    assert_eq!(column_of("BodyActL").as_deref(), Some("torso"));
    assert_eq!(column_of("ALElbowAct").as_deref(), Some("left"));
    assert_eq!(column_of("ARElbowAct").as_deref(), Some("right"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `compare` writes `elbow_forces.svg`. Read back from the figure's own data: in the force panels,
/// the tree-upper curve goes beyond the ± force limit drawn there and the full curve does not; the
/// largest ratio read from the figure is the comparison's `max_force_ratio` of tree-upper.
#[test]
fn compare_elbow_figure_shows_tree_upper_over_the_limit_and_full_within() {
    let dir = run_rh5("compare");
    assert!(parse_all(&dir).iter().any(|n| n == "elbow_forces.svg"));
    let text = std::fs::read_to_string(dir.join("elbow_forces.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let force_panels: Vec<roxmltree::Node> = doc
        .descendants()
        .filter(|n| {
            n.attribute("class") == Some("panel")
                && n.attribute("data-title").is_some_and(|t| t.ends_with(" force"))
        })
        .collect();
    let titles: Vec<&str> = force_panels.iter().filter_map(|n| n.attribute("data-title")).collect();
    assert_eq!(titles, ["ALElbowAct force", "ARElbowAct force"]);
    let mut peak = std::collections::BTreeMap::<String, f64>::new();
    for panel in &force_panels {
        let curves: Vec<(String, String, Vec<f64>)> = panel
            .descendants()
            .filter_map(|n| {
                Some((
                    n.attribute("data-role")?.into(),
                    n.attribute("data-label")?.into(),
                    numbers(n.attribute("data-y")?),
                ))
            })
            .collect();
        let limit =
            curves.iter().filter(|c| c.0 == "limit").map(|c| c.2[0].abs()).fold(f64::NAN, f64::max);
        assert!((limit - 921.0).abs() < 1e-9, "force limit {limit}");
        for (role, label, y) in curves.iter().filter(|c| c.0 == "data") {
            assert_eq!(role, "data");
            assert_eq!(y.len(), 120, "{label}: one force per interval");
            let ratio = y.iter().map(|v| v.abs() / limit).fold(0.0, f64::max);
            let p = peak.entry(label.clone()).or_insert(0.0);
            *p = p.max(ratio);
        }
    }
    assert!(peak["tree-upper"] > 1.0 + 1e-3, "tree-upper peak {}", peak["tree-upper"]);
    assert!(peak["full"] <= 1.0 + 1e-6, "full peak {}", peak["full"]);
    let compare: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    let row =
        compare["rows"].as_array().unwrap().iter().find(|r| r["variant"] == "tree-upper").unwrap();
    assert!(row["max_force_actuator"].as_str().unwrap().contains("Elbow"));
    let expected = row["max_force_ratio"].as_f64().unwrap();
    assert!(
        (peak["tree-upper"] - expected).abs() < 1e-12,
        "figure {} vs compare.json {expected}",
        peak["tree-upper"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
