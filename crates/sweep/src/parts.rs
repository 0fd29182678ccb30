//! The runs table on disk: Parquet part files under `DIR/runs/` (and CSV beside them), one per
//! chunk, each written under a temporary name and renamed into place once complete, so a killed
//! sweep leaves only whole parts; `DIR/sweep.json` names the sweep they belong to.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, ConvertedType, LogicalType, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;
use serde::{Deserialize, Serialize};

use crate::{Column, ColumnKind, Row, RowSink, Spec, SweepError, Value};

/// The folder of the part files inside a sweep's output folder.
pub const RUNS_DIR: &str = "runs";
/// The manifest file inside a sweep's output folder.
pub const MANIFEST: &str = "sweep.json";

/// What `sweep.json` holds: enough to check that a folder belongs to a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The spec's name.
    pub name: String,
    /// Fingerprint of the spec and base scenario text.
    pub fingerprint: String,
    /// Runs of the whole sweep.
    pub total_runs: u64,
    /// The columns, in order.
    pub columns: Vec<Column>,
    /// The axis paths.
    pub axes: Vec<String>,
    /// The spec file, as given.
    pub spec: PathBuf,
    /// The base scenario file.
    pub scenario: PathBuf,
}

impl Manifest {
    /// The manifest of `spec`.
    #[must_use]
    pub fn of(spec: &Spec) -> Manifest {
        Manifest {
            name: spec.name.clone(),
            fingerprint: spec.fingerprint.clone(),
            total_runs: spec.runs(),
            columns: crate::columns(spec),
            axes: spec.axis_names(),
            spec: spec.path.clone(),
            scenario: spec.scenario_path.clone(),
        }
    }

    /// Reads `DIR/sweep.json`.
    ///
    /// # Errors
    /// If it cannot be read or parsed (the message names the file).
    pub fn read(dir: &Path) -> Result<Manifest, SweepError> {
        let path = dir.join(MANIFEST);
        let text =
            std::fs::read_to_string(&path).map_err(|source| io_err(&path, "reading", source))?;
        serde_json::from_str(&text).map_err(|e| {
            SweepError::Mismatch(format!("{}: not a sweep manifest: {e}", path.display()))
        })
    }

    /// Writes `DIR/sweep.json` (atomically).
    ///
    /// # Errors
    /// Any I/O error.
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let path = dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        let tmp = dir.join(format!("{MANIFEST}.tmp"));
        std::fs::write(&tmp, text + "\n")
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|source| io_err(&path, "writing", source))
    }
}

fn io_err(path: &Path, what: &str, source: io::Error) -> SweepError {
    SweepError::Io {
        context: format!("{what} {}", path.display()),
        source,
    }
}

/// Writes each chunk as `runs/part-FIRST-LAST.parquet` (and `.csv` with `csv`).
#[derive(Debug)]
pub struct PartWriter {
    dir: PathBuf,
    columns: Vec<Column>,
    csv: bool,
    /// Part files written.
    pub parts: u64,
}

impl PartWriter {
    /// A writer into `out/runs/` (created) for rows of `columns`.
    ///
    /// # Errors
    /// If the folder cannot be created.
    pub fn create(out: &Path, columns: Vec<Column>, csv: bool) -> Result<PartWriter, SweepError> {
        let dir = out.join(RUNS_DIR);
        std::fs::create_dir_all(&dir).map_err(|source| io_err(&dir, "creating", source))?;
        Ok(PartWriter {
            dir,
            columns,
            csv,
            parts: 0,
        })
    }
}

impl RowSink for PartWriter {
    fn write_chunk(&mut self, rows: &[Row]) -> io::Result<()> {
        let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
            return Ok(());
        };
        let cells: Vec<Vec<Value>> = rows.iter().map(Row::cells).collect();
        let stem = format!("part-{:012}-{:012}", first.run_index, last.run_index);
        if self.csv {
            let path = self.dir.join(format!("{stem}.csv"));
            write_atomic(&path, |f| write_csv(f, &self.columns, &cells))?;
        }
        let path = self.dir.join(format!("{stem}.parquet"));
        write_atomic(&path, |f| write_parquet(f, &self.columns, &cells))?;
        self.parts += 1;
        Ok(())
    }
}

