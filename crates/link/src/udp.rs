//! The main application's side of the UDP wire protocol: [`UdpLink`].

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use crate::wire::{self, BenchReport, Header, MAX_DATAGRAM, Message};
use crate::{
    BenchDescription, BenchLink, CommandFrame, LinkError, LinkStats, Pace, SensorFrame, SeqTracker,
};

/// How long [`UdpLink::connect`] waits for the bench by default.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);
/// How often HELLO, START and STOP are repeated until answered.
pub const RETRY_INTERVAL: Duration = Duration::from_millis(100);
/// How long [`BenchLink::stop`] waits for the bench's STOPPED.
pub const STOP_TIMEOUT: Duration = Duration::from_millis(500);
/// Slice of a wait for a datagram (the socket is non-blocking: a wait never overshoots its
/// deadline by more than this and the scheduler's wake-up).
pub const RECV_POLL: Duration = Duration::from_micros(50);
/// A wait longer than this blocks in the kernel (woken by the datagram) until
/// [`BLOCKING_MARGIN`] before its deadline, then polls: a socket's own timeout is only as fine as
/// the kernel's tick.
pub const BLOCK_ABOVE: Duration = Duration::from_millis(20);
/// See [`BLOCK_ABOVE`].
pub const BLOCKING_MARGIN: Duration = Duration::from_millis(10);

/// A bench in another process (or on another machine) over UDP: the virtual bench
/// (`absbench virtual-bench`) or any bench that speaks `docs/wire-protocol.md`.
///
/// After [`UdpLink::connect`] (the handshake), sending a command and receiving a sensor frame use
/// a non-blocking socket and a fixed buffer: no allocation, no blocking beyond the given timeout.
/// Datagrams from another address, of another session, malformed or of another version are
/// counted in [`LinkStats::datagrams_malformed`] and ignored; lost, late and duplicated sensor
/// frames are counted (see [`SeqTracker`]) and never returned.
pub struct UdpLink {
    socket: UdpSocket,
    addr: SocketAddr,
    addr_text: String,
    description: BenchDescription,
    session: u32,
    control_seq: u64,
    t0: Instant,
    started: Option<Pace>,
    pending: Option<SensorFrame>,
    seq: SeqTracker,
    stats: LinkStats,
    report: Option<BenchReport>,
    blocking: bool,
    buf: [u8; MAX_DATAGRAM],
}

impl std::fmt::Debug for UdpLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UdpLink")
            .field("addr", &self.addr)
            .field("session", &self.session)
            .field("started", &self.started)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

/// What one wait for a datagram gave.
enum Received {
    /// A valid datagram of this bench's session: its length in the buffer.
    Datagram(usize),
    /// Nothing before the deadline.
    Timeout,
}

/// Parses `HOST:PORT` or `udp://HOST:PORT` into the first address it names.
///
/// # Errors
///
/// [`LinkError::BadAddress`] naming the text and what is wrong.
pub fn parse_address(text: &str) -> Result<SocketAddr, LinkError> {
    let bare = text.strip_prefix("udp://").unwrap_or(text);
    let bad = |reason: String| LinkError::BadAddress {
        addr: text.to_owned(),
        reason,
    };
    if bare.is_empty() || bare.contains('/') {
        return Err(bad("expected udp://HOST:PORT".into()));
    }
    let mut addrs = bare
        .to_socket_addrs()
        .map_err(|e| bad(format!("{e} (expected udp://HOST:PORT)")))?;
    addrs
        .next()
        .ok_or_else(|| bad("the name resolves to no address".into()))
}

/// The description before the handshake has given the bench's own.
fn unknown_description() -> BenchDescription {
    BenchDescription {
        limits: absbench_plant::BenchLimits::default(),
        amplifier: absbench_plant::ValveAmplifier {
            max_voltage_v: 0.0,
            pressure_per_volt_pa_per_v: 0.0,
        },
        dt_s: 0.0,
        sensor_period_s: 0.0,
        rolling_radius_m: 0.0,
        initial_speed_mps: 0.0,
    }
}

