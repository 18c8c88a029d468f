//! Sweep tables on disk: CSV and Parquet files, shard parts, and the journal that makes a sweep
//! resumable.
//!
//! A table has one row per grid point in index order: the grid values, every measurement of
//! `simulate --json`, and `status`. Numbers are written in Rust's shortest round-trip form, so
//! every value reads back to the identical `f64`, and the same rows always give the same bytes.
//!
//! Three kinds of file share the columns:
//!
//! * the **result** (`--out FILE.csv|FILE.parquet`): a plain CSV, or a Parquet file whose
//!   key-value metadata `vibrobot-sweep` describes the run;
//! * a **part** (`--shard I/N`): the same, but a CSV part starts with one line
//!   `# vibrobot-sweep {JSON}` so that `merge` knows the grid and which shard it holds;
//! * the **journal** (`FILE.journal`, while a sweep runs): that line, then `index,`, the
//!   columns and `,crc32`, then rows appended as points finish, in completion order, each
//!   ending in its checksum: a comma and the CRC-32 (IEEE) of the row's bytes before that
//!   comma, as 8 lowercase hexadecimal digits ([`push_checked_line`]). `--resume` refuses a
//!   row that fails its checksum (it was changed after it was written), naming its line; a
//!   last row without its newline is one cut short by a kill, and is dropped.
//!
//! Only the journal carries checksums: results and parts are as they were.

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{anyhow, bail, Context, Result};
use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;
use serde_json::json;
use vibrobot_core::robots::default_robot;
use vibrobot_core::study::sweep::{
    csv_cell, csv_record, measurement_fields, row_cells, status, Axis, Grid, Layout, Shard, Spacing,
};
use vibrobot_core::Params;
use vibrobot_core::{SimError, Summary, Value};

/// Marks the metadata line of CSV parts and journals, and names the Parquet metadata key.
pub const META_KEY: &str = "vibrobot-sweep";
/// Version of the file layout, part of the metadata.
const FORMAT: u32 = 1;
/// Rows per Parquet row group.
const ROW_GROUP: usize = 1 << 20;

/// Everything that determines a sweep's rows: the grid, the parameters it starts from, the
/// run options, and which shard is computed (`None`: the whole grid, as one result).
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The grid.
    pub grid: Grid,
    /// Parameters of every point before the grid's keys are set.
    pub base: Params,
    /// `--steady-periods`.
    pub steady_periods: Option<u32>,
    /// The shard this file holds.
    pub shard: Option<Shard>,
}

impl RunInfo {
    /// Column names of the table.
    pub fn columns(&self) -> Vec<String> {
        self.grid.column_names()
    }

    /// The shard's point indices, ascending.
    pub fn indices(&self) -> impl Iterator<Item = u64> + Clone {
        self.shard.unwrap_or(Shard::WHOLE).indices(self.grid.len())
    }

    /// Number of points in the shard.
    pub fn len(&self) -> u64 {
        self.shard.unwrap_or(Shard::WHOLE).len(self.grid.len())
    }

    /// The same run, as a whole result.
    pub fn whole(&self) -> RunInfo {
        RunInfo {
            shard: None,
            ..self.clone()
        }
    }

    /// The metadata as one line of JSON.
    pub fn to_json(&self) -> String {
        let grid: Vec<_> = self
            .grid
            .axes()
            .iter()
            .map(|a| match a.spacing() {
                Spacing::Even { start, stop, count } => {
                    json!({"key": a.key, "start": start, "stop": stop, "count": count})
                }
                Spacing::Values(values) => json!({"key": a.key, "values": values}),
            })
            .collect();
        let base: serde_json::Map<String, serde_json::Value> = self
            .base
            .iter()
            .map(|(s, v)| (s.key.to_string(), json!(v)))
            .collect();
        let shard = self
            .shard
            .map(|s| json!({"index": s.index, "count": s.count, "layout": s.layout.name()}));
        let mut info = json!({
            "format": FORMAT,
            "vibrobot": env!("CARGO_PKG_VERSION"),
            "grid": grid,
            "base": base,
            "method": "event",
            "steady_periods": self.steady_periods,
            "shard": shard,
            "columns": self.columns(),
        });
        // The default robot is the one of files without `model` (those of earlier versions
        // too), so its files carry none.
        let robot = self.base.robot();
        if robot.name() != default_robot().name() {
            info["model"] = json!(robot.name());
        }
        info.to_string()
    }

