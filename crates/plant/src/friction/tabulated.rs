//! A tabulated µ–s curve with monotone cubic (PCHIP) interpolation.

use crate::error::PlantError;
use crate::fmt::fmt_num;
use crate::friction::MAX_MU;
use std::path::Path;

/// The largest CSV curve file read, bytes (16 MiB; 100 000 points take about 2 MB).
pub const MAX_CSV_BYTES: u64 = 16 << 20;

/// A µ–s curve given by points, interpolated by a monotone piecewise-cubic Hermite spline
/// (PCHIP, Fritsch–Carlson), so the interpolant never overshoots the data: between two points it stays
/// between their values, and it keeps every local maximum of the data where the data has it.
///
/// Slip points are finite and strictly increasing in `[0, 1]`; µ values are finite and in
/// `[0, 3]` ([`crate::MAX_MU`]). When the first
/// slip is above 0, the point `(0, 0)` is prepended (no slip, no force). Beyond the last point the last
/// µ is held.
///
/// # Examples
///
/// ```
/// use absbench_plant::TabulatedCurve;
/// let t = TabulatedCurve::from_points(vec![0.0, 0.1, 0.2, 1.0], vec![0.0, 0.9, 1.0, 0.7])?;
/// assert_eq!(t.mu(0.1), 0.9);
/// let m = t.mu(0.15);
/// assert!(m > 0.9 && m < 1.0);
/// assert_eq!(t.peak(), (0.2, 1.0));
/// # Ok::<(), absbench_plant::PlantError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedCurve {
    slip: Vec<f64>,
    mu: Vec<f64>,
    /// Hermite derivatives at the knots.
    d: Vec<f64>,
    peak: (f64, f64),
}

impl TabulatedCurve {
    /// Builds a curve from points.
    ///
    /// # Errors
    ///
    /// [`PlantError::Table`] naming the point: fewer than 2 points, lengths that differ, a value that is
    /// not finite, slip outside [0, 1] or not strictly increasing, µ outside [0, 3].
    pub fn from_points(slip: Vec<f64>, mu: Vec<f64>) -> Result<Self, PlantError> {
        Self::build(slip, mu).map_err(|(index, msg)| PlantError::Table { index, msg })
    }

