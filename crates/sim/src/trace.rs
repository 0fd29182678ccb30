//! The recorded outputs of a run (the paper's Table II): a columnar, preallocated trace.
//!
//! One `Vec<f64>` per [`Channel`], all the same length. The runner records into a chunk of fixed
//! room and hands full chunks to a [`TraceSink`](crate::TraceSink); a `Trace` is itself a sink that keeps every row
//! in memory (growing by whole chunks, with `try_reserve`, so that running out of memory is an
//! error of the run and not an abort).

use std::io::Write;

use absbench_core::{BrakeCommand, Measurement, Signals};

macro_rules! channels {
    ($( $(#[$doc:meta])* $variant:ident => $name:literal ),* $(,)?) => {
        /// One recorded channel. Its [`Channel::name`] is the unit-suffixed column name in `trace.csv`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Channel {
            $( $(#[$doc])* $variant, )*
        }

        impl Channel {
            /// Every channel, in column order.
            pub const ALL: &'static [Channel] = &[ $( Channel::$variant, )* ];

            /// The unit-suffixed column name (`belt_speed_mps`, …).
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self { $( Channel::$variant => $name, )* }
            }

            /// Looks a channel up by its column name.
            #[must_use]
            pub fn from_name(name: &str) -> Option<Channel> {
                match name { $( $name => Some(Channel::$variant), )* _ => None }
            }
        }
    };
}

channels! {
    /// Time since the start of the run, s.
    Time => "t_s",
    /// True belt speed (the vehicle speed), m/s.
    BeltSpeed => "belt_speed_mps",
    /// Belt speed measured by the bench's speed sensor (the paper's "real" speed), m/s.
    BeltSpeedMeas => "belt_speed_meas_mps",
    /// The controller's belt-speed estimate v̂ (eq. 6), m/s; NaN if the controller has none.
    BeltSpeedEst => "belt_speed_est_mps",
    /// Wheel circumferential speed ω·re, m/s.
    WheelSpeed => "wheel_speed_mps",
    /// True wheel angular speed ω, rad/s.
    WheelOmega => "wheel_omega_rad_s",
    /// Measured wheel angular speed (notched-disc sensor), rad/s.
    WheelOmegaMeas => "wheel_omega_meas_rad_s",
    /// Belt travel since the start, m.
    BeltDistance => "belt_distance_m",
    /// True slip (eq. 1).
    Slip => "slip",
    /// The controller's slip estimate ŝ.
    SlipEst => "slip_est",
    /// Friction coefficient used by the tyre model, µ(s).
    Mu => "mu",
    /// Peak friction coefficient µ* of the surface under the wheel.
    MuPeak => "mu_peak",
    /// Slip at the peak, s*, of the surface under the wheel.
    SlipPeak => "slip_peak",
    /// The controller's friction estimate µ̂ (RLS, eq. 4–5).
    MuEst => "mu_est",
    /// Road type from the road-type fuzzy block, in [0, 1].
    RoadType => "road_type",
    /// Slip reference s_ref = 0.3 · road type.
    SlipRef => "slip_ref",
    /// Slip error e = s_ref − ŝ.
    SlipError => "slip_error",
    /// Change of the slip error over one control sample (eq. 7).
    SlipErrorDelta => "slip_error_delta",
    /// Driver's pressure demand, Pa.
    PressureDemand => "pressure_demand_pa",
    /// Pressure commanded by the controller (held between control instants), Pa.
    PressureCmd => "pressure_cmd_pa",
    /// True caliper pressure, Pa.
    PressureCaliper => "pressure_caliper_pa",
    /// Measured line pressure, Pa.
    PressureMeas => "pressure_meas_pa",
    /// Raw output of the pressure fuzzy block, Pa.
    PressureBlock => "pressure_block_pa",
    /// Brake torque KB · pad friction · PB, N·m.
    BrakeTorque => "brake_torque_nm",
    /// Longitudinal tyre force Fx, N.
    TireForce => "tire_force_n",
    /// Vertical load Fz, N.
    NormalLoad => "normal_load_n",
    /// Pad-friction factor on KB (1 = nominal).
    PadFriction => "pad_friction",
    /// 1 while ABS modulates the pressure, 0 while the demand passes through; NaN if not reported.
    AbsActive => "abs_active",
    /// The controller's fault flags (`absbench_core::fault`), as a number.
    Fault => "fault",
    /// Index of the surface segment under the wheel.
    Segment => "segment",
    /// Lateral tyre force Fy, N (wheel frame, ISO sign: positive to the wheel's left).
    LateralForce => "lateral_force_n",
    /// Self-aligning moment Mz, N·m.
    AligningMoment => "aligning_moment_nm",
    /// Side-force coefficient µy = Fy/Fz.
    MuY => "mu_y",
    /// Free-rolling reference Fy0: the lateral force with the wheel rolling freely at the same
    /// slip angle, camber, load and surface, N (sampled at each row).
    FreeRollingLateralForce => "free_rolling_lateral_force_n",
    /// Camber setpoint (commanded, clamped to the bench's range), rad.
    CamberCmd => "camber_cmd_rad",
    /// Camber actuator position, rad.
    Camber => "camber_rad",
    /// Slip-angle setpoint, rad.
    SlipAngleCmd => "slip_angle_cmd_rad",
    /// Slip-angle actuator position, rad.
    SlipAngle => "slip_angle_rad",
    /// Vertical-load setpoint, N (the position is `normal_load_n`).
    NormalLoadCmd => "normal_load_cmd_n",
    /// Lateral-position setpoint of the wheel on the belt, m.
    LateralPositionCmd => "lateral_position_cmd_m",
    /// Lateral position of the wheel on the belt (0 = centre line), m.
    LateralPosition => "lateral_position_m",
}

/// Number of channels.
pub const CHANNEL_COUNT: usize = Channel::ALL.len();

/// One row of true bench state, as the runner hands it to [`Trace::push`].
///
/// A plain copy of the fields the trace needs, so that this module does not depend on the plant's
/// state layout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrueRow {
    /// Time, s.
    pub t_s: f64,
    /// Belt speed, m/s.
    pub belt_speed_mps: f64,
    /// Belt travel, m.
    pub belt_distance_m: f64,
    /// Wheel angular speed, rad/s.
    pub wheel_omega_rad_s: f64,
    /// Rolling radius, m (for ω·re).
    pub rolling_radius_m: f64,
    /// True slip.
    pub slip: f64,
    /// µ used.
    pub mu: f64,
    /// µ* under the wheel.
    pub peak_mu: f64,
    /// s* under the wheel.
    pub peak_slip: f64,
    /// Caliper pressure, Pa.
    pub caliper_pressure_pa: f64,
    /// Brake torque, N·m.
    pub brake_torque_nm: f64,
    /// Tyre force, N.
    pub tire_force_n: f64,
    /// Vertical load, N.
    pub normal_load_n: f64,
    /// Pad-friction factor.
    pub pad_friction: f64,
    /// Surface segment index.
    pub segment: usize,
    /// Lateral force Fy, N.
    pub lateral_force_n: f64,
    /// Aligning moment Mz, N·m.
    pub aligning_moment_nm: f64,
    /// Side-force coefficient µy.
    pub mu_y: f64,
    /// Free-rolling lateral force Fy0, N.
    pub free_rolling_lateral_force_n: f64,
    /// Camber setpoint, rad.
    pub camber_cmd_rad: f64,
    /// Camber position, rad.
    pub camber_rad: f64,
    /// Slip-angle setpoint, rad.
    pub slip_angle_cmd_rad: f64,
    /// Slip-angle position, rad.
    pub slip_angle_rad: f64,
    /// Vertical-load setpoint, N.
    pub normal_load_cmd_n: f64,
    /// Lateral-position setpoint, m.
    pub lateral_position_cmd_m: f64,
    /// Lateral position, m.
    pub lateral_position_m: f64,
}

/// A recorded run: one column per [`Channel`], all of equal length.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    columns: Vec<Vec<f64>>,
}

