//! The core's tables ([`Frame`]) as CSV or Parquet files: the outputs of `bifurcate`,
//! `basins` and `continue`, written through a temporary file renamed into place.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use anyhow::{anyhow, Context, Result};
use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use vibrobot_core::report::Real;
use vibrobot_core::steady::tables::{Cells, Frame};

use crate::table::{sibling, Format};

/// Write `frame` to `path`, CSV or Parquet by its extension: numbers in their shortest
/// round-trip form, `NaN` as an empty CSV cell.
pub fn write(frame: &Frame, path: &Path) -> Result<()> {
    let format =
        Format::of(path).ok_or_else(|| anyhow!("`{}`: use .csv or .parquet", path.display()))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))?;
    }
    let tmp = sibling(path, ".tmp");
    let file = File::create(&tmp).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    let mut out = std::io::BufWriter::new(file);
    match format {
        Format::Csv => write_csv(frame, &mut out)?,
        Format::Parquet => write_parquet(frame, &mut out)?,
    }
    out.flush()
        .with_context(|| format!("cannot write `{}`", tmp.display()))?;
    drop(out);
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot move `{}` into place", tmp.display()))
}

fn real(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        Real(v).to_string()
    }
}

fn write_csv<W: Write>(frame: &Frame, out: &mut W) -> Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(frame.columns.iter().map(|(n, _)| n.as_str()))?;
    for i in 0..frame.rows() {
        w.write_record(frame.columns.iter().map(|(_, c)| match c {
            Cells::Real(v) => real(v[i]),
            Cells::Count(v) => v[i].to_string(),
            Cells::Text(v) => v[i].clone(),
            Cells::Flag(v) => v[i].to_string(),
        }))?;
    }
    w.flush()?;
    Ok(())
}

fn write_parquet<W: Write + Send>(frame: &Frame, out: W) -> Result<()> {
    let fields = frame
        .columns
        .iter()
        .map(|(name, c)| {
            let (physical, logical) = match c {
                Cells::Real(_) => (PhysicalType::DOUBLE, None),
                Cells::Count(_) => (PhysicalType::INT64, None),
                Cells::Text(_) => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
                Cells::Flag(_) => (PhysicalType::BOOLEAN, None),
            };
            Ok(Arc::new(
                Type::primitive_type_builder(name, physical)
                    .with_repetition(Repetition::REQUIRED)
                    .with_logical_type(logical)
                    .build()?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let schema = Arc::new(
        Type::group_type_builder("table")
            .with_fields(fields)
            .build()?,
    );
    let props = WriterProperties::builder()
        .set_created_by(format!("vibrobot {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut writer = SerializedFileWriter::new(out, schema, Arc::new(props))?;
    let mut group = writer.next_row_group()?;
    let mut columns = frame.columns.iter();
    while let Some(mut col) = group.next_column()? {
        let (_, cells) = columns.next().expect("a column per field");
        match cells {
            Cells::Real(v) => {
                col.typed::<DoubleType>().write_batch(v, None, None)?;
            }
            Cells::Count(v) => {
                let v: Vec<i64> = v.iter().map(|&n| n as i64).collect();
                col.typed::<Int64Type>().write_batch(&v, None, None)?;
            }
            Cells::Text(v) => {
                let v: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
            }
            Cells::Flag(v) => {
                col.typed::<BoolType>().write_batch(v, None, None)?;
            }
        }
        col.close()?;
    }
    group.close()?;
    writer.close()?;
    Ok(())
}