    /// Read the metadata back.
    pub fn from_json(text: &str) -> Result<RunInfo> {
        let v: serde_json::Value = serde_json::from_str(text).context("metadata is not JSON")?;
        if v["format"] != json!(FORMAT) || v["vibrobot"] != json!(env!("CARGO_PKG_VERSION")) {
            bail!(
                "written by vibrobot {} (file format {}); this is vibrobot {} (format {FORMAT})",
                v["vibrobot"],
                v["format"],
                env!("CARGO_PKG_VERSION")
            );
        }
        let num = |v: &serde_json::Value, what: &str| {
            v.as_f64()
                .ok_or_else(|| anyhow!("metadata: `{what}` is not a number"))
        };
        let count = |v: &serde_json::Value, what: &str| {
            v.as_u64()
                .ok_or_else(|| anyhow!("metadata: `{what}` is not a whole number"))
        };
        let mut base = match &v["model"] {
            serde_json::Value::Null => Params::default(),
            name => Params::of(name.as_str().context("metadata: `model` is not a name")?)?,
        };
        let mut axes = Vec::new();
        for a in v["grid"].as_array().context("metadata: no grid")? {
            let key = a["key"].as_str().context("metadata: axis without key")?;
            let axis = match a["values"].as_array() {
                Some(values) => {
                    let values = values
                        .iter()
                        .map(|v| num(v, "values"))
                        .collect::<Result<Vec<_>>>()?;
                    Axis::explicit(&base, key, values)?
                }
                None => Axis::new(
                    &base,
                    key,
                    num(&a["start"], "start")?,
                    num(&a["stop"], "stop")?,
                    count(&a["count"], "count")?,
                )?,
            };
            axes.push(axis);
        }
        let grid = Grid::new(axes, u64::MAX)?;
        for s in base.table() {
            base.set(s.key, num(&v["base"][s.key], s.key)?)?;
        }
        let steady_periods = match &v["steady_periods"] {
            serde_json::Value::Null => None,
            n => Some(u32::try_from(count(n, "steady_periods")?)?),
        };
        let shard = match &v["shard"] {
            serde_json::Value::Null => None,
            s => {
                let layout = match s["layout"].as_str() {
                    Some("interleaved") => Layout::Interleaved,
                    Some("contiguous") => Layout::Contiguous,
                    other => bail!("metadata: unknown shard layout {other:?}"),
                };
                Some(Shard::new(
                    count(&s["index"], "shard index")?,
                    count(&s["count"], "shard count")?,
                    layout,
                )?)
            }
        };
        let info = RunInfo {
            grid,
            base,
            steady_periods,
            shard,
        };
        if v["columns"] != json!(info.columns()) {
            bail!("metadata: the columns do not match the grid");
        }
        Ok(info)
    }
}

/// One grid point's row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Point index in the grid.
    pub index: u64,
    /// Grid values, one per axis.
    pub grid: Vec<f64>,
    /// The measurements, in `Summary::fields` order; `None` when the run failed.
    pub fields: Option<Vec<Value>>,
    /// `ok` or the error.
    pub status: String,
}

impl Row {
    /// The row of point `index` (grid values `grid`) that ended with `outcome`.
    pub fn new(index: u64, grid: Vec<f64>, outcome: &Result<Summary, SimError>) -> Row {
        Row {
            index,
            grid,
            fields: outcome
                .as_ref()
                .ok()
                .map(|s| s.fields().iter().map(|(_, v)| *v).collect()),
            status: status(outcome),
        }
    }

    /// The cells as text, shortest round-trip numbers, failed measurements empty
    /// ([`row_cells`]).
    fn cells(&self) -> Vec<String> {
        row_cells(&self.grid, self.fields.as_deref(), &self.status)
    }

    /// Parse cells written by [`Row::cells`] for point `index` of `info`'s grid.
    fn parse(info: &RunInfo, index: u64, cells: &[&str]) -> Result<Row> {
        let n_grid = info.grid.axes().len();
        let kinds = measurement_fields();
        if cells.len() != n_grid + kinds.len() + 1 {
            bail!(
                "has {} cells, expected {}",
                cells.len(),
                n_grid + kinds.len() + 1
            );
        }
        let real = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| anyhow!("`{s}` is not a number"))
        };
        let grid = cells[..n_grid]
            .iter()
            .map(|s| real(s))
            .collect::<Result<Vec<_>>>()?;
        let measured = &cells[n_grid..n_grid + kinds.len()];
        let fields = if measured.iter().all(|s| s.is_empty()) {
            None
        } else {
            let mut f = Vec::with_capacity(kinds.len());
            for (s, (_, kind)) in measured.iter().zip(&kinds) {
                f.push(match kind {
                    Value::Real(_) => Value::Real(real(s)?),
                    Value::Count(_) => Value::Count(
                        s.parse()
                            .map_err(|_| anyhow!("`{s}` is not a whole number"))?,
                    ),
                });
            }
            Some(f)
        };
        let row = Row {
            index,
            grid,
            fields,
            status: cells[cells.len() - 1].to_string(),
        };
        row.check(info)?;
        Ok(row)
    }

    /// The grid values must be the point's.
    fn check(&self, info: &RunInfo) -> Result<()> {
        if index_valid(info, self.index) && self.grid == info.grid.values(self.index) {
            Ok(())
        } else {
            bail!(
                "holds grid values {:?}, which are not those of point {}",
                self.grid,
                self.index
            )
        }
    }
}

fn index_valid(info: &RunInfo, index: u64) -> bool {
    index < info.grid.len()
}

/// A table: the run's description and its rows, in index order.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What was computed.
    pub info: RunInfo,
    /// The rows, ascending by index.
    pub rows: Vec<Row>,
}

/// Output format, from the file name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.csv`
    Csv,
    /// `.parquet`
    Parquet,
}

impl Format {
    /// The format of `path`, or `None` for another extension.
    pub fn of(path: &Path) -> Option<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => Some(Format::Csv),
            Some("parquet") => Some(Format::Parquet),
            _ => None,
        }
    }
}

