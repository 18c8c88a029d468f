//! What the steady-state analysis tells its callers, built once for every front end: the
//! orbit's [`Report`] (`vibrobot orbit --json`, the dict of `vibrobot.orbit`) and the
//! [`Frame`]s of the diagrams, branches and basin maps (the CSV and Parquet files of the
//! CLI, the DataFrames of Python).

use super::basins::{Attractor, Settled};
use super::continuation::Branch;
use super::diagram::DiagramRun;
use super::orbit::Orbit;
use crate::report::{Field, Report};

/// One column of a [`Frame`].
#[derive(Clone, Debug, PartialEq)]
pub enum Cells {
    /// Real numbers (`NaN` where a row has none).
    Real(Vec<f64>),
    /// Whole numbers.
    Count(Vec<u64>),
    /// Text.
    Text(Vec<String>),
    /// Flags (`true`, `false` in a CSV file).
    Flag(Vec<bool>),
}

impl Cells {
    /// Its length.
    pub fn len(&self) -> usize {
        match self {
            Cells::Real(v) => v.len(),
            Cells::Count(v) => v.len(),
            Cells::Text(v) => v.len(),
            Cells::Flag(v) => v.len(),
        }
    }
    /// Whether it is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A table: named columns of one length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// The columns in order.
    pub columns: Vec<(String, Cells)>,
}

impl Frame {
    /// Its rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }
    /// Append a column.
    pub fn push(&mut self, name: impl Into<String>, cells: Cells) {
        debug_assert!(self.columns.is_empty() || cells.len() == self.rows());
        self.columns.push((name.into(), cells));
    }
    /// The column `name`.
    pub fn column(&self, name: &str) -> Option<&Cells> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }
}

fn pairs(m: &[(f64, f64)]) -> Field {
    Field::List(
        m.iter()
            .map(|&(re, im)| Field::List(vec![re.into(), im.into()]))
            .collect(),
    )
}

/// The orbit's report: `period_multiple`, `multipliers` (`[re, im]` pairs, largest modulus
/// first), `stable`, `stability` (`stable`, `unstable` or `neutral`), `spectral_radius`, `steady_speed`, `advance_per_period`,
/// `impacts_per_period`, `events_per_period`, `start` (the keys that start a run on it),
/// `fixed_point` (the reduced state by component), `period` (the drive's, s),
/// `newton_iterations`, `residual` and `jacobian` (how `DP^k` was computed).
pub fn orbit_report(o: &Orbit) -> Report {
    let mut r = Report::new();
    r.push("period_multiple", o.period_multiple);
    r.push("multipliers", pairs(&o.multipliers));
    r.push("stable", o.stable);
    r.push("stability", o.stability());
    r.push("spectral_radius", o.spectral_radius());
    r.push("steady_speed", o.steady_speed);
    r.push("advance_per_period", o.advance_per_period);
    r.push("impacts_per_period", o.impacts_per_period);
    r.push("events_per_period", o.events_per_period);
    let mut start = Report::new();
    for &(k, v) in &o.start {
        start.push(k, v);
    }
    r.push("start", start);
    let mut fixed = Report::new();
    for (n, v) in o.names.iter().zip(&o.fixed_point) {
        fixed.push(n.clone(), *v);
    }
    r.push("fixed_point", fixed);
    r.push("period", o.period);
    r.push("newton_iterations", o.newton_iterations);
    r.push("residual", o.residual);
    r.push("jacobian", o.jacobian.name());
    r
}

