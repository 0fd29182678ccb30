//! Streaming trace writers: a run's columns written to CSV or Parquet as they are recorded.
//!
//! A [`TraceSink`] takes equal-length columns in the channel order given at construction and
//! appends them as rows. The library still does no file I/O of its own: a sink writes into any
//! [`Write`]r the caller hands it (a file, a socket, a `Vec<u8>`).
//!
//! # CSV ([`CsvSink`])
//!
//! Numbers are written rounded to [`CSV_SIGNIFICANT_DIGITS`] (9) significant digits, in the
//! shortest form that reads back as that rounded value: `0`, `1`, `27.2`, `0.000123`, `1e300`,
//! `-2.5e-12`. Plain decimals are used for magnitudes from 1e-5 up to 1e15, exponent form outside;
//! integers have no `.0`; NaN is `NaN`, infinities are `inf` and `-inf` (all read by Rust's `f64`
//! parser, pandas and numpy). Nine digits are a relative resolution of 1e-9, while the bench's
//! signals carry far fewer: the sensors' noise and quantisation, the models' parameters (known to
//! 2–4 digits) and the integration step (1e-4 s) all limit them to a handful of digits. Nine digits still
//! resolve time stamps to 1 µs up to 1000 s and pressures to 0.1 Pa at 100 bar, and make a trace
//! 0.6 times the size of the round-trip form (2.4 against 4.0 MB for a 9.6-s stop recorded at
//! 1 kHz). [`CsvPrecision::RoundTrip`] writes Rust's shortest round-trip form instead (bit-exact,
//! about 1.6× larger files).
//!
//! # Parquet ([`ParquetSink`])
//!
//! One non-nullable `DOUBLE` column per channel at full precision (NaN and ±inf kept), Snappy
//! compression, written one row group per [`PARQUET_ROW_GROUP_ROWS`] rows as they arrive.
//!
//! # What survives a kill
//!
//! [`TraceSink::flush`] pushes everything written so far to the writer. A CSV file is readable at
//! any point up to its last flushed row (a process killed between flushes may leave a torn last
//! line). A Parquet file is readable only once [`TraceSink::finish`] has written its footer: a
//! process killed before that leaves nothing a Parquet reader accepts. A caller that stops on a
//! signal should therefore stop the run cooperatively and call `finish`, which gives a complete,
//! valid file of every row so far in both formats.

mod threaded;

pub use threaded::ThreadedSink;

use std::io::{self, Write};
use std::ops::Range;
use std::sync::Arc;

use parquet::basic::{Compression, Repetition, Type as PhysicalType};
use parquet::data_type::DoubleType;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use crate::trace::{CHANNEL_COUNT, Channel, Trace};

/// A streaming writer of trace rows.
pub trait TraceSink {
    /// Appends rows: equal-length columns in the order of the channel names given at construction.
    ///
    /// # Errors
    /// `InvalidInput` if the number of columns or their lengths differ, or after [`finish`](Self::finish);
    /// any error of the underlying writer.
    fn write_rows(&mut self, columns: &[&[f64]]) -> io::Result<()>;

    /// Flushes everything written so far to the underlying writer (for SIGINT/SIGTERM and
    /// failures). A CSV file is readable after it; a Parquet file only after [`finish`](Self::finish)
    /// (see the module docs).
    ///
    /// # Errors
    /// Any error of the underlying writer.
    fn flush(&mut self) -> io::Result<()>;

    /// Ends the file (the footer for Parquet) and flushes. Further writes are refused; calling it
    /// again does nothing.
    ///
    /// # Errors
    /// Any error of the underlying writer.
    fn finish(&mut self) -> io::Result<()>;
}

/// The file formats a trace can be written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TraceFormat {
    /// Comma-separated text with a header of channel names ([`CsvSink`]).
    Csv,
    /// Apache Parquet, one `DOUBLE` column per channel ([`ParquetSink`]).
    Parquet,
}

impl TraceFormat {
    /// Every format.
    pub const ALL: &'static [TraceFormat] = &[TraceFormat::Csv, TraceFormat::Parquet];

    /// Looks a format up by its name (`csv`, `parquet`), as a user types it.
    #[must_use]
    pub fn from_name(name: &str) -> Option<TraceFormat> {
        match name {
            "csv" => Some(TraceFormat::Csv),
            "parquet" => Some(TraceFormat::Parquet),
            _ => None,
        }
    }

