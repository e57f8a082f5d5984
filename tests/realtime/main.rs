//! The tests that run the real-time process set (four stage processes over
//! iceoryx2, the supervisor), one test binary. Each test holds
//! `common::realtime::SERIAL` for its whole body: runs in parallel would
//! only starve each other on a small machine and make their bounds lie.
//! One robot's or one subject's tests: `cargo test --release --test
//! realtime restarts::`.

#[path = "../common/mod.rs"]
mod common;

mod delta;
mod faults;
mod fivebar;
mod gough;
mod mepam;
mod restarts;
mod rogue;
mod scheduling;
mod soak;