/// The frame of an orbit diagram: one row per recorded period of each run, in the order of
/// `runs` — the parameter (`key`), the run's `direction`, the `sample` (0 for the first
/// recorded period), the reduced state's components (`names`), the platform's `advance`
/// over that period (m) and its `speed` (advance over the period, m/s), the run's
/// `mean_speed` over its record, and `status` (`ok`, or the error of a run that failed: one
/// row of `NaN`s).
pub fn diagram_frame(
    key: &str,
    names: &[String],
    runs: &[(f64, Result<DiagramRun, String>)],
) -> Frame {
    let rows: usize = runs
        .iter()
        .map(|(_, r)| r.as_ref().map_or(1, |r| r.samples.len()))
        .sum();
    let d = names.len();
    let mut value = Vec::with_capacity(rows);
    let mut direction = Vec::with_capacity(rows);
    let mut sample = Vec::with_capacity(rows);
    let mut comps = vec![Vec::with_capacity(rows); d];
    let mut advance = Vec::with_capacity(rows);
    let mut speed = Vec::with_capacity(rows);
    let mut mean = Vec::with_capacity(rows);
    let mut status = Vec::with_capacity(rows);
    for (v, run) in runs {
        match run {
            Ok(r) => {
                for (n, (s, a)) in r.samples.iter().zip(&r.advances).enumerate() {
                    value.push(*v);
                    direction.push(r.direction.name().to_string());
                    sample.push(n as u64);
                    for (c, x) in comps.iter_mut().zip(s) {
                        c.push(*x);
                    }
                    advance.push(*a);
                    speed.push(a / r.period);
                    mean.push(r.mean_speed);
                    status.push(crate::study::sweep::STATUS_OK.to_string());
                }
            }
            Err(e) => {
                value.push(*v);
                direction.push(String::new());
                sample.push(0);
                for c in &mut comps {
                    c.push(f64::NAN);
                }
                advance.push(f64::NAN);
                speed.push(f64::NAN);
                mean.push(f64::NAN);
                status.push(e.clone());
            }
        }
    }
    let mut f = Frame::default();
    f.push(key, Cells::Real(value));
    f.push("direction", Cells::Text(direction));
    f.push("sample", Cells::Count(sample));
    for (n, c) in names.iter().zip(comps) {
        f.push(n.clone(), Cells::Real(c));
    }
    f.push("advance", Cells::Real(advance));
    f.push("speed", Cells::Real(speed));
    f.push("mean_speed", Cells::Real(mean));
    f.push("status", Cells::Text(status));
    f
}

/// The frame of a basin map: one row per cell (the first key varying slowest) — the two
/// keys' values, the `attractor` (its index in `attractors`, most common first; empty for a
/// failed cell), its `period` (0: none up to the maximum), its `speed` (m/s), the reduced
/// state at the cell's last sample, and `status`.
pub fn basin_frame(
    keys: [&str; 2],
    names: &[String],
    cells: &[([f64; 2], Result<Settled, String>)],
    of_cell: &[Option<usize>],
) -> Frame {
    let n = cells.len();
    let d = names.len();
    let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut attractor = Vec::with_capacity(n);
    let mut period = Vec::with_capacity(n);
    let mut speed = Vec::with_capacity(n);
    let mut comps = vec![Vec::with_capacity(n); d];
    let mut status = Vec::with_capacity(n);
    for ((values, cell), id) in cells.iter().zip(of_cell) {
        a.push(values[0]);
        b.push(values[1]);
        attractor.push(id.map_or(String::new(), |i| i.to_string()));
        match cell {
            Ok(c) => {
                period.push(u64::from(c.period.unwrap_or(0)));
                speed.push(c.speed);
                for (col, x) in comps.iter_mut().zip(&c.state) {
                    col.push(*x);
                }
                status.push(crate::study::sweep::STATUS_OK.to_string());
            }
            Err(e) => {
                period.push(0);
                speed.push(f64::NAN);
                for col in &mut comps {
                    col.push(f64::NAN);
                }
                status.push(e.clone());
            }
        }
    }
    let mut f = Frame::default();
    f.push(keys[0], Cells::Real(a));
    f.push(keys[1], Cells::Real(b));
    f.push("attractor", Cells::Text(attractor));
    f.push("period", Cells::Count(period));
    f.push("speed", Cells::Real(speed));
    for (name, c) in names.iter().zip(comps) {
        f.push(name.clone(), Cells::Real(c));
    }
    f.push("status", Cells::Text(status));
    f
}