impl Table {
    /// Write the table to `path` (CSV or Parquet by extension), through a temporary file
    /// renamed into place, so that `path` is either absent, the old file, or complete.
    pub fn write(&self, path: &Path) -> Result<()> {
        let format = Format::of(path)
            .ok_or_else(|| anyhow!("`{}`: use .csv or .parquet", path.display()))?;
        let tmp = sibling(path, ".tmp");
        let file =
            File::create(&tmp).with_context(|| format!("cannot write `{}`", tmp.display()))?;
        let mut out = std::io::BufWriter::new(file);
        match format {
            Format::Csv => self.write_csv(&mut out)?,
            Format::Parquet => {
                self.write_parquet(&mut out)?;
            }
        }
        out.flush()
            .and_then(|()| out.get_ref().sync_all())
            .with_context(|| format!("cannot write `{}`", tmp.display()))?;
        drop(out);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move `{}` into place", tmp.display()))
    }

    fn write_csv<W: Write>(&self, out: &mut W) -> Result<()> {
        if self.info.shard.is_some() {
            writeln!(out, "# {META_KEY} {}", self.info.to_json())?;
        }
        writeln!(out, "{}", csv_record(&self.info.columns()))?;
        for r in &self.rows {
            writeln!(out, "{}", csv_record(&r.cells()))?;
        }
        out.flush()?;
        Ok(())
    }

    fn write_parquet<W: Write + Send>(&self, out: W) -> Result<()> {
        let columns = self.info.columns();
        let n_grid = self.info.grid.axes().len();
        let kinds = measurement_fields();
        let mut fields = Vec::with_capacity(columns.len());
        for (j, name) in columns.iter().enumerate() {
            let (physical, repetition, logical) = if j < n_grid {
                (PhysicalType::DOUBLE, Repetition::REQUIRED, None)
            } else if j < n_grid + kinds.len() {
                let physical = match kinds[j - n_grid].1 {
                    Value::Real(_) => PhysicalType::DOUBLE,
                    Value::Count(_) => PhysicalType::INT64,
                };
                (physical, Repetition::OPTIONAL, None)
            } else {
                (
                    PhysicalType::BYTE_ARRAY,
                    Repetition::REQUIRED,
                    Some(LogicalType::String),
                )
            };
            fields.push(Arc::new(
                Type::primitive_type_builder(name, physical)
                    .with_repetition(repetition)
                    .with_logical_type(logical)
                    .build()?,
            ));
        }
        let schema = Arc::new(
            Type::group_type_builder("sweep")
                .with_fields(fields)
                .build()?,
        );
        let props = WriterProperties::builder()
            .set_created_by(format!("vibrobot {}", env!("CARGO_PKG_VERSION")))
            .set_key_value_metadata(Some(vec![KeyValue::new(
                META_KEY.to_string(),
                self.info.to_json(),
            )]))
            .build();
        let mut writer = SerializedFileWriter::new(out, schema, Arc::new(props))?;
        for rows in self.rows.chunks(ROW_GROUP) {
            let mut group = writer.next_row_group()?;
            let mut j = 0;
            while let Some(mut col) = group.next_column()? {
                if j < n_grid {
                    let v: Vec<f64> = rows.iter().map(|r| r.grid[j]).collect();
                    col.typed::<DoubleType>().write_batch(&v, None, None)?;
                } else if j < n_grid + kinds.len() {
                    let k = j - n_grid;
                    let def: Vec<i16> =
                        rows.iter().map(|r| i16::from(r.fields.is_some())).collect();
                    let present = rows.iter().filter_map(|r| r.fields.as_ref().map(|f| f[k]));
                    match kinds[k].1 {
                        Value::Real(_) => {
                            let v: Vec<f64> = present.map(Value::as_f64).collect();
                            col.typed::<DoubleType>()
                                .write_batch(&v, Some(&def), None)?;
                        }
                        Value::Count(_) => {
                            let v: Vec<i64> = present
                                .map(|x| match x {
                                    Value::Count(n) => n as i64,
                                    Value::Real(x) => x as i64,
                                })
                                .collect();
                            col.typed::<Int64Type>().write_batch(&v, Some(&def), None)?;
                        }
                    }
                } else {
                    let v: Vec<ByteArray> = rows
                        .iter()
                        .map(|r| ByteArray::from(r.status.as_str()))
                        .collect();
                    col.typed::<ByteArrayType>().write_batch(&v, None, None)?;
                }
                col.close()?;
                j += 1;
            }
            group.close()?;
        }
        writer.close()?;
        Ok(())
    }

    /// Read a part or a Parquet result: any file that carries its run's metadata.
    pub fn read(path: &Path) -> Result<Table> {
        match Format::of(path) {
            Some(Format::Parquet) => Self::read_parquet(path),
            Some(Format::Csv) => Self::read_csv_part(path),
            None => bail!("`{}`: not a .csv or .parquet file", path.display()),
        }
    }