impl UdpLink {
    /// Connects to the bench at `addr` (`HOST:PORT` or `udp://HOST:PORT`): sends HELLO every
    /// [`RETRY_INTERVAL`] until the bench answers WELCOME (its description) or BUSY, or `timeout`
    /// passes.
    ///
    /// # Errors
    ///
    /// [`LinkError::BadAddress`] for an address that does not parse or resolve,
    /// [`LinkError::Unreachable`] naming the address when nothing answered within `timeout`,
    /// [`LinkError::Busy`] when the bench serves another rig, [`LinkError::Io`] when the socket
    /// fails.
    pub fn connect(addr: &str, timeout: Duration) -> Result<UdpLink, LinkError> {
        let target = parse_address(addr)?;
        let local: SocketAddr = if target.is_ipv4() {
            (std::net::Ipv4Addr::UNSPECIFIED, 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(local)?;
        socket.set_nonblocking(true)?;
        let t0 = Instant::now();
        // A nonce of the local port, the process and the clock: the answer must echo it.
        let clock_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let nonce = u64::from(socket.local_addr()?.port())
            ^ (u64::from(std::process::id()) << 16)
            ^ clock_ns.rotate_left(40);
        let mut link = UdpLink {
            socket,
            addr: target,
            addr_text: addr.to_owned(),
            description: unknown_description(),
            session: 0,
            control_seq: 0,
            t0,
            started: None,
            pending: None,
            seq: SeqTracker::new(),
            stats: LinkStats::default(),
            report: None,
            blocking: false,
            buf: [0; MAX_DATAGRAM],
        };
        let deadline = t0 + timeout;
        let mut next_send = t0;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(LinkError::Unreachable {
                    addr: link.addr_text.clone(),
                    waited: timeout,
                });
            }
            if now >= next_send {
                link.send_control(&Message::Hello { nonce })?;
                next_send = now + RETRY_INTERVAL;
            }
            let until = next_send.min(deadline);
            if let Received::Datagram(n) = link.wait(until, false)? {
                match wire::decode(&link.buf[..n]) {
                    Ok((
                        h,
                        Message::Welcome {
                            nonce: echo,
                            description,
                        },
                    )) if echo == nonce => {
                        link.session = h.session;
                        link.description = description;
                        return Ok(link);
                    }
                    Ok((_, Message::Busy { .. })) => {
                        return Err(LinkError::Busy {
                            addr: link.addr_text.clone(),
                        });
                    }
                    _ => link.stats.datagrams_malformed += 1,
                }
            }
        }
    }

    /// The bench's address as given.
    #[must_use]
    pub fn address(&self) -> &str {
        &self.addr_text
    }

    /// The session the bench granted.
    #[must_use]
    pub fn session(&self) -> u32 {
        self.session
    }

    /// What the bench counted in the test, from its STOPPED (after [`BenchLink::stop`], when the
    /// bench answered).
    #[must_use]
    pub fn bench_report(&self) -> Option<BenchReport> {
        self.report
    }

