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

/// What `/proc/<pid>/stat` says of a process beyond "it exists".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    Running,
    /// Stopped (SIGSTOP, SIGTSTP or a tracer's stop): it does nothing until continued.
    Stopped,
    /// Exiting or a zombie: killed or crashed, its teardown under way
    /// (the kernel unmaps its memory before `waitpid` reports it, which
    /// for a renderer takes milliseconds).
    Exiting,
}

/// The condition of process `pid`; `None` when it is gone (reaped) or its
/// `/proc/<pid>/stat` cannot be read.
///
/// Called for every child on each supervisor tick, so it allocates
/// nothing: the path and the line live on the stack (a `stat` line is a few
/// hundred bytes).
pub fn condition(pid: u32) -> Option<Condition> {
    use std::io::{Read, Write};
    use std::os::unix::ffi::OsStrExt;
    let mut path = [0u8; 32];
    let len = {
        let mut w = &mut path[..];
        write!(w, "/proc/{pid}/stat").ok()?;
        32 - w.len()
    };
    let mut file = std::fs::File::open(std::ffi::OsStr::from_bytes(&path[..len])).ok()?;
    let mut line = [0u8; 1024];
    let mut filled = 0;
    while filled < line.len() {
        match file.read(&mut line[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return None,
        }
    }
    // the name may hold any bytes; what follows its closing parenthesis is ASCII
    let after_name = line[..filled].iter().rposition(|&b| b == b')')?;
    condition_in_stat(std::str::from_utf8(&line[after_name..filled]).ok()?)
}

/// The kernel's `PF_EXITING` task flag.
const PF_EXITING: u64 = 0x4;

/// The state (field 3) and flags (field 9) of a `/proc/<pid>/stat` line,
/// read after the command's parenthesised name (which may itself hold
/// spaces and parentheses).
fn condition_in_stat(stat: &str) -> Option<Condition> {
    let mut fields = stat[stat.rfind(')')? + 1..].split_whitespace();
    let state = fields.next()?;
    let flags: u64 = fields.nth(5)?.parse().ok()?;
    Some(match state {
        "Z" | "X" | "x" => Condition::Exiting,
        _ if flags & PF_EXITING != 0 => Condition::Exiting,
        "T" | "t" => Condition::Stopped,
        _ => Condition::Running,
    })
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

    /// The pid of the process that started this one.
    pub fn pid(&self) -> u32 {
        self.parent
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

#[cfg(test)]
mod stat_tests {
    use super::*;

    #[test]
    fn the_state_and_flags_are_read_after_the_name_whatever_the_name_holds() {
        let line = |name: &str, state: &str, flags: u64| format!("42 ({name}) {state} 1 42 42 0 -1 {flags} 9 0");
        assert_eq!(condition_in_stat(&line("legservo-plant", "S", 0x40_0000)), Some(Condition::Running));
        assert_eq!(condition_in_stat(&line("a) T (b", "T", 0)), Some(Condition::Stopped));
        assert_eq!(condition_in_stat(&line("x", "t", 0)), Some(Condition::Stopped));
        assert_eq!(condition_in_stat(&line("x", "R", 0x40_0044)), Some(Condition::Exiting));
        assert_eq!(condition_in_stat(&line("x", "Z", 0)), Some(Condition::Exiting));
        assert_eq!(condition_in_stat("garbage"), None);
        assert_eq!(condition_in_stat("42 (x) S 1"), None);
    }

    #[test]
    fn this_process_runs_and_a_child_is_seen_stopped_then_exiting() {
        assert_eq!(condition(std::process::id()), Some(Condition::Running));
        let mut child = std::process::Command::new("sleep").arg("30").spawn().expect("sleep starts");
        let seen = |want: Condition| {
            (0..200).any(|_| {
                let now = condition(child.id()) == Some(want);
                if !now {
                    std::thread::sleep(Duration::from_millis(5));
                }
                now
            })
        };
        send_signal(child.id(), Kill::Stop).expect("SIGSTOP");
        assert!(seen(Condition::Stopped), "a SIGSTOPped child reads as stopped");
        send_signal(child.id(), Kill::Kill).expect("SIGKILL");
        assert!(seen(Condition::Exiting), "a killed child not yet reaped reads as exiting");
        let _ = child.wait();
        assert_eq!(condition(child.id()), None, "a reaped child is gone");
    }
}