    fn read_csv_part(path: &Path) -> Result<Table> {
        let file = File::open(path).with_context(|| format!("cannot read `{}`", path.display()))?;
        let mut reader = BufReader::new(file);
        let info = read_meta_line(&mut reader).with_context(|| {
            format!(
                "`{}` is not a sweep part (a part starts with a `# {META_KEY}` line; \
                 parts are written by `vibrobot sweep --shard`)",
                path.display()
            )
        })?;
        let mut csv = csv::Reader::from_reader(reader);
        let header: Vec<String> = csv.headers()?.iter().map(str::to_string).collect();
        if header != info.columns() {
            bail!(
                "`{}`: the header does not match its metadata",
                path.display()
            );
        }
        let mut rows = Vec::new();
        let mut indices = info.indices();
        for (line, record) in csv.records().enumerate() {
            let record = record.with_context(|| format!("`{}`: damaged row", path.display()))?;
            let cells: Vec<&str> = record.iter().collect();
            let index = indices.next().ok_or_else(|| {
                anyhow!("`{}` has more rows than its shard holds", path.display())
            })?;
            rows.push(
                Row::parse(&info, index, &cells)
                    .with_context(|| format!("`{}`, row {}", path.display(), line + 1))?,
            );
        }
        Ok(Table { info, rows })
    }

    fn read_parquet(path: &Path) -> Result<Table> {
        let file = File::open(path).with_context(|| format!("cannot read `{}`", path.display()))?;
        let reader = SerializedFileReader::new(file)
            .with_context(|| format!("`{}` is not a Parquet file", path.display()))?;
        let meta = reader
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .and_then(|kv| kv.iter().find(|k| k.key == META_KEY))
            .and_then(|k| k.value.clone())
            .ok_or_else(|| {
                anyhow!(
                    "`{}` has no `{META_KEY}` metadata: not written by vibrobot sweep",
                    path.display()
                )
            })?;
        let info = RunInfo::from_json(&meta).with_context(|| format!("`{}`", path.display()))?;
        let columns = info.columns();
        let mut rows = Vec::new();
        let mut indices = info.indices();
        for (n, row) in reader.get_row_iter(None)?.enumerate() {
            let row = row?;
            let fields: Vec<(&String, &Field)> = row.get_column_iter().collect();
            if fields.len() != columns.len()
                || fields.iter().zip(&columns).any(|((a, _), b)| *a != b)
            {
                bail!(
                    "`{}`: the columns do not match its metadata",
                    path.display()
                );
            }
            let cells: Vec<String> = fields
                .iter()
                .map(|(_, f)| match f {
                    Field::Null => Ok(String::new()),
                    Field::Double(v) => Ok(v.to_string()),
                    Field::Long(v) => Ok(v.to_string()),
                    Field::Str(s) => Ok(s.clone()),
                    other => Err(anyhow!("unexpected value {other}")),
                })
                .collect::<Result<_>>()?;
            let cells: Vec<&str> = cells.iter().map(String::as_str).collect();
            let index = indices.next().ok_or_else(|| {
                anyhow!("`{}` has more rows than its shard holds", path.display())
            })?;
            rows.push(
                Row::parse(&info, index, &cells)
                    .with_context(|| format!("`{}`, row {}", path.display(), n + 1))?,
            );
        }
        Ok(Table { info, rows })
    }
}

/// `path` with `suffix` appended to its file name.
pub fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

fn read_meta_line<R: BufRead>(reader: &mut R) -> Result<RunInfo> {
    let mut first = String::new();
    reader.read_line(&mut first)?;
    meta_of_line(&first)
}

fn meta_of_line(first: &str) -> Result<RunInfo> {
    let json = first
        .strip_prefix("# ")
        .and_then(|s| s.strip_prefix(META_KEY))
        .ok_or_else(|| anyhow!("no `# {META_KEY}` line"))?;
    RunInfo::from_json(json.trim())
}

/// The last column of a journal: each row's checksum.
const CHECKSUM_COLUMN: &str = "crc32";

/// The CRC-32 of `bytes`: the IEEE polynomial, reflected, as zlib, PNG and `cksum -a crc32b`
/// compute it.
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut bit = 0;
            while bit < 8 {
                c = if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                bit += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    !bytes.iter().fold(!0u32, |c, &b| {
        TABLE[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8)
    })
}

/// Append to `out` the line `row` (without a newline) followed by its checksum: a comma, the
/// [`crc32`] of `row` as 8 lowercase hexadecimal digits, and the newline.
pub fn push_checked_line(out: &mut Vec<u8>, row: &[u8]) {
    out.extend_from_slice(row);
    out.extend_from_slice(format!(",{:08x}\n", crc32(row)).as_bytes());
}

/// The row of a line written by [`push_checked_line`] (given without its newline), or `None`
/// if the line does not end in the checksum of the rest.
pub fn checked_row(line: &[u8]) -> Option<&[u8]> {
    let comma = line.iter().rposition(|&b| b == b',')?;
    let (row, sum) = (&line[..comma], &line[comma + 1..]);
    if sum.len() != 8 || !sum.iter().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f')) {
        return None;
    }
    let sum = u32::from_str_radix(std::str::from_utf8(sum).ok()?, 16).ok()?;
    (sum == crc32(row)).then_some(row)
}

/// What [`read_record`] found.
enum Record {
    /// The end of the file.
    End,
    /// A record of `lines` lines, `len` bytes with its newline.
    Complete { lines: usize, len: u64 },
    /// The file ends inside a quoted cell: a record cut short.
    CutShort,
}