impl Default for Trace {
    fn default() -> Self {
        Self::with_capacity(0)
    }
}

impl Trace {
    /// An empty trace with room for `rows` samples in every column (no allocation until exceeded).
    #[must_use]
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            columns: (0..CHANNEL_COUNT)
                .map(|_| Vec::with_capacity(rows))
                .collect(),
        }
    }

    /// An empty trace with room reserved for up to `rows` samples, capped at
    /// [`Trace::RESERVE_CAP_ROWS`] (a run that may last an hour but stops in seconds reserves no
    /// more than that; the columns grow past it as needed). The reservation is fallible: when
    /// the memory is not there, the trace starts empty and grows as the rows come.
    #[must_use]
    pub fn reserved_for(rows: usize) -> Self {
        let mut t = Self::with_capacity(0);
        let rows = rows.min(Self::RESERVE_CAP_ROWS);
        for c in &mut t.columns {
            if c.try_reserve_exact(rows).is_err() {
                break;
            }
        }
        t
    }

    /// The most rows [`Trace::reserved_for`] reserves up front: 131 072, ≈ 43 MB at 41 channels
    /// (131 s at 1 kHz); past it the columns grow by doubling.
    pub const RESERVE_CAP_ROWS: usize = 1 << 17;

    /// Number of recorded samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.columns[0].len()
    }

    /// Whether nothing has been recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Spare capacity left in the columns (samples that can be pushed without allocating).
    #[must_use]
    pub fn spare_capacity(&self) -> usize {
        self.columns
            .iter()
            .map(|c| c.capacity() - c.len())
            .min()
            .unwrap_or(0)
    }

    /// Drops every sample but keeps the allocated capacity.
    pub fn clear(&mut self) {
        for c in &mut self.columns {
            c.clear();
        }
    }

    /// One channel's samples.
    #[must_use]
    pub fn get(&self, channel: Channel) -> &[f64] {
        &self.columns[channel as usize]
    }

    /// Rows `rows` of every column, in [`Channel::ALL`] order (no allocation).
    ///
    /// # Panics
    /// If `rows` is outside the trace (a caller bug).
    #[must_use]
    pub fn columns_range(&self, rows: std::ops::Range<usize>) -> [&[f64]; CHANNEL_COUNT] {
        std::array::from_fn(|i| &self.columns[i][rows.clone()])
    }

    /// Reserves room for `additional` more rows in every column, fallibly.
    ///
    /// # Errors
    /// `OutOfMemory` when the memory is not there.
    pub fn try_grow(&mut self, additional: usize) -> std::io::Result<()> {
        for c in &mut self.columns {
            c.try_reserve(additional).map_err(|e| {
                std::io::Error::new(
                    std::io::ErrorKind::OutOfMemory,
                    format!("keeping the trace in memory: {e}"),
                )
            })?;
        }
        Ok(())
    }

    /// Every column, in [`Channel::ALL`] order (no allocation).
    #[must_use]
    pub fn columns(&self) -> [&[f64]; CHANNEL_COUNT] {
        std::array::from_fn(|i| self.columns[i].as_slice())
    }

    /// Appends one sample of every channel (no allocation while capacity lasts).
    #[inline]
    pub fn push(
        &mut self,
        row: &TrueRow,
        meas: &Measurement,
        demand_pa: f64,
        cmd: &BrakeCommand,
        signals: &Signals,
    ) {
        let values: [f64; CHANNEL_COUNT] = [
            row.t_s,
            row.belt_speed_mps,
            meas.belt_speed_mps,
            signals.belt_speed_est_mps,
            row.wheel_omega_rad_s * row.rolling_radius_m,
            row.wheel_omega_rad_s,
            meas.wheel_omega_rad_s,
            row.belt_distance_m,
            row.slip,
            signals.slip_est,
            row.mu,
            row.peak_mu,
            row.peak_slip,
            signals.mu_est,
            signals.road_type,
            signals.slip_ref,
            signals.slip_error,
            signals.slip_error_delta,
            demand_pa,
            cmd.pressure_pa,
            row.caliper_pressure_pa,
            meas.brake_pressure_pa,
            signals.pressure_block_pa,
            row.brake_torque_nm,
            row.tire_force_n,
            row.normal_load_n,
            row.pad_friction,
            signals.abs_active,
            f64::from(signals.fault),
            row.segment as f64,
            row.lateral_force_n,
            row.aligning_moment_nm,
            row.mu_y,
            row.free_rolling_lateral_force_n,
            row.camber_cmd_rad,
            row.camber_rad,
            row.slip_angle_cmd_rad,
            row.slip_angle_rad,
            row.normal_load_cmd_n,
            row.lateral_position_cmd_m,
            row.lateral_position_m,
        ];
        for (col, v) in self.columns.iter_mut().zip(values) {
            col.push(v);
        }
    }

    /// Appends a raw row in [`Channel::ALL`] order (for tests and readers).
    ///
    /// # Panics
    /// If `values.len() != CHANNEL_COUNT` (a caller bug).
    pub fn push_values(&mut self, values: &[f64]) {
        assert_eq!(values.len(), CHANNEL_COUNT, "one value per channel");
        for (col, &v) in self.columns.iter_mut().zip(values) {
            col.push(v);
        }
    }

    /// Writes the trace as CSV: a header of unit-suffixed channel names, then one row per sample.
    /// Numbers use Rust's shortest round-trip form, NaN is written as `NaN`.
    ///
    /// # Errors
    /// Any I/O error of `out`.
    pub fn write_csv<W: Write>(&self, out: W) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(out);
        let header: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
        writeln!(w, "{}", header.join(","))?;
        for i in 0..self.len() {
            for (j, col) in self.columns.iter().enumerate() {
                if j > 0 {
                    w.write_all(b",")?;
                }
                write!(w, "{}", col[i])?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }
}

