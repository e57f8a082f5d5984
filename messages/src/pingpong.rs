//! Raw one-hop latency: a pinger publishes a sample and notifies, a ponger
//! woken by its `WaitSet` echoes it back the same way, the pinger (woken by
//! its own `WaitSet`) takes the round trip with its monotonic clock. No busy
//! polling anywhere: both sides sleep in the kernel between samples.
//!
//! Payloads match the loop's: [`PingPongPayload::Command`] a 64-byte fixed
//! sample, [`PingPongPayload::Image`] a `[u8]` slice with a
//! [`FrameHeader`] (the pinger fills the loan, a memset; the ponger copies
//! the received image into its loan, a memcpy: [`copy_baseline_us`] measures
//! that pair without any transport). Services are built by the same
//! functions as the loop's, so they have the same settings.
//!
//! [`ping`] and [`pong`] are the two ends (two processes: the `pingpong`
//! binary); [`ping_pong_threads`] runs both in one process. A report holds
//! round trips; one hop is about half of one.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use crate::services::{open_fixed, open_slices, Receiver, Sender, ServiceSpec};
use crate::{FrameHeader, Histogram, Ipc, PortError, Run, RunError, ServiceError};

/// Sequence number that tells the ponger to stop.
const STOP: u64 = u64::MAX;
/// Sequence number of the handshake pings.
const HELLO: u64 = 0;

/// The fixed-size ping: 64 bytes, like a command sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("legservo.Ping64.v1")]
pub struct Ping64 {
    pub sequence: u64,
    pub words: [u64; 7],
}

const _: () = assert!(core::mem::size_of::<Ping64>() == 64);

/// What travels each way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PingPongPayload {
    /// A 64-byte fixed-size sample.
    Command,
    /// An 8-bit image of `width × height` bytes with a frame header.
    Image { width: u32, height: u32 },
}

impl PingPongPayload {
    /// The loop's camera image, 1280 × 1024.
    pub const IMAGE_1280X1024: Self = Self::Image { width: 1280, height: 1024 };

    /// Payload bytes per sample (without the frame header).
    pub fn bytes(self) -> usize {
        match self {
            Self::Command => core::mem::size_of::<Ping64>(),
            Self::Image { width, height } => width as usize * height as usize,
        }
    }
}

/// What the pinger does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PingConfig {
    pub payload: PingPongPayload,
    /// Round trips recorded.
    pub rounds: usize,
    /// Round trips run first and not recorded (page faults, caches).
    pub warmup: usize,
    /// How long to wait for the ponger to answer the handshake.
    pub connect_timeout: Duration,
    /// How long one round trip may take before the run is abandoned.
    pub round_timeout: Duration,
}

impl PingConfig {
    pub fn new(payload: PingPongPayload, rounds: usize) -> Self {
        Self {
            payload,
            rounds,
            warmup: rounds.min(100),
            connect_timeout: Duration::from_secs(10),
            round_timeout: Duration::from_secs(2),
        }
    }
}

/// Round trips of one ping-pong run.
#[derive(Debug, Clone, PartialEq)]
pub struct PingPongReport {
    pub payload: PingPongPayload,
    pub payload_bytes: usize,
    /// One entry per recorded round (µs), in order.
    pub round_trip_us: Vec<f64>,
}

impl PingPongReport {
    pub fn histogram(&self) -> Histogram {
        let mut h = Histogram::new();
        for &us in &self.round_trip_us {
            h.record_ns((us * 1e3).round() as u64);
        }
        h
    }
}

