//! legservo's real-time process set: one thin binary per stage
//! (`legservo-plant`, `legservo-camera`, `legservo-estimator`,
//! `legservo-controller`, in `src/bin/`) that wraps its library stage, and
//! the supervisor's side of the shared memory (the [`recorder`]).
//!
//! Why a crate of its own: the stage libraries (`plant`, `camera`,
//! `estimator`, `controller`) must stay free of iceoryx2, and the four
//! processes share their start-up, heartbeat and construction code; the root
//! crate's supervisor reaches the shared memory only through this crate and
//! `messages`.
//!
//! - [`stage`]: command line (the run's scenario file and name), start-up
//!   (the robot the scenario names, resolved once through `robots::registry`;
//!   each stage's loop is generic over `R: Robot` from there), heartbeat,
//!   WaitSet wait, exit codes of a stage process.
//! - [`recorder`]: the supervisor's passive subscriber (and its heartbeat that lets the plant move).
//! - [`os`]: the shared `CLOCK_MONOTONIC` clock and signals.
//!
//! The loop, per process (each sleeps in a `WaitSet`, none polls):
//! - plant: a 1 kHz [`stage::Ticker`]; integrates the newest command over the elapsed
//!   time and publishes its state (with the true pose where the joints do not fix it,
//!   which only the simulated camera and the recorder read). Watchdogs: a command older than
//!   `--command-timeout-ms` (by its issue stamp) means zero velocity, and
//!   the plant moves only while the supervisor's heartbeat is fresh.
//! - camera: woken by each new state; at most one measurement per control
//!   period: exact edges (`ideal`, `thesis-rounding`, edges topic) or a
//!   rendered frame written straight into the shared-memory loan (frame
//!   topic). The newest state wins: states that arrive while it renders are
//!   skipped.
//! - estimator: woken by each frame or edge set; publishes the leg lines and
//!   the pose they give (none when the estimate failed).
//! - controller: a 1 kHz [`stage::Ticker`], 300 µs after the plant's ticks;
//!   the law on the newest lines and the newest state; zero velocity when
//!   either is older than its limit or the law has no answer.
//!
//! Every process publishes a heartbeat (work cycles, work time, missed
//! deadlines, rejected samples). Received samples are untrusted: they are
//! decoded with checks, and a sample that fails them, or whose sequence does
//! not advance, or whose stamps lie in the future, is counted and dropped.
//! Per sample the stage code allocates nothing (iceoryx2's own WaitSet wait
//! allocates a small vector when an attachment fires).
//!
//! This crate knows the `Robot` trait and iceoryx2; it names no robot, and
//! knows nothing of summaries, figures or experiments.

pub mod os;
pub mod recorder;
pub mod stage;

/// A hash of the sources the stage binaries are built from (`build.rs`):
/// every stage sends it in its heartbeat, and the supervisor, which links
/// this crate too, refuses a stage whose heartbeat carries another (a stale
/// binary, left by a build of the supervisor alone).
pub const SOURCE_ID: u64 = hex_u64(env!("LEGSERVO_SOURCE_ID"));

const fn hex_u64(s: &str) -> u64 {
    let b = s.as_bytes();
    let (mut v, mut i) = (0u64, 0);
    while i < b.len() {
        let d = match b[i] {
            c @ b'0'..=b'9' => c - b'0',
            c @ b'a'..=b'f' => c - b'a' + 10,
            _ => panic!("LEGSERVO_SOURCE_ID is not lower-case hex"),
        };
        v = v << 4 | d as u64;
        i += 1;
    }
    v
}