fn write_atomic(path: &Path, body: impl FnOnce(File) -> io::Result<()>) -> io::Result<()> {
    let tmp = path.with_extension("partial");
    let f = File::create(&tmp)?;
    body(f)?;
    std::fs::rename(&tmp, path)
}

/// Writes rows (cells in `columns` order) as CSV with a header.
///
/// # Errors
/// Any I/O error.
pub fn write_csv(f: File, columns: &[Column], cells: &[Vec<Value>]) -> io::Result<()> {
    let mut w = csv::Writer::from_writer(BufWriter::new(f));
    w.write_record(columns.iter().map(|c| c.name.as_str()))?;
    for row in cells {
        w.write_record(row.iter().map(Value::csv))?;
    }
    let inner = w
        .into_inner()
        .map_err(|e| io::Error::other(e.to_string()))?;
    inner.into_inner().map_err(|e| e.into_error())?.sync_all()
}

fn pq(e: parquet::errors::ParquetError) -> io::Error {
    io::Error::other(e.to_string())
}

/// The Parquet schema of `columns`: `run_index` required, the rest optional.
fn schema(columns: &[Column]) -> io::Result<Type> {
    let fields = columns
        .iter()
        .map(|c| {
            let (t, logical) = match c.kind {
                ColumnKind::Bool => (PhysicalType::BOOLEAN, None),
                ColumnKind::Int => (PhysicalType::INT64, None),
                ColumnKind::Float => (PhysicalType::DOUBLE, None),
                ColumnKind::Str => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
            };
            let rep = if c.name == "run_index" {
                Repetition::REQUIRED
            } else {
                Repetition::OPTIONAL
            };
            let mut b = Type::primitive_type_builder(&c.name, t).with_repetition(rep);
            if logical.is_some() {
                b = b
                    .with_logical_type(logical)
                    .with_converted_type(ConvertedType::UTF8);
            }
            b.build().map(Arc::new).map_err(pq)
        })
        .collect::<io::Result<Vec<_>>>()?;
    Type::group_type_builder("sweep")
        .with_fields(fields)
        .build()
        .map_err(pq)
}

/// Writes rows (cells in `columns` order) as one Parquet row group, Snappy-compressed.
///
/// # Errors
/// Any I/O or encoding error.
pub fn write_parquet(f: File, columns: &[Column], cells: &[Vec<Value>]) -> io::Result<()> {
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let mut w =
        SerializedFileWriter::new(f, Arc::new(schema(columns)?), Arc::new(props)).map_err(pq)?;
    let mut rg = w.next_row_group().map_err(pq)?;
    let mut c = 0;
    while let Some(mut col) = rg.next_column().map_err(pq)? {
        let required = columns[c].name == "run_index";
        let defs: Vec<i16> = cells
            .iter()
            .map(|r| i16::from(!matches!(r[c], Value::Null)))
            .collect();
        let defs_opt = if required {
            None
        } else {
            Some(defs.as_slice())
        };
        match columns[c].kind {
            ColumnKind::Bool => {
                let v: Vec<bool> = cells
                    .iter()
                    .filter_map(|r| match r[c] {
                        Value::Bool(b) => Some(b),
                        _ => None,
                    })
                    .collect();
                col.typed::<BoolType>().write_batch(&v, defs_opt, None)
            }
            ColumnKind::Int => {
                let v: Vec<i64> = cells
                    .iter()
                    .filter_map(|r| match r[c] {
                        Value::Int(i) => Some(i),
                        _ => None,
                    })
                    .collect();
                col.typed::<Int64Type>().write_batch(&v, defs_opt, None)
            }
            ColumnKind::Float => {
                let v: Vec<f64> = cells.iter().filter_map(|r| r[c].as_f64()).collect();
                col.typed::<DoubleType>().write_batch(&v, defs_opt, None)
            }
            ColumnKind::Str => {
                let v: Vec<ByteArray> = cells
                    .iter()
                    .filter_map(|r| match &r[c] {
                        Value::Str(s) => Some(ByteArray::from(s.as_str())),
                        _ => None,
                    })
                    .collect();
                col.typed::<ByteArrayType>().write_batch(&v, defs_opt, None)
            }
        }
        .map_err(pq)?;
        col.close().map_err(pq)?;
        c += 1;
    }
    rg.close().map_err(pq)?;
    w.close().map_err(pq)?;
    Ok(())
}

