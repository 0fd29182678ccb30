//! The virtual bench: a simulated bench served over UDP ([`VirtualBench`]), one test at a time.
//!
//! It steps the same [`BenchEngine`] as the in-process [`crate::SimLink`], with the same
//! real-time pace ([`RealTimeStepper`]) and the same lockstep stepping
//! ([`BenchEngine::step_lockstep`]); only the transport differs.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use absbench_plant::BenchConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::wire::{self, BenchReport, Header, MAX_DATAGRAM, Message};
use crate::{BenchDescription, BenchEngine, CommandFrame, LinkError, Pace, RealTimeStepper};

/// Longest wait of a blocking receive, so that the stop flag is seen.
const BLOCKING_SLICE: Duration = Duration::from_millis(50);
/// Longest sleep between wake-ups in real time: a command is applied at most this late.
pub const WAKE_MAX: Duration = Duration::from_micros(200);
pub use crate::{MAX_CONTROL_PERIOD, MAX_LOCKSTEP_TICKS, MIN_CONTROL_PERIOD};

/// How the virtual bench serves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerOptions {
    /// Serve lockstep tests (else real-time ones); a test of the other pace is refused.
    pub lockstep: bool,
    /// Fraction of real-time sensor frames deliberately not sent, in [0, 1) (lockstep sends all).
    pub drop_frames: f64,
    /// Seed of the choice of dropped frames (the same seed drops the same frames).
    pub drop_seed: u64,
    /// End after one test.
    pub once: bool,
    /// A rig silent this long (after a handshake, or after the watchdog) ends its session.
    pub idle_timeout: Duration,
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            lockstep: false,
            drop_frames: 0.0,
            drop_seed: 1,
            once: false,
            idle_timeout: Duration::from_secs(2),
        }
    }
}

/// Why a test ended on the bench's side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// The rig sent STOP.
    Stopped,
    /// The rig went silent (no datagram for the idle timeout).
    Silent,
    /// The bench itself was interrupted (its stop flag).
    Interrupted,
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EndReason::Stopped => "stopped by the rig",
            EndReason::Silent => "the rig went silent",
            EndReason::Interrupted => "interrupted",
        })
    }
}

/// What the virtual bench reports as it serves (for its log lines).
#[derive(Debug, Clone, PartialEq)]
pub enum ServerEvent<'a> {
    /// A rig completed the handshake.
    Session {
        /// The rig's address.
        peer: SocketAddr,
        /// The session granted.
        session: u32,
    },
    /// A second rig was refused while busy.
    Busy {
        /// The refused rig's address.
        peer: SocketAddr,
    },
    /// A test started.
    Started {
        /// The rig's address.
        peer: SocketAddr,
        /// Its pace.
        pace: Pace,
    },
    /// A start was refused.
    Refused {
        /// The rig's address.
        peer: SocketAddr,
        /// Why.
        reason: &'a str,
    },
    /// A session ended (with or without a test); the bench is free again.
    Ended {
        /// The rig's address.
        peer: SocketAddr,
        /// Why.
        why: EndReason,
        /// The bench's counters.
        report: BenchReport,
        /// Sensor frames sent.
        frames_sent: u64,
        /// The plant tick reached.
        tick: u64,
    },
}

/// How [`VirtualBench::serve`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServeEnd {
    /// One test was served (`once`).
    Once,
    /// The stop flag was set.
    Interrupted,
}

/// A simulated bench served over UDP.
pub struct VirtualBench {
    socket: UdpSocket,
    template: BenchEngine,
    options: ServerOptions,
    next_session: u32,
    malformed: u64,
    blocking: Option<bool>,
    last_ended: Option<(SocketAddr, u32, BenchReport)>,
    buf: [u8; MAX_DATAGRAM],
    control_seq: u64,
    t0: Instant,
}