/// Read the next CSV record into `buf`, without its final newline: lines up to one that ends
/// outside quotes (a quoted cell may hold a line break; a complete record has an even number of
/// `"`, its doubled inner quotes included).
fn read_record<R: BufRead>(reader: &mut R, buf: &mut Vec<u8>) -> std::io::Result<Record> {
    buf.clear();
    let mut lines = 0;
    let mut quotes = 0usize;
    loop {
        let from = buf.len();
        if reader.read_until(b'\n', buf)? == 0 {
            return Ok(if lines == 0 {
                Record::End
            } else {
                Record::CutShort
            });
        }
        lines += 1;
        quotes += buf[from..].iter().filter(|&&b| b == b'"').count();
        if buf.last() != Some(&b'\n') {
            return Ok(Record::CutShort);
        }
        if quotes.is_multiple_of(2) {
            let len = buf.len() as u64;
            buf.pop();
            return Ok(Record::Complete { lines, len });
        }
    }
}

/// The cells of one CSV record.
fn parse_record(bytes: &[u8]) -> Result<csv::StringRecord> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .buffer_capacity(bytes.len() + 1)
        .from_reader(bytes);
    let mut record = csv::StringRecord::new();
    if !reader.read_record(&mut record)? {
        bail!("an empty line");
    }
    if reader.read_record(&mut csv::StringRecord::new())? {
        bail!("more than one row on a line");
    }
    Ok(record)
}

/// The journal of a running sweep: rows appended as points finish, flushed at once, so that an
/// interrupted sweep loses at most the points in flight.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Start a new journal for `info` (fails if one exists).
    pub fn create(path: &Path, info: &RunInfo) -> Result<Journal> {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .with_context(|| format!("cannot create `{}`", path.display()))?;
        file.write_all(Journal::head(info).as_bytes())?;
        file.flush()?;
        Ok(Journal {
            path: path.to_path_buf(),
            file,
        })
    }

    /// The first two lines of the journal of `info`: its metadata and its header.
    fn head(info: &RunInfo) -> String {
        let mut head = format!("# {META_KEY} {}\nindex", info.to_json());
        for c in info.columns() {
            head.push(',');
            head.push_str(&csv_cell(&c));
        }
        head.push_str(&format!(",{CHECKSUM_COLUMN}\n"));
        head
    }

    /// Open an existing journal to continue it: its metadata must describe `info`. Returns the
    /// journal and the rows it holds (a row cut short by a kill is dropped, and cut off the
    /// file; a head cut short, by a kill as the journal was created, is written again). A row
    /// that fails its checksum, or does not read back, is refused with its line.
    pub fn resume(path: &Path, info: &RunInfo) -> Result<(Journal, Vec<Row>), JournalError> {
        let damaged = |e: anyhow::Error| {
            JournalError::Damaged(e.context(format!("journal `{}`", path.display())))
        };
        let at_line = |line: usize, e: anyhow::Error| {
            JournalError::Damaged(e.context(format!("journal `{}`, line {line}", path.display())))
        };
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| damaged(e.into()))?;
        // Killed between creating the file and writing its head, a sweep leaves an empty
        // journal (or, in principle, the beginning of its head): no row, and nothing to keep.
        let head = Journal::head(info);
        let len = file.metadata().map_err(|e| damaged(e.into()))?.len();
        if len < head.len() as u64 {
            let mut start = Vec::new();
            (&mut file)
                .take(len)
                .read_to_end(&mut start)
                .map_err(|e| damaged(e.into()))?;
            if head.as_bytes().starts_with(&start) {
                file.set_len(0)
                    .and_then(|()| file.seek(SeekFrom::Start(0)).map(drop))
                    .and_then(|()| file.write_all(head.as_bytes()))
                    .and_then(|()| file.flush())
                    .map_err(|e| damaged(e.into()))?;
                let journal = Journal {
                    path: path.to_path_buf(),
                    file,
                };
                return Ok((journal, Vec::new()));
            }
        }
        let valid = complete_lines_len(&mut file).map_err(|e| damaged(e.into()))?;
        file.set_len(valid).map_err(|e| damaged(e.into()))?;
        file.seek(SeekFrom::Start(0))
            .map_err(|e| damaged(e.into()))?;
        let mut reader = BufReader::new(&mut file);
        let mut first = Vec::new();
        reader
            .read_until(b'\n', &mut first)
            .map_err(|e| damaged(e.into()))?;
        let found = std::str::from_utf8(&first)
            .map_err(anyhow::Error::from)
            .and_then(meta_of_line)
            .map_err(damaged)?;
        if found != *info {
            return Err(JournalError::Mismatch {
                path: path.to_path_buf(),
                found: Box::new(found),
            });
        }
        let mut end = first.len() as u64;
        let mut line = 2;
        let mut buf = Vec::new();
        let header = match read_record(&mut reader, &mut buf).map_err(|e| damaged(e.into()))? {
            Record::Complete { lines, len } => {
                end += len;
                line += lines;
                parse_record(&buf).map_err(|e| at_line(2, e))?
            }
            Record::End | Record::CutShort => return Err(damaged(anyhow!("no header"))),
        };
        let columns = info.columns();
        let expected = std::iter::once("index")
            .chain(columns.iter().map(String::as_str))
            .chain([CHECKSUM_COLUMN]);
        if header.iter().ne(expected) {
            let unchecked = std::iter::once("index").chain(columns.iter().map(String::as_str));
            return Err(at_line(
                2,
                if header.iter().eq(unchecked) {
                    anyhow!(
                        "its rows have no checksums (it was written by an earlier vibrobot): \
                         delete it to compute every point again"
                    )
                } else {
                    anyhow!("the header does not match its metadata")
                },
            ));
        }
        let mut rows = Vec::new();
        loop {
            let start = line;
            match read_record(&mut reader, &mut buf).map_err(|e| damaged(e.into()))? {
                Record::End => break,
                Record::CutShort => {
                    // A kill in the middle of a row with a line break in a quoted cell: the
                    // rest of the file is that row's beginning.
                    drop(reader);
                    file.set_len(end).map_err(|e| damaged(e.into()))?;
                    break;
                }
                Record::Complete { lines, len } => {
                    end += len;
                    line += lines;
                }
            }
            let row = checked_row(&buf).ok_or_else(|| {
                at_line(
                    start,
                    anyhow!(
                        "the row does not match its checksum, so it was changed after the \
                         sweep wrote it; delete that line to compute its point again (or the \
                         journal, to start over)"
                    ),
                )
            })?;
            let record = parse_record(row).map_err(|e| at_line(start, e))?;
            let cells: Vec<&str> = record.iter().collect();
            let index = cells
                .first()
                .and_then(|s| s.parse::<u64>().ok())
                .filter(|&i| index_valid(info, i))
                .ok_or_else(|| at_line(start, anyhow!("a row without a valid point index")))?;
            rows.push(Row::parse(info, index, &cells[1..]).map_err(|e| at_line(start, e))?);
        }
        file.seek(SeekFrom::End(0)).map_err(|e| damaged(e.into()))?;
        Ok((
            Journal {
                path: path.to_path_buf(),
                file,
            },
            rows,
        ))
    }

    /// Append rows, each with its checksum, and hand them to the operating system at once (a
    /// killed process keeps them).
    pub fn append(&mut self, rows: &[Row]) -> Result<()> {
        let mut bytes = Vec::new();
        for r in rows {
            let mut cells = r.cells();
            cells.insert(0, r.index.to_string());
            push_checked_line(&mut bytes, csv_record(&cells).as_bytes());
        }
        self.file
            .write_all(&bytes)
            .and_then(|()| self.file.flush())
            .with_context(|| format!("cannot append to `{}`", self.path.display()))
    }

    /// Delete the journal (once the result is written).
    pub fn remove(self) -> Result<()> {
        drop(self.file);
        std::fs::remove_file(&self.path)
            .with_context(|| format!("cannot remove `{}`", self.path.display()))
    }
}