    /// The format's name (`csv`, `parquet`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            TraceFormat::Csv => "csv",
            TraceFormat::Parquet => "parquet",
        }
    }

    /// The file-name extension, without the dot (`csv`, `parquet`).
    #[must_use]
    pub const fn extension(self) -> &'static str {
        self.name()
    }
}

/// A sink that keeps nothing (for runs that only need the in-memory trace).
#[derive(Debug, Clone, Copy, Default)]
pub struct NullSink;

impl TraceSink for NullSink {
    fn write_rows(&mut self, _columns: &[&[f64]]) -> io::Result<()> {
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl<T: TraceSink + ?Sized> TraceSink for &mut T {
    fn write_rows(&mut self, columns: &[&[f64]]) -> io::Result<()> {
        (**self).write_rows(columns)
    }

    fn flush(&mut self) -> io::Result<()> {
        (**self).flush()
    }

    fn finish(&mut self) -> io::Result<()> {
        (**self).finish()
    }
}

/// A sink of the given format writing into `w`, for callers that pick the format at run time.
///
/// # Errors
/// As [`CsvSink::new`] and [`ParquetSink::new`].
pub fn new_sink<'w, W: Write + Send + 'w>(
    format: TraceFormat,
    w: W,
    names: &[&str],
) -> io::Result<Box<dyn TraceSink + Send + 'w>> {
    Ok(match format {
        TraceFormat::Csv => Box::new(CsvSink::new(w, names)?),
        TraceFormat::Parquet => Box::new(ParquetSink::new(w, names)?),
    })
}

/// The column names of a [`Trace`], in [`Channel::ALL`] order (for [`CsvSink::new`] and
/// [`ParquetSink::new`]).
#[must_use]
pub fn trace_channel_names() -> [&'static str; CHANNEL_COUNT] {
    std::array::from_fn(|i| Channel::ALL[i].name())
}

/// Writes rows `rows` of `trace` (every channel, [`Channel::ALL`] order) to `sink`, without
/// allocating: a streaming caller records into the trace and hands on the new rows.
///
/// # Errors
/// `InvalidInput` if `rows` is outside the trace; any error of the sink.
pub fn write_trace_rows(
    sink: &mut (impl TraceSink + ?Sized),
    trace: &Trace,
    rows: Range<usize>,
) -> io::Result<()> {
    if rows.start > rows.end || rows.end > trace.len() {
        return Err(invalid(format!(
            "rows {}..{} are outside the trace of {} rows",
            rows.start,
            rows.end,
            trace.len()
        )));
    }
    let columns: [&[f64]; CHANNEL_COUNT] =
        std::array::from_fn(|i| &trace.get(Channel::ALL[i])[rows.clone()]);
    sink.write_rows(&columns)
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Checks the channel names (at least one, non-empty, unique, no CSV special characters).
fn check_names(names: &[&str]) -> io::Result<()> {
    if names.is_empty() {
        return Err(invalid("a trace needs at least one channel".to_owned()));
    }
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() {
            return Err(invalid(format!("channel {i} has an empty name")));
        }
        if n.contains([',', '"', '\n', '\r']) {
            return Err(invalid(format!(
                "channel name `{n}` contains a comma, a quote or a line break"
            )));
        }
        if names[..i].contains(n) {
            return Err(invalid(format!("channel name `{n}` appears twice")));
        }
    }
    Ok(())
}

/// Checks that there is one column per channel and that all have the same length; returns it.
fn check_columns(columns: &[&[f64]], width: usize) -> io::Result<usize> {
    if columns.len() != width {
        return Err(invalid(format!(
            "{} columns given for {width} channels",
            columns.len()
        )));
    }
    let rows = columns[0].len();
    if let Some((j, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != rows) {
        return Err(invalid(format!(
            "columns of unequal length: column 0 has {rows} rows, column {j} has {}",
            c.len()
        )));
    }
    Ok(rows)
}

fn finished_error() -> io::Error {
    invalid("the trace file is already finished".to_owned())
}

// ---------------------------------------------------------------------------------------------
// CSV

/// Significant digits of the numbers in a CSV trace ([`CsvPrecision::Significant9`]).
pub const CSV_SIGNIFICANT_DIGITS: usize = 9;

/// How [`CsvSink`] writes numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CsvPrecision {
    /// Rounded to 9 significant digits, shortest form (the default; see the module docs).
    #[default]
    Significant9,
    /// Rust's shortest form that reads back bit for bit (larger files).
    RoundTrip,
}

/// Bytes buffered before they are handed to the writer.
const CSV_BUFFER_BYTES: usize = 64 * 1024;
/// Longest number written: `-1.23456789e-308` in 9 digits, `-2.2250738585072014e-308` round-trip.
const CSV_MAX_NUMBER_BYTES: usize = 32;

/// A CSV trace writer: a header of channel names, then one line per row.
///
/// Buffered (64 KiB) and allocation-free per row: numbers are formatted into a reused buffer.
#[derive(Debug)]
pub struct CsvSink<W: Write> {
    out: W,
    /// Fixed-size buffer; `buf[..pos]` is pending.
    buf: Vec<u8>,
    pos: usize,
    /// The longest line that can be formatted.
    line_bytes: usize,
    width: usize,
    precision: CsvPrecision,
    finished: bool,
}

impl<W: Write> CsvSink<W> {
    /// A sink writing 9-significant-digit numbers; writes the header line (into the buffer).
    ///
    /// # Errors
    /// `InvalidInput` if `names` is empty, has an empty or repeated name, or a name with a comma,
    /// a quote or a line break.
    pub fn new(w: W, names: &[&str]) -> io::Result<Self> {
        Self::with_precision(w, names, CsvPrecision::default())
    }

