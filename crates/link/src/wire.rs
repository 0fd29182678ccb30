//! The UDP wire protocol between the main application (the rig) and a bench: fixed-layout,
//! little-endian binary datagrams, one message per datagram. `docs/wire-protocol.md` is the
//! normative description; this module is its implementation.
//!
//! Every datagram starts with a 32-byte [`Header`] (magic, version, kind, flags, length, session,
//! sequence number, timestamp); the payload's layout is fixed by the kind. [`encode`] writes into a
//! caller's fixed buffer and [`decode`] checks the magic, version, kind, flags and exact length
//! before reading a value; neither allocates nor panics, whatever the bytes.

use absbench_plant::{BenchLimits, BenchState, Range, Setpoints, ValveAmplifier};

use crate::{BenchDescription, CommandFrame, PROTOCOL_VERSION, Pace, SensorFrame, Truth};

/// The first four bytes of every datagram.
pub const MAGIC: [u8; 4] = *b"ABSB";
/// Size of the header, bytes.
pub const HEADER_LEN: usize = 32;
/// The longest reason text of a BUSY or REFUSED message, bytes of UTF-8.
pub const MAX_REASON_LEN: usize = 200;
/// Size of a receive buffer that holds any valid datagram (and shows a longer one as too long).
pub const MAX_DATAGRAM: usize = 512;
/// Header flag of a SENSOR message: the truth block follows the readings.
pub const FLAG_TRUTH: u8 = 1 << 0;

/// Payload sizes, bytes.
mod size {
    pub const HELLO: usize = 8;
    pub const WELCOME: usize = 8 + 23 * 8;
    pub const START: usize = 32;
    pub const COMMAND: usize = 6 * 8;
    pub const SENSOR: usize = 8 + 8 + 9 * 8;
    pub const TRUTH: usize = 31 * 8;
    pub const STOPPED: usize = 4 * 8;
    pub const REASON_PREFIX: usize = 4;
}

/// The kind of a message (header byte 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Rig → bench: asks for a session.
    Hello = 1,
    /// Bench → rig: the session is granted; the bench's description.
    Welcome = 2,
    /// Bench → rig: the bench is serving another rig.
    Busy = 3,
    /// Rig → bench: start the test at a pace.
    Start = 4,
    /// Bench → rig: the test has started.
    Started = 5,
    /// Bench → rig: the start was refused, with the reason.
    Refused = 6,
    /// Rig → bench: a valve command and the movement setpoints.
    Command = 7,
    /// Bench → rig: the sensors' readings at one plant tick.
    Sensor = 8,
    /// Rig → bench: end the test.
    Stop = 9,
    /// Bench → rig: the test has ended; the bench's counters.
    Stopped = 10,
}

impl Kind {
    /// The kind of a header byte.
    #[must_use]
    pub fn from_byte(b: u8) -> Option<Kind> {
        Some(match b {
            1 => Kind::Hello,
            2 => Kind::Welcome,
            3 => Kind::Busy,
            4 => Kind::Start,
            5 => Kind::Started,
            6 => Kind::Refused,
            7 => Kind::Command,
            8 => Kind::Sensor,
            9 => Kind::Stop,
            10 => Kind::Stopped,
            _ => return None,
        })
    }
}

/// The fixed header of every datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Header {
    /// The session the bench granted in WELCOME (0 before it: HELLO, BUSY).
    pub session: u32,
    /// The sender's sequence number: the frame's own for COMMAND and SENSOR, else the sender's
    /// count of control messages.
    pub seq: u64,
    /// The sender's clock when sent, ns (for COMMAND and SENSOR the frame's `sent_ns`).
    pub timestamp_ns: u64,
}

/// What the bench counted during a test, reported in STOPPED.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BenchReport {
    /// Command frames received and applied (real time: the newest of each wake-up).
    pub commands_received: u64,
    /// Datagrams that were malformed, of another version or from a foreign sender.
    pub datagrams_malformed: u64,
    /// Sensor frames deliberately not sent (`--drop-frames`).
    pub frames_dropped: u64,
    /// How often the watchdog released the valve.
    pub watchdog_trips: u64,
}

