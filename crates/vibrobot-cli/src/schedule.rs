//! The figure of `vibrobot simulate --schedule SCHEDULE.toml --out DIR`: the platform's speed
//! under the schedule above the drive. The file itself is read by
//! [`vibrobot_input::schedule_file`].

use std::path::Path;

use vibrobot_core::params::ParamSpec;
use vibrobot_core::run::schedule::Leg;
use vibrobot_plot::{LinePlot, Series, Stack, Style};

use crate::output;

pub use vibrobot_input::schedule_file::read;

/// The schedule figure: the platform's mean speed over each drive cycle (`cycles`: the start
/// of each and the platform's position there; the run ends at `end = (t_end, x2_end)`) above
/// the drive's frequency and amplitude, on one time axis.
/// `amplitude` is the robot's `F` (its unit for the label), `None` where its drive has no
/// amplitude (then the panel is left out).
pub fn draw(
    dir: &Path,
    legs: &[Leg],
    cycles: &[(f64, f64)],
    end: (f64, f64),
    amplitude: Option<&ParamSpec>,
) -> anyhow::Result<Vec<String>> {
    let starts: Vec<f64> = cycles.iter().map(|c| c.0).collect();
    let x2: Vec<f64> = cycles.iter().map(|c| c.1).collect();
    // Mean speed over each cycle, drawn as a step over the cycle. The run's end closes the
    // last interval: a remainder shorter than a quarter of the cycle before it joins that
    // cycle, so that the panel spans the run without a spike from a sliver.
    let (mut ends, mut x) = (starts, x2);
    let n = ends.len();
    if n >= 2 && end.0 - ends[n - 1] < 0.25 * (ends[n - 1] - ends[n - 2]) {
        ends.pop();
        x.pop();
    }
    if end.0 > ends[ends.len() - 1] {
        ends.push(end.0);
        x.push(end.1);
    }
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for k in 1..ends.len() {
        let speed = (x[k] - x[k - 1]) / (ends[k] - ends[k - 1]);
        t.extend([ends[k - 1], ends[k]]);
        v.extend([speed, speed]);
    }
    if t.is_empty() {
        return Ok(Vec::new());
    }
    // The drive: each span's ends (a step shows as a vertical jump).
    let (mut ts, mut omega, mut force) = (Vec::new(), Vec::new(), Vec::new());
    for s in legs {
        ts.extend([s.t0, s.t1]);
        omega.extend([s.omega.0, s.omega.1]);
        force.extend([s.force.0, s.force.1]);
    }
    let panel = |title, x_label, y_label, x, y| LinePlot {
        title,
        x_label,
        y_label,
        series: vec![Series { label: "", x, y }],
        points: vec![],
        style: Style::Lines,
        dashes: vec![],
    };
    let amplitude_label = amplitude.map(|s| format!("drive amplitude F, {}", s.unit));
    let mut panels = vec![
        panel(
            "Platform speed under the schedule (mean over each drive cycle) and the drive",
            "",
            "platform speed, m/s",
            &t,
            &v,
        ),
        panel(
            "",
            if amplitude_label.is_some() {
                ""
            } else {
                "time t, s"
            },
            "drive frequency omega, rad/s",
            &ts,
            &omega,
        ),
    ];
    if let Some(label) = &amplitude_label {
        panels.push(panel("", "time t, s", label, &ts, &force));
    }
    let stack = Stack { panels };
    output::save_figure(dir, "schedule", |path| stack.write(path))
}