    /// A sink with the given number format; writes the header line (into the buffer).
    ///
    /// # Errors
    /// As [`CsvSink::new`].
    pub fn with_precision(w: W, names: &[&str], precision: CsvPrecision) -> io::Result<Self> {
        check_names(names)?;
        // The longest line: every number at its longest, plus a separator (one byte of slack
        // for the slot of the last number).
        let line_bytes = names.len() * (CSV_MAX_NUMBER_BYTES + 1) + 1;
        let header = names.join(",") + "\n";
        let mut buf = vec![0u8; CSV_BUFFER_BYTES.max(line_bytes).max(header.len())];
        buf[..header.len()].copy_from_slice(header.as_bytes());
        Ok(Self {
            out: w,
            pos: header.len(),
            buf,
            line_bytes,
            width: names.len(),
            precision,
            finished: false,
        })
    }

    /// The underlying writer.
    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// Finishes the file (if not yet done) and returns the underlying writer.
    ///
    /// # Errors
    /// Any error of the underlying writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.finish()?;
        Ok(self.out)
    }

    fn drain(&mut self) -> io::Result<()> {
        if self.pos > 0 {
            let r = self.out.write_all(&self.buf[..self.pos]);
            self.pos = 0;
            r?;
        }
        Ok(())
    }
}

impl<W: Write> TraceSink for CsvSink<W> {
    fn write_rows(&mut self, columns: &[&[f64]]) -> io::Result<()> {
        if self.finished {
            return Err(finished_error());
        }
        let rows = check_columns(columns, self.width)?;
        match self.precision {
            CsvPrecision::Significant9 => self.write_formatted(columns, rows, format_sig9),
            CsvPrecision::RoundTrip => self.write_formatted(columns, rows, format_round_trip),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.drain()?;
        self.out.flush()
    }

    fn finish(&mut self) -> io::Result<()> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        self.flush()
    }
}

impl<W: Write> CsvSink<W> {
    /// The rows of checked `columns`, each number by `format` (inlined: one copy per format).
    #[inline]
    fn write_formatted(
        &mut self,
        columns: &[&[f64]],
        rows: usize,
        format: impl Fn(f64, &mut [u8; CSV_MAX_NUMBER_BYTES]) -> usize,
    ) -> io::Result<()> {
        for i in 0..rows {
            if self.pos + self.line_bytes > self.buf.len() {
                self.drain()?;
            }
            for col in columns {
                // Each number goes straight into the buffer, followed by its separator.
                let slot: &mut [u8; CSV_MAX_NUMBER_BYTES] = (&mut self.buf
                    [self.pos..self.pos + CSV_MAX_NUMBER_BYTES])
                    .try_into()
                    .map_err(|_| io::Error::other("CSV buffer too short"))?;
                let n = format(col[i], slot);
                self.buf[self.pos + n] = b',';
                self.pos += n + 1;
            }
            // The last separator becomes the line end.
            self.buf[self.pos - 1] = b'\n';
        }
        Ok(())
    }
}

