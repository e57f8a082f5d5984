//! Test helpers: a run that tears itself down, and a timeout guard.

use std::sync::mpsc;
use std::time::Duration;

use messages::{Run, RunName};

/// A run with a unique name, torn down when dropped (also when the test
/// panics). Declare it before the nodes so it is dropped after them.
pub struct TestRun(pub Run);

impl TestRun {
    pub fn new(tag: &str) -> Self {
        Self(Run::new(RunName::unique(tag).expect("valid tag")).expect("run config"))
    }
}

impl std::ops::Deref for TestRun {
    type Target = Run;
    fn deref(&self) -> &Run {
        &self.0
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        if let Err(e) = self.0.teardown() {
            eprintln!("teardown of test run {}: {e}", self.0.name().as_str());
        }
    }
}

/// Runs `body` on its own thread and fails the test if it takes longer than
/// `limit` (a hang guard, not a speed assertion: limits are generous).
pub fn with_timeout<T: Send + 'static>(limit: Duration, body: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(body());
    });
    match rx.recv_timeout(limit) {
        Ok(value) => {
            let _ = handle.join();
            value
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => panic!("test body ended without a result"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("test did not finish within {limit:?}: hung?"),
    }
}

pub const LIMIT: Duration = Duration::from_secs(60);
