//! Basins of attraction: for each cell of a grid over two keys (two start keys, `x1_0` and
//! `v1_0` say, or any parameters), the attractor its run settles on, classified by period and
//! speed — the direction of motion included.
//!
//! Each cell runs `transient_periods` periods from its start, then `4·max_period` periods
//! whose samples show its period ([`super::orbit::repeat_period`]); its speed is the
//! platform's advance over the whole periods of the record (a multiple of the period found)
//! over their time. [`classify`] then groups the cells: the same period and speeds within
//! [`SPEED_TOLERANCE`] of the map's largest speed are one attractor (and a period that is a
//! multiple of another's at the same speed, ending near its state, is that one, seen by a
//! cell still spiralling in);
//! cells whose samples repeat with no period up to `max_period` form one class of their own,
//! but for those whose speed is a periodic attractor's: they are on their way there.

use super::orbit::{self, check_periods, repeat_period, DEFAULT_MAX_PERIOD};
use crate::error::{ParamError, SimError};
use crate::robot::Params;
use crate::run::RunOptions;

/// Two cells' speeds belong to one attractor where they differ by less than this fraction
/// of the largest speed in the map (or 1e-9 m/s).
pub const SPEED_TOLERANCE: f64 = 1e-3;

/// How each cell runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasinOptions {
    /// Periods run before the record.
    pub transient_periods: u32,
    /// The longest period sought.
    pub max_period: u32,
    /// How each run is integrated.
    pub run: RunOptions,
}

impl Default for BasinOptions {
    fn default() -> Self {
        BasinOptions {
            transient_periods: super::orbit::DEFAULT_TRANSIENT,
            max_period: DEFAULT_MAX_PERIOD,
            run: RunOptions::default(),
        }
    }
}

impl BasinOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_periods("transient_periods", self.transient_periods, 0)?;
        super::orbit::OrbitOptions {
            max_period: self.max_period,
            ..Default::default()
        }
        .validate()
    }
}

/// Where one cell's run settled.
#[derive(Clone, Debug, PartialEq)]
pub struct Settled {
    /// The period its samples repeat with, or `None` (none up to the maximum).
    pub period: Option<u32>,
    /// Its speed, m/s.
    pub speed: f64,
    /// The reduced state at its last sample.
    pub state: Vec<f64>,
}

/// The run of the cell whose parameters are `base` with `values` at `keys`.
pub fn cell(
    base: &Params,
    keys: [&str; 2],
    values: [f64; 2],
    options: &BasinOptions,
) -> Result<Settled, SimError> {
    let p = base.with_values(&[(keys[0], values[0]), (keys[1], values[1])])?;
    let settled = orbit::settle(
        &p,
        options.run,
        options.transient_periods,
        options.max_period,
    )?;
    let (section, rec) = (&settled.section, &settled.record);
    let period = repeat_period(&rec.states, options.max_period, &settled.scale).ok();
    // The speed over whole periods of the attractor: the record's last multiple of k.
    let k = period.unwrap_or(1) as usize;
    let whole = (rec.periods() / k) * k;
    let from = rec.periods() - whole;
    let advance = rec.advance() - rec.advances[from];
    Ok(Settled {
        period,
        speed: advance / (whole as f64 * section.period()),
        state: rec.end().to_vec(),
    })
}

/// Whether the reduced state `a` lies within 5 % of `b`'s largest component of `b`.
fn near(a: &[f64], b: &[f64]) -> bool {
    let size = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 0.05 * size)
}

/// An attractor of a basin map.
#[derive(Clone, Debug, PartialEq)]
pub struct Attractor {
    /// Its period, or `None` for the cells with no period up to the maximum.
    pub period: Option<u32>,
    /// Its speed: the mean of its cells', m/s.
    pub speed: f64,
    /// How many cells settle on it.
    pub cells: usize,
}

impl Attractor {
    /// A label for a legend: `period 1, +0.0738 m/s`, `no period up to 8, -0.0120 m/s`.
    pub fn label(&self, max_period: u32) -> String {
        let period = match self.period {
            Some(k) => format!("period {k}"),
            None => format!("no period up to {max_period}"),
        };
        format!("{period}, {:+.4} m/s", self.speed)
    }
}