/// Pairs of decimal digits "00".."99", to write two digits per division.
const DIGIT_PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819202122232425262728293031323334353637383940414243444546474849\
5051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";

/// Writes exactly `count` decimal digits of `m` (leading zeros included) ending before `end`.
fn write_digits(mut m: u64, count: usize, out: &mut [u8; CSV_MAX_NUMBER_BYTES], end: usize) {
    let mut i = end;
    let stop = end - count;
    while i >= stop + 2 {
        let d = (m % 100) as usize * 2;
        m /= 100;
        out[i - 2] = DIGIT_PAIRS[d];
        out[i - 1] = DIGIT_PAIRS[d + 1];
        i -= 2;
    }
    if i > stop {
        out[i - 1] = b'0' + (m % 10) as u8;
    }
}

/// Number of decimal digits of `m` (1 ≤ m < 10^9).
fn digit_count(m: u64) -> usize {
    match m {
        0..=9 => 1,
        10..=99 => 2,
        100..=999 => 3,
        1_000..=9_999 => 4,
        10_000..=99_999 => 5,
        100_000..=999_999 => 6,
        1_000_000..=9_999_999 => 7,
        10_000_000..=99_999_999 => 8,
        _ => 9,
    }
}

/// Powers of ten 1e0..=1e22, all exact in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Powers of ten as integers, 10^0..=10^9.
const POW10_U64: [u64; 10] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// Formats `v` rounded to 9 significant digits in its shortest form into `out`; returns the length.
///
/// Plain decimals for 1e-5 ≤ |v| < 1e15, exponent form otherwise; no `.0` on integers.
fn format_sig9(v: f64, out: &mut [u8; CSV_MAX_NUMBER_BYTES]) -> usize {
    if !v.is_finite() {
        let s: &[u8] = if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        };
        out[..s.len()].copy_from_slice(s);
        return s.len();
    }
    let neg = v.is_sign_negative();
    let a = v.abs();
    if a == 0.0 {
        let s: &[u8] = if neg { b"-0" } else { b"0" };
        out[..s.len()].copy_from_slice(s);
        return s.len();
    }
    if !(1e-5..1e15).contains(&a) {
        return format_sig9_exponent(v, out);
    }
    // Decimal exponent e10 with 10^e10 ≤ a < 10^(e10+1), from the binary exponent (at most one
    // too low, corrected below).
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut e10 = (e2 * 78_913) >> 18; // floor(e2 · log10 2)
    // m = a · 10^(8 − e10) rounded: one correctly rounded multiply or divide by an exact power of
    // ten (e10 ∈ [-6, 15], so |8 − e10| ≤ 14).
    let scaled = |e10: i32| {
        let k = 8 - e10;
        let x = if k >= 0 {
            a * POW10[k as usize]
        } else {
            a / POW10[(-k) as usize]
        };
        // Round half up (x > 0); `as` saturates, and x < 1e10 here.
        (x + 0.5) as u64
    };
    let mut m = scaled(e10);
    if m >= 1_000_000_000 {
        e10 += 1;
        m = scaled(e10);
        if m >= 1_000_000_000 {
            // Rounded up to the next power of ten (e.g. 9.999999999 → 10).
            m /= 10;
            e10 += 1;
        }
    }
    // Strip trailing zeros: `digits` significant digits remain.
    while m.is_multiple_of(10) {
        m /= 10;
    }
    let digits = digit_count(m);
    let mut n = usize::from(neg);
    out[0] = b'-';
    if e10 < 0 {
        // 0.000ddd: "0." and -e10 − 1 zeros (at most 4), then the digits.
        out[n..n + 6].copy_from_slice(b"0.0000");
        n += 2 + (-e10 - 1) as usize;
        write_digits(m, digits, out, n + digits);
        n + digits
    } else {
        let int_digits = (e10 + 1) as usize;
        if digits <= int_digits {
            // An integer: the digits, then zeros (at most 15 digits in all).
            out[n..n + 16].copy_from_slice(b"0000000000000000");
            write_digits(m, digits, out, n + digits);
            n + int_digits
        } else {
            // ddd.ddd
            let frac = digits - int_digits;
            let p = POW10_U64[frac];
            write_digits(m / p, int_digits, out, n + int_digits);
            out[n + int_digits] = b'.';
            write_digits(m % p, frac, out, n + digits + 1);
            n + digits + 1
        }
    }
}

