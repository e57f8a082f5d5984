//! The shared-memory side of legservo's real-time process set: the
//! `#[repr(C)]` sample types that cross process boundaries through iceoryx2,
//! their checked conversions to and from the stage types of
//! `kinematics::stage`, the one place where every service is built (so every
//! opener uses the same settings), the per-run iceoryx2 configuration with its
//! teardown, and a raw ping-pong latency probe with a percentile histogram.
//!
//! - [`samples`], [`lines`], [`edges`]: the wire types. Each has a stable
//!   `#[type_name]`, fixed capacity ([`MAX_JOINTS`], [`MAX_LEGS`]) with a
//!   count, and explicit padding fields. A received sample is *untrusted*:
//!   decoding (`TryFrom`) rejects NaN and infinities, wrong counts, flags
//!   other than 0/1, non-unit directions, impossible image sizes.
//! - [`run`]: [`Run`]: one run's iceoryx2 `Config` (own `global.prefix`, own
//!   short root under `/tmp`, never a config-file search), its node factory
//!   and [`Run::teardown`].
//! - [`services`]: [`Topic`] and the `open_*` functions that build each
//!   publish-subscribe service with its paired event service, and the
//!   [`Sender`] / [`Receiver`] ports (send + notify, drain + newest sample).
//! - [`pingpong`]: one-hop ping-pong round trips woken by WaitSet, in two
//!   threads or two processes (the `pingpong` binary).
//! - [`wire`]: the samples as bytes ([`Wire`]: each type's name and
//!   layout in words, the schema a recording stores beside the bytes).
//! - [`histogram`]: a fixed-memory latency histogram (p50 … p99.9, max).
//!
//! This crate deliberately knows nothing of robots beyond the stage types'
//! shapes, of scenarios, rendering, estimation or control laws. Only this
//! crate and the process binaries know iceoryx2; the stage crates must not
//! depend on it.

pub mod edges;
pub mod error;
pub mod histogram;
pub mod lines;
pub mod pingpong;
pub mod run;
pub mod samples;
pub mod services;
pub mod windows;
pub mod wire;

pub use edges::{EdgesSample, LegEdgesWire};
pub use error::{DecodeError, PortError, RunError, ServiceError};
pub use histogram::{Histogram, Percentiles};
pub use lines::{LegLineWire, LinesSample};
pub use pingpong::{PingPongPayload, PingPongReport};
pub use run::{clean_stale_runs, stale_runs, Run, RunName, TeardownReport};
pub use samples::{CommandSample, FrameHeader, FrameInfo, Heartbeat, HeartbeatSample, StageId, StateSample};
pub use services::{Channel, Receiver, Sender, Topic};
pub use windows::{WindowsSample, WireWindows};
pub use wire::{from_bytes, to_bytes, Wire};

/// The iceoryx2 service flavour the process set uses (inter-process, not thread-safe ports).
pub type Ipc = iceoryx2::service::ipc::Service;

/// Capacity of the joint arrays of the samples: enough for the six actuated
/// joints of the robots here (a robot uses the first `joints`).
pub const MAX_JOINTS: usize = 6;

/// Capacity of the per-leg array of [`LinesSample`] and [`EdgesSample`]: six legs.
pub const MAX_LEGS: usize = 6;

/// Largest image side accepted from a frame header (px).
pub const MAX_IMAGE_SIDE: u32 = 16_384;

/// The robot id every typed sample carries: set by the robot's encoder,
/// checked by its decoder (a sample of another robot whose counts happen
/// to agree must not pass).
macro_rules! robot_tag {
    ($($t:ty => $topic:literal),* $(,)?) => {$(
        impl $t {
            /// This sample tagged with robot id `id`.
            pub fn with_robot(mut self, id: u32) -> Self {
                self.robot = id;
                self
            }

            /// `Ok` when the sample is of robot `id`.
            pub fn check_robot(&self, id: u32) -> Result<(), DecodeError> {
                if self.robot == id {
                    Ok(())
                } else {
                    Err(DecodeError::WrongRobot { topic: $topic, expected: id, found: self.robot })
                }
            }
        }
    )*};
}

robot_tag!(StateSample => "state", EdgesSample => "edges", LinesSample => "lines", CommandSample => "command");

/// Checks that `values[..count]` are finite and `values[count..]` are zero.
pub(crate) fn check_slots(field: &'static str, values: &[f64], count: usize) -> Result<(), DecodeError> {
    for (index, &value) in values.iter().enumerate() {
        if index < count {
            if !value.is_finite() {
                return Err(DecodeError::NonFinite { field, index, value });
            }
        } else if value != 0.0 {
            return Err(DecodeError::UnusedSlotNotZero { field, index, value });
        }
    }
    Ok(())
}

/// Checks that a `u32` count equals what the receiving stage type holds.
pub(crate) fn check_count(field: &'static str, found: u32, expected: usize) -> Result<usize, DecodeError> {
    if found as usize != expected {
        return Err(DecodeError::WrongCount { field, expected, found });
    }
    Ok(expected)
}

/// Decodes a 0/1 flag; anything else is garbage.
pub(crate) fn decode_flag(field: &'static str, value: u32) -> Result<bool, DecodeError> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(DecodeError::BadFlag { field, value }),
    }
}