/// One message.
#[derive(Debug, Clone, PartialEq)]
pub enum Message<'a> {
    /// Rig → bench: asks for a session; `nonce` is echoed in WELCOME.
    Hello {
        /// The rig's choice, to match the answer.
        nonce: u64,
    },
    /// Bench → rig: session granted (in the header), with the bench's description.
    Welcome {
        /// The HELLO's nonce.
        nonce: u64,
        /// The bench's ranges and parameters.
        description: BenchDescription,
    },
    /// Bench → rig: refused, the bench serves another rig.
    Busy {
        /// Why, for the operator.
        reason: &'a str,
    },
    /// Rig → bench: start the test.
    Start(Pace),
    /// Bench → rig: started (echoes the pace).
    Started(Pace),
    /// Bench → rig: the start was refused.
    Refused {
        /// Why, for the operator.
        reason: &'a str,
    },
    /// Rig → bench: a command (its `seq` and `sent_ns` travel in the header).
    Command(CommandFrame),
    /// Bench → rig: a sensor frame (its `seq` and `sent_ns` travel in the header).
    Sensor(SensorFrame),
    /// Rig → bench: end the test.
    Stop,
    /// Bench → rig: the test has ended.
    Stopped(BenchReport),
}

impl Message<'_> {
    /// The message's kind.
    #[must_use]
    pub fn kind(&self) -> Kind {
        match self {
            Message::Hello { .. } => Kind::Hello,
            Message::Welcome { .. } => Kind::Welcome,
            Message::Busy { .. } => Kind::Busy,
            Message::Start(_) => Kind::Start,
            Message::Started(_) => Kind::Started,
            Message::Refused { .. } => Kind::Refused,
            Message::Command(_) => Kind::Command,
            Message::Sensor(_) => Kind::Sensor,
            Message::Stop => Kind::Stop,
            Message::Stopped(_) => Kind::Stopped,
        }
    }
}

/// Why a datagram was not decoded (or a message not encoded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Shorter than the header.
    #[error("datagram of {len} bytes is shorter than the {HEADER_LEN}-byte header")]
    Truncated {
        /// Its length.
        len: usize,
    },
    /// Not this protocol.
    #[error("datagram does not start with the magic `ABSB`")]
    Magic,
    /// Another version of the protocol.
    #[error("protocol version {found}, this side speaks {PROTOCOL_VERSION}")]
    Version {
        /// The version in the header.
        found: u16,
    },
    /// An unknown kind.
    #[error("unknown message kind {found}")]
    Kind {
        /// The kind byte.
        found: u8,
    },
    /// Flags this kind does not define.
    #[error("flags {flags:#04x} are not defined for this kind")]
    Flags {
        /// The flags byte.
        flags: u8,
    },
    /// The header's length differs from the datagram's.
    #[error("header says {declared} bytes, the datagram has {actual}")]
    Length {
        /// The header's length field.
        declared: u32,
        /// The datagram's length.
        actual: usize,
    },
    /// The length does not fit the kind.
    #[error("a {kind:?} message of {len} bytes (the kind's layout wants another length)")]
    Layout {
        /// The kind.
        kind: Kind,
        /// The datagram's length.
        len: usize,
    },
    /// A field's value is not allowed (a pace code, a reserved byte, a flag word).
    #[error("field `{field}` holds a value the protocol does not allow")]
    Field {
        /// The field.
        field: &'static str,
    },
    /// The reason text is not UTF-8 or too long.
    #[error("reason text is not UTF-8 or longer than {MAX_REASON_LEN} bytes")]
    Reason,
    /// The buffer is too small for the message.
    #[error("buffer of {len} bytes is too small")]
    Buffer {
        /// The buffer's length.
        len: usize,
    },
}

struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        // The caller checked the total length first.
        if let Some(dst) = self.buf.get_mut(self.pos..self.pos + b.len()) {
            dst.copy_from_slice(b);
        }
        self.pos += b.len();
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    fn range(&mut self, r: Range) {
        self.f64(r.min);
        self.f64(r.max);
    }
    fn setpoints(&mut self, s: &Setpoints) {
        self.f64(s.camber_rad);
        self.f64(s.slip_angle_rad);
        self.f64(s.normal_load_n);
        self.f64(s.lateral_position_m);
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // Lengths are checked before reading: a short read gives zeros, never a panic.
        if let Some(src) = self.buf.get(self.pos..self.pos + N) {
            out.copy_from_slice(src);
        }
        self.pos += N;
        out
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.array())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.array())
    }
    fn range(&mut self) -> Range {
        let min = self.f64();
        Range::new(min, self.f64())
    }
    fn setpoints(&mut self) -> Setpoints {
        Setpoints {
            camber_rad: self.f64(),
            slip_angle_rad: self.f64(),
            normal_load_n: self.f64(),
            lateral_position_m: self.f64(),
        }
    }
}

fn payload_len(message: &Message<'_>) -> usize {
    match message {
        Message::Hello { .. } => size::HELLO,
        Message::Welcome { .. } => size::WELCOME,
        Message::Busy { reason } | Message::Refused { reason } => {
            size::REASON_PREFIX + reason.len().min(MAX_REASON_LEN)
        }
        Message::Start(_) | Message::Started(_) => size::START,
        Message::Command(_) => size::COMMAND,
        Message::Sensor(f) => size::SENSOR + if f.truth.is_some() { size::TRUTH } else { 0 },
        Message::Stop => 0,
        Message::Stopped(_) => size::STOPPED,
    }
}

/// The longest prefix of `s` of at most `max` bytes that ends on a character boundary.
fn clip_utf8(s: &str, max: usize) -> &str {
    if s.len() <= max {
        return s;
    }
    let mut end = max;
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    s.get(..end).unwrap_or("")
}

/// Writes `message` with `header` into `buf`; returns the datagram's length. For COMMAND and
/// SENSOR the header's `seq` and `timestamp_ns` are taken from the frame. A reason longer than
/// [`MAX_REASON_LEN`] bytes is cut at a character boundary. No allocation.
///
/// # Errors
///
/// [`WireError::Buffer`] when `buf` is too small ([`MAX_DATAGRAM`] always suffices).
pub fn encode(header: &Header, message: &Message<'_>, buf: &mut [u8]) -> Result<usize, WireError> {
    let len = HEADER_LEN + payload_len(message);
    if buf.len() < len {
        return Err(WireError::Buffer { len: buf.len() });
    }
    let (seq, ts, flags) = match message {
        Message::Command(c) => (c.seq, c.sent_ns, 0),
        Message::Sensor(f) => (
            f.seq,
            f.sent_ns,
            if f.truth.is_some() { FLAG_TRUTH } else { 0 },
        ),
        _ => (header.seq, header.timestamp_ns, 0),
    };
    let mut w = Writer { buf, pos: 0 };
    w.bytes(&MAGIC);
    w.bytes(&PROTOCOL_VERSION.to_le_bytes());
    w.bytes(&[message.kind() as u8, flags]);
    w.bytes(&u32::try_from(len).unwrap_or(u32::MAX).to_le_bytes());
    w.bytes(&header.session.to_le_bytes());
    w.u64(seq);
    w.u64(ts);
    match message {
        Message::Hello { nonce } => w.u64(*nonce),
        Message::Welcome { nonce, description } => {
            w.u64(*nonce);
            write_description(&mut w, description);
        }
        Message::Busy { reason } | Message::Refused { reason } => {
            let r = clip_utf8(reason, MAX_REASON_LEN);
            w.bytes(&u16::try_from(r.len()).unwrap_or(0).to_le_bytes());
            w.bytes(&[0, 0]);
            w.bytes(r.as_bytes());
        }
        Message::Start(p) | Message::Started(p) => write_pace(&mut w, p),
        Message::Command(c) => {
            w.u64(c.tick);
            w.f64(c.valve_voltage_v);
            w.setpoints(&c.setpoints);
        }
        Message::Sensor(f) => {
            w.u64(f.tick);
            w.bytes(&f.status.to_le_bytes());
            w.bytes(&[0; 4]);
            w.f64(f.wheel_omega_rad_s);
            w.f64(f.brake_pressure_pa);
            w.f64(f.belt_speed_mps);
            w.f64(f.belt_distance_m);
            w.f64(f.normal_load_n);
            w.setpoints(&f.positions);
            if let Some(t) = &f.truth {
                write_truth(&mut w, t);
            }
        }
        Message::Stop => {}
        Message::Stopped(r) => {
            w.u64(r.commands_received);
            w.u64(r.datagrams_malformed);
            w.u64(r.frames_dropped);
            w.u64(r.watchdog_trips);
        }
    }
    Ok(len)
}

