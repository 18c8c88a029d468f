//! The plot of a sweep's table (`sweep --plot`, `merge --plot`): a line plot with markers over
//! one grid key, a heat map over two; axis labels from the core's tables.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use vibrobot_core::robots::library_spec;
use vibrobot_core::run::measure::measurement;
use vibrobot_core::study::sweep::{measurement_fields, Grid, SweepError};
use vibrobot_core::Params;
use vibrobot_plot::{HeatMap, LinePlot, Series, Style};

use crate::failure::{input, Failure};
use crate::table::{check_writable, Row, Table};

/// The plot of a sweep's result.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// Also draw the result: .png or .svg (a line plot for one grid key, a heat map for two).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Measurement drawn by --plot.
    #[arg(
        long,
        value_name = "NAME",
        default_value = "mean_speed",
        requires = "plot"
    )]
    pub plot_field: String,
}

/// A `--plot` file: `FILE.png` or `FILE.svg`, where a file can be written (checked before
/// any work).
pub fn check_figure(plot: &Path) -> Result<(), Failure> {
    let ext = plot
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "svg")) {
        return Err(input(anyhow!(
            "`--plot {}`: name it FILE.png or FILE.svg",
            plot.display()
        )));
    }
    check_writable("--plot", plot).map_err(input)
}

