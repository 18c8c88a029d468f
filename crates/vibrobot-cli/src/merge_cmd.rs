//! `vibrobot merge`: the part files of a sharded sweep joined into exactly the file a single
//! run writes, refusing parts that overlap, are missing, are incomplete or come from another
//! sweep.

use std::collections::HashSet;
use std::path::PathBuf;

use anyhow::anyhow;
use vibrobot_core::study::sweep::Grid;

use crate::failure::{input, run_err, Failure};
use crate::table::{check_out, describe, Row, RunInfo, Table};
use crate::table_plot::{check_plot, plot_table, PlotArgs};

/// Arguments of `vibrobot merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Part files written by `vibrobot sweep --shard` (CSV or Parquet).
    #[arg(value_name = "PART", required = true)]
    parts: Vec<PathBuf>,
    /// Merged result: .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    plot: PlotArgs,
}

/// `vibrobot merge`.
pub fn merge(args: MergeArgs) -> Result<(), Failure> {
    check_out(&args.out).map_err(input)?;
    let mut parts = Vec::with_capacity(args.parts.len());
    for p in &args.parts {
        check_part(p, &args.out).map_err(input)?;
        parts.push(Table::read(p).map_err(input)?);
    }
    let whole = parts[0].info.whole();
    if let Some(p) = &args.plot.plot {
        check_plot(p, &whole.grid, &args.plot.plot_field)?;
    }
    for (t, path) in parts.iter().zip(&args.parts).skip(1) {
        if t.info.whole() != whole {
            return Err(input(anyhow!(
                "`{}` is from a different sweep than `{}`:\n  {}\n  {}",
                path.display(),
                args.parts[0].display(),
                describe(&t.info),
                describe(&parts[0].info)
            )));
        }
    }
    for (t, path) in parts.iter().zip(&args.parts) {
        if t.rows.len() as u64 != t.info.len() {
            return Err(input(anyhow!(
                "`{}` holds {} of the {} points of its shard{}: it is incomplete",
                path.display(),
                t.rows.len(),
                t.info.len(),
                t.info.shard.map(|s| format!(" {s}")).unwrap_or_default()
            )));
        }
    }
    let total = whole.grid.len();
    let mut owner: Vec<Option<usize>> = vec![None; total as usize];
    for (k, t) in parts.iter().enumerate() {
        for r in &t.rows {
            if let Some(other) = owner[r.index as usize] {
                return Err(input(anyhow!(
                    "`{}` and `{}` both hold point {} ({}): the parts overlap{}",
                    args.parts[other].display(),
                    args.parts[k].display(),
                    r.index,
                    point_text(&whole.grid, r.index),
                    shard_pair(&parts[other].info, &t.info)
                )));
            }
            owner[r.index as usize] = Some(k);
        }
    }
    let missing: Vec<u64> = (0..total)
        .filter(|&i| owner[i as usize].is_none())
        .collect();
    if let Some(&first) = missing.first() {
        return Err(input(anyhow!(
            "{} of the {} points are in no part (the first is point {first}, {}){}",
            missing.len(),
            total,
            point_text(&whole.grid, first),
            missing_shards(&parts)
        )));
    }
    let mut rows: Vec<Row> = parts.into_iter().flat_map(|t| t.rows).collect();
    rows.sort_by_key(|r| r.index);
    let table = Table { info: whole, rows };
    table.write(&args.out).map_err(run_err)?;
    eprintln!(
        "merged {} parts, {} points; wrote {}",
        args.parts.len(),
        total,
        args.out.display()
    );
    if let Some(p) = &args.plot.plot {
        plot_table(&table, p, &args.plot.plot_field).map_err(run_err)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn point_text(grid: &Grid, index: u64) -> String {
    grid.axes()
        .iter()
        .zip(grid.values(index))
        .map(|(a, v)| format!("{} = {v}", a.key))
        .collect::<Vec<_>>()
        .join(", ")
}

fn shard_pair(a: &RunInfo, b: &RunInfo) -> String {
    let name = |i: &RunInfo| {
        i.shard
            .map_or("the whole grid".to_string(), |s| format!("shard {s}"))
    };
    format!(" ({} and {})", name(a), name(b))
}

/// Which shards are absent, when all parts slice the grid the same way.
fn missing_shards(parts: &[Table]) -> String {
    let Some(first) = parts[0].info.shard else {
        return String::new();
    };
    if parts.iter().any(|t| {
        t.info
            .shard
            .is_none_or(|s| s.count != first.count || s.layout != first.layout)
    }) {
        return String::new();
    }
    let present: HashSet<u64> = parts
        .iter()
        .filter_map(|t| t.info.shard.map(|s| s.index))
        .collect();
    let absent: Vec<String> = (0..first.count)
        .filter(|i| !present.contains(i))
        .map(|i| format!("{i}/{}", first.count))
        .collect();
    format!(
        "; missing shard{}: {}",
        if absent.len() == 1 { "" } else { "s" },
        absent.join(", ")
    )
}

/// A part must be a regular file (a FIFO blocked the merge for ever) and not the output itself
/// (`merge p0.csv p1.csv --out p0.csv` destroyed the part it read).
fn check_part(part: &std::path::Path, out: &std::path::Path) -> anyhow::Result<()> {
    let meta = std::fs::metadata(part)
        .map_err(|e| anyhow!("cannot read the part `{}`: {e}", part.display()))?;
    if !meta.is_file() {
        return Err(anyhow!(
            "the part `{}` is not a regular file: a part is a sweep's CSV or Parquet file",
            part.display()
        ));
    }
    let same = |a: &std::path::Path| std::fs::canonicalize(a).ok();
    if same(part).is_some() && same(part) == same(out) {
        return Err(anyhow!(
            "`--out {}` is the part `{}`: the merge would write over what it reads; name \
             another file",
            out.display(),
            part.display()
        ));
    }
    Ok(())
}