/// The attractors of a basin map: `attractor` (index), `period` (0: none up to the
/// maximum), `speed` (m/s), `cells`, `label`.
pub fn attractors_frame(attractors: &[Attractor], max_period: u32) -> Frame {
    let mut f = Frame::default();
    f.push(
        "attractor",
        Cells::Count((0..attractors.len() as u64).collect()),
    );
    f.push(
        "period",
        Cells::Count(
            attractors
                .iter()
                .map(|a| u64::from(a.period.unwrap_or(0)))
                .collect(),
        ),
    );
    f.push(
        "speed",
        Cells::Real(attractors.iter().map(|a| a.speed).collect()),
    );
    f.push(
        "cells",
        Cells::Count(attractors.iter().map(|a| a.cells as u64).collect()),
    );
    f.push(
        "label",
        Cells::Text(attractors.iter().map(|a| a.label(max_period)).collect()),
    );
    f
}

/// The frame of a branch's points: `point`, the parameter, the fixed point's components,
/// `steady_speed`, `advance_per_period`, `impacts_per_period`, `events_per_period`,
/// `stable`, `spectral_radius`, and each multiplier as `mu{i}_re`, `mu{i}_im` (largest
/// modulus first).
pub fn branch_frame(b: &Branch) -> Frame {
    let mut f = Frame::default();
    let p = &b.points;
    f.push("point", Cells::Count((0..p.len() as u64).collect()));
    f.push(
        b.key.clone(),
        Cells::Real(p.iter().map(|x| x.value).collect()),
    );
    for (i, n) in b.names.iter().enumerate() {
        f.push(
            n.clone(),
            Cells::Real(p.iter().map(|x| x.state[i]).collect()),
        );
    }
    f.push(
        "steady_speed",
        Cells::Real(p.iter().map(|x| x.steady_speed).collect()),
    );
    f.push(
        "advance_per_period",
        Cells::Real(p.iter().map(|x| x.advance_per_period).collect()),
    );
    f.push(
        "impacts_per_period",
        Cells::Real(p.iter().map(|x| x.impacts_per_period).collect()),
    );
    f.push(
        "events_per_period",
        Cells::Real(p.iter().map(|x| x.events_per_period).collect()),
    );
    f.push("stable", Cells::Flag(p.iter().map(|x| x.stable).collect()));
    f.push(
        "spectral_radius",
        Cells::Real(
            p.iter()
                .map(|x| super::orbit::spectral_radius(&x.multipliers))
                .collect(),
        ),
    );
    for i in 0..b.names.len() {
        f.push(
            format!("mu{}_re", i + 1),
            Cells::Real(p.iter().map(|x| x.multipliers[i].0).collect()),
        );
        f.push(
            format!("mu{}_im", i + 1),
            Cells::Real(p.iter().map(|x| x.multipliers[i].1).collect()),
        );
    }
    f
}

/// The frame of a branch's bifurcations: `kind`, the parameter's value there, the points it
/// lies between (`after`, `before`), and the multiplier that crossed (`mu_re`, `mu_im`;
/// `NaN` for grazing and stick changes).
pub fn bifurcations_frame(b: &Branch) -> Frame {
    let x = &b.bifurcations;
    let mut f = Frame::default();
    f.push(
        "kind",
        Cells::Text(x.iter().map(|y| y.kind.name().to_string()).collect()),
    );
    f.push(
        b.key.clone(),
        Cells::Real(x.iter().map(|y| y.value).collect()),
    );
    f.push(
        "after",
        Cells::Count(x.iter().map(|y| y.between.0 as u64).collect()),
    );
    f.push(
        "before",
        Cells::Count(x.iter().map(|y| y.between.1 as u64).collect()),
    );
    f.push(
        "mu_re",
        Cells::Real(x.iter().map(|y| y.multiplier.0).collect()),
    );
    f.push(
        "mu_im",
        Cells::Real(x.iter().map(|y| y.multiplier.1).collect()),
    );
    f
}
