//! The few operating-system services the process set needs, through
//! iceoryx2's POSIX layer (no `unsafe` here): the clock every process of a
//! run stamps its samples with, and signals to and from processes.
//!
//! The clock is `CLOCK_MONOTONIC`: one clock for all processes of the
//! machine (unlike `std::time::Instant`, whose values cannot leave a
//! process), so a stamp taken in the plant and one taken in the controller
//! subtract to a latency.

use std::time::Duration;

use iceoryx2_bb_posix::clock::{ClockType, Time};
use iceoryx2_bb_posix::process::{Process, ProcessId};
use iceoryx2_bb_posix::signal::{Signal, SignalHandler};

/// The clock cannot be read (never on Linux; checked once at start-up).
#[derive(Debug, thiserror::Error)]
#[error("CLOCK_MONOTONIC cannot be read: {reason}")]
pub struct ClockError {
    pub reason: String,
}

/// Checks once that the shared clock works; after that [`now_ns`] cannot fail.
pub fn check_clock() -> Result<u64, ClockError> {
    Time::now_with_clock(ClockType::Monotonic)
        .map(|t| duration_ns(t.as_duration()))
        .map_err(|e| ClockError { reason: format!("{e:?}") })
}

/// Now, in ns of `CLOCK_MONOTONIC` (0 if the clock failed, which
/// [`check_clock`] rules out at start-up).
pub fn now_ns() -> u64 {
    Time::now_with_clock(ClockType::Monotonic).map_or(0, |t| duration_ns(t.as_duration()))
}

fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// Which signal to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kill {
    /// SIGTERM: asks the process to stop (a stage's WaitSet returns).
    Terminate,
    /// SIGINT: Ctrl-C.
    Interrupt,
    /// SIGKILL.
    Kill,
    /// SIGSTOP: freezes the process (tests: a hung stage).
    Stop,
    /// SIGCONT.
    Continue,
}

/// Sends `signal` to process `pid`.
pub fn send_signal(pid: u32, signal: Kill) -> Result<(), String> {
    let pid = i32::try_from(pid).map_err(|_| format!("pid {pid} out of range"))?;
    let signal = match signal {
        Kill::Terminate => Signal::Terminate,
        Kill::Interrupt => Signal::Interrupt,
        Kill::Kill => Signal::Kill,
        Kill::Stop => Signal::StopExecution,
        Kill::Continue => Signal::Continue,
    };
    Process::from_pid(ProcessId::new(pid)).send_signal(signal).map_err(|e| format!("{e:?}"))
}

/// Whether SIGTERM or SIGINT has reached this process since it started
/// (iceoryx2's handler, installed with the first node, records them).
pub fn termination_requested() -> bool {
    SignalHandler::termination_requested()
}

/// Notices when the process that started this one is gone (this one is then
/// re-parented): a stage must not outlive its supervisor.
#[derive(Debug, Clone, Copy)]
pub struct ParentWatch {
    parent: u32,
}

impl ParentWatch {
    pub fn new() -> Self {
        Self { parent: std::os::unix::process::parent_id() }
    }

    /// The original parent's pid, while it is still the parent.
    pub fn lost(&self) -> Option<u32> {
        (std::os::unix::process::parent_id() != self.parent).then_some(self.parent)
    }
}

impl Default for ParentWatch {
    fn default() -> Self {
        Self::new()
    }
}

/// A thread started by [`spawn_pinned`]; [`Pinned::join`] returns its result.
pub struct Pinned<T> {
    rx: std::sync::mpsc::Receiver<T>,
    thread: Option<iceoryx2_bb_posix::thread::Thread>,
}

impl<T> Pinned<T> {
    /// Waits for the thread's result (`None` if it panicked).
    pub fn join(mut self) -> Option<T> {
        let value = self.rx.recv().ok();
        drop(self.thread.take()); // joins
        value
    }
}

/// Runs `f` on a new thread, pinned to `cpu` when given (benchmarks: where
/// a wake-up lands decides its cost).
pub fn spawn_pinned<T: Send + 'static>(
    cpu: Option<u32>,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<Pinned<T>, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    let run = move || {
        let _ = tx.send(f());
    };
    let mut builder = iceoryx2_bb_posix::thread::ThreadBuilder::new();
    if let Some(cpu) = cpu {
        builder = builder.affinity(&[cpu as usize]);
    }
    let thread = builder.spawn(run).map_err(|e| format!("cannot start a thread on CPU {cpu:?}: {e:?}"))?;
    Ok(Pinned { rx, thread: Some(thread) })
}
