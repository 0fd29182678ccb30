//! A test variable of the paper's Table I as a function of time.

use crate::error::PlantError;
use crate::fmt::fmt_num;

/// The most points a [`Schedule`] may have: 100 000 (one point per 0.1 ms over a 10-s run; the
/// look-up is a binary search, so the step's cost does not grow with it, but a larger file is
/// almost certainly a mistake).
pub const MAX_SCHEDULE_POINTS: usize = 100_000;

/// How a [`Schedule`] goes from one point to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise constant: each point's value holds until the next point.
    Steps,
    /// Piecewise linear between points.
    Linear,
}

/// A Table I test variable (vertical load, pad friction, driver demand, …) as a function of time:
/// piecewise constant or piecewise linear through `(t_s, value)` points. Before the first point the
/// first value holds, after the last point the last value holds.
///
/// [`Schedule::at`] does not allocate (binary search over the points).
///
/// # Examples
///
/// ```
/// use absbench_plant::Schedule;
/// let load = Schedule::linear(vec![(0.0, 3000.0), (2.0, 4000.0)])?;
/// assert_eq!(load.at(1.0), 3500.0);
/// assert_eq!(load.at(5.0), 4000.0);
/// let pads = Schedule::steps(vec![(0.0, 1.0), (1.5, 0.8)])?;
/// assert_eq!(pads.at(1.49), 1.0);
/// assert_eq!(pads.at(1.5), 0.8);
/// # Ok::<(), absbench_plant::PlantError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    times_s: Vec<f64>,
    values: Vec<f64>,
    interpolation: Interpolation,
}

impl Schedule {
    /// A constant value.
    #[must_use]
    pub fn constant(value: f64) -> Self {
        Self {
            times_s: vec![0.0],
            values: vec![value],
            interpolation: Interpolation::Steps,
        }
    }

    /// Piecewise constant through `(t_s, value)` points.
    ///
    /// # Errors
    ///
    /// [`PlantError::Schedule`]: no points, more than [`MAX_SCHEDULE_POINTS`], a time or value that
    /// is not finite, times not strictly increasing.
    pub fn steps(points: Vec<(f64, f64)>) -> Result<Self, PlantError> {
        Self::new(points, Interpolation::Steps)
    }

    /// Piecewise linear through `(t_s, value)` points.
    ///
    /// # Errors
    ///
    /// As [`Schedule::steps`].
    pub fn linear(points: Vec<(f64, f64)>) -> Result<Self, PlantError> {
        Self::new(points, Interpolation::Linear)
    }

    /// A schedule with the given interpolation.
    ///
    /// # Errors
    ///
    /// As [`Schedule::steps`].
    pub fn new(points: Vec<(f64, f64)>, interpolation: Interpolation) -> Result<Self, PlantError> {
        if points.is_empty() {
            return Err(PlantError::Schedule {
                index: 0,
                msg: "a schedule needs at least one point".into(),
            });
        }
        if points.len() > MAX_SCHEDULE_POINTS {
            return Err(PlantError::Schedule {
                index: MAX_SCHEDULE_POINTS,
                msg: format!(
                    "a schedule takes at most {MAX_SCHEDULE_POINTS} points, found {}",
                    points.len()
                ),
            });
        }
        for (i, &(t, v)) in points.iter().enumerate() {
            if !t.is_finite() || !v.is_finite() {
                return Err(PlantError::Schedule {
                    index: i,
                    msg: format!(
                        "time {} s and value {} must be finite",
                        fmt_num(t),
                        fmt_num(v)
                    ),
                });
            }
            if i > 0 && t <= points[i - 1].0 {
                return Err(PlantError::Schedule {
                    index: i,
                    msg: format!(
                        "times must be strictly increasing: {} s follows {} s",
                        fmt_num(t),
                        fmt_num(points[i - 1].0)
                    ),
                });
            }
        }
        Ok(Self {
            times_s: points.iter().map(|p| p.0).collect(),
            values: points.iter().map(|p| p.1).collect(),
            interpolation,
        })
    }