impl std::fmt::Debug for VirtualBench {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VirtualBench")
            .field("socket", &self.socket)
            .field("options", &self.options)
            .field("malformed", &self.malformed)
            .finish_non_exhaustive()
    }
}

/// The rig being served.
#[derive(Debug, Clone, Copy)]
struct Peer {
    addr: SocketAddr,
    session: u32,
}

/// A datagram the serving loop must act on.
enum Event {
    Command(CommandFrame),
    Start(Pace),
    Stop,
    Nothing,
}

impl VirtualBench {
    /// A virtual bench on a bound socket.
    ///
    /// # Errors
    ///
    /// [`LinkError::Bench`] with what the plant refuses in `config` or a drop fraction outside
    /// [0, 1); [`LinkError::Io`] when the socket cannot be set up.
    pub fn new(
        socket: UdpSocket,
        config: BenchConfig,
        options: ServerOptions,
    ) -> Result<VirtualBench, LinkError> {
        if !(0.0..1.0).contains(&options.drop_frames) {
            return Err(LinkError::Bench(format!(
                "drop-frames fraction {} is outside [0, 1)",
                options.drop_frames
            )));
        }
        let template = BenchEngine::new(config).map_err(|e| LinkError::Bench(e.to_string()))?;
        socket.local_addr()?;
        Ok(VirtualBench {
            socket,
            template,
            options,
            next_session: std::process::id().rotate_left(16) | 1,
            malformed: 0,
            blocking: None,
            last_ended: None,
            buf: [0; MAX_DATAGRAM],
            control_seq: 0,
            t0: Instant::now(),
        })
    }

    /// The address it listens on.
    ///
    /// # Errors
    ///
    /// [`LinkError::Io`] from the socket.
    pub fn local_addr(&self) -> Result<SocketAddr, LinkError> {
        Ok(self.socket.local_addr()?)
    }

    /// What it reports in the handshake.
    #[must_use]
    pub fn description(&self) -> &BenchDescription {
        self.template.description()
    }

    /// Serves tests one at a time until `stop` is set (or after one test with `once`). Each test
    /// starts from a fresh copy of the configured bench.
    ///
    /// # Errors
    ///
    /// [`LinkError::Io`] when the socket fails.
    pub fn serve(
        &mut self,
        stop: &AtomicBool,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<ServeEnd, LinkError> {
        loop {
            let Some(peer) = self.wait_hello(stop)? else {
                return Ok(ServeEnd::Interrupted);
            };
            events(ServerEvent::Session {
                peer: peer.addr,
                session: peer.session,
            });
            let (why, report, frames_sent, tick) = match self.wait_start(peer, stop, events)? {
                Ok(pace) => {
                    events(ServerEvent::Started {
                        peer: peer.addr,
                        pace,
                    });
                    match pace {
                        Pace::Lockstep {
                            ticks_per_command,
                            ticks_per_frame,
                        } => self.run_lockstep(
                            peer,
                            ticks_per_command,
                            ticks_per_frame,
                            stop,
                            events,
                        )?,
                        Pace::RealTime { control_period } => {
                            self.run_real_time(peer, control_period, stop, events)?
                        }
                    }
                }
                Err(why) => {
                    let report = BenchReport {
                        datagrams_malformed: self.malformed,
                        ..BenchReport::default()
                    };
                    (why, report, 0, 0)
                }
            };
            self.malformed = 0;
            if why != EndReason::Silent {
                self.send_control(peer, &Message::Stopped(report))?;
            }
            self.last_ended = Some((peer.addr, peer.session, report));
            events(ServerEvent::Ended {
                peer: peer.addr,
                why,
                report,
                frames_sent,
                tick,
            });
            if why == EndReason::Interrupted || stop.load(Ordering::Relaxed) {
                return Ok(ServeEnd::Interrupted);
            }
            if self.options.once {
                return Ok(ServeEnd::Once);
            }
        }
    }

    fn set_blocking(&mut self, blocking: bool) -> Result<(), LinkError> {
        if self.blocking != Some(blocking) {
            self.socket.set_nonblocking(!blocking)?;
            if blocking {
                self.socket.set_read_timeout(Some(BLOCKING_SLICE))?;
            }
            self.blocking = Some(blocking);
        }
        Ok(())
    }

    /// One datagram if there is one (blocking: within [`BLOCKING_SLICE`]).
    fn recv(&mut self) -> Result<Option<(usize, SocketAddr)>, LinkError> {
        loop {
            match self.socket.recv_from(&mut self.buf) {
                Ok(x) => return Ok(Some(x)),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Ok(None);
                }
                // An ICMP error of an earlier send (the rig has gone): not this datagram's.
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::ConnectionRefused
                            | ErrorKind::ConnectionReset
                            | ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(LinkError::Io(e)),
            }
        }
    }