impl crate::sink::TraceSink for Trace {
    /// Appends the rows (the columns must be [`CHANNEL_COUNT`] of equal length).
    fn write_rows(&mut self, columns: &[&[f64]]) -> std::io::Result<()> {
        let rows = columns.first().map_or(0, |c| c.len());
        if columns.len() != CHANNEL_COUNT || columns.iter().any(|c| c.len() != rows) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "a trace takes {CHANNEL_COUNT} columns of equal length, not {}",
                    columns.len()
                ),
            ));
        }
        for (col, new) in self.columns.iter_mut().zip(columns) {
            col.try_reserve(new.len()).map_err(|e| {
                std::io::Error::new(
                    std::io::ErrorKind::OutOfMemory,
                    format!("keeping the trace in memory: {e}"),
                )
            })?;
            col.extend_from_slice(new);
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        let mut seen = std::collections::HashSet::new();
        for &c in Channel::ALL {
            assert_eq!(Channel::from_name(c.name()), Some(c));
            assert!(seen.insert(c.name()));
        }
        assert_eq!(Channel::from_name("nope"), None);
    }

    #[test]
    fn push_writes_each_value_into_its_own_channel() {
        // Every source field gets a distinct value; each channel must hold the one its name says.
        let row = TrueRow {
            t_s: 1.0,
            belt_speed_mps: 2.0,
            belt_distance_m: 3.0,
            wheel_omega_rad_s: 4.0,
            rolling_radius_m: 0.5,
            slip: 6.0,
            mu: 7.0,
            peak_mu: 8.0,
            peak_slip: 9.0,
            caliper_pressure_pa: 10.0,
            brake_torque_nm: 11.0,
            tire_force_n: 12.0,
            normal_load_n: 13.0,
            pad_friction: 14.0,
            segment: 15,
            lateral_force_n: 31.0,
            aligning_moment_nm: 32.0,
            mu_y: 33.0,
            free_rolling_lateral_force_n: 34.0,
            camber_cmd_rad: 35.0,
            camber_rad: 36.0,
            slip_angle_cmd_rad: 37.0,
            slip_angle_rad: 38.0,
            normal_load_cmd_n: 39.0,
            lateral_position_cmd_m: 40.0,
            lateral_position_m: 41.0,
        };
        let meas = Measurement {
            t_s: 99.0,
            wheel_omega_rad_s: 16.0,
            brake_pressure_pa: 17.0,
            driver_demand_pa: 98.0,
            belt_speed_mps: 18.0,
            truth: None,
        };
        let signals = Signals {
            mu_est: 19.0,
            belt_speed_est_mps: 20.0,
            slip_est: 21.0,
            road_type: 22.0,
            slip_ref: 23.0,
            slip_error: 24.0,
            slip_error_delta: 25.0,
            pressure_block_pa: 26.0,
            abs_active: 27.0,
            fault: 28,
        };
        let mut t = Trace::with_capacity(1);
        t.push(
            &row,
            &meas,
            29.0,
            &BrakeCommand { pressure_pa: 30.0 },
            &signals,
        );
        let expected: [(&str, f64); CHANNEL_COUNT] = [
            ("t_s", 1.0),
            ("belt_speed_mps", 2.0),
            ("belt_speed_meas_mps", 18.0),
            ("belt_speed_est_mps", 20.0),
            ("wheel_speed_mps", 2.0),
            ("wheel_omega_rad_s", 4.0),
            ("wheel_omega_meas_rad_s", 16.0),
            ("belt_distance_m", 3.0),
            ("slip", 6.0),
            ("slip_est", 21.0),
            ("mu", 7.0),
            ("mu_peak", 8.0),
            ("slip_peak", 9.0),
            ("mu_est", 19.0),
            ("road_type", 22.0),
            ("slip_ref", 23.0),
            ("slip_error", 24.0),
            ("slip_error_delta", 25.0),
            ("pressure_demand_pa", 29.0),
            ("pressure_cmd_pa", 30.0),
            ("pressure_caliper_pa", 10.0),
            ("pressure_meas_pa", 17.0),
            ("pressure_block_pa", 26.0),
            ("brake_torque_nm", 11.0),
            ("tire_force_n", 12.0),
            ("normal_load_n", 13.0),
            ("pad_friction", 14.0),
            ("abs_active", 27.0),
            ("fault", 28.0),
            ("segment", 15.0),
            ("lateral_force_n", 31.0),
            ("aligning_moment_nm", 32.0),
            ("mu_y", 33.0),
            ("free_rolling_lateral_force_n", 34.0),
            ("camber_cmd_rad", 35.0),
            ("camber_rad", 36.0),
            ("slip_angle_cmd_rad", 37.0),
            ("slip_angle_rad", 38.0),
            ("normal_load_cmd_n", 39.0),
            ("lateral_position_cmd_m", 40.0),
            ("lateral_position_m", 41.0),
        ];
        for (name, value) in expected {
            let c = Channel::from_name(name).unwrap_or_else(|| panic!("no channel {name}"));
            assert_eq!(t.get(c), &[value], "channel {name}");
        }
    }

    #[test]
    fn push_fills_every_column_and_csv_has_header() {
        let mut t = Trace::with_capacity(2);
        let row = TrueRow {
            t_s: 0.5,
            belt_speed_mps: 20.0,
            wheel_omega_rad_s: 50.0,
            rolling_radius_m: 0.28,
            segment: 1,
            ..TrueRow::default()
        };
        t.push(
            &row,
            &Measurement::default(),
            1e6,
            &BrakeCommand { pressure_pa: 2e6 },
            &Signals::default(),
        );
        assert_eq!(t.len(), 1);
        assert_eq!(t.get(Channel::BeltSpeed), &[20.0]);
        assert!((t.get(Channel::WheelSpeed)[0] - 14.0).abs() < 1e-12);
        assert_eq!(t.get(Channel::PressureCmd), &[2e6]);
        assert_eq!(t.get(Channel::Segment), &[1.0]);
        assert!(t.get(Channel::MuEst)[0].is_nan());
        let mut buf = Vec::new();
        t.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("t_s,belt_speed_mps,"));
        assert!(lines.next().unwrap().starts_with("0.5,20,"));
    }
}