/// Why a journal cannot be resumed.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// Unreadable or not a journal.
    #[error("{0:#}")]
    Damaged(anyhow::Error),
    /// It belongs to another run.
    #[error("journal `{}` belongs to a different sweep ({}); delete it or repeat that sweep's arguments", path.display(), describe(found))]
    Mismatch {
        /// The journal.
        path: PathBuf,
        /// What it describes.
        found: Box<RunInfo>,
    },
}

/// A short description of a run, for messages.
pub fn describe(info: &RunInfo) -> String {
    let grid: Vec<String> = info
        .grid
        .axes()
        .iter()
        .map(|a| format!("--grid {a}"))
        .collect();
    let mut s = grid.join(" ");
    let robot = info.base.robot();
    if robot.name() != default_robot().name() {
        s.push_str(&format!(" --model {}", robot.name()));
    }
    let defaults = Params::new(robot);
    for (p, v) in info.base.iter() {
        let d = defaults.get(p.key);
        if Some(v) != d && !info.grid.axes().iter().any(|a| a.key == p.key) {
            s.push_str(&format!(" --set {}={}", p.key, v));
        }
    }
    if let Some(n) = info.steady_periods {
        s.push_str(&format!(" --steady-periods {n}"));
    }
    if let Some(sh) = info.shard {
        s.push_str(&format!(
            " --shard {sh} --shard-layout {}",
            sh.layout.name()
        ));
    }
    s
}

/// Length of the file up to its last newline.
fn complete_lines_len(file: &mut File) -> std::io::Result<u64> {
    let len = file.metadata()?.len();
    let tail = len.min(1 << 16);
    file.seek(SeekFrom::Start(len - tail))?;
    let mut buf = Vec::with_capacity(tail as usize);
    file.take(tail).read_to_end(&mut buf)?;
    Ok(match buf.iter().rposition(|&b| b == b'\n') {
        Some(p) => len - tail + p as u64 + 1,
        None if len <= tail => 0,
        None => len,
    })
}

/// An `--out` that names a result: `FILE.csv` or `FILE.parquet`, where a file can be written
/// (checked before any work: not a folder, no file where a folder of its path should be).
pub fn check_out(out: &Path) -> anyhow::Result<Format> {
    let format = Format::of(out).ok_or_else(|| {
        anyhow::anyhow!(
            "`--out {}`: the result is written as CSV or Parquet; name it FILE.csv or FILE.parquet",
            out.display()
        )
    })?;
    check_writable("--out", out)?;
    Ok(format)
}

