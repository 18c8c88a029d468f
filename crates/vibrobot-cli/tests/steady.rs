//! The steady-state commands as a user runs them: `orbit`, `bifurcate`, `continue`,
//! `basins` — their outputs, files and exit codes.

mod common;

use common::{json, vibrobot};
use predicates::prelude::*;

#[test]
fn orbit_json_starts_a_simulation_on_the_orbit() {
    let o = json(&["orbit", "--set", "F=10", "--set", "omega=25", "--json"]);
    for key in [
        "period_multiple",
        "multipliers",
        "stable",
        "steady_speed",
        "advance_per_period",
        "impacts_per_period",
        "start",
    ] {
        assert!(o.get(key).is_some(), "missing {key} in {o}");
    }
    assert_eq!(o["period_multiple"], 1);
    assert_eq!(o["stable"], true);
    assert_eq!(o["multipliers"][0].as_array().unwrap().len(), 2);
    // `simulate --set` with `start` and t_end = k·T returns to it.
    let start = o["start"].as_object().unwrap();
    let mut args = vec!["simulate".to_string(), "--json".to_string()];
    for (k, v) in start {
        args.push("--set".into());
        args.push(format!("{k}={v}"));
    }
    let t = o["period"].as_f64().unwrap();
    args.extend([
        "--set".into(),
        "F=10".into(),
        "--set".into(),
        "omega=25".into(),
    ]);
    args.extend(["--t-end".into(), format!("{t}")]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let s = json(&args);
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let rel = f(&s["x1_end"]) - f(&s["x2_end"]);
    assert!((rel - f(&start["x1_0"])).abs() < 1e-9);
    assert!((f(&s["v1_end"]) - f(&start["v1_0"])).abs() < 1e-9);
    assert!((f(&s["v2_end"]) - f(&start["v2_0"])).abs() < 1e-9);
    assert!((f(&s["x2_end"]) - f(&o["advance_per_period"])).abs() < 1e-12);
}

#[test]
fn orbit_out_writes_its_report_trajectory_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    vibrobot()
        .args(["orbit", "--set", "F=10", "--set", "omega=25", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("period-1 orbit"));
    for f in ["orbit.json", "trajectory.csv", "orbit.png", "orbit.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn no_orbit_is_exit_1_and_says_why() {
    // The coil-driven robot at 60 rad/s settles on a period-2 orbit.
    vibrobot()
        .args([
            "orbit",
            "--model",
            "electromagnetic",
            "--set",
            "omega=60",
            "--max-period",
            "1",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "no orbit of period up to 1 found: the samples after the transient repeat every 2 periods",
        ));
}

#[test]
fn bad_steady_input_is_exit_2_naming_the_option() {
    for (args, needle) in [
        (vec!["orbit", "--max-period", "0"], "max-period"),
        (vec!["orbit", "--set", "omega=-1"], "omega"),
        (
            vec!["bifurcate", "--param", "omega=10:60", "--out", "x.csv"],
            "omega=10:60",
        ),
        (
            vec!["bifurcate", "--param", "nope=1:2:3", "--out", "x.csv"],
            "nope",
        ),
        (
            vec!["bifurcate", "--param", "omega=10:60:3", "--out", "x.txt"],
            "--out",
        ),
        (vec!["continue", "--param", "omega=10"], "KEY=START:STOP"),
        (vec!["continue", "--param", "omega=10:-5"], "omega"),
        (
            vec!["basins", "--grid", "x1_0=-1:1:3", "--out", "b.csv"],
            "two axes",
        ),
        (
            vec!["orbit", "--model", "rotors", "--set", "n2=0.123456789"],
            "n2",
        ),
    ] {
        vibrobot()
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
}

#[test]
fn bifurcate_writes_the_samples_of_every_value() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    let png = dir.path().join("d.png");
    vibrobot()
        .args([
            "bifurcate",
            "--param",
            "omega=20:30:3",
            "--transient-periods",
            "20",
            "--record-periods",
            "5",
            "--direction",
            "both",
            "--out",
        ])
        .arg(&csv)
        .arg("--plot")
        .arg(&png)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "omega,direction,sample,x1_rel,v1,v2,advance,speed,mean_speed,status"
    );
    // Both directions: every value twice, five samples each.
    assert_eq!(lines.count(), 2 * 3 * 5);
    assert!(png.is_file());
}

#[test]
fn continue_writes_the_branch_and_its_bifurcations() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    vibrobot()
        .args(["continue", "--param", "omega=23.2:22.4", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "period-doubling  at omega = 22.748",
        ));
    let bif = std::fs::read_to_string(out.join("bifurcations.csv")).unwrap();
    assert!(
        bif.starts_with("kind,omega,after,before,mu_re,mu_im\n"),
        "{bif}"
    );
    assert!(bif.contains("period-doubling,22.748"), "{bif}");
    for f in ["continuation.csv", "continuation.png", "continuation.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn basins_classify_a_bistable_case() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("b.csv");
    vibrobot()
        .args([
            "basins",
            "--set",
            "omega=22.9",
            "--grid",
            "x1_0=-3:0:2",
            "--grid",
            "v1_0=-30:0:2",
            "--transient-periods",
            "1500",
            "--out",
        ])
        .arg(&csv)
        .assert()
        .success()
        .stderr(predicate::str::contains("period 2, +0.0436 m/s"))
        .stderr(predicate::str::contains("period 1, +0.0168 m/s"));
    let legend = std::fs::read_to_string(dir.path().join("b.attractors.csv")).unwrap();
    assert!(
        legend.starts_with("attractor,period,speed,cells,label\n"),
        "{legend}"
    );
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1 + 4
    );
}

#[test]
fn an_interrupted_basin_map_keeps_the_cells_it_finished() {
    // A map of 40,000 cells (about 20 s on one thread) stopped after a moment by SIGINT:
    // exit 130, the cells done in the file.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("b.csv");
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args([
            "basins",
            "--grid",
            "x1_0=-0.3:0.3:200",
            "--grid",
            "v1_0=-3:3:200",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&csv)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted: the "), "{stderr}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert!(rows > 0 && rows < 40_000, "{rows} cells kept");
}

#[test]
fn diagrams_and_basin_maps_write_parquet_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("d.parquet");
    vibrobot()
        .args([
            "bifurcate",
            "--param",
            "omega=20:30:2",
            "--record-periods",
            "3",
            "--out",
        ])
        .arg(&d)
        .assert()
        .success();
    let b = dir.path().join("b.parquet");
    vibrobot()
        .args([
            "basins",
            "--grid",
            "x1_0=0:0.01:2",
            "--grid",
            "v1_0=0:1:2",
            "--out",
        ])
        .arg(&b)
        .assert()
        .success();
    for f in [d, b, dir.path().join("b.attractors.parquet")] {
        let bytes = std::fs::read(&f).unwrap();
        assert!(
            bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"),
            "{}",
            f.display()
        );
    }
}