/// Group the cells that settled (`None`: a failed cell) into attractors, the most common
/// first; returns them and each cell's attractor index.
pub fn classify(cells: &[Option<&Settled>]) -> (Vec<Attractor>, Vec<Option<usize>>) {
    let largest = cells
        .iter()
        .flatten()
        .map(|c| c.speed.abs())
        .fold(0.0, f64::max);
    let tol = (SPEED_TOLERANCE * largest).max(1e-9);
    // Sort by (period, speed) and cut where the speed jumps by more than the tolerance.
    let mut order: Vec<usize> = (0..cells.len()).filter(|&i| cells[i].is_some()).collect();
    let key = |i: usize| {
        let c = cells[i].expect("settled");
        (c.period.map_or(u32::MAX, |k| k), c.speed)
    };
    order.sort_by(|&a, &b| {
        let (ka, sa) = key(a);
        let (kb, sb) = key(b);
        ka.cmp(&kb).then(sa.total_cmp(&sb))
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        let (k, s) = key(i);
        match groups.last_mut() {
            Some(g)
                if {
                    let (gk, gs) = key(*g.last().expect("a group has a cell"));
                    gk == k && (k == u32::MAX || s - gs <= tol)
                } =>
            {
                g.push(i)
            }
            _ => groups.push(vec![i]),
        }
    }
    // A cell still spiralling into a period-k orbit can return near itself every m·k
    // periods first (a multiplier pair turning by 2π/m per period): a group whose period is
    // a multiple of another's, at the same speed and ending near its state, is that
    // attractor.
    let mut merged: Vec<Vec<usize>> = Vec::new();
    for g in groups {
        let (k, s) = key(g[0]);
        let state = |i: usize| &cells[i].expect("settled").state;
        let into = merged.iter_mut().find(|m| {
            let (mk, ms) = key(m[0]);
            k != u32::MAX
                && mk != u32::MAX
                && k.is_multiple_of(mk)
                && (s - ms).abs() <= tol
                && near(state(g[0]), state(m[0]))
        });
        match into {
            Some(m) => m.extend(g),
            None => merged.push(g),
        }
    }
    // A cell with no period whose speed is a periodic attractor's is on its way there (its
    // transient not over).
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut aperiodic = Vec::new();
    for g in merged {
        if key(g[0]).0 == u32::MAX {
            aperiodic = g;
        } else {
            groups.push(g);
        }
    }
    let mut still = Vec::new();
    for i in aperiodic {
        let s = key(i).1;
        match groups.iter_mut().find(|g| (key(g[0]).1 - s).abs() <= tol) {
            Some(g) => g.push(i),
            None => still.push(i),
        }
    }
    if !still.is_empty() {
        groups.push(still);
    }
    groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
    let mut of_cell = vec![None; cells.len()];
    let attractors = groups
        .iter()
        .enumerate()
        .map(|(id, g)| {
            for &i in g {
                of_cell[i] = Some(id);
            }
            let first = cells[g[0]].expect("settled");
            Attractor {
                period: first.period,
                speed: g
                    .iter()
                    .map(|&i| cells[i].expect("settled").speed)
                    .sum::<f64>()
                    / g.len() as f64,
                cells: g.len(),
            }
        })
        .collect();
    (attractors, of_cell)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settled(period: Option<u32>, speed: f64) -> Settled {
        // A period-2 orbit ends at one of its two points, away from the period-1 ones.
        let state = vec![if period == Some(2) { 5.0 } else { 1.0 }, 0.5];
        Settled {
            period,
            speed,
            state,
        }
    }

    #[test]
    fn cells_group_by_period_and_speed() {
        let cells = [
            settled(Some(1), 0.1),
            settled(Some(1), 0.10000001),
            settled(Some(2), 0.1),
            settled(Some(1), -0.05),
            settled(None, 0.02),
            settled(None, -0.03),
            settled(Some(1), 0.1000002),
            settled(Some(4), 0.1000001),
            settled(None, 0.10000005),
        ];
        let refs: Vec<Option<&Settled>> = cells.iter().map(Some).chain([None]).collect();
        let (attractors, of) = classify(&refs);
        assert_eq!(attractors.len(), 4, "{attractors:?}");
        // The most common first: period 1 at 0.1 (five cells: one seen with period 4, one
        // with none yet).
        assert_eq!(attractors[0].cells, 5);
        assert_eq!(attractors[0].period, Some(1));
        assert_eq!(of[0], of[1]);
        assert_eq!(of[0], of[6]);
        assert_eq!(of[0], of[7]);
        assert_ne!(of[0], of[2]);
        assert_ne!(of[0], of[3]);
        assert_eq!(of[4], of[5], "the cells with no period are one class");
        assert_eq!(of[0], of[8]);
        assert_eq!(of[9], None);
        assert_eq!(attractors[0].label(8), "period 1, +0.1000 m/s");
    }
}