    fn now_ns(&self) -> u64 {
        u64::try_from(self.t0.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    fn send_to(&self, addr: SocketAddr, bytes: &[u8]) -> Result<(), LinkError> {
        match self.socket.send_to(bytes, addr) {
            Ok(_) => Ok(()),
            // The peer's port is closed (it died): the idle timeout ends the session.
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::ConnectionRefused
                        | ErrorKind::WouldBlock
                        | ErrorKind::ConnectionReset
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(LinkError::Io(e)),
        }
    }

    fn send_message(
        &mut self,
        addr: SocketAddr,
        session: u32,
        message: &Message<'_>,
    ) -> Result<(), LinkError> {
        let header = Header {
            session,
            seq: self.control_seq,
            timestamp_ns: self.now_ns(),
        };
        self.control_seq += 1;
        let mut out = [0u8; MAX_DATAGRAM];
        let n = wire::encode(&header, message, &mut out)
            .map_err(|e| LinkError::Bench(e.to_string()))?;
        self.send_to(addr, &out[..n])
    }

    fn send_control(&mut self, peer: Peer, message: &Message<'_>) -> Result<(), LinkError> {
        self.send_message(peer.addr, peer.session, message)
    }

    fn refuse_busy(
        &mut self,
        addr: SocketAddr,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<(), LinkError> {
        let reason = "the bench is serving another rig; try again when its test has ended";
        self.send_message(addr, 0, &Message::Busy { reason })?;
        events(ServerEvent::Busy { peer: addr });
        Ok(())
    }

    /// Waits for a HELLO; answers WELCOME with a new session. Late STOPs of the previous session
    /// get its STOPPED again; anything else is counted as malformed.
    fn wait_hello(&mut self, stop: &AtomicBool) -> Result<Option<Peer>, LinkError> {
        self.set_blocking(true)?;
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let Some((n, from)) = self.recv()? else {
                continue;
            };
            match wire::decode(&self.buf[..n]) {
                Ok((_, Message::Hello { nonce })) => {
                    let session = self.next_session;
                    self.next_session = self.next_session.wrapping_add(1).max(1);
                    let peer = Peer {
                        addr: from,
                        session,
                    };
                    let description = self.template.description().clone();
                    self.send_control(peer, &Message::Welcome { nonce, description })?;
                    return Ok(Some(peer));
                }
                Ok((h, Message::Stop)) => match self.last_ended {
                    Some((addr, session, report)) if addr == from && session == h.session => {
                        self.send_message(addr, session, &Message::Stopped(report))?;
                    }
                    _ => self.malformed += 1,
                },
                _ => self.malformed += 1,
            }
        }
    }

    /// Sorts a datagram received during a session.
    fn classify(
        &mut self,
        n: usize,
        from: SocketAddr,
        peer: Peer,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<Event, LinkError> {
        let decoded = wire::decode(&self.buf[..n]);
        let (h, message) = match decoded {
            Ok(x) => x,
            Err(_) => {
                self.malformed += 1;
                return Ok(Event::Nothing);
            }
        };
        if from != peer.addr {
            if matches!(message, Message::Hello { .. }) {
                self.refuse_busy(from, events)?;
            } else {
                self.malformed += 1;
            }
            return Ok(Event::Nothing);
        }
        if let Message::Hello { nonce } = message {
            // The rig repeated its HELLO: the same session again.
            let description = self.template.description().clone();
            self.send_control(peer, &Message::Welcome { nonce, description })?;
            return Ok(Event::Nothing);
        }
        if h.session != peer.session {
            self.malformed += 1;
            return Ok(Event::Nothing);
        }
        Ok(match message {
            Message::Command(c) => Event::Command(c),
            Message::Start(p) => Event::Start(p),
            Message::Stop => Event::Stop,
            _ => {
                self.malformed += 1;
                Event::Nothing
            }
        })
    }

    fn check_pace(&self, pace: Pace) -> Result<(), String> {
        match pace {
            Pace::RealTime { .. } if self.options.lockstep => Err(
                "this virtual bench serves lockstep tests (it was started with --lockstep)".into(),
            ),
            Pace::Lockstep { .. } if !self.options.lockstep => Err(
                "this virtual bench serves real-time tests (start it with --lockstep for lockstep)"
                    .into(),
            ),
            _ => pace.validate(),
        }
    }

    /// After the handshake: waits for START (answering STARTED or REFUSED).
    fn wait_start(
        &mut self,
        peer: Peer,
        stop: &AtomicBool,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<Result<Pace, EndReason>, LinkError> {
        self.set_blocking(true)?;
        let mut last_heard = Instant::now();
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(Err(EndReason::Interrupted));
            }
            if last_heard.elapsed() > self.options.idle_timeout {
                return Ok(Err(EndReason::Silent));
            }
            let Some((n, from)) = self.recv()? else {
                continue;
            };
            if from == peer.addr {
                last_heard = Instant::now();
            }
            match self.classify(n, from, peer, events)? {
                Event::Start(pace) => match self.check_pace(pace) {
                    Ok(()) => {
                        self.send_control(peer, &Message::Started(pace))?;
                        return Ok(Ok(pace));
                    }
                    Err(reason) => {
                        self.send_control(peer, &Message::Refused { reason: &reason })?;
                        events(ServerEvent::Refused {
                            peer: peer.addr,
                            reason: &reason,
                        });
                    }
                },
                Event::Stop => return Ok(Err(EndReason::Stopped)),
                Event::Command(_) => self.malformed += 1,
                Event::Nothing => {}
            }
        }
    }

    fn send_frame(&self, peer: Peer, frame: &crate::SensorFrame) -> Result<(), LinkError> {
        let mut out = [0u8; MAX_DATAGRAM];
        let header = Header {
            session: peer.session,
            ..Header::default()
        };
        let n = wire::encode(&header, &Message::Sensor(*frame), &mut out)
            .map_err(|e| LinkError::Bench(e.to_string()))?;
        self.send_to(peer.addr, &out[..n])
    }

    fn run_lockstep(
        &mut self,
        peer: Peer,
        ticks_per_command: u64,
        ticks_per_frame: u64,
        stop: &AtomicBool,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<(EndReason, BenchReport, u64, u64), LinkError> {
        self.set_blocking(true)?;
        let mut engine = self.template.clone();
        let first = engine.sensor_frame(engine.sim_time_ns());
        self.send_frame(peer, &first)?;
        let mut frames_sent = 1u64;
        let mut commands = 0u64;
        let mut last_seq: Option<u64> = None;
        let mut last_heard = Instant::now();
        let why = loop {
            if stop.load(Ordering::Relaxed) {
                break EndReason::Interrupted;
            }
            if last_heard.elapsed() > self.options.idle_timeout {
                break EndReason::Silent;
            }
            let Some((n, from)) = self.recv()? else {
                continue;
            };
            if from == peer.addr {
                last_heard = Instant::now();
            }
            match self.classify(n, from, peer, events)? {
                Event::Command(c) => {
                    if last_seq.is_some_and(|s| c.seq <= s) {
                        // A duplicated or late command: never applied twice.
                        continue;
                    }
                    last_seq = Some(c.seq);
                    commands += 1;
                    let mut result = Ok(());
                    engine.step_lockstep(&c, ticks_per_command, ticks_per_frame, |f| {
                        if result.is_ok() {
                            result = self.send_frame(peer, f);
                            frames_sent += 1;
                        }
                    });
                    result?;
                }
                Event::Start(p) => {
                    // STARTED was lost: again, with the first frame if no command came yet.
                    self.send_control(peer, &Message::Started(p))?;
                    if commands == 0 {
                        self.send_frame(peer, &first)?;
                    }
                }
                Event::Stop => break EndReason::Stopped,
                Event::Nothing => {}
            }
        };
        engine.release(false);
        let report = BenchReport {
            commands_received: commands,
            datagrams_malformed: self.malformed,
            frames_dropped: 0,
            watchdog_trips: 0,
        };
        Ok((why, report, frames_sent, engine.tick()))
    }

    fn run_real_time(
        &mut self,
        peer: Peer,
        control_period: Duration,
        stop: &AtomicBool,
        events: &mut dyn FnMut(ServerEvent<'_>),
    ) -> Result<(EndReason, BenchReport, u64, u64), LinkError> {
        self.set_blocking(false)?;
        let mut rt = RealTimeStepper::new(self.template.clone(), control_period);
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.drop_seed);
        let drop_fraction = self.options.drop_frames;
        let silent_after = control_period * crate::WATCHDOG_PERIODS + self.options.idle_timeout;
        let t0 = Instant::now();
        let ns = |t: Instant| u64::try_from(t.duration_since(t0).as_nanos()).unwrap_or(u64::MAX);
        let mut last_heard = t0;
        let mut last_seq: Option<u64> = None;
        let (mut frames_sent, mut frames_dropped) = (0u64, 0u64);
        let why = loop {
            if stop.load(Ordering::Relaxed) {
                break EndReason::Interrupted;
            }
            let now = Instant::now();
            let now_ns = ns(now);
            let mut result = Ok(());
            let next_frame_ns = rt.advance(now_ns, |f| {
                if drop_fraction > 0.0 && rng.random::<f64>() < drop_fraction {
                    frames_dropped += 1;
                } else if result.is_ok() {
                    result = self.send_frame(peer, f);
                    frames_sent += 1;
                }
            });
            result?;
            let mut newest: Option<CommandFrame> = None;
            let mut stopped = false;
            while let Some((n, from)) = self.recv()? {
                if from == peer.addr {
                    last_heard = now;
                }
                match self.classify(n, from, peer, events)? {
                    Event::Command(c) => {
                        if last_seq.is_none_or(|s| c.seq > s) {
                            last_seq = Some(c.seq);
                            newest = Some(c);
                        }
                    }
                    Event::Start(p) => self.send_control(peer, &Message::Started(p))?,
                    Event::Stop => stopped = true,
                    Event::Nothing => {}
                }
            }
            if let Some(c) = newest {
                rt.command(&c, now_ns);
            }
            rt.watchdog(now_ns);
            if stopped {
                break EndReason::Stopped;
            }
            if now.duration_since(last_heard) > silent_after {
                break EndReason::Silent;
            }
            let wait = Duration::from_nanos(next_frame_ns.saturating_sub(ns(Instant::now())));
            let wait = wait.min(WAKE_MAX);
            if !wait.is_zero() {
                std::thread::sleep(wait);
            }
        };
        rt.release();
        let report = BenchReport {
            commands_received: rt.commands(),
            datagrams_malformed: self.malformed,
            frames_dropped,
            watchdog_trips: rt.watchdog_trips(),
        };
        Ok((why, report, frames_sent, rt.engine().tick()))
    }
}
