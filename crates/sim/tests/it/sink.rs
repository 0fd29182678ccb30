//! The streaming trace sinks: CSV at 9 significant digits, Parquet bit for bit.

use std::io::{self, Write};

use absbench_sim::sink::{
    CsvPrecision, CsvSink, ParquetSink, TraceFormat, TraceSink, new_sink, trace_channel_names,
    write_trace_rows,
};
use absbench_sim::trace::CHANNEL_COUNT;
use absbench_sim::{Channel, Trace};
use parquet::column::reader::ColumnReader;
use parquet::file::reader::{FileReader, SerializedFileReader};

use absbench_test_support::allocations_during;

/// A deterministic spread of values over many magnitudes and signs (xorshift).
fn values(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mant = 1.0 + (x >> 11) as f64 / (1u64 << 53) as f64;
            let exp = (x % 48) as i32 - 24;
            let sign = if x & (1 << 5) == 0 { 1.0 } else { -1.0 };
            sign * mant * 10f64.powi(exp)
        })
        .collect()
}

fn csv_text(columns: &[&[f64]], names: &[&str], precision: CsvPrecision) -> String {
    let mut sink = CsvSink::with_precision(Vec::new(), names, precision).unwrap();
    sink.write_rows(columns).unwrap();
    String::from_utf8(sink.into_inner().unwrap()).unwrap()
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect::<Vec<_>>();
    let mut cols = vec![Vec::new(); header.len()];
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), header.len(), "{line}");
        for (c, f) in cols.iter_mut().zip(fields) {
            c.push(f.parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

#[test]
fn csv_round_trips_at_nine_significant_digits() {
    let a = values(5000, 1);
    let b = values(5000, 2);
    let text = csv_text(&[&a, &b], &["a_m", "b_s"], CsvPrecision::Significant9);
    let (header, cols) = parse_csv(&text);
    assert_eq!(header, ["a_m", "b_s"]);
    for (orig, back) in [(&a, &cols[0]), (&b, &cols[1])] {
        assert_eq!(orig.len(), back.len());
        for (&v, &w) in orig.iter().zip(back) {
            // Rounded to 9 significant digits: within half a unit of the 9th digit.
            assert!(
                (v - w).abs() <= 5.000_001e-9 * v.abs(),
                "{v:e} read back as {w:e}"
            );
            // And no more digits than that: rounding again to 9 digits changes nothing.
            assert_eq!(format!("{w:.8e}").parse::<f64>().unwrap(), w);
        }
    }
    // Not bit-exact in general (that is RoundTrip's job).
    assert!(a.iter().zip(&cols[0]).any(|(v, w)| v != w));
}

#[test]
fn csv_round_trip_precision_is_bit_exact() {
    let a = values(5000, 3);
    let text = csv_text(&[&a], &["a"], CsvPrecision::RoundTrip);
    let (_, cols) = parse_csv(&text);
    for (v, w) in a.iter().zip(&cols[0]) {
        assert_eq!(v.to_bits(), w.to_bits());
    }
}

#[test]
fn csv_number_forms() {
    let v = [
        0.0,
        1.0,
        -3.0,
        0.5,
        27.2,
        1e300,
        1e-12,
        -2.5e-12,
        0.000_123,
        1e7,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.1 + 0.2,
    ];
    let expect =
        "x\n0\n1\n-3\n0.5\n27.2\n1e300\n1e-12\n-2.5e-12\n0.000123\n10000000\nNaN\ninf\n-inf\n0.3\n";
    assert_eq!(csv_text(&[&v], &["x"], CsvPrecision::Significant9), expect);
    let round_trip = "x\n0\n1\n-3\n0.5\n27.2\n1e300\n1e-12\n-2.5e-12\n0.000123\n10000000\nNaN\ninf\n-inf\n0.30000000000000004\n";
    assert_eq!(csv_text(&[&v], &["x"], CsvPrecision::RoundTrip), round_trip);
    // What the readers make of the special values.
    let (_, cols) = parse_csv(expect);
    assert!(cols[0][10].is_nan());
    assert_eq!(cols[0][11], f64::INFINITY);
    assert_eq!(cols[0][12], f64::NEG_INFINITY);
}

#[test]
fn csv_rows_stream_in_chunks_and_flush_makes_them_readable() {
    let a: Vec<f64> = (0..1000).map(|i| f64::from(i) * 0.001).collect();
    let mut file = tempfile::NamedTempFile::new().unwrap();
    let path = file.path().to_owned();
    let mut sink = CsvSink::new(file.as_file_mut(), &["t_s"]).unwrap();
    for chunk in a.chunks(64) {
        sink.write_rows(&[chunk]).unwrap();
    }
    sink.flush().unwrap();
    // Readable before finish: every row so far.
    let text = std::fs::read_to_string(&path).unwrap();
    let (_, cols) = parse_csv(&text);
    assert_eq!(cols[0].len(), 1000);
    assert_eq!(cols[0][999], 0.999);
    sink.finish().unwrap();
    assert_eq!(
        sink.write_rows(&[&[1.0]]).unwrap_err().kind(),
        io::ErrorKind::InvalidInput
    );
}

#[test]
fn unequal_or_missing_columns_are_errors_not_panics() {
    let a = [1.0, 2.0, 3.0];
    let b = [1.0, 2.0];
    let mut csv = CsvSink::new(Vec::new(), &["a", "b"]).unwrap();
    let e = csv.write_rows(&[&a, &b]).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("unequal length"), "{e}");
    let e = csv.write_rows(&[&a]).unwrap_err();
    assert!(
        e.to_string().contains("1 columns given for 2 channels"),
        "{e}"
    );
    assert!(csv.write_rows(&[]).is_err());
    let mut pq = ParquetSink::new(Vec::new(), &["a", "b"]).unwrap();
    assert_eq!(
        pq.write_rows(&[&a, &b]).unwrap_err().kind(),
        io::ErrorKind::InvalidInput
    );
    assert!(pq.write_rows(&[&a, &a, &a]).is_err());
    // Nothing half-written: the failed calls left the sinks usable.
    csv.write_rows(&[&b, &b]).unwrap();
    let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
    assert_eq!(text, "a,b\n1,1\n2,2\n");
}

#[test]
fn bad_channel_names_are_refused() {
    for names in [
        &[][..],
        &[""][..],
        &["a", "a"][..],
        &["a,b"][..],
        &["a\""][..],
        &["a\n"][..],
    ] {
        assert_eq!(
            CsvSink::new(Vec::new(), names).unwrap_err().kind(),
            io::ErrorKind::InvalidInput,
            "{names:?}"
        );
        assert!(ParquetSink::new(Vec::new(), names).is_err(), "{names:?}");
    }
}

fn read_parquet(path: &std::path::Path) -> (Vec<String>, usize, Vec<Vec<f64>>) {
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let meta = reader.metadata();
    let schema = meta.file_metadata().schema_descr();
    let names: Vec<String> = schema
        .columns()
        .iter()
        .map(|c| c.name().to_owned())
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for rg in 0..reader.num_row_groups() {
        let group = reader.get_row_group(rg).unwrap();
        for (c, col) in cols.iter_mut().enumerate() {
            match group.get_column_reader(c).unwrap() {
                ColumnReader::DoubleColumnReader(mut r) => {
                    let mut vals = Vec::new();
                    loop {
                        let (records, _, _) = r.read_records(4096, None, None, &mut vals).unwrap();
                        if records == 0 {
                            break;
                        }
                    }
                    col.extend(vals);
                }
                _ => panic!("column {c} is not DOUBLE"),
            }
        }
    }
    (names, reader.num_row_groups(), cols)
}

#[test]
fn parquet_round_trips_bit_for_bit() {
    let n = 2500;
    let mut a = values(n, 4);
    a[7] = f64::NAN;
    a[8] = f64::INFINITY;
    a[9] = f64::NEG_INFINITY;
    a[10] = -0.0;
    a[11] = f64::MIN_POSITIVE / 4.0; // subnormal
    a[12] = f64::MAX;
    // A column with few distinct values (dictionary encoding) and NaN in it.
    let b: Vec<f64> = (0..n)
        .map(|i| if i % 3 == 0 { f64::NAN } else { (i % 5) as f64 })
        .collect();
    let file = tempfile::NamedTempFile::new().unwrap();
    let mut sink =
        ParquetSink::with_row_group_rows(file.reopen().unwrap(), &["a_m", "b"], 1000).unwrap();
    for (ca, cb) in a[..1700].chunks(333).zip(b[..1700].chunks(333)) {
        sink.write_rows(&[ca, cb]).unwrap();
    }
    // A flush closes the buffered rows as a short row group.
    sink.flush().unwrap();
    sink.write_rows(&[&a[1700..], &b[1700..]]).unwrap();
    sink.finish().unwrap();
    sink.finish().unwrap(); // twice: no-op
    assert!(sink.write_rows(&[&[1.0], &[1.0]]).is_err());

    let (names, groups, cols) = read_parquet(file.path());
    assert_eq!(names, ["a_m", "b"]);
    // 1000 + 700 (flushed) + 800.
    assert_eq!(groups, 3);
    for (orig, back) in [(&a, &cols[0]), (&b, &cols[1])] {
        assert_eq!(back.len(), n);
        for (i, (v, w)) in orig.iter().zip(back).enumerate() {
            assert_eq!(v.to_bits(), w.to_bits(), "row {i}: {v:e} vs {w:e}");
        }
    }
}

#[test]
fn whole_trace_through_new_sink_in_both_formats() {
    let mut trace = Trace::with_capacity(100);
    for i in 0..100 {
        let row: Vec<f64> = (0..CHANNEL_COUNT)
            .map(|j| (i * 100 + j) as f64 * 0.5)
            .collect();
        trace.push_values(&row);
    }
    let names = trace_channel_names();
    assert_eq!(names[0], "t_s");
    assert_eq!(names.len(), Channel::ALL.len());
    // The lateral channels and the movement actuators (commanded and actual) are columns too.
    for n in [
        "lateral_force_n",
        "aligning_moment_nm",
        "mu_y",
        "free_rolling_lateral_force_n",
        "camber_cmd_rad",
        "camber_rad",
        "slip_angle_cmd_rad",
        "slip_angle_rad",
        "normal_load_cmd_n",
        "normal_load_n",
        "lateral_position_cmd_m",
        "lateral_position_m",
    ] {
        assert!(names.contains(&n), "{n}");
    }

    let csv = tempfile::NamedTempFile::new().unwrap();
    let mut sink = new_sink(TraceFormat::Csv, csv.reopen().unwrap(), &names).unwrap();
    write_trace_rows(&mut *sink, &trace, 0..40).unwrap();
    write_trace_rows(&mut *sink, &trace, 40..100).unwrap();
    assert!(write_trace_rows(&mut *sink, &trace, 90..101).is_err());
    sink.finish().unwrap();
    let (header, cols) = parse_csv(&std::fs::read_to_string(csv.path()).unwrap());
    assert_eq!(header, names);
    for &c in Channel::ALL {
        assert_eq!(cols[c as usize], trace.get(c), "{}", c.name());
    }

    let pq = tempfile::NamedTempFile::new().unwrap();
    let mut sink = new_sink(TraceFormat::Parquet, pq.reopen().unwrap(), &names).unwrap();
    write_trace_rows(&mut *sink, &trace, 0..100).unwrap();
    sink.finish().unwrap();
    let (pnames, _, cols) = read_parquet(pq.path());
    assert_eq!(pnames, names);
    for &c in Channel::ALL {
        assert_eq!(cols[c as usize], trace.get(c), "{}", c.name());
    }
}

#[test]
fn trace_format_names() {
    for &f in TraceFormat::ALL {
        assert_eq!(TraceFormat::from_name(f.name()), Some(f));
        assert_eq!(f.extension(), f.name());
    }
    assert_eq!(TraceFormat::Csv.extension(), "csv");
    assert_eq!(TraceFormat::Parquet.extension(), "parquet");
    assert_eq!(TraceFormat::from_name("CSV"), None);
    assert_eq!(TraceFormat::from_name("json"), None);
}

#[test]
fn write_errors_are_reported() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return; // not on this system
    };
    let a = values(20_000, 5);
    let mut sink = CsvSink::new(full, &["a"]).unwrap();
    // The 64-KiB buffer fills and is handed to /dev/full within these rows, or at the flush.
    let r = sink.write_rows(&[&a]).and_then(|()| sink.flush());
    let e = r.unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::StorageFull, "{e}");

    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let r = ParquetSink::new(full, &["a"]).and_then(|mut s| {
        s.write_rows(&[&a])?;
        s.finish()
    });
    assert!(r.is_err());
}