    /// The value at time `t_s`. No allocation.
    #[must_use]
    pub fn at(&self, t_s: f64) -> f64 {
        let n = self.times_s.len();
        if n == 1 {
            return self.values[0];
        }
        // Number of points with t_i <= t_s.
        let k = self.times_s.partition_point(|&t| t <= t_s);
        if k == 0 {
            return self.values[0];
        }
        if k == n {
            return self.values[n - 1];
        }
        match self.interpolation {
            Interpolation::Steps => self.values[k - 1],
            Interpolation::Linear => {
                let (t0, t1) = (self.times_s[k - 1], self.times_s[k]);
                let (v0, v1) = (self.values[k - 1], self.values[k]);
                v0 + (v1 - v0) * (t_s - t0) / (t1 - t0)
            }
        }
    }

    /// Whether the schedule has a single point (a constant value).
    #[must_use]
    pub fn is_constant(&self) -> bool {
        self.times_s.len() == 1
    }

    /// The interpolation.
    #[must_use]
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The points `(t_s, value)`.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.times_s
            .iter()
            .copied()
            .zip(self.values.iter().copied())
    }

    /// The smallest and largest value the schedule takes (the extremes are at points).
    #[must_use]
    pub fn range(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Checks that every value lies in `[min, max]`.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] naming `field` and the first value outside the range.
    pub fn validate_range(&self, field: &str, min: f64, max: f64) -> Result<(), PlantError> {
        for (t, v) in self.points() {
            if !(min..=max).contains(&v) {
                return Err(PlantError::param(
                    format!("{field} (at t = {} s)", fmt_num(t)),
                    v,
                    format!("must lie in [{}, {}]", fmt_num(min), fmt_num(max)),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_hold_values() {
        let s = Schedule::steps(vec![(1.0, 10.0), (2.0, 20.0), (3.0, 5.0)]).unwrap();
        assert_eq!(s.at(-1.0), 10.0);
        assert_eq!(s.at(1.0), 10.0);
        assert_eq!(s.at(1.999), 10.0);
        assert_eq!(s.at(2.0), 20.0);
        assert_eq!(s.at(2.5), 20.0);
        assert_eq!(s.at(99.0), 5.0);
        assert_eq!(s.range(), (5.0, 20.0));
    }

    #[test]
    fn linear_interpolates() {
        let s = Schedule::linear(vec![(0.0, 0.0), (1.0, 10.0), (3.0, 0.0)]).unwrap();
        assert!((s.at(0.25) - 2.5).abs() < 1e-12);
        assert!((s.at(2.0) - 5.0).abs() < 1e-12);
        assert_eq!(s.at(-1.0), 0.0);
        assert_eq!(s.at(4.0), 0.0);
    }

    #[test]
    fn constant_is_constant() {
        let s = Schedule::constant(3200.0);
        for t in [-1.0, 0.0, 1e9] {
            assert_eq!(s.at(t), 3200.0);
        }
    }

    #[test]
    fn rejects_bad_points() {
        assert!(Schedule::steps(vec![]).is_err());
        let e = Schedule::linear(vec![(0.0, 1.0), (0.0, 2.0)]).unwrap_err();
        assert!(e.to_string().contains("point 1"), "{e}");
        assert!(Schedule::linear(vec![(0.0, f64::NAN)]).is_err());
        let e = Schedule::constant(-1.0)
            .validate_range("normal_load", 0.0, 1e5)
            .unwrap_err();
        assert!(e.to_string().contains("normal_load") && e.to_string().contains("-1"));
    }

    #[test]
    fn bounds_the_number_of_points() {
        let pts = |n: usize| (0..n).map(|i| (i as f64 * 1e-4, 1.0)).collect::<Vec<_>>();
        assert!(Schedule::linear(pts(MAX_SCHEDULE_POINTS)).is_ok());
        let e = Schedule::steps(pts(MAX_SCHEDULE_POINTS + 1))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "invalid schedule at point 100000: a schedule takes at most 100000 points, found 100001"
        );
    }

    #[test]
    fn messages_write_extreme_numbers_in_exponent_form() {
        let e = Schedule::linear(vec![(0.0, 1.0), (1e300, f64::INFINITY)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("time 1e300 s and value inf"), "{e}");
        let e = Schedule::constant(1e-12)
            .validate_range("pad_friction", 1e-3, 1e7)
            .unwrap_err()
            .to_string();
        assert!(e.contains("= 1e-12") && e.contains("[0.001, 1e7]"), "{e}");
    }
}