fn write_description(w: &mut Writer<'_>, d: &BenchDescription) {
    let l = &d.limits;
    w.f64(l.max_belt_speed_mps);
    w.range(l.normal_load_n);
    w.range(l.pressure_pa);
    w.range(l.dt_s);
    w.range(l.camber_rad);
    w.range(l.slip_angle_rad);
    w.range(l.lateral_position_m);
    w.f64(l.camber_rate_rad_per_s);
    w.f64(l.slip_angle_rate_rad_per_s);
    w.f64(l.normal_load_rate_n_per_s);
    w.f64(l.lateral_rate_m_per_s);
    w.f64(d.amplifier.max_voltage_v);
    w.f64(d.amplifier.pressure_per_volt_pa_per_v);
    w.f64(d.dt_s);
    w.f64(d.sensor_period_s);
    w.f64(d.rolling_radius_m);
    w.f64(d.initial_speed_mps);
}

fn read_description(r: &mut Reader<'_>) -> BenchDescription {
    let limits = BenchLimits {
        max_belt_speed_mps: r.f64(),
        normal_load_n: r.range(),
        pressure_pa: r.range(),
        dt_s: r.range(),
        camber_rad: r.range(),
        slip_angle_rad: r.range(),
        lateral_position_m: r.range(),
        camber_rate_rad_per_s: r.f64(),
        slip_angle_rate_rad_per_s: r.f64(),
        normal_load_rate_n_per_s: r.f64(),
        lateral_rate_m_per_s: r.f64(),
    };
    BenchDescription {
        limits,
        amplifier: ValveAmplifier {
            max_voltage_v: r.f64(),
            pressure_per_volt_pa_per_v: r.f64(),
        },
        dt_s: r.f64(),
        sensor_period_s: r.f64(),
        rolling_radius_m: r.f64(),
        initial_speed_mps: r.f64(),
    }
}

const PACE_REAL_TIME: u8 = 0;
const PACE_LOCKSTEP: u8 = 1;

fn write_pace(w: &mut Writer<'_>, p: &Pace) {
    match p {
        Pace::RealTime { control_period } => {
            w.bytes(&[PACE_REAL_TIME, 0, 0, 0, 0, 0, 0, 0]);
            w.u64(u64::try_from(control_period.as_nanos()).unwrap_or(u64::MAX));
            w.u64(0);
            w.u64(0);
        }
        Pace::Lockstep {
            ticks_per_command,
            ticks_per_frame,
        } => {
            w.bytes(&[PACE_LOCKSTEP, 0, 0, 0, 0, 0, 0, 0]);
            w.u64(0);
            w.u64(*ticks_per_command);
            w.u64(*ticks_per_frame);
        }
    }
}

fn read_pace(r: &mut Reader<'_>) -> Result<Pace, WireError> {
    let code: [u8; 8] = r.array();
    if code[1..] != [0; 7] {
        return Err(WireError::Field { field: "pace" });
    }
    let period_ns = r.u64();
    let ticks_per_command = r.u64();
    let ticks_per_frame = r.u64();
    match code[0] {
        PACE_REAL_TIME if ticks_per_command == 0 && ticks_per_frame == 0 => Ok(Pace::RealTime {
            control_period: std::time::Duration::from_nanos(period_ns),
        }),
        PACE_LOCKSTEP if period_ns == 0 => Ok(Pace::Lockstep {
            ticks_per_command,
            ticks_per_frame,
        }),
        _ => Err(WireError::Field { field: "pace" }),
    }
}