/// Exponent form of `v` rounded to 9 significant digits (`1.5e-12`, `1e300`), for magnitudes
/// outside the plain-decimal range.
fn format_sig9_exponent(v: f64, out: &mut [u8; CSV_MAX_NUMBER_BYTES]) -> usize {
    // core's exact formatting of "{:.8e}": `-d.dddddddde-x`; no allocation.
    let mut w = SliceWriter { buf: out, len: 0 };
    let _ = std::fmt::write(&mut w, format_args!("{v:.8e}"));
    let len = w.len;
    let e_pos = out[..len].iter().position(|&b| b == b'e').unwrap_or(len);
    // Strip trailing zeros of the mantissa (and a bare '.').
    let mut mant_end = e_pos;
    while mant_end > 0 && out[mant_end - 1] == b'0' {
        mant_end -= 1;
    }
    if mant_end > 0 && out[mant_end - 1] == b'.' {
        mant_end -= 1;
    }
    out.copy_within(e_pos..len, mant_end);
    mant_end + (len - e_pos)
}

/// Rust's shortest round-trip form (`ryu`), with exponent form outside 1e-5..1e16 and no `.0`.
fn format_round_trip(v: f64, out: &mut [u8; CSV_MAX_NUMBER_BYTES]) -> usize {
    if !v.is_finite() {
        return format_sig9(v, out);
    }
    let mut b = ryu::Buffer::new();
    let s = b.format_finite(v).as_bytes();
    let s = s.strip_suffix(b".0").unwrap_or(s);
    out[..s.len()].copy_from_slice(s);
    s.len()
}

/// A `fmt::Write` into a fixed byte slice (formatting without allocation).
struct SliceWriter<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl std::fmt::Write for SliceWriter<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        if end > self.buf.len() {
            return Err(std::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Parquet

/// Rows per Parquet row group.
pub const PARQUET_ROW_GROUP_ROWS: usize = 65_536;

fn parquet_error(e: parquet::errors::ParquetError) -> io::Error {
    match e {
        parquet::errors::ParquetError::External(inner) => match inner.downcast::<io::Error>() {
            Ok(io) => *io,
            Err(other) => io::Error::other(other),
        },
        other => io::Error::other(format!("parquet: {other}")),
    }
}

/// A Parquet trace writer: one non-nullable `DOUBLE` column per channel, full precision, Snappy.
///
/// Rows are buffered per channel and written as a row group every [`PARQUET_ROW_GROUP_ROWS`]
/// rows; [`TraceSink::flush`] writes the buffered rows as a (shorter) row group.
pub struct ParquetSink<W: Write + Send> {
    writer: Option<SerializedFileWriter<W>>,
    done: Option<W>,
    columns: Vec<Vec<f64>>,
    row_group_rows: usize,
}

impl<W: Write + Send> std::fmt::Debug for ParquetSink<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetSink")
            .field("channels", &self.columns.len())
            .field("buffered_rows", &self.columns[0].len())
            .field("finished", &self.writer.is_none())
            .finish_non_exhaustive()
    }
}

impl<W: Write + Send> ParquetSink<W> {
    /// A sink with row groups of [`PARQUET_ROW_GROUP_ROWS`] rows; writes the file's magic bytes.
    ///
    /// # Errors
    /// `InvalidInput` for bad `names` (as [`CsvSink::new`]); any error of the writer.
    pub fn new(w: W, names: &[&str]) -> io::Result<Self> {
        Self::with_row_group_rows(w, names, PARQUET_ROW_GROUP_ROWS)
    }

    /// A sink with row groups of `rows` rows (at least 1).
    ///
    /// # Errors
    /// As [`ParquetSink::new`].
    pub fn with_row_group_rows(w: W, names: &[&str], rows: usize) -> io::Result<Self> {
        check_names(names)?;
        let rows = rows.max(1);
        let fields = names
            .iter()
            .map(|n| {
                Type::primitive_type_builder(n, PhysicalType::DOUBLE)
                    .with_repetition(Repetition::REQUIRED)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(parquet_error)?;
        let schema = Type::group_type_builder("trace")
            .with_fields(fields)
            .build()
            .map_err(parquet_error)?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("absbench {}", env!("CARGO_PKG_VERSION")))
            .build();
        let writer = SerializedFileWriter::new(w, Arc::new(schema), Arc::new(props))
            .map_err(parquet_error)?;
        Ok(Self {
            writer: Some(writer),
            done: None,
            columns: (0..names.len()).map(|_| Vec::with_capacity(rows)).collect(),
            row_group_rows: rows,
        })
    }

    /// Finishes the file (if not yet done) and returns the underlying writer.
    ///
    /// # Errors
    /// Any error of the underlying writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.finish()?;
        self.done
            .take()
            .ok_or_else(|| io::Error::other("parquet writer lost after a failed finish"))
    }