    /// Reads a curve from a CSV file (UTF-8, a byte-order mark at the start is accepted): a header
    /// line `slip,mu`, then one `slip,mu` pair per line. Blank lines and lines starting with `#` are
    /// ignored; a `#` after the values starts a comment.
    ///
    /// # Errors
    ///
    /// [`PlantError::Io`] when the file cannot be read, [`PlantError::Csv`] naming the file and line
    /// for a missing or wrong header, a line without exactly two fields, a bad number, and every check of
    /// [`TabulatedCurve::from_points`].
    pub fn from_csv_path(path: &Path) -> Result<Self, PlantError> {
        let io = |source| PlantError::Io {
            path: path.to_path_buf(),
            source,
        };
        let bytes = absbench_core::io::read_bounded(path, MAX_CSV_BYTES).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|e| {
            io(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "not valid UTF-8 text (byte {})",
                    e.utf8_error().valid_up_to()
                ),
            ))
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parses CSV text as [`TabulatedCurve::from_csv_path`] does; `path` only labels the errors.
    /// At most [`crate::MAX_SCHEDULE_POINTS`] points.
    ///
    /// # Errors
    ///
    /// As [`TabulatedCurve::from_csv_path`], without the I/O error.
    pub fn from_csv_str(text: &str, path: &Path) -> Result<Self, PlantError> {
        let err = |line: usize, msg: String| PlantError::Csv {
            path: path.to_path_buf(),
            line,
            msg,
        };
        let mut header_seen = false;
        let mut slip = Vec::new();
        let mut mu = Vec::new();
        let mut lines = Vec::new();
        // A UTF-8 byte-order mark (spreadsheets write one) is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content.split(',').map(str::trim).collect();
            if !header_seen {
                let ok = fields.len() == 2
                    && fields[0].eq_ignore_ascii_case("slip")
                    && fields[1].eq_ignore_ascii_case("mu");
                if !ok {
                    return Err(err(
                        line_no,
                        format!("expected the header `slip,mu`, found `{content}`"),
                    ));
                }
                header_seen = true;
                continue;
            }
            if fields.len() != 2 {
                return Err(err(
                    line_no,
                    format!("expected 2 fields `slip,mu`, found {}", fields.len()),
                ));
            }
            let parse = |name: &str, s: &str| -> Result<f64, PlantError> {
                s.parse::<f64>()
                    .map_err(|_| err(line_no, format!("{name} `{s}` is not a number")))
            };
            if slip.len() >= crate::MAX_SCHEDULE_POINTS {
                return Err(err(
                    line_no,
                    format!(
                        "more than {} points: a curve table is limited to that many",
                        crate::MAX_SCHEDULE_POINTS
                    ),
                ));
            }
            slip.push(parse("slip", fields[0])?);
            mu.push(parse("mu", fields[1])?);
            lines.push(line_no);
        }
        if !header_seen {
            return Err(err(0, "empty file: expected the header `slip,mu`".into()));
        }
        Self::build(slip, mu).map_err(|(index, msg)| {
            let line = lines.get(index).copied().unwrap_or(0);
            err(line, msg)
        })
    }

    /// Validation and construction; errors are `(point index, message)`.
    fn build(mut slip: Vec<f64>, mut mu: Vec<f64>) -> Result<Self, (usize, String)> {
        if slip.len() != mu.len() {
            return Err((
                slip.len().min(mu.len()),
                format!("{} slip values but {} mu values", slip.len(), mu.len()),
            ));
        }
        if slip.len() < 2 {
            return Err((
                slip.len(),
                format!("need at least 2 points, found {}", slip.len()),
            ));
        }
        for (i, (&s, &m)) in slip.iter().zip(&mu).enumerate() {
            if !(0.0..=1.0).contains(&s) {
                return Err((
                    i,
                    format!("slip {} must be finite and in [0, 1]", fmt_num(s)),
                ));
            }
            if !(0.0..=MAX_MU).contains(&m) {
                return Err((
                    i,
                    format!(
                        "mu {} must be finite and in [0, {}] (the physical range of tyre friction)",
                        fmt_num(m),
                        fmt_num(MAX_MU)
                    ),
                ));
            }
            if i > 0 && s <= slip[i - 1] {
                return Err((
                    i,
                    format!(
                        "slip must be strictly increasing: {} follows {}",
                        fmt_num(s),
                        fmt_num(slip[i - 1])
                    ),
                ));
            }
        }
        if slip[0] > 0.0 {
            slip.insert(0, 0.0);
            mu.insert(0, 0.0);
        }
        let d = pchip_slopes(&slip, &mu);
        let mut t = Self {
            slip,
            mu,
            d,
            peak: (0.0, 0.0),
        };
        // The interpolant is monotone between knots, so the maximum is at a knot.
        let (i, &m) =
            t.mu.iter()
                .enumerate()
                .fold(
                    (0, &f64::NEG_INFINITY),
                    |acc, x| if x.1 > acc.1 { x } else { acc },
                );
        t.peak = (t.slip[i], m);
        Ok(t)
    }

    /// The knots' slips.
    #[must_use]
    pub fn slips(&self) -> &[f64] {
        &self.slip
    }

    /// The knots' µ values.
    #[must_use]
    pub fn mus(&self) -> &[f64] {
        &self.mu
    }

    /// The peak `(s*, µ*)`: the largest knot (the interpolant never exceeds its knots).
    #[must_use]
    pub fn peak(&self) -> (f64, f64) {
        self.peak
    }

    /// µ at `slip` (clamped to the table's range).
    #[must_use]
    pub fn mu(&self, slip: f64) -> f64 {
        self.mu_and_slope(slip).0
    }

    /// µ and dµ/ds at `slip`; outside the table's range the end value is held with slope 0.
    /// No allocation (binary search over the knots).
    #[must_use]
    pub fn mu_and_slope(&self, slip: f64) -> (f64, f64) {
        let n = self.slip.len();
        if slip.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if slip <= self.slip[0] {
            return (self.mu[0], 0.0);
        }
        if slip >= self.slip[n - 1] {
            return (self.mu[n - 1], 0.0);
        }
        let k = self.slip.partition_point(|&x| x <= slip) - 1;
        let h = self.slip[k + 1] - self.slip[k];
        let t = (slip - self.slip[k]) / h;
        let (y0, y1, d0, d1) = (self.mu[k], self.mu[k + 1], self.d[k], self.d[k + 1]);
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let y = h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1;
        let dh00 = (6.0 * t2 - 6.0 * t) / h;
        let dh10 = 3.0 * t2 - 4.0 * t + 1.0;
        let dh01 = (-6.0 * t2 + 6.0 * t) / h;
        let dh11 = 3.0 * t2 - 2.0 * t;
        let dy = dh00 * y0 + dh10 * d0 + dh01 * y1 + dh11 * d1;
        (y, dy)
    }
}