fn write_truth(w: &mut Writer<'_>, t: &Truth) {
    let s = &t.state;
    for v in [
        s.t_s,
        s.belt_speed_mps,
        s.belt_distance_m,
        s.wheel_omega_rad_s,
        s.wheel_angle_rad,
        s.slip,
        s.mu,
        s.peak_mu,
        s.peak_slip,
        s.commanded_pressure_pa,
        s.caliper_pressure_pa,
        s.brake_torque_nm,
        s.tire_force_n,
        s.belt_decel_mps2,
        s.normal_load_n,
        s.lateral_force_n,
        s.aligning_moment_nm,
        s.mu_y,
    ] {
        w.f64(v);
    }
    w.setpoints(&s.movement);
    w.setpoints(&s.movement_setpoints);
    w.f64(s.pad_friction);
    w.u64(u64::try_from(s.segment).unwrap_or(u64::MAX));
    w.f64(s.surface_weight);
    w.u64(u64::from(s.wheel_locked));
    w.f64(t.free_rolling_lateral_force_n);
}

fn read_truth(r: &mut Reader<'_>) -> Result<Truth, WireError> {
    let mut s = BenchState {
        t_s: r.f64(),
        belt_speed_mps: r.f64(),
        belt_distance_m: r.f64(),
        wheel_omega_rad_s: r.f64(),
        wheel_angle_rad: r.f64(),
        slip: r.f64(),
        mu: r.f64(),
        peak_mu: r.f64(),
        peak_slip: r.f64(),
        commanded_pressure_pa: r.f64(),
        caliper_pressure_pa: r.f64(),
        brake_torque_nm: r.f64(),
        tire_force_n: r.f64(),
        belt_decel_mps2: r.f64(),
        normal_load_n: r.f64(),
        lateral_force_n: r.f64(),
        aligning_moment_nm: r.f64(),
        mu_y: r.f64(),
        ..BenchState::default()
    };
    s.movement = r.setpoints();
    s.movement_setpoints = r.setpoints();
    s.pad_friction = r.f64();
    s.segment = usize::try_from(r.u64()).map_err(|_| WireError::Field {
        field: "truth.segment",
    })?;
    s.surface_weight = r.f64();
    s.wheel_locked = match r.u64() {
        0 => false,
        1 => true,
        _ => {
            return Err(WireError::Field {
                field: "truth.wheel_locked",
            });
        }
    };
    Ok(Truth {
        state: s,
        free_rolling_lateral_force_n: r.f64(),
    })
}

