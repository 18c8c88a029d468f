//! The browser app's calls into the core (`vibrobot-web`'s `api`, the functions its
//! WebAssembly bindings pass to the page) against the command line: the same reports and the
//! same files, byte for byte. The browser test (`web/test/e2e.mjs`) checks the compiled module
//! in Chromium against the command line the same way.

mod common;

use common::{json, vibrobot};
use vibrobot_core::robots;
use vibrobot_web::api;

/// `vibrobot simulate ARGS --json` as printed, without its newline.
fn simulate_json(args: &[&str]) -> String {
    let out = vibrobot()
        .arg("simulate")
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .trim_end()
        .to_string()
}

#[test]
fn the_base_case_report_is_the_command_lines_text() {
    let run = api::simulate("paper", "{}", false).unwrap();
    assert_eq!(run.report_json(), simulate_json(&[]));
}

/// A point of each robot away from its defaults (ω raised by a tenth, the form's text as the
/// page sends it): the report is the command line's, character for character, so every
/// number is the same double.
#[test]
fn a_point_of_every_robot_reports_the_command_lines_numbers() {
    for robot in robots::all() {
        let name = robot.name();
        let omega = robot
            .table()
            .iter()
            .find(|s| s.key == "omega")
            .unwrap()
            .default
            * 1.1;
        let values = format!(r#"{{"omega": "{omega}"}}"#);
        let run = api::simulate(name, &values, false).unwrap();
        let set = format!("omega={omega}");
        assert_eq!(
            run.report_json(),
            simulate_json(&["--model", name, "--set", &set]),
            "{name}"
        );
    }
}

#[test]
fn the_trajectory_is_the_file_simulate_out_writes() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["paper", "jumping"] {
        let out = dir.path().join(name);
        vibrobot()
            .args(["simulate", "--model", name, "--out"])
            .arg(&out)
            .assert()
            .success();
        let file = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let run = api::simulate(name, "{}", true).unwrap();
        assert!(run.trajectory_csv().unwrap() == file, "{name}");
        assert_eq!(
            run.column("t").unwrap().len(),
            file.lines().count() - 1,
            "{name}"
        );
    }
}

#[test]
fn the_map_is_the_file_sweep_writes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.csv");
    vibrobot()
        .args([
            "sweep",
            "--model",
            "two-sided",
            "--set",
            "t_end=2",
            "--set",
            "c2=2500",
        ])
        .args(["--grid", "F=0:150:3", "--grid", "omega=20:50:4", "--out"])
        .arg(&out)
        .assert()
        .success();
    let file = std::fs::read_to_string(&out).unwrap();
    let map = api::speed_map(
        "two-sided",
        r#"{"t_end": 2, "c2": "2500"}"#,
        "F=0:150:3",
        "omega=20:50:4",
    )
    .unwrap();
    assert_eq!(map.len(), 12);
    let mut text = map.header() + "\n";
    // In any order, as workers finish them: a point's row depends on its index only.
    let mut rows: Vec<_> = (0..map.len()).rev().map(|i| map.point(i)).collect();
    rows.sort_by_key(|p| p.index);
    for p in rows {
        text.push_str(&p.line);
        text.push('\n');
    }
    assert!(text == file, "page:\n{text}\nsweep:\n{file}");
}

#[test]
fn the_saved_scenario_reads_back_to_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let values = r#"{"omega": "41.5", "F": 87, "mu": "1e-3", "t_end": "3"}"#;
    let toml = api::scenario_toml("nonlinear", values).unwrap();
    let file = dir.path().join("scenario.toml");
    std::fs::write(&file, &toml).unwrap();
    let from_file = json(&["simulate", file.to_str().unwrap(), "--json"]);
    let page: serde_json::Value = serde_json::from_str(
        &api::simulate("nonlinear", values, false)
            .unwrap()
            .report_json(),
    )
    .unwrap();
    assert_eq!(from_file, page);
    assert!(toml.starts_with("model = \"nonlinear\"\n"), "{toml}");
}

#[test]
fn bad_values_are_refused_on_their_fields_with_the_cores_messages() {
    let checked = api::check("paper", r#"{"F": "-5", "m": "abc", "nope": 1}"#);
    let errors = checked["errors"].as_array().unwrap();
    let field = |k: &str| {
        errors
            .iter()
            .find(|e| e["field"] == k)
            .unwrap_or_else(|| panic!("no error on {k}: {checked}"))["message"]
            .as_str()
            .unwrap()
            .to_string()
    };
    // The command line's message for the same value, word for word.
    let out = vibrobot()
        .args(["simulate", "--set", "F=-5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(&field("F")));
    assert!(
        field("m").contains("`abc` is not a number"),
        "{}",
        field("m")
    );
    assert!(field("nope").contains("unknown parameter `nope`"));
    // Valid fields together that the robot refuses: the message of its own check.
    let together = api::check("paper", r#"{"c1": 1e25}"#);
    assert_eq!(
        together["errors"].as_array().unwrap().len(),
        1,
        "{together}"
    );
    assert!(api::check("paper", r#"{"omega": 40}"#)["errors"] == serde_json::json!([]));
    let e = api::speed_map("paper", "{}", "omega=20:60:0", "F=1:2:2")
        .err()
        .unwrap();
    assert!(
        e.field == "grid" && e.message.contains("COUNT `0`"),
        "{e:?}"
    );
    let e = api::speed_map("paper", "{}", "omega=-1:60:3", "F=1:2:2")
        .err()
        .unwrap();
    assert_eq!(e.field, "omega", "{e:?}");
}

#[test]
fn every_robot_publishes_its_table_to_the_page() {
    for robot in robots::all() {
        let m = api::model(robot.name()).unwrap();
        let keys: Vec<&str> = m["groups"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|g| g["params"].as_array().unwrap())
            .map(|p| p["key"].as_str().unwrap())
            .collect();
        let mut table: Vec<&str> = robot.table().iter().map(|s| s.key).collect();
        let mut listed = keys.clone();
        table.sort_unstable();
        listed.sort_unstable();
        assert_eq!(listed, table, "{}", robot.name());
        assert!(api::sketch(robot.name(), "{}").unwrap()["kind"].is_string());
    }
}