/// The complete part files under `dir/runs/`, sorted by name (= by first run index).
///
/// # Errors
/// If the folder cannot be listed.
pub fn part_files(dir: &Path) -> Result<Vec<PathBuf>, SweepError> {
    let runs = dir.join(RUNS_DIR);
    let mut out = Vec::new();
    let entries = match std::fs::read_dir(&runs) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(out),
        Err(source) => return Err(io_err(&runs, "listing", source)),
    };
    for e in entries {
        let e = e.map_err(|source| io_err(&runs, "listing", source))?;
        let p = e.path();
        if p.extension().is_some_and(|x| x == "parquet") {
            out.push(p);
        }
    }
    out.sort();
    Ok(out)
}

/// Reads one part file: the column names and the rows' cells.
///
/// # Errors
/// If the file cannot be read or is not a runs table.
pub fn read_part(path: &Path) -> Result<(Vec<String>, Vec<Vec<Value>>), SweepError> {
    let bad = |e: parquet::errors::ParquetError| {
        SweepError::Mismatch(format!(
            "{}: not a readable Parquet runs table: {e}",
            path.display()
        ))
    };
    let f = File::open(path).map_err(|source| io_err(path, "reading", source))?;
    let reader = SerializedFileReader::new(f).map_err(bad)?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_owned())
        .collect();
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).map_err(bad)? {
        let row = row.map_err(bad)?;
        rows.push(
            row.get_column_iter()
                .map(|(_, f)| match f {
                    Field::Bool(b) => Value::Bool(*b),
                    Field::Long(i) => Value::Int(*i),
                    Field::Int(i) => Value::Int(i64::from(*i)),
                    Field::Double(d) => Value::Float(*d),
                    Field::Float(d) => Value::Float(f64::from(*d)),
                    Field::Str(s) => Value::Str(s.clone()),
                    _ => Value::Null,
                })
                .collect(),
        );
    }
    Ok((names, rows))
}

/// Every row under `dir/runs/` (cells in the part files' column order), sorted by run index, and
/// the column names; checks that every part has the same columns.
///
/// # Errors
/// Unreadable parts or parts with other columns.
pub fn read_rows(dir: &Path) -> Result<(Vec<String>, Vec<Vec<Value>>), SweepError> {
    let mut names: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    for p in part_files(dir)? {
        let (n, r) = read_part(&p)?;
        match &names {
            None => names = Some(n),
            Some(m) if *m != n => {
                return Err(SweepError::Mismatch(format!(
                    "{}: other columns than the first part",
                    p.display()
                )));
            }
            Some(_) => {}
        }
        rows.extend(r);
    }
    rows.sort_by_key(|r| match r.first() {
        Some(Value::Int(i)) => *i,
        _ => i64::MAX,
    });
    Ok((names.unwrap_or_default(), rows))
}

/// The run indices already written under `dir/runs/` (for `--resume`): only the `run_index`
/// column is read, so resuming a large sweep does not load its rows.
///
/// # Errors
/// Unreadable parts, or parts whose first column is not `run_index`.
pub fn written_indices(dir: &Path) -> Result<BTreeSet<u64>, SweepError> {
    let mut out = BTreeSet::new();
    for path in part_files(dir)? {
        let bad = |what: String| {
            SweepError::Mismatch(format!(
                "{}: not a readable runs table: {what}",
                path.display()
            ))
        };
        let f = File::open(&path).map_err(|source| io_err(&path, "reading", source))?;
        let reader = SerializedFileReader::new(f).map_err(|e| bad(e.to_string()))?;
        let first = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .first()
            .map(|c| c.name().to_owned());
        if first.as_deref() != Some("run_index") {
            return Err(bad("the first column is not `run_index`".into()));
        }
        for g in 0..reader.num_row_groups() {
            let group = reader.get_row_group(g).map_err(|e| bad(e.to_string()))?;
            let ColumnReader::Int64ColumnReader(mut r) =
                group.get_column_reader(0).map_err(|e| bad(e.to_string()))?
            else {
                return Err(bad("`run_index` is not INT64".into()));
            };
            let mut vals = Vec::new();
            loop {
                let (records, _, _) = r
                    .read_records(4096, None, None, &mut vals)
                    .map_err(|e| bad(e.to_string()))?;
                if records == 0 {
                    break;
                }
            }
            out.extend(vals.into_iter().filter_map(|i| u64::try_from(i).ok()));
        }
    }
    Ok(out)
}