/// Counts writes, so the test can see that the sink buffers.
struct CountingWriter(usize);

impl Write for CountingWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0 += 1;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn csv_write_rows_does_not_allocate_and_buffers() {
    let cols: Vec<Vec<f64>> = (0..CHANNEL_COUNT as u64)
        .map(|j| values(10_000, j + 10))
        .collect();
    let mut cols_nan = cols.clone();
    cols_nan[3]
        .iter_mut()
        .step_by(7)
        .for_each(|v| *v = f64::NAN);
    cols_nan[4].iter_mut().step_by(5).for_each(|v| *v = 1e-300);
    let refs: Vec<&[f64]> = cols_nan.iter().map(Vec::as_slice).collect();
    for precision in [CsvPrecision::Significant9, CsvPrecision::RoundTrip] {
        let mut sink =
            CsvSink::with_precision(CountingWriter(0), &trace_channel_names(), precision).unwrap();
        let warm: Vec<&[f64]> = refs.iter().map(|c| &c[..10]).collect();
        sink.write_rows(&warm).unwrap();
        let n = allocations_during(|| {
            for start in (10..10_000).step_by(250) {
                let chunk: [&[f64]; CHANNEL_COUNT] =
                    std::array::from_fn(|j| &refs[j][start..(start + 250).min(10_000)]);
                sink.write_rows(&chunk).unwrap();
            }
            sink.flush().unwrap();
        });
        assert_eq!(n, 0, "{precision:?}: {n} allocations");
        // 10 000 rows of 30 numbers: a few MB in 64-KiB writes, not one write per row.
        let writes = sink.get_ref().0;
        assert!((10..200).contains(&writes), "{writes} writes");
    }
}