/// A sweep's `--plot` and `--plot-field`, checked before any work.
pub fn check_plot(plot: &Path, grid: &Grid, field: &str) -> Result<(), Failure> {
    check_figure(plot)?;
    if grid.axes().len() > 2 {
        return Err(input(anyhow!(
            "`--plot` draws one grid key (a line plot) or two (a heat map); this grid has {}",
            grid.axes().len()
        )));
    }
    if !measurement_fields().iter().any(|(n, _)| *n == field) {
        return Err(input(anyhow!(
            "`--plot-field {field}` is not a measurement; choose one of: {}",
            measurement_fields()
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(())
}

/// Meaning and unit of a measurement, for axis labels.
fn field_label(field: &str) -> (&'static str, &'static str) {
    measurement(field).map_or(("", "-"), |m| (m.meaning, m.unit))
}

fn with_unit(text: &str, unit: &str) -> String {
    if unit == "-" {
        text.to_string()
    } else {
        format!("{text}, {unit}")
    }
}

/// Axis label of a grid key: meaning, key and unit, as the robot of `base` has them (a drive's
/// amplitude is a force or a voltage), else as the library does. A long meaning loses its
/// parenthesis and is cut at a word ([`MAX_MEANING`] characters), so that the key and unit
/// always fit on the axis.
pub fn key_label(base: &Params, key: &str) -> String {
    let spec = base
        .spec(key)
        .map(|(_, s)| s)
        .or_else(|| library_spec(key))
        .expect("grid keys are parameters");
    with_unit(&format!("{} {key}", short_meaning(spec.meaning)), spec.unit)
}

/// The most characters of a meaning in an axis label.
pub const MAX_MEANING: usize = 48;

/// `meaning` without its parenthesis, cut at a word to at most [`MAX_MEANING`] characters
/// (with `…`).
fn short_meaning(meaning: &str) -> String {
    let bare = meaning.split(" (").next().unwrap_or(meaning).trim_end();
    if bare.chars().count() <= MAX_MEANING {
        return bare.to_string();
    }
    let mut out = String::new();
    for word in bare.split(' ') {
        if out.chars().count() + word.chars().count() + 1 > MAX_MEANING - 1 {
            break;
        }
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(word);
    }
    out + "…"
}

#[cfg(test)]
mod label_tests {
    use super::*;

    #[test]
    fn long_meanings_are_shortened_at_a_word() {
        assert_eq!(
            short_meaning("initial height above the rest height on the legs (0: at rest)"),
            "initial height above the rest height on the legs"
        );
        assert_eq!(
            short_meaning("excitation circular frequency"),
            "excitation circular frequency"
        );
        let cut = short_meaning(
            "rear rotor's speed over the front one's turning the other way when negative ever",
        );
        assert!(
            cut.ends_with('…') && cut.chars().count() <= MAX_MEANING,
            "{cut}"
        );
        let p = Params::of("jumping").unwrap();
        assert_eq!(
            key_label(&p, "y_0"),
            "initial height above the rest height on the legs y_0, m"
        );
    }
}

/// Axis label of a measurement.
pub fn field_axis_label(field: &str) -> String {
    let (meaning, unit) = field_label(field);
    with_unit(&format!("{meaning} ({field})"), unit)
}

/// Draw `field` of a table: a line plot with markers over one grid key, a heat map over two.
pub fn plot_table(table: &Table, path: &Path, field: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow!("cannot create `{}`: {e}", dir.display()))?;
    }
    let k = measurement_fields()
        .iter()
        .position(|(n, _)| *n == field)
        .ok_or_else(|| anyhow!("unknown measurement `{field}`"))?;
    let value = |r: &Row| r.fields.as_ref().map_or(f64::NAN, |f| f[k].as_f64());
    let axes = table.info.grid.axes();
    let (meaning, _) = field_label(field);
    let mut title = meaning.to_string();
    if let Some(first) = title.get_mut(0..1) {
        first.make_ascii_uppercase();
    }
    match axes {
        [a] => {
            let (x, y): (Vec<f64>, Vec<f64>) = table
                .rows
                .iter()
                .map(|r| (r.grid[0], value(r)))
                .filter(|(_, y)| y.is_finite())
                .unzip();
            if x.is_empty() {
                return Err(anyhow!("no point of the sweep finished: nothing to plot"));
            }
            let title = format!("{title} over {}", a.key);
            let x_label = key_label(&table.info.base, a.key);
            let y_label = field_axis_label(field);
            LinePlot {
                title: &title,
                x_label: &x_label,
                y_label: &y_label,
                series: vec![Series {
                    label: field,
                    x: &x,
                    y: &y,
                }],
                points: vec![],
                style: Style::LinesAndMarkers,
                dashes: vec![],
            }
            .write(path)?;
        }
        [a, b] => {
            let x: Vec<f64> = a.values().collect();
            let y: Vec<f64> = b.values().collect();
            // Rows are a-major (b fastest); the heat map wants z[j·nx + i] at (x[i], y[j]).
            let (nx, ny) = (x.len(), y.len());
            let mut z = vec![f64::NAN; nx * ny];
            for r in &table.rows {
                let c = table.info.grid.coordinates(r.index);
                z[c[1] as usize * nx + c[0] as usize] = value(r);
            }
            let title = format!("{title} over ({}, {})", a.key, b.key);
            let (x_label, y_label) = (
                key_label(&table.info.base, a.key),
                key_label(&table.info.base, b.key),
            );
            let z_label = field_axis_label(field);
            HeatMap {
                title: &title,
                x_label: &x_label,
                y_label: &y_label,
                z_label: &z_label,
                x: &x,
                y: &y,
                z: &z,
                level: None,
                marks: &[],
            }
            .write(path)?;
        }
        _ => return Err(SweepError::NoAxes.into()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vibrobot_core::study::sweep::measurement_fields;

    #[test]
    fn labels_carry_units() {
        assert_eq!(
            key_label(&Params::default(), "omega"),
            "excitation circular frequency omega, rad/s"
        );
        assert_eq!(
            key_label(&Params::default(), "f1"),
            "friction coefficient platform-ground f1"
        );
        let coil = Params::of("electromagnetic").unwrap();
        assert_eq!(key_label(&coil, "F"), "supply voltage amplitude F, V");
        assert_eq!(
            field_axis_label("mean_speed"),
            "mean platform speed (mean_speed), m/s"
        );
        for (name, _) in measurement_fields() {
            assert!(!field_label(name).0.is_empty(), "{name} has no label");
        }
    }
}