    fn now_ns(&self) -> u64 {
        u64::try_from(self.t0.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    fn send_control(&mut self, message: &Message<'_>) -> Result<(), LinkError> {
        let header = Header {
            session: self.session,
            seq: self.control_seq,
            timestamp_ns: self.now_ns(),
        };
        self.control_seq += 1;
        let mut out = [0u8; MAX_DATAGRAM];
        let n = wire::encode(&header, message, &mut out)
            .map_err(|e| LinkError::Bench(e.to_string()))?;
        self.send(&out[..n])
    }

    fn send(&self, bytes: &[u8]) -> Result<(), LinkError> {
        match self.socket.send_to(bytes, self.addr) {
            Ok(_) => Ok(()),
            // The bench's port is closed (an ICMP error of an earlier datagram): it is not there
            // (yet); the handshake's timeout or the supervisor's sensor timeout says so.
            Err(e) if matches!(e.kind(), ErrorKind::ConnectionRefused) => Ok(()),
            Err(e) => Err(LinkError::Io(e)),
        }
    }

    /// Waits until `deadline` for a datagram from the bench of this session (`session` true) or
    /// of any session (handshake); counts and skips foreign and undecodable ones.
    fn wait(&mut self, deadline: Instant, session: bool) -> Result<Received, LinkError> {
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let block = remaining > BLOCK_ABOVE;
            if block {
                self.socket
                    .set_read_timeout(Some(remaining - BLOCKING_MARGIN))?;
            }
            if block != self.blocking {
                self.socket.set_nonblocking(!block)?;
                self.blocking = block;
            }
            match self.socket.recv_from(&mut self.buf) {
                Ok((n, from)) => {
                    if from != self.addr {
                        self.stats.datagrams_malformed += 1;
                        continue;
                    }
                    match wire::decode(&self.buf[..n]) {
                        Ok((h, _)) if !session || h.session == self.session => {
                            return Ok(Received::Datagram(n));
                        }
                        _ => self.stats.datagrams_malformed += 1,
                    }
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    let now = Instant::now();
                    if now >= deadline {
                        return Ok(Received::Timeout);
                    }
                    if !block {
                        std::thread::sleep((deadline - now).min(RECV_POLL));
                    }
                }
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

    /// Handles a datagram of the session that is not the awaited answer; returns a sensor frame
    /// to use.
    fn on_other(&mut self, n: usize) -> Option<SensorFrame> {
        match wire::decode(&self.buf[..n]) {
            Ok((_, Message::Sensor(f))) => self.seq.observe(f.seq, &mut self.stats).then_some(f),
            Ok((_, Message::Stopped(r))) => {
                self.report = Some(r);
                None
            }
            // Answers to repeated requests.
            Ok((_, Message::Welcome { .. } | Message::Started(_))) => None,
            _ => {
                self.stats.datagrams_malformed += 1;
                None
            }
        }
    }
}

impl BenchLink for UdpLink {
    fn description(&self) -> &BenchDescription {
        &self.description
    }

    fn start(&mut self, pace: Pace) -> Result<(), LinkError> {
        if self.started.is_some() {
            return Err(LinkError::Refused("the test has already started".into()));
        }
        pace.validate().map_err(LinkError::Refused)?;
        let t = Instant::now();
        let deadline = t + CONNECT_TIMEOUT;
        let mut next_send = t;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(LinkError::Unreachable {
                    addr: self.addr_text.clone(),
                    waited: CONNECT_TIMEOUT,
                });
            }
            if now >= next_send {
                self.send_control(&Message::Start(pace))?;
                next_send = now + RETRY_INTERVAL;
            }
            if let Received::Datagram(n) = self.wait(next_send.min(deadline), true)? {
                match wire::decode(&self.buf[..n]) {
                    Ok((_, Message::Started(p))) if p == pace => {
                        self.started = Some(pace);
                        return Ok(());
                    }
                    Ok((_, Message::Refused { reason })) => {
                        return Err(LinkError::Refused(reason.to_owned()));
                    }
                    Ok((_, Message::Sensor(_))) => {
                        // STARTED was lost and the test runs: keep the frame.
                        if let Some(f) = self.on_other(n) {
                            self.pending = Some(f);
                        }
                        self.started = Some(pace);
                        return Ok(());
                    }
                    _ => {
                        let _ = self.on_other(n);
                    }
                }
            }
        }
    }

    fn send_command(&mut self, command: &CommandFrame) -> Result<(), LinkError> {
        let mut out = [0u8; MAX_DATAGRAM];
        let header = Header {
            session: self.session,
            ..Header::default()
        };
        let n = wire::encode(&header, &Message::Command(*command), &mut out)
            .map_err(|e| LinkError::Bench(e.to_string()))?;
        self.send(&out[..n])?;
        self.stats.commands_sent += 1;
        Ok(())
    }

    fn recv_sensor(&mut self, timeout: Duration) -> Result<Option<SensorFrame>, LinkError> {
        if let Some(f) = self.pending.take() {
            return Ok(Some(f));
        }
        let deadline = Instant::now() + timeout;
        loop {
            match self.wait(deadline, true)? {
                Received::Timeout => return Ok(None),
                Received::Datagram(n) => {
                    if let Some(f) = self.on_other(n) {
                        return Ok(Some(f));
                    }
                }
            }
        }
    }

    fn stop(&mut self) -> Result<(), LinkError> {
        let t = Instant::now();
        let deadline = t + STOP_TIMEOUT;
        let mut next_send = t;
        self.report = None;
        while Instant::now() < deadline {
            if Instant::now() >= next_send {
                self.send_control(&Message::Stop)?;
                next_send = Instant::now() + RETRY_INTERVAL;
            }
            if let Received::Datagram(n) = self.wait(next_send.min(deadline), true)? {
                // Frames still in flight are dropped uncounted: the test is over.
                if let Ok((_, Message::Stopped(r))) = wire::decode(&self.buf[..n]) {
                    self.report = Some(r);
                    break;
                }
            }
        }
        self.started = None;
        // A bench that does not answer has released the valve itself (its watchdog).
        Ok(())
    }

    fn stats(&self) -> LinkStats {
        self.stats
    }
}