    /// Writes the buffered rows as one row group.
    fn write_row_group(&mut self) -> io::Result<()> {
        if self.columns[0].is_empty() {
            return Ok(());
        }
        let writer = self.writer.as_mut().ok_or_else(finished_error)?;
        let mut rg = writer.next_row_group().map_err(parquet_error)?;
        for col in &self.columns {
            let mut cw = rg
                .next_column()
                .map_err(parquet_error)?
                .ok_or_else(|| io::Error::other("parquet: fewer columns than channels"))?;
            cw.typed::<DoubleType>()
                .write_batch(col, None, None)
                .map_err(parquet_error)?;
            cw.close().map_err(parquet_error)?;
        }
        rg.close().map_err(parquet_error)?;
        for col in &mut self.columns {
            col.clear();
        }
        Ok(())
    }
}

impl<W: Write + Send> TraceSink for ParquetSink<W> {
    fn write_rows(&mut self, columns: &[&[f64]]) -> io::Result<()> {
        if self.writer.is_none() {
            return Err(finished_error());
        }
        let rows = check_columns(columns, self.columns.len())?;
        let mut from = 0;
        while from < rows {
            let room = self.row_group_rows - self.columns[0].len();
            let to = rows.min(from + room);
            for (buf, col) in self.columns.iter_mut().zip(columns) {
                buf.extend_from_slice(&col[from..to]);
            }
            from = to;
            if self.columns[0].len() >= self.row_group_rows {
                self.write_row_group()?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.writer.as_mut() {
            Some(_) => {
                self.write_row_group()?;
                self.writer.as_mut().map_or(Ok(()), |w| w.flush())
            }
            None => self.done.as_mut().map_or(Ok(()), |w| w.flush()),
        }
    }

    fn finish(&mut self) -> io::Result<()> {
        if self.writer.is_none() {
            return Ok(());
        }
        self.write_row_group()?;
        let writer = self.writer.take().ok_or_else(finished_error)?;
        let mut w = writer.into_inner().map_err(parquet_error)?;
        w.flush()?;
        self.done = Some(w);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sig9(v: f64) -> String {
        let mut b = [0u8; CSV_MAX_NUMBER_BYTES];
        let n = format_sig9(v, &mut b);
        String::from_utf8(b[..n].to_vec()).unwrap()
    }

    #[test]
    fn sig9_forms() {
        for (v, s) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (-1.0, "-1"),
            (27.2, "27.2"),
            (0.1 + 0.2, "0.3"),
            (1e7, "10000000"),
            (123_456_789_012.0, "123456789000"),
            (0.000_123, "0.000123"),
            (1e-5, "0.00001"),
            (9.999_999_999, "10"),
            (0.999_999_999_7, "1"),
            (1e300, "1e300"),
            (-2.5e-12, "-2.5e-12"),
            (1e15, "1e15"),
            (999_999_999_999_999.0, "1000000000000000"),
            (1.234_567_891_234e20, "1.23456789e20"),
            (f64::MAX, "1.79769313e308"),
            (f64::MIN_POSITIVE, "2.22507386e-308"),
            (5e-324, "4.94065646e-324"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(sig9(v), s, "{v:e}");
        }
    }

    #[test]
    fn sig9_matches_exact_rounding() {
        // Against core's exact "{:.8e}" on a spread of magnitudes and mantissas.
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mant = 1.0 + (x >> 11) as f64 / (1u64 << 53) as f64;
            let exp = ((x % 80) as i32) - 20;
            let v = mant * 10f64.powi(exp);
            let ours: f64 = sig9(v).parse().unwrap();
            let exact: f64 = format!("{v:.8e}").parse().unwrap();
            assert_eq!(ours.to_bits(), exact.to_bits(), "{v:e}: {}", sig9(v));
        }
    }
}