/// Reads one datagram: checks the magic, the version, the kind, the flags and the exact length
/// for the kind before reading a value. Reason texts borrow from `buf`. No allocation, no panic.
///
/// # Errors
///
/// [`WireError`] saying what is wrong.
pub fn decode(buf: &[u8]) -> Result<(Header, Message<'_>), WireError> {
    if buf.len() < HEADER_LEN {
        return Err(WireError::Truncated { len: buf.len() });
    }
    let mut r = Reader { buf, pos: 0 };
    if r.array::<4>() != MAGIC {
        return Err(WireError::Magic);
    }
    let version = u16::from_le_bytes(r.array());
    if version != PROTOCOL_VERSION {
        return Err(WireError::Version { found: version });
    }
    let [kind_byte, flags] = r.array::<2>();
    let kind = Kind::from_byte(kind_byte).ok_or(WireError::Kind { found: kind_byte })?;
    let declared = u32::from_le_bytes(r.array());
    if usize::try_from(declared).ok() != Some(buf.len()) {
        return Err(WireError::Length {
            declared,
            actual: buf.len(),
        });
    }
    let header = Header {
        session: u32::from_le_bytes(r.array()),
        seq: r.u64(),
        timestamp_ns: r.u64(),
    };
    let allowed_flags = if kind == Kind::Sensor { FLAG_TRUTH } else { 0 };
    if flags & !allowed_flags != 0 {
        return Err(WireError::Flags { flags });
    }
    let payload = buf.len() - HEADER_LEN;
    let want = match kind {
        Kind::Hello => Some(size::HELLO),
        Kind::Welcome => Some(size::WELCOME),
        Kind::Busy | Kind::Refused => None,
        Kind::Start | Kind::Started => Some(size::START),
        Kind::Command => Some(size::COMMAND),
        Kind::Sensor => Some(
            size::SENSOR
                + if flags & FLAG_TRUTH != 0 {
                    size::TRUTH
                } else {
                    0
                },
        ),
        Kind::Stop => Some(0),
        Kind::Stopped => Some(size::STOPPED),
    };
    if want.is_some_and(|w| w != payload) {
        return Err(WireError::Layout {
            kind,
            len: buf.len(),
        });
    }
    let message = match kind {
        Kind::Hello => Message::Hello { nonce: r.u64() },
        Kind::Welcome => Message::Welcome {
            nonce: r.u64(),
            description: read_description(&mut r),
        },
        Kind::Busy | Kind::Refused => {
            if payload < size::REASON_PREFIX {
                return Err(WireError::Layout {
                    kind,
                    len: buf.len(),
                });
            }
            let n = usize::from(u16::from_le_bytes(r.array()));
            if r.array::<2>() != [0, 0] {
                return Err(WireError::Field {
                    field: "reason.reserved",
                });
            }
            if n > MAX_REASON_LEN {
                return Err(WireError::Reason);
            }
            if payload != size::REASON_PREFIX + n {
                return Err(WireError::Layout {
                    kind,
                    len: buf.len(),
                });
            }
            let text = buf
                .get(HEADER_LEN + size::REASON_PREFIX..)
                .and_then(|b| std::str::from_utf8(b).ok())
                .ok_or(WireError::Reason)?;
            if kind == Kind::Busy {
                Message::Busy { reason: text }
            } else {
                Message::Refused { reason: text }
            }
        }
        Kind::Start => Message::Start(read_pace(&mut r)?),
        Kind::Started => Message::Started(read_pace(&mut r)?),
        Kind::Command => Message::Command(CommandFrame {
            seq: header.seq,
            sent_ns: header.timestamp_ns,
            tick: r.u64(),
            valve_voltage_v: r.f64(),
            setpoints: r.setpoints(),
        }),
        Kind::Sensor => {
            let tick = r.u64();
            let [a, b, c, d] = r.array::<4>();
            let status = u32::from_le_bytes([a, b, c, d]);
            if r.array::<4>() != [0; 4] {
                return Err(WireError::Field {
                    field: "sensor.reserved",
                });
            }
            let mut f = SensorFrame {
                seq: header.seq,
                sent_ns: header.timestamp_ns,
                tick,
                wheel_omega_rad_s: r.f64(),
                brake_pressure_pa: r.f64(),
                belt_speed_mps: r.f64(),
                belt_distance_m: r.f64(),
                normal_load_n: r.f64(),
                positions: r.setpoints(),
                status,
                truth: None,
            };
            if flags & FLAG_TRUTH != 0 {
                f.truth = Some(read_truth(&mut r)?);
            }
            Message::Sensor(f)
        }
        Kind::Stop => Message::Stop,
        Kind::Stopped => Message::Stopped(BenchReport {
            commands_received: r.u64(),
            datagrams_malformed: r.u64(),
            frames_dropped: r.u64(),
            watchdog_trips: r.u64(),
        }),
    };
    Ok((header, message))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_layout_is_as_documented() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let h = Header {
            session: 0x0102_0304,
            seq: 7,
            timestamp_ns: 9,
        };
        let n = encode(&h, &Message::Stop, &mut buf).unwrap();
        assert_eq!(n, 32);
        assert_eq!(&buf[..4], b"ABSB");
        assert_eq!(&buf[4..6], &[1, 0]);
        assert_eq!(buf[6], 9);
        assert_eq!(buf[7], 0);
        assert_eq!(&buf[8..12], &[32, 0, 0, 0]);
        assert_eq!(&buf[12..16], &[4, 3, 2, 1]);
        assert_eq!(&buf[16..24], &7u64.to_le_bytes());
        assert_eq!(&buf[24..32], &9u64.to_le_bytes());
        assert_eq!(decode(&buf[..n]).unwrap(), (h, Message::Stop));
    }

    #[test]
    fn sizes_of_the_frames() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let h = Header::default();
        let mut f = SensorFrame::default();
        assert_eq!(encode(&h, &Message::Sensor(f), &mut buf).unwrap(), 120);
        f.truth = Some(Truth::default());
        assert_eq!(encode(&h, &Message::Sensor(f), &mut buf).unwrap(), 368);
        let c = Message::Command(CommandFrame::default());
        assert_eq!(encode(&h, &c, &mut buf).unwrap(), 80);
        assert_eq!(
            encode(&h, &Message::Hello { nonce: 1 }, &mut buf).unwrap(),
            40
        );
        assert!(matches!(
            encode(&h, &c, &mut buf[..79]),
            Err(WireError::Buffer { len: 79 })
        ));
    }

    fn f64_at(buf: &[u8], at: usize) -> f64 {
        f64::from_le_bytes(buf[at..at + 8].try_into().unwrap())
    }

    #[test]
    fn payload_offsets_are_as_documented() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let h = Header::default();
        let mut d = crate::BenchEngine::new(absbench_plant::BenchConfig::default())
            .unwrap()
            .description()
            .clone();
        d.initial_speed_mps = 12.5;
        let n = encode(
            &h,
            &Message::Welcome {
                nonce: 3,
                description: d.clone(),
            },
            &mut buf,
        )
        .unwrap();
        assert_eq!(n, 224);
        assert_eq!(f64_at(&buf, 40), d.limits.max_belt_speed_mps);
        assert_eq!(f64_at(&buf, 176), d.amplifier.max_voltage_v);
        assert_eq!(f64_at(&buf, 208), d.rolling_radius_m);
        assert_eq!(f64_at(&buf, 216), 12.5);
        let n = encode(
            &h,
            &Message::Start(Pace::Lockstep {
                ticks_per_command: 100,
                ticks_per_frame: 10,
            }),
            &mut buf,
        )
        .unwrap();
        assert_eq!((n, buf[32]), (64, 1));
        assert_eq!(&buf[48..56], &100u64.to_le_bytes());
        let f = SensorFrame {
            normal_load_n: 3.5,
            positions: Setpoints {
                lateral_position_m: 0.25,
                ..Setpoints::default()
            },
            truth: Some(Truth {
                state: BenchState {
                    t_s: 1.5,
                    mu_y: 0.75,
                    segment: 2,
                    wheel_locked: true,
                    ..BenchState::default()
                },
                free_rolling_lateral_force_n: -4.0,
            }),
            ..SensorFrame::default()
        };
        encode(&h, &Message::Sensor(f), &mut buf).unwrap();
        assert_eq!(buf[7], FLAG_TRUTH);
        assert_eq!(f64_at(&buf, 80), 3.5);
        assert_eq!(f64_at(&buf, 112), 0.25);
        assert_eq!(f64_at(&buf, 120), 1.5);
        assert_eq!(f64_at(&buf, 256), 0.75);
        assert_eq!(&buf[336..344], &2u64.to_le_bytes());
        assert_eq!(&buf[352..360], &1u64.to_le_bytes());
        assert_eq!(f64_at(&buf, 360), -4.0);
        let c = CommandFrame {
            valve_voltage_v: 2.5,
            setpoints: Setpoints {
                lateral_position_m: 0.5,
                ..Setpoints::default()
            },
            ..CommandFrame::default()
        };
        encode(&h, &Message::Command(c), &mut buf).unwrap();
        assert_eq!(f64_at(&buf, 40), 2.5);
        assert_eq!(f64_at(&buf, 72), 0.5);
    }

    #[test]
    fn a_long_reason_is_cut_at_a_character_boundary() {
        let mut buf = [0u8; MAX_DATAGRAM];
        let long = "é".repeat(150);
        let n = encode(
            &Header::default(),
            &Message::Busy { reason: &long },
            &mut buf,
        )
        .unwrap();
        let (_, m) = decode(&buf[..n]).unwrap();
        let Message::Busy { reason } = m else {
            panic!("{m:?}")
        };
        assert_eq!(reason.len(), MAX_REASON_LEN);
        assert!(long.starts_with(reason));
    }
}
