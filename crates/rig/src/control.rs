//! The control thread: read the newest sensor frame → movements → `Controller::step` → command
//! (the valve's amplifier voltage and the setpoints) → send; one row per frame to the
//! acquisition ring. In real time it wakes at absolute deadlines; in lockstep it follows the
//! bench tick by tick in the offline runner's order. No lock, no allocation once started.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use absbench_core::{BrakeCommand, Controller, Measurement, Signals};
use absbench_link::{BenchDescription, BenchLink, CommandFrame, Pace, SensorFrame, status};
use absbench_plant::Setpoints;
use absbench_sim::trace::TrueRow;
use absbench_sim::{RunPlan, StopReason};

use crate::acquisition::{RIG_N, Row, col};
use crate::fault::{Fault, FaultKind};
use crate::monitor::{RigMonitor, RigThread, ThreadState};
use crate::shared::{Shared, reading};
use crate::supervisor::{self, SILENT_PERIODS};

/// How a test ended, as the control thread saw it.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// Ran to its end time or standstill.
    Completed(StopReason),
    /// A fault: the valve followed the driver's demand, the actuators held, the test ended.
    FailSafe(Fault),
    /// The operator stopped it (SIGINT, SIGTERM) at bench time `at_s`: the valve was released.
    Interrupted {
        /// Bench time, s.
        at_s: f64,
    },
    /// The link failed at the start.
    Failed {
        /// Why.
        reason: String,
        /// Bench time, s.
        at_s: f64,
    },
}

/// Timing as the control thread measured it (in preallocated room).
#[derive(Debug, Default)]
pub(crate) struct Measured {
    pub jitter_ns: Vec<u64>,
    /// Per step: command sent (rig clock) − frame sent (bench clock), ns.
    pub raw_latency_ns: Vec<i64>,
    /// Smallest frame arrival (rig clock) − frame sent (bench clock), ns.
    pub min_offset_ns: Option<i64>,
    pub steps: u64,
    pub deadline_misses: u64,
    pub overruns: u64,
    pub stale_steps: u64,
    pub rows_dropped: u64,
    pub allocations: Option<u64>,
}

/// What the control thread is asked from outside, and where it reports.
#[derive(Clone, Copy)]
pub(crate) struct Requests<'a> {
    /// SIGINT / SIGTERM: release the valve and end.
    pub stop: Option<&'a AtomicBool>,
    /// The operator's fail-safe (the console's stop).
    pub fail_safe: Option<&'a AtomicBool>,
    /// The console's live view.
    pub monitor: Option<&'a RigMonitor>,
}

pub(crate) struct ControlLoop<'a> {
    pub link: &'a mut dyn BenchLink,
    pub controller: &'a mut dyn Controller,
    pub plan: &'a RunPlan,
    pub desc: BenchDescription,
    pub shared: &'a Shared,
    pub ring: rtrb::Producer<Row>,
    pub stop: Option<&'a AtomicBool>,
    pub fail_safe_req: Option<&'a AtomicBool>,
    pub monitor: Option<&'a RigMonitor>,
    pub alloc_probe: Option<fn() -> u64>,
    pub spin_ns: u64,
    pub measured: Measured,
    // Held between control instants, as the runner holds them.
    meas: Measurement,
    demand_pa: f64,
    cmd: BrakeCommand,
    signals: Signals,
    voltage_v: f64,
    setpoints: Setpoints,
    seq: u64,
    start_tick: Option<u64>,
    last_seq: Option<u64>,
    fail_safe: Option<Fault>,
    wants_truth: bool,
}

/// Silence after which a lockstep bench counts as gone (wall time; lockstep has no period).
pub const LOCKSTEP_TIMEOUT: Duration = Duration::from_secs(2);

/// Wait for the first sensor frame after the start.
pub const FIRST_FRAME_TIMEOUT: Duration = Duration::from_secs(2);

const HOLD: Setpoints = Setpoints {
    camber_rad: f64::NAN,
    slip_angle_rad: f64::NAN,
    normal_load_n: f64::NAN,
    lateral_position_m: f64::NAN,
};

