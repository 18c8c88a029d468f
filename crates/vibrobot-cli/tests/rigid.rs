//! `vibrobot rigid` and `vibrobot compare`: the engine's run through the command line, its
//! files, and its refusals.

mod common;

use common::{json, vibrobot};

#[test]
fn rigid_json_names_its_measurements_as_simulate_does() {
    // Every measurement `rigid --json` prints is one of `simulate --json`'s, under the same
    // name, and close to it on a short base case (1 s: the same 6 impacts).
    let rigid = json(&["rigid", "--t-end", "1", "--json"]);
    let equations = json(&["simulate", "--t-end", "1", "--json"]);
    for name in [
        "t_end",
        "x1_end",
        "v1_end",
        "x2_end",
        "v2_end",
        "mean_speed",
        "steady_speed",
        "steady_periods",
        "impacts",
        "min_rel_disp",
        "max_rel_disp",
        "stick_fraction",
    ] {
        assert!(equations.get(name).is_some(), "simulate has no {name}");
        assert!(rigid.get(name).is_some(), "rigid has no {name}");
    }
    assert_eq!(rigid["impacts"], equations["impacts"]);
    assert_eq!(rigid["model"], "paper");
    assert_eq!(rigid["dt"], 1e-4);
    let gap = (rigid["x2_end"].as_f64().unwrap() - equations["x2_end"].as_f64().unwrap()).abs();
    assert!(gap < 5e-3, "{gap}");
}

#[test]
fn rigid_out_writes_the_trajectory_its_plots_the_poses_and_the_animation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    vibrobot()
        .args(["rigid", "--model", "two-sided", "--t-end", "0.5", "--out"])
        .arg(&out)
        .assert()
        .success();
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(
        csv.starts_with("t,x1,v1,x2,v2,u,y1,y2,front,rear\n"),
        "{csv:.80}"
    );
    // A row every 1/200 of a period (2π/30 s) over 0.5 s, and the start.
    assert!(csv.lines().count() > 470, "{}", csv.lines().count());
    let scene = std::fs::read_to_string(out.join("scene.json")).unwrap();
    let scene: serde_json::Value = serde_json::from_str(&scene).unwrap();
    assert_eq!(scene["frames"].as_array().unwrap().len(), 13); // 25 a second, from 0
    assert!(scene["stops"][1].is_number(), "two-sided has a rear stop");
    let svg = std::fs::read_to_string(out.join("robot.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("<animate"),
        "{svg:.80}"
    );
    for plot in [
        "displacements.png",
        "platform_position.svg",
        "platform_speed.png",
    ] {
        assert!(out.join(plot).is_file(), "{plot}");
    }
}

#[test]
fn compare_writes_a_report_with_its_convergence_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let run = vibrobot()
        .args(["compare", "--t-end", "0.5", "--dt", "2e-4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "| mean_speed |",
        "| 8e-4 |",
        "| 1e-4 |",
        "What the engine does differently",
        "compare_difference.png",
    ] {
        assert!(report.contains(needle), "{needle} missing");
    }
    for plot in [
        "compare_displacements.png",
        "compare_speed.svg",
        "compare_difference.png",
    ] {
        assert!(out.join(plot).is_file(), "{plot}");
    }
}

#[test]
fn rigid_refuses_a_robot_it_has_no_bodies_for_and_a_bad_step() {
    let run = vibrobot()
        .args(["rigid", "--model", "jumping"])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("`--model paper` or `two-sided`, not `jumping`"),
        "{stderr}"
    );
    for dt in ["0", "-1", "1"] {
        let run = vibrobot().args(["compare", "--dt", dt]).output().unwrap();
        assert_eq!(run.status.code(), Some(2), "--dt {dt}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains("`dt`") && stderr.contains("at most"),
            "{stderr}"
        );
    }
}