/// Whether a file can be written at `path` (the option `flag` names it): not an existing
/// folder, and no file where a folder of its path should be. Checked before any work, so that
/// a sweep does not compute every point to fail at the end.
pub fn check_writable(flag: &str, path: &Path) -> anyhow::Result<()> {
    if path.is_dir() {
        anyhow::bail!(
            "`{flag} {}`: a folder of that name exists; name a file",
            path.display()
        );
    }
    for ancestor in path.ancestors().skip(1) {
        if ancestor.as_os_str().is_empty() {
            break;
        }
        if ancestor.exists() && !ancestor.is_dir() {
            anyhow::bail!(
                "`{flag} {}`: `{}` is a file, not a folder",
                path.display(),
                ancestor.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vibrobot_core::study::sweep::MAX_POINTS;

    fn info(shard: Option<Shard>) -> RunInfo {
        RunInfo {
            grid: Grid::new(
                vec![
                    Axis::parse(&Params::default(), "omega=10:60:3").unwrap(),
                    Axis::parse(&Params::default(), "F=50:300:2").unwrap(),
                ],
                MAX_POINTS,
            )
            .unwrap(),
            base: Params::default().with_values(&[("t_end", 0.5)]).unwrap(),
            steady_periods: None,
            shard,
        }
    }

    /// Rows with awkward values: a failed point whose message has commas and quotes,
    /// tiny, negative-zero and large numbers.
    fn rows(info: &RunInfo) -> Vec<Row> {
        info.indices()
            .map(|i| {
                let n = measurement_fields().len();
                let fields = (i != 2).then(|| {
                    measurement_fields()
                        .iter()
                        .enumerate()
                        .map(|(k, (_, kind))| match kind {
                            Value::Real(_) => Value::Real(
                                [1e-300, -0.0, 0.1 + 0.2, -4.55799162053081, 1e21][k % 5]
                                    * (i as f64 + 1.0),
                            ),
                            Value::Count(_) => Value::Count(u64::MAX >> 2 ^ k as u64),
                        })
                        .collect::<Vec<_>>()
                });
                assert!(fields.as_ref().is_none_or(|f| f.len() == n));
                Row {
                    index: i,
                    grid: info.grid.values(i),
                    status: if fields.is_some() {
                        "ok".into()
                    } else {
                        "Zeno behaviour: \"stuck\", at t = 1, mode ground stick".into()
                    },
                    fields,
                }
            })
            .collect()
    }

    #[test]
    fn metadata_round_trips() {
        for shard in [None, Some(Shard::new(1, 3, Layout::Contiguous).unwrap())] {
            let mut i = info(shard);
            // Numbers that a fast but inexact float parser reads back one ulp off.
            i.base = i
                .base
                .with_values(&[("c", 189.79242441810558), ("f1", 0.1 + 0.2)])
                .unwrap();
            i.grid = Grid::new(
                vec![Axis::new(&Params::default(), "F", 1.0 / 3.0, 2.0 / 3.0, 7).unwrap()],
                MAX_POINTS,
            )
            .unwrap();
            assert_eq!(RunInfo::from_json(&i.to_json()).unwrap(), i);
        }
    }

    #[test]
    fn parts_round_trip_in_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        for shard in [None, Some(Shard::new(1, 2, Layout::Interleaved).unwrap())] {
            let info = info(shard);
            let table = Table {
                rows: rows(&info),
                info,
            };
            for ext in ["parquet", "csv"] {
                if ext == "csv" && shard.is_none() {
                    continue; // a plain CSV result has no metadata to read back
                }
                let p = dir.path().join(format!("t.{ext}"));
                table.write(&p).unwrap();
                let back = Table::read(&p).unwrap();
                assert_eq!(back, table, "{ext} {shard:?}");
                // Same rows, same bytes.
                let first = std::fs::read(&p).unwrap();
                back.write(&p).unwrap();
                assert_eq!(std::fs::read(&p).unwrap(), first);
            }
        }
    }

    #[test]
    fn a_journal_cut_mid_row_resumes_with_the_complete_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.journal");
        let info = info(None);
        let all = rows(&info);
        let mut j = Journal::create(&path, &info).unwrap();
        j.append(&all[..4]).unwrap();
        drop(j);
        // A kill in the middle of writing row 4.
        let mut text = std::fs::read(&path).unwrap();
        text.extend_from_slice(b"4,50,50,0.5,0.1");
        std::fs::write(&path, &text).unwrap();
        let (mut j, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back, all[..4]);
        j.append(&all[4..]).unwrap();
        let (_, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back, all);
        // Another run's journal is refused.
        let other = RunInfo {
            steady_periods: Some(1),
            ..info
        };
        let e = Journal::resume(&path, &other).unwrap_err().to_string();
        assert!(
            e.contains("different sweep") && e.contains("--grid omega=10:60:3"),
            "{e}"
        );
    }
}

#[cfg(test)]
mod checksum_tests {
    use super::*;
    use vibrobot_core::study::sweep::MAX_POINTS;

    #[test]
    fn crc32_is_the_ieee_checksum() {
        // The check value of the CRC-32 of zlib, PNG and Ethernet.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
        let mut line = Vec::new();
        push_checked_line(&mut line, b"123456789");
        assert_eq!(line, b"123456789,cbf43926\n");
        assert_eq!(
            checked_row(&line[..line.len() - 1]),
            Some(&b"123456789"[..])
        );
        for bad in [
            &b"123456780,cbf43926"[..],
            b"123456789,cbf43927",
            b"123456789,CBF43926",
            b"123456789,cbf4392",
            b"123456789",
        ] {
            assert_eq!(checked_row(bad), None, "{}", String::from_utf8_lossy(bad));
        }
    }

    fn info() -> RunInfo {
        RunInfo {
            grid: Grid::new(
                vec![Axis::parse(&Params::default(), "F=50:300:6").unwrap()],
                MAX_POINTS,
            )
            .unwrap(),
            base: Params::default(),
            steady_periods: None,
            shard: None,
        }
    }

    /// Rows of `info()`: point 1 failed with a message across two lines, in quotes.
    fn rows(info: &RunInfo) -> Vec<Row> {
        info.indices()
            .map(|i| {
                let fields = (i != 1).then(|| {
                    measurement_fields()
                        .iter()
                        .enumerate()
                        .map(|(k, (_, kind))| match kind {
                            Value::Real(_) => Value::Real(0.123456789 * (k + 1) as f64 + i as f64),
                            Value::Count(_) => Value::Count(31 * k as u64 + i),
                        })
                        .collect()
                });
                Row {
                    index: i,
                    grid: info.grid.values(i),
                    status: if fields.is_some() {
                        "ok".into()
                    } else {
                        "stuck, \"Zeno\"\nat t = 1".into()
                    },
                    fields,
                }
            })
            .collect()
    }

    /// The journal's text after `rows` were appended.
    fn journal(path: &Path, info: &RunInfo, rows: &[Row]) -> String {
        let mut j = Journal::create(path, info).unwrap();
        j.append(rows).unwrap();
        drop(j);
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn journal_rows_carry_their_checksum_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.journal");
        let info = info();
        let all = rows(&info);
        let text = journal(&path, &info, &all);
        let header = text.lines().nth(1).unwrap();
        assert!(
            header.starts_with("index,F,") && header.ends_with(",status,crc32"),
            "{header}"
        );
        // Every row (the failed one spans two lines) ends in the CRC-32 of the rest.
        let row = text.lines().nth(2).unwrap();
        let (rest, sum) = row.rsplit_once(',').unwrap();
        assert_eq!(sum, format!("{:08x}", crc32(rest.as_bytes())));
        let (_, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back, all);
    }

    #[test]
    fn an_edited_journal_row_is_refused_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.journal");
        let info = info();
        let all = rows(&info);
        let text = journal(&path, &info, &all);
        // Line 1 the metadata, 2 the header, 3 point 0, 4-5 point 1 (two lines), 6 point 2.
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        assert!(lines[5].starts_with("2,"), "{}", lines[5]);
        let cells: Vec<&str> = lines[5].split(',').collect();
        let n_grid = info.grid.axes().len();
        let measured = cells[1 + n_grid];
        let digit = measured.find(|c: char| c.is_ascii_digit()).unwrap();
        let mut changed = measured.to_string();
        let d = changed.as_bytes()[digit];
        let other = if d == b'9' { "8" } else { "9" };
        changed.replace_range(digit..=digit, other);
        let mut edited = cells.clone();
        edited[1 + n_grid] = &changed;
        lines[5] = edited.join(",");
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let e = Journal::resume(&path, &info).unwrap_err();
        assert!(matches!(e, JournalError::Damaged(_)));
        let e = crate::failure::cause_chain(&anyhow::Error::new(e));
        assert!(
            e.contains(&format!("journal `{}`, line 6", path.display()))
                && e.contains("checksum")
                && e.contains("delete that line"),
            "{e}"
        );
        // As the message says, without that line the journal resumes, that point to compute.
        let mut without = lines.clone();
        without.remove(5);
        std::fs::write(&path, without.join("\n") + "\n").unwrap();
        let (_, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back[..2], all[..2]);
        assert_eq!(back[2..], all[3..]);
        // Its checksum recomputed, the row reads back (with the edited value): the check is
        // the checksum, nothing else.
        let (rest, _) = lines[5].rsplit_once(',').unwrap();
        let mut fixed = Vec::new();
        push_checked_line(&mut fixed, rest.as_bytes());
        lines[5] = String::from_utf8(fixed).unwrap().trim_end().to_string();
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let (_, back) = Journal::resume(&path, &info).unwrap();
        assert_ne!(back[2], all[2]);
        assert_eq!(back[3..], all[3..]);
    }

    #[test]
    fn a_row_cut_short_inside_a_quoted_line_break_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.journal");
        let info = info();
        let all = rows(&info);
        let text = journal(&path, &info, &all[..1]);
        // A kill after the first line of point 1's row: the file ends with a newline, inside
        // the quoted status.
        let mut row = Vec::new();
        Journal::create(&dir.path().join("k.journal"), &info)
            .unwrap()
            .append(&all[1..2])
            .unwrap();
        let k = std::fs::read_to_string(dir.path().join("k.journal")).unwrap();
        row.extend_from_slice(k.lines().nth(2).unwrap().as_bytes());
        row.push(b'\n');
        std::fs::write(&path, [text.as_bytes(), &row].concat()).unwrap();
        let (mut j, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back, all[..1]);
        // The partial row is cut off: the journal continues cleanly.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        j.append(&all[1..]).unwrap();
        let (_, back) = Journal::resume(&path, &info).unwrap();
        assert_eq!(back, all);
    }

    #[test]
    fn a_journal_without_checksums_is_refused_with_what_to_do() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.journal");
        let info = info();
        let text = journal(&path, &info, &rows(&info)[..2]);
        std::fs::write(&path, text.replacen(",crc32\n", "\n", 1)).unwrap();
        let e = Journal::resume(&path, &info).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("no checksums") && e.contains("delete it"),
            "{e}"
        );
    }
}