impl<'a> ControlLoop<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        link: &'a mut dyn BenchLink,
        controller: &'a mut dyn Controller,
        plan: &'a RunPlan,
        desc: BenchDescription,
        shared: &'a Shared,
        ring: rtrb::Producer<Row>,
        requests: Requests<'a>,
        alloc_probe: Option<fn() -> u64>,
        spin_ns: u64,
    ) -> Self {
        let steps = (plan.total_ticks / plan.ticks_per_control.max(1)) as usize + 64;
        let wants_truth = controller.wants_truth();
        Self {
            link,
            controller,
            plan,
            desc,
            shared,
            ring,
            stop: requests.stop,
            fail_safe_req: requests.fail_safe,
            monitor: requests.monitor,
            alloc_probe,
            spin_ns,
            measured: Measured {
                jitter_ns: Vec::with_capacity(steps),
                raw_latency_ns: Vec::with_capacity(steps),
                ..Measured::default()
            },
            meas: Measurement::default(),
            demand_pa: 0.0,
            cmd: BrakeCommand::default(),
            signals: Signals::default(),
            voltage_v: 0.0,
            setpoints: plan.movements.initial(),
            seq: 0,
            start_tick: None,
            last_seq: None,
            fail_safe: None,
            wants_truth,
        }
    }

    fn stop_requested(&self) -> bool {
        self.stop.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The operator's fail-safe request: enters the fail-safe at bench time `t_s`.
    fn check_operator(&mut self, t_s: f64) {
        if self.fail_safe.is_none()
            && self
                .fail_safe_req
                .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            self.enter_fail_safe(Fault {
                kind: FaultKind::Operator,
                value: 0.0,
                at_s: t_s,
            });
        }
    }

    fn running(&self) {
        if let Some(m) = self.monitor {
            m.set_thread(RigThread::Control, ThreadState::Running);
        }
    }

    /// Stores the step's state into the console's monitor.
    fn report(&self, t_s: f64) {
        if let Some(m) = self.monitor {
            m.set_t_s(t_s);
            m.set_overruns(self.measured.overruns);
            if let Some(f) = self.fail_safe {
                m.set_fault(f, true);
            } else if let Some(f) = self.shared.fault.get() {
                m.set_fault(f, false);
            }
        }
    }

    fn t_of(&self, f: &SensorFrame) -> f64 {
        f.tick as f64 * self.plan.bench.params.dt_s
    }

    /// Plant ticks since the start of the test.
    fn k_of(&mut self, f: &SensorFrame) -> u64 {
        let start = *self.start_tick.get_or_insert(f.tick);
        f.tick.saturating_sub(start)
    }

    fn true_row(&self, f: &SensorFrame) -> TrueRow {
        match &f.truth {
            Some(t) => {
                // The commanded setpoints are what the rig sent (as the bench clamps them): the
                // frame of a control instant left the bench before that instant's command reached
                // it. Holding (fail-safe) sends no setpoint: the bench's own then stand.
                let mut state = t.state;
                if self.setpoints.is_finite() {
                    state.movement_setpoints = self.setpoints.clamped(&self.desc.limits);
                }
                absbench_sim::runner::true_row(
                    &state,
                    t.free_rolling_lateral_force_n,
                    self.plan.rolling_radius_m,
                )
            }
            // A real bench: the measured values where the trace has a channel for them.
            None => TrueRow {
                t_s: self.t_of(f),
                belt_speed_mps: f.belt_speed_mps,
                belt_distance_m: f.belt_distance_m,
                wheel_omega_rad_s: f.wheel_omega_rad_s,
                rolling_radius_m: self.plan.rolling_radius_m,
                slip: f64::NAN,
                mu: f64::NAN,
                peak_mu: f64::NAN,
                peak_slip: f64::NAN,
                caliper_pressure_pa: f.brake_pressure_pa,
                brake_torque_nm: f64::NAN,
                tire_force_n: f64::NAN,
                normal_load_n: f.normal_load_n,
                pad_friction: f64::NAN,
                segment: 0,
                lateral_force_n: f64::NAN,
                aligning_moment_nm: f64::NAN,
                mu_y: f64::NAN,
                free_rolling_lateral_force_n: f64::NAN,
                camber_cmd_rad: self.setpoints.camber_rad,
                camber_rad: f.positions.camber_rad,
                slip_angle_cmd_rad: self.setpoints.slip_angle_rad,
                slip_angle_rad: f.positions.slip_angle_rad,
                normal_load_cmd_n: self.setpoints.normal_load_n,
                lateral_position_cmd_m: self.setpoints.lateral_position_m,
                lateral_position_m: f.positions.lateral_position_m,
            },
        }
    }

    /// Pushes one row for frame `f` with the held measurement and command.
    fn record(&mut self, f: &SensorFrame, jitter_us: f64, latency_us: f64) {
        let lost = match self.last_seq {
            Some(s) if f.seq > s => (f.seq - s - 1) as f64,
            _ => 0.0,
        };
        self.last_seq = Some(f.seq);
        if let Some(m) = self.monitor {
            m.add_frames_lost(lost as u64);
        }
        let mut rig = [0.0; RIG_N];
        rig[col::T] = self.t_of(f);
        rig[col::SEQ] = f.seq as f64;
        rig[col::TICK] = f.tick as f64;
        rig[col::STATUS] = f64::from(f.status);
        rig[col::LOST] = lost;
        rig[col::JITTER] = jitter_us;
        rig[col::LATENCY] = latency_us;
        rig[col::VOLTAGE] = self.voltage_v;
        let sp = self.setpoints;
        rig[col::SETPOINTS..col::SETPOINTS + 4].copy_from_slice(&[
            sp.camber_rad,
            sp.slip_angle_rad,
            sp.normal_load_n,
            sp.lateral_position_m,
        ]);
        let p = f.positions;
        rig[col::POSITIONS..col::POSITIONS + 4].copy_from_slice(&[
            p.camber_rad,
            p.slip_angle_rad,
            f.normal_load_n,
            p.lateral_position_m,
        ]);
        rig[col::FAULT] = self.fail_safe.map_or(0.0, |x| f64::from(x.kind as u32));
        rig[col::FAIL_SAFE] = f64::from(u8::from(self.fail_safe.is_some()));
        let row = Row {
            true_row: self.true_row(f),
            meas: self.meas,
            demand_pa: self.demand_pa,
            cmd: self.cmd,
            signals: self.signals,
            rig,
        };
        if self.ring.push(row).is_err() {
            self.measured.rows_dropped += 1;
            self.shared.fault.raise(Fault {
                kind: FaultKind::Acquisition,
                value: self.measured.rows_dropped as f64,
                at_s: self.t_of(f),
            });
        }
    }

    /// The control instant on frame `f`: demand, setpoints, measurement, controller step (or
    /// the fail-safe command), the command frame. Returns the frame to send.
    fn compute(&mut self, f: &SensorFrame, setpoints: Setpoints) -> CommandFrame {
        let t_s = self.t_of(f);
        self.demand_pa = self.plan.demand.at(t_s);
        self.meas = Measurement {
            t_s,
            wheel_omega_rad_s: f.wheel_omega_rad_s,
            brake_pressure_pa: f.brake_pressure_pa,
            driver_demand_pa: self.demand_pa,
            belt_speed_mps: f.belt_speed_mps,
            truth: None,
        };
        if self.wants_truth
            && let Some(t) = &f.truth
        {
            let s = &t.state;
            self.meas.truth = Some(absbench_core::Truth {
                belt_speed_mps: s.belt_speed_mps,
                wheel_omega_rad_s: s.wheel_omega_rad_s,
                peak_slip: s.peak_slip,
                peak_mu: s.peak_mu,
                caliper_pressure_pa: s.caliper_pressure_pa,
            });
        }
        if self.fail_safe.is_none() {
            self.setpoints = setpoints;
            self.cmd =
                self.controller
                    .step(&self.meas, self.plan.control_period_s, &mut self.signals);
            if !self.cmd.pressure_pa.is_finite() {
                self.enter_fail_safe(Fault {
                    kind: FaultKind::NonFiniteCommand,
                    value: self.cmd.pressure_pa,
                    at_s: t_s,
                });
            }
        }
        if self.fail_safe.is_some() {
            // Conventional braking: the valve follows the driver, the actuators hold.
            self.setpoints = HOLD;
            self.cmd = BrakeCommand {
                pressure_pa: self.demand_pa,
            };
        }
        self.voltage_v = self.desc.amplifier.voltage_for(self.cmd.pressure_pa);
        let frame = CommandFrame {
            seq: self.seq,
            sent_ns: 0,
            tick: f.tick,
            valve_voltage_v: self.voltage_v,
            setpoints: self.setpoints,
        };
        self.seq += 1;
        frame
    }

    fn enter_fail_safe(&mut self, fault: Fault) {
        if self.fail_safe.is_none() {
            self.shared.fault.raise(fault);
            self.fail_safe = Some(self.shared.fault.get().unwrap_or(fault));
        }
    }

    /// The supervisor's checks that lockstep runs inline (so that a fault comes at the same
    /// tick every time): plausibility and the controller's flags.
    fn inline_checks(&mut self, f: &SensorFrame) {
        if let Some(fault) = supervisor::check_reading(
            &self.desc,
            self.t_of(f),
            f.wheel_omega_rad_s,
            f.brake_pressure_pa,
            f.belt_speed_mps,
        ) {
            self.enter_fail_safe(fault);
        }
        if self.signals.fault != 0 {
            self.enter_fail_safe(Fault {
                kind: FaultKind::ControllerFault,
                value: f64::from(self.signals.fault),
                at_s: self.t_of(f),
            });
        }
    }

    /// Releases the valve (zero command) and holds the actuators: the operator's stop.
    fn release(&mut self, tick: u64) {
        let frame = CommandFrame {
            seq: self.seq,
            sent_ns: self.shared.clock.now_ns(),
            tick,
            valve_voltage_v: 0.0,
            setpoints: HOLD,
        };
        self.seq += 1;
        let _ = self.link.send_command(&frame);
    }

    fn terminal(&self, f: &SensorFrame) -> Option<End> {
        if f.status & status::NON_FINITE != 0 {
            return Some(End::FailSafe(self.fail_safe.unwrap_or(Fault {
                kind: FaultKind::BenchNonFinite,
                value: f64::NAN,
                at_s: self.t_of(f),
            })));
        }
        if f.status & status::STOPPED != 0 {
            return Some(self.finished(StopReason::Standstill));
        }
        None
    }

    fn finished(&self, reason: StopReason) -> End {
        match self.fail_safe {
            Some(f) => End::FailSafe(f),
            None => End::Completed(reason),
        }
    }

    fn probe(&self) -> Option<u64> {
        self.alloc_probe.map(|p| p())
    }

    /// Lockstep: the bench advances one control period per command, sending a frame every
    /// record interval; the order per frame is the runner's (control, record, end check, send).
    pub fn run_lockstep(&mut self) -> End {
        let plan = self.plan;
        let (tpc, tpr) = (plan.ticks_per_control, plan.ticks_per_record);
        if let Err(e) = self.link.start(Pace::Lockstep {
            ticks_per_command: tpc,
            ticks_per_frame: tpr,
        }) {
            return End::Failed {
                reason: e.to_string(),
                at_s: 0.0,
            };
        }
        self.running();
        let before = self.probe();
        let end = self.lockstep_loop(tpc, tpr);
        if let (Some(b), Some(a)) = (before, self.probe()) {
            self.measured.allocations = Some(a - b);
        }
        let _ = self.link.stop();
        end
    }

    fn lockstep_loop(&mut self, tpc: u64, tpr: u64) -> End {
        let mut last_t = 0.0;
        loop {
            let f = match self.link.recv_sensor(LOCKSTEP_TIMEOUT) {
                Ok(Some(f)) => f,
                Ok(None) => {
                    return End::FailSafe(self.fail_safe.unwrap_or(Fault {
                        kind: FaultKind::SilentBench,
                        value: LOCKSTEP_TIMEOUT.as_secs_f64(),
                        at_s: last_t,
                    }));
                }
                Err(_) => {
                    return End::FailSafe(self.fail_safe.unwrap_or(Fault {
                        kind: FaultKind::Link,
                        value: f64::NAN,
                        at_s: last_t,
                    }));
                }
            };
            last_t = self.t_of(&f);
            let k = self.k_of(&f);
            if let Some(end) = self.terminal(&f) {
                self.record(&f, f64::NAN, f64::NAN);
                return end;
            }
            let control = k.is_multiple_of(tpc);
            let mut command = None;
            if control {
                if self.stop_requested() {
                    self.release(f.tick);
                    return End::Interrupted { at_s: last_t };
                }
                self.check_operator(last_t);
                if let Some(fault) = self.shared.fault.get() {
                    self.enter_fail_safe(fault);
                }
                if self.fail_safe.is_none() {
                    self.inline_checks(&f);
                }
                let sp = self.plan.movements.at(last_t, f.belt_distance_m);
                command = Some(self.compute(&f, sp));
                if self.fail_safe.is_none() && self.signals.fault != 0 {
                    self.inline_checks(&f);
                }
                self.measured.steps += 1;
                self.report(last_t);
            }
            if k.is_multiple_of(tpr) {
                self.record(&f, f64::NAN, f64::NAN);
            }
            if k >= self.plan.total_ticks {
                return self.finished(StopReason::EndTime);
            }
            if let Some(c) = command
                && self.link.send_command(&c).is_err()
            {
                return End::FailSafe(self.fail_safe.unwrap_or(Fault {
                    kind: FaultKind::Link,
                    value: f64::NAN,
                    at_s: last_t,
                }));
            }
        }
    }

    fn publish_reading(&self, f: &SensorFrame, overruns: u32) {
        let mut r = [0.0; reading::N];
        r[reading::T] = self.t_of(f);
        r[reading::WHEEL] = f.wheel_omega_rad_s;
        r[reading::PRESSURE] = f.brake_pressure_pa;
        r[reading::BELT] = f.belt_speed_mps;
        r[reading::DISTANCE] = f.belt_distance_m;
        r[reading::CONTROLLER_FAULT] = f64::from(self.signals.fault);
        r[reading::OVERRUNS] = f64::from(overruns);
        self.shared.readings.publish(&r);
    }

    /// Real time: a step per control period at absolute deadlines.
    pub fn run_realtime(&mut self) -> End {
        if let Err(e) = self.link.start(Pace::RealTime {
            control_period: Duration::from_secs_f64(self.plan.control_period_s),
        }) {
            return End::Failed {
                reason: e.to_string(),
                at_s: 0.0,
            };
        }
        let first = match self.link.recv_sensor(FIRST_FRAME_TIMEOUT) {
            Ok(Some(f)) => f,
            Ok(None) | Err(_) => {
                let _ = self.link.stop();
                return End::FailSafe(Fault {
                    kind: FaultKind::SilentBench,
                    value: FIRST_FRAME_TIMEOUT.as_secs_f64(),
                    at_s: 0.0,
                });
            }
        };
        self.running();
        let before = self.probe();
        let end = self.realtime_loop(first);
        if let (Some(b), Some(a)) = (before, self.probe()) {
            self.measured.allocations = Some(a - b);
        }
        let _ = self.link.stop();
        end
    }

    fn take(&mut self, f: SensorFrame, pending: &mut Option<SensorFrame>, recv_ns: u64) {
        let offset = recv_ns as i64 - f.sent_ns as i64;
        self.measured.min_offset_ns = Some(
            self.measured
                .min_offset_ns
                .map_or(offset, |m| m.min(offset)),
        );
        self.shared.last_frame_ns.store(recv_ns, Ordering::Release);
        if let Some(p) = pending.replace(f) {
            self.record(&p, f64::NAN, f64::NAN);
        }
    }

    /// Real time. Step `n` wakes at the absolute deadline `arrival(first frame) + n·period −
    /// margin`, takes the frames that queued up, then waits (briefly) for the frame of its target
    /// tick `start + n·ticks_per_control`, so that the control instants fall on the same plant
    /// ticks as offline and the command leaves right after its readings arrive.
    fn realtime_loop(&mut self, first: SensorFrame) -> End {
        let clock = self.shared.clock;
        let period_ns = (self.plan.control_period_s * 1e9).round() as u64;
        let margin_ns = PHASE_MARGIN_NS.min(period_ns / 4);
        let wait_ns = (2.0 * self.desc.sensor_period_s * 1e9) as u64 + margin_ns;
        let silent_ns = (SILENT_PERIODS * self.plan.control_period_s * 1e9) as u64;
        let tpc = self.plan.ticks_per_control;
        let mut pending = None;
        let arrival = clock.now_ns();
        let start_tick = first.tick;
        self.k_of(&first);
        self.publish_reading(&first, 0);
        self.take(first, &mut pending, arrival);
        self.shared.watching.store(true, Ordering::Release);
        let deadline_of =
            |n: u64| (arrival + n * period_ns).saturating_sub(if n == 0 { 0 } else { margin_ns });
        let mut n = 0u64;
        let mut consecutive = 0u32;
        let mut last_t = 0.0;
        let mut last_tick = start_tick;
        let mut fail_safe_since_ns = None;
        loop {
            let deadline = deadline_of(n);
            if n > 0 {
                clock.wait_until_ns(deadline, self.spin_ns);
            }
            let wake = clock.now_ns();
            let jitter = wake.saturating_sub(deadline);
            let target = start_tick + n * tpc;
            // Receive: what queued up since the last step, then (briefly) the target frame.
            let mut link_failed = false;
            loop {
                match self.link.recv_sensor(Duration::ZERO) {
                    Ok(Some(f)) => {
                        let now = clock.now_ns();
                        self.take(f, &mut pending, now);
                    }
                    Ok(None) => break,
                    Err(_) => {
                        link_failed = true;
                        break;
                    }
                }
            }
            let until = wake.max(deadline) + wait_ns;
            while !link_failed
                && pending
                    .as_ref()
                    .is_none_or(|p: &SensorFrame| p.tick < target)
            {
                let now = clock.now_ns();
                if now >= until {
                    break;
                }
                match self.link.recv_sensor(Duration::from_nanos(until - now)) {
                    Ok(Some(f)) => {
                        let now = clock.now_ns();
                        self.take(f, &mut pending, now);
                    }
                    Ok(None) => break,
                    Err(_) => link_failed = true,
                }
            }
            if link_failed {
                self.enter_fail_safe(Fault {
                    kind: FaultKind::Link,
                    value: f64::NAN,
                    at_s: last_t,
                });
            }
            let mut terminal = None;
            if let Some(p) = &pending {
                let p = *p;
                last_t = self.t_of(&p);
                last_tick = p.tick;
                let k = self.k_of(&p);
                terminal = self.terminal(&p);
                if terminal.is_none() && k >= self.plan.total_ticks {
                    terminal = Some(self.finished(StopReason::EndTime));
                }
                if terminal.is_none()
                    && p.status & status::WATCHDOG != 0
                    && k > 3 * tpc
                    && self.fail_safe.is_none()
                {
                    self.enter_fail_safe(Fault {
                        kind: FaultKind::BenchWatchdog,
                        value: f64::from(p.status),
                        at_s: last_t,
                    });
                }
            }
            if let Some(end) = terminal {
                if let Some(p) = pending.take() {
                    self.record(&p, f64::NAN, f64::NAN);
                }
                if let End::FailSafe(_) = end {
                    self.release(last_tick);
                }
                return end;
            }
            if self.stop_requested() {
                self.release(last_tick);
                if let Some(p) = pending.take() {
                    self.record(&p, f64::NAN, f64::NAN);
                }
                return End::Interrupted { at_s: last_t };
            }
            self.check_operator(last_t);
            if let Some(fault) = self.shared.fault.get() {
                self.enter_fail_safe(fault);
            }
            if self.fail_safe.is_some() {
                let since = *fail_safe_since_ns.get_or_insert(wake);
                let silent = wake.saturating_sub(self.shared.last_frame_ns.load(Ordering::Acquire));
                if silent > silent_ns && wake.saturating_sub(since) > silent_ns {
                    // The bench is gone: nothing more to command.
                    if let Some(p) = pending.take() {
                        self.record(&p, f64::NAN, f64::NAN);
                    }
                    return self.finished(StopReason::EndTime);
                }
            }
            // The control instant.
            let sp = self.shared.setpoints.read();
            let setpoints = Setpoints {
                camber_rad: sp[0],
                slip_angle_rad: sp[1],
                normal_load_n: sp[2],
                lateral_position_m: sp[3],
            };
            let used = match pending.take() {
                Some(p) => {
                    let mut c = self.compute(&p, setpoints);
                    c.sent_ns = clock.now_ns();
                    let sent = self.link.send_command(&c);
                    let latency_raw = c.sent_ns as i64 - p.sent_ns as i64;
                    if self.measured.raw_latency_ns.len() < self.measured.raw_latency_ns.capacity()
                    {
                        self.measured.raw_latency_ns.push(latency_raw);
                    }
                    if sent.is_err() {
                        self.enter_fail_safe(Fault {
                            kind: FaultKind::Link,
                            value: f64::NAN,
                            at_s: last_t,
                        });
                    }
                    self.record(&p, jitter as f64 * 1e-3, latency_raw as f64 * 1e-3);
                    Some((p, c.sent_ns))
                }
                None => {
                    // No new frame since the last step: the held command again (the bench's
                    // watchdog must not trip on one lost frame); the supervisor counts the silence.
                    self.measured.stale_steps += 1;
                    let c = CommandFrame {
                        seq: self.seq,
                        sent_ns: clock.now_ns(),
                        tick: last_tick,
                        valve_voltage_v: self.voltage_v,
                        setpoints: if self.fail_safe.is_some() {
                            HOLD
                        } else {
                            self.setpoints
                        },
                    };
                    self.seq += 1;
                    let _ = self.link.send_command(&c);
                    None
                }
            };
            self.measured.steps += 1;
            self.report(last_t);
            if self.measured.jitter_ns.len() < self.measured.jitter_ns.capacity() {
                self.measured.jitter_ns.push(jitter);
            }
            let sent_ns = used.map_or_else(|| clock.now_ns(), |(_, s)| s);
            if sent_ns.saturating_sub(deadline) > period_ns / 2 {
                self.measured.deadline_misses += 1;
            }
            let done_ns = clock.now_ns();
            n += 1;
            if done_ns > deadline_of(n) {
                consecutive += 1;
                self.measured.overruns += 1;
            } else {
                consecutive = 0;
            }
            if let Some((p, _)) = used {
                self.publish_reading(&p, consecutive);
            } else {
                let mut r = self.shared.readings.read();
                r[reading::OVERRUNS] = f64::from(consecutive);
                self.shared.readings.publish(&r);
            }
            // Deadlines already past are skipped (counted as misses), not run back to back.
            while deadline_of(n + 1) <= done_ns {
                n += 1;
                self.measured.deadline_misses += 1;
            }
        }
    }
}

/// How long before the target frame's expected arrival the control thread wakes, ns (a design
/// choice: room for the wake-up jitter, at most a quarter of the period).
pub const PHASE_MARGIN_NS: u64 = 500_000;