/// A ping-pong run that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum PingPongError {
    #[error("ping-pong setup: {source}")]
    Run {
        #[from]
        source: RunError,
    },
    #[error("ping-pong service: {source}")]
    Service {
        #[from]
        source: ServiceError,
    },
    #[error("ping-pong port: {source}")]
    Port {
        #[from]
        source: PortError,
    },
    #[error("ping-pong WaitSet: cannot {what}: {reason}")]
    WaitSet { what: &'static str, reason: String },
    #[error("ping-pong {side}: nothing arrived within {waited_ms} ms ({phase})")]
    Timeout { side: &'static str, phase: &'static str, waited_ms: u128 },
    #[error("ping-pong {side}: interrupted by a signal")]
    Interrupted { side: &'static str },
    #[error("ping-pong: the pong thread failed: {reason}")]
    PongThread { reason: String },
}

fn spec(label: &'static str) -> ServiceSpec {
    ServiceSpec { label, max_publishers: 1, max_subscribers: 1, max_buffer: 1 }
}

/// The two directions of one payload kind.
enum Ends {
    Command { out: Sender<Ping64>, back: Receiver<Ping64> },
    Image { out: Sender<[u8], FrameHeader>, back: Receiver<[u8], FrameHeader>, len: usize },
}

impl Ends {
    /// Opens both directions; `side` picks which one this end sends on.
    fn open(node: &Node<Ipc>, run: &Run, payload: PingPongPayload, side: Side) -> Result<Self, PingPongError> {
        // Distinct names per payload kind: one run can host both.
        let (ping, pong) = match payload {
            PingPongPayload::Command => ("ping64", "pong64"),
            PingPongPayload::Image { .. } => ("pingimage", "pongimage"),
        };
        let (tx, rx) = match side {
            Side::Ping => (ping, pong),
            Side::Pong => (pong, ping),
        };
        Ok(match payload {
            PingPongPayload::Command => {
                let (a, b) = (open_fixed::<Ping64>(node, run, spec(tx))?, open_fixed::<Ping64>(node, run, spec(rx))?);
                Self::Command { out: a.sender()?, back: b.receiver()? }
            }
            PingPongPayload::Image { .. } => {
                let len = payload.bytes();
                let (a, b) = (
                    open_slices::<FrameHeader>(node, run, spec(tx))?,
                    open_slices::<FrameHeader>(node, run, spec(rx))?,
                );
                Self::Image { out: a.sender(len)?, back: b.receiver()?, len }
            }
        })
    }

    fn listener(&self) -> &iceoryx2::port::listener::Listener<Ipc> {
        match self {
            Self::Command { back, .. } => back.listener(),
            Self::Image { back, .. } => back.listener(),
        }
    }

    /// Sends a fresh sample `sequence` (memset of the image).
    fn send(&self, sequence: u64) -> Result<(), PortError> {
        match self {
            Self::Command { out, .. } => out.send(Ping64 { sequence, words: [sequence; 7] }).map(drop),
            Self::Image { out, len, .. } => {
                let loan_err = |source| PortError::Loan { topic: "ping-image", source };
                let mut loan = out.publisher().loan_slice_uninit(*len).map_err(loan_err)?;
                loan.user_header_mut().sequence = sequence;
                let byte = sequence as u8;
                loan.write_from_fn(|_| byte)
                    .send()
                    .map_err(|source| PortError::Send { topic: "ping-image", source })?;
                out.notify()
            }
        }
    }

    /// The newest received sample's sequence, echoing it back first when `echo`.
    fn receive(&self, echo: bool) -> Result<Option<u64>, PortError> {
        match self {
            Self::Command { out, back } => {
                let Some(sample) = back.take_newest()? else { return Ok(None) };
                let value = *sample.payload();
                drop(sample);
                if echo && value.sequence != STOP {
                    out.send(value)?;
                }
                Ok(Some(value.sequence))
            }
            Self::Image { out, back, len } => {
                let Some(sample) = back.take_newest()? else { return Ok(None) };
                let header = *sample.user_header();
                if echo && header.sequence != STOP && sample.payload().len() <= *len {
                    let loan_err = |source| PortError::Loan { topic: "pong-image", source };
                    let mut loan = out.publisher().loan_slice_uninit(sample.payload().len()).map_err(loan_err)?;
                    *loan.user_header_mut() = header;
                    loan.write_from_slice(sample.payload())
                        .send()
                        .map_err(|source| PortError::Send { topic: "pong-image", source })?;
                    out.notify()?;
                }
                Ok(Some(header.sequence))
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Ping,
    Pong,
}

impl Side {
    fn name(self) -> &'static str {
        match self {
            Self::Ping => "pinger",
            Self::Pong => "ponger",
        }
    }
}

type Guard<'w, 'a> = WaitSetGuard<'w, 'a, Ipc>;

/// Sleeps on `waitset` until the attached listener fires or `timeout` passes; true when it fired.
fn wait_once(waitset: &WaitSet<Ipc>, guard: &Guard, timeout: Duration, side: Side) -> Result<bool, PingPongError> {
    let mut fired = false;
    let result = waitset
        .wait_and_process_once_with_timeout(
            |id| {
                fired |= id.has_event_from(guard);
                CallbackProgression::Continue
            },
            timeout,
        )
        .map_err(|e| PingPongError::WaitSet { what: "wait", reason: e.to_string() })?;
    match result {
        WaitSetRunResult::Interrupt | WaitSetRunResult::TerminationRequest => {
            Err(PingPongError::Interrupted { side: side.name() })
        }
        _ => Ok(fired),
    }
}

fn attach<'w, 'a>(waitset: &'w WaitSet<Ipc>, ends: &'a Ends) -> Result<Guard<'w, 'a>, PingPongError> {
    waitset
        .attach_notification(ends.listener())
        .map_err(|e| PingPongError::WaitSet { what: "attach the listener", reason: e.to_string() })
}

fn new_waitset() -> Result<WaitSet<Ipc>, PingPongError> {
    WaitSetBuilder::new()
        .create::<Ipc>()
        .map_err(|e| PingPongError::WaitSet { what: "create a WaitSet", reason: e.to_string() })
}

/// Waits until a sample with `sequence` comes back, for at most `timeout`.
fn await_sequence(
    (waitset, guard): (&WaitSet<Ipc>, &Guard),
    ends: &Ends,
    sequence: u64,
    timeout: Duration,
    phase: &'static str,
) -> Result<(), PingPongError> {
    let start = Instant::now();
    loop {
        // A sample may already be there (the notification was drained with an older one).
        if ends.receive(false)? == Some(sequence) {
            return Ok(());
        }
        let left = timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Err(PingPongError::Timeout { side: "pinger", phase, waited_ms: timeout.as_millis() });
        }
        wait_once(waitset, guard, left, Side::Ping)?;
    }
}

/// The pinger: handshake, warm-up, `rounds` measured round trips, then tells the ponger to stop.
pub fn ping(run: &Run, config: &PingConfig) -> Result<PingPongReport, PingPongError> {
    let node = run.node("pinger")?;
    let ends = Ends::open(&node, run, config.payload, Side::Ping)?;
    ping_with(&ends, config)
}

fn ping_with(ends: &Ends, config: &PingConfig) -> Result<PingPongReport, PingPongError> {
    let waitset = new_waitset()?;
    let guard = attach(&waitset, ends)?;
    let sleeper = (&waitset, &guard);
    let start = Instant::now();
    loop {
        ends.send(HELLO)?;
        let retry = Duration::from_millis(20);
        match await_sequence(sleeper, ends, HELLO, retry, "handshake") {
            Ok(()) => break,
            Err(PingPongError::Timeout { .. }) if start.elapsed() < config.connect_timeout => continue,
            Err(PingPongError::Timeout { side, .. }) => {
                return Err(PingPongError::Timeout {
                    side,
                    phase: "handshake: is the ponger running?",
                    waited_ms: config.connect_timeout.as_millis(),
                })
            }
            Err(e) => return Err(e),
        }
    }
    let mut round_trip_us = Vec::with_capacity(config.rounds);
    for round in 0..config.warmup + config.rounds {
        let sequence = round as u64 + 1;
        let sent = Instant::now();
        ends.send(sequence)?;
        await_sequence(sleeper, ends, sequence, config.round_timeout, "round trip")?;
        let elapsed = sent.elapsed();
        if round >= config.warmup {
            round_trip_us.push(elapsed.as_secs_f64() * 1e6);
        }
    }
    ends.send(STOP)?;
    Ok(PingPongReport { payload: config.payload, payload_bytes: config.payload.bytes(), round_trip_us })
}

/// The ponger's end, opened: services, ports, node.
pub struct Ponger {
    // Ports first: they drop before their node.
    ends: Ends,
    _node: Node<Ipc>,
}

impl Ponger {
    pub fn open(run: &Run, payload: PingPongPayload) -> Result<Self, PingPongError> {
        let node = run.node("ponger")?;
        Ok(Self { ends: Ends::open(&node, run, payload, Side::Pong)?, _node: node })
    }

    /// Echoes every ping until the stop sample; gives up after
    /// `idle_timeout` without any. Returns the number of pings echoed.
    pub fn run(&self, idle_timeout: Duration) -> Result<u64, PingPongError> {
        pong_with(&self.ends, idle_timeout)
    }
}

/// The ponger: [`Ponger::open`] then [`Ponger::run`].
pub fn pong(run: &Run, payload: PingPongPayload, idle_timeout: Duration) -> Result<u64, PingPongError> {
    Ponger::open(run, payload)?.run(idle_timeout)
}

fn pong_with(ends: &Ends, idle_timeout: Duration) -> Result<u64, PingPongError> {
    let waitset = new_waitset()?;
    let guard = attach(&waitset, ends)?;
    let mut echoed = 0;
    loop {
        match ends.receive(true)? {
            Some(STOP) => return Ok(echoed),
            Some(_) => echoed += 1,
            None => {
                if !wait_once(&waitset, &guard, idle_timeout, Side::Pong)? {
                    return Err(PingPongError::Timeout {
                        side: "ponger",
                        phase: "waiting for a ping",
                        waited_ms: idle_timeout.as_millis(),
                    });
                }
            }
        }
    }
}

/// Both ends in one process: the ponger on a second thread with its own node.
pub fn ping_pong_threads(run: &Run, config: &PingConfig) -> Result<PingPongReport, PingPongError> {
    let node = run.node("pinger")?;
    let ends = Ends::open(&node, run, config.payload, Side::Ping)?;
    let (pong_run, payload) = (run.clone(), config.payload);
    let idle = config.connect_timeout.max(config.round_timeout);
    let ponger = std::thread::spawn(move || pong(&pong_run, payload, idle).map_err(|e| e.to_string()));
    let report = ping_with(&ends, config);
    let pong_result = ponger.join().map_err(|_| PingPongError::PongThread { reason: "it panicked".into() })?;
    let report = report?;
    pong_result.map_err(|reason| PingPongError::PongThread { reason })?;
    Ok(report)
}

/// Time of the memset + memcpy of `len` bytes that an image round trip
/// contains, without any transport (µs per round).
pub fn copy_baseline_us(len: usize, rounds: usize) -> Vec<f64> {
    let (mut a, mut b) = (vec![0u8; len], vec![0u8; len]);
    (0..rounds)
        .map(|i| {
            let start = Instant::now();
            a.fill(i as u8);
            b.copy_from_slice(std::hint::black_box(&a));
            std::hint::black_box(&b);
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect()
}