/// Fritsch–Carlson monotone slopes with the weighted harmonic mean at interior knots (Fritsch and
/// Butland) and the shape-preserving three-point formula at the ends.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut d = vec![0.0; n];
    if n == 2 {
        d[0] = delta[0];
        d[1] = delta[0];
        return d;
    }
    for k in 1..n - 1 {
        if delta[k - 1] * delta[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| -> f64 {
        let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if m.signum() != d0.signum() || d0 == 0.0 {
            0.0
        } else if d0.signum() != d1.signum() && m.abs() > (3.0 * d0).abs() {
            3.0 * d0
        } else {
            m
        }
    };
    d[0] = end(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample() -> TabulatedCurve {
        TabulatedCurve::from_points(
            vec![0.0, 0.05, 0.1, 0.15, 0.3, 0.6, 1.0],
            vec![0.0, 0.6, 0.9, 1.0, 0.92, 0.8, 0.7],
        )
        .unwrap()
    }

    #[test]
    fn interpolates_knots_exactly() {
        let t = sample();
        for (&s, &m) in t.slips().iter().zip(t.mus()) {
            assert_relative_eq!(t.mu(s), m, epsilon = 1e-12);
        }
    }

    #[test]
    fn is_monotone_between_knots() {
        let t = sample();
        for k in 0..t.slips().len() - 1 {
            let (a, b) = (t.slips()[k], t.slips()[k + 1]);
            let (ya, yb) = (t.mus()[k], t.mus()[k + 1]);
            let mut prev = ya;
            for i in 1..=100 {
                let y = t.mu(a + (b - a) * i as f64 / 100.0);
                assert!(y >= ya.min(yb) - 1e-12 && y <= ya.max(yb) + 1e-12);
                if yb >= ya {
                    assert!(y >= prev - 1e-12);
                } else {
                    assert!(y <= prev + 1e-12);
                }
                prev = y;
            }
        }
    }

    #[test]
    fn slope_matches_finite_difference() {
        let t = sample();
        for i in 1..199 {
            let s = i as f64 / 200.0 + 0.001;
            let h = 1e-7;
            let fd = (t.mu(s + h) - t.mu(s - h)) / (2.0 * h);
            assert!((fd - t.mu_and_slope(s).1).abs() < 1e-4, "at {s}");
        }
    }

    #[test]
    fn peak_and_ends() {
        let t = sample();
        assert_eq!(t.peak(), (0.15, 1.0));
        assert_eq!(t.mu(1.0), 0.7);
        assert_eq!(t.mu(-0.1), 0.0);
    }

    #[test]
    fn prepends_origin() {
        let t = TabulatedCurve::from_points(vec![0.1, 1.0], vec![1.0, 0.8]).unwrap();
        assert_eq!(t.slips(), &[0.0, 0.1, 1.0]);
        assert_eq!(t.mu(0.0), 0.0);
    }

    #[test]
    fn rejects_bad_points() {
        let e =
            |s: Vec<f64>, m: Vec<f64>| TabulatedCurve::from_points(s, m).unwrap_err().to_string();
        assert!(e(vec![0.0], vec![0.0]).contains("at least 2"));
        assert!(e(vec![0.0, 0.1, 0.1], vec![0.0, 1.0, 1.0]).contains("point 2"));
        assert!(
            e(vec![0.0, 1.2], vec![0.0, 1.0]).contains("slip 1.2 must be finite and in [0, 1]")
        );
        assert!(e(vec![0.0, 0.5], vec![0.0, -1.0]).contains("mu -1 must be finite and in [0, 3]"));
        assert!(e(vec![0.0, 0.5], vec![0.0, 3.5]).contains("mu 3.5 must be finite and in [0, 3]"));
        assert!(e(vec![0.0, f64::INFINITY], vec![0.0, 1.0]).contains("slip inf"));
        assert!(TabulatedCurve::from_points(vec![0.0, 0.5], vec![0.0, 3.0]).is_ok());
        assert!(e(vec![0.0, 0.5], vec![0.0, f64::NAN]).contains("finite"));
        assert!(e(vec![0.0, 0.5], vec![0.0]).contains("2 slip values but 1 mu values"));
    }

    #[test]
    fn csv_errors_name_the_line() {
        let p = Path::new("belt.csv");
        let e = |text: &str| {
            TabulatedCurve::from_csv_str(text, p)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e("# c\nslip,mu\n0,0\n0.1,x\n"),
            "belt.csv:4: mu `x` is not a number"
        );
        assert!(
            e("slip,mu\n0,0\n0.2,1\n0.1,0.9\n").starts_with("belt.csv:4: slip must be strictly")
        );
        assert!(e("s,m\n").starts_with("belt.csv:1: expected the header"));
        assert!(e("slip,mu\n0,0,1\n").starts_with("belt.csv:2: expected 2 fields"));
        assert!(e("slip,mu\n0,0\n").contains("at least 2"));
        assert!(e("# only a comment\n").starts_with("belt.csv: empty file"));
        assert!(e("slip,mu\n0,0\n\n0.5,-0.2\n").starts_with("belt.csv:4: mu -0.2"));
    }

    #[test]
    fn csv_refuses_unphysical_mu_with_the_line() {
        let p = Path::new("belt.csv");
        let e = |text: &str| {
            TabulatedCurve::from_csv_str(text, p)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e("slip,mu\n0,0\n0.1,1e300\n1,0.8\n"),
            "belt.csv:3: mu 1e300 must be finite and in [0, 3] (the physical range of tyre friction)"
        );
        assert!(
            e("slip,mu\n0,0\n0.1,0.9\n# c\n0.2,50\n").starts_with("belt.csv:5: mu 50 must be"),
            "{}",
            e("slip,mu\n0,0\n0.1,0.9\n# c\n0.2,50\n")
        );
        // 1e400 parses as infinity.
        assert!(e("slip,mu\n0,0\n0.1,1e400\n").starts_with("belt.csv:3: mu inf must be finite"));
        assert!(e("slip,mu\n0,0\n1e-300,0.5\n2,0.5\n").starts_with("belt.csv:4: slip 2 must"));
        assert!(e("slip,mu\n0,0\nNaN,0.5\n").starts_with("belt.csv:3: slip NaN must be finite"));
        assert!(e("slip,mu\n0,0\n0.5,1e-12\n0.4,0\n").contains("0.4 follows 0.5"));
    }

    #[test]
    fn csv_accepts_a_byte_order_mark() {
        let t = TabulatedCurve::from_csv_str(
            "\u{feff}slip,mu\n0,0\n0.2,1.0\n1,0.8\n",
            Path::new("x.csv"),
        )
        .unwrap();
        assert_eq!(t.peak(), (0.2, 1.0));
        let t = TabulatedCurve::from_csv_str(
            "\u{feff}# made by a spreadsheet\nslip,mu\n0.1,0.5\n1,0.8\n",
            Path::new("x.csv"),
        )
        .unwrap();
        assert_eq!(t.slips(), &[0.0, 0.1, 1.0]);
        // Only at the start: a mark inside the file is still an error.
        let e = TabulatedCurve::from_csv_str("slip,mu\n\u{feff}0,0\n1,0.8\n", Path::new("x.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.csv:2: slip"), "{e}");
    }

    #[test]
    fn csv_parses_comments_and_blank_lines() {
        let t = TabulatedCurve::from_csv_str(
            "# synthetic\n\nslip, mu\n0.0, 0.0 # origin\n0.2, 1.0\n1.0, 0.8\n",
            Path::new("x.csv"),
        )
        .unwrap();
        assert_eq!(t.slips(), &[0.0, 0.2, 1.0]);
    }
}
