//! Wire types of the state, command, frame and heartbeat services, and their
//! checked conversions.
//!
//! Layout rules for every sample: `#[repr(C)]`, fields ordered so no implicit
//! padding exists (explicit `reserved` fields instead: padding bytes would be
//! uninitialised shared memory), no `bool` or enum fields (a received byte
//! that is neither 0 nor 1 would be undefined behaviour as `bool`: flags are
//! `u32` and decoded), fixed capacities with a count. The `#[type_name]`
//! carries a layout version: change it whenever the layout changes.
//!
//! Encoding is infallible and takes what the stage type lacks (sequence,
//! stamps) as arguments; decoding (`decode_*`, `TryFrom<&Sample>`) checks
//! everything. Each robot maps its own stage values onto these (`robots`).

use iceoryx2::prelude::*;

use crate::windows::WireWindows;
use crate::{check_count, check_slots, DecodeError, MAX_IMAGE_SIDE, MAX_JOINTS};

/// The plant's state at one tick (service [`Topic::State`](crate::Topic::State)).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.StateSample.v3")]
pub struct StateSample {
    /// Stamp of this state (ns of the run's clock): the origin stamp every
    /// downstream sample carries.
    pub stamp_ns: u64,
    /// Publisher's counter, +1 per sample: gaps are drops.
    pub sequence: u64,
    /// Used entries of `q` and `qdot`.
    pub joints: u32,
    /// 1 when `true_pose` holds the simulated platform's pose (a robot whose
    /// joints do not fix it); 0: all zeros.
    pub has_true_pose: u32,
    /// The robot's id (its registry's `Robot::ID`), checked on decoding.
    pub robot: u32,
    pub reserved: u32,
    /// Actuated joint positions (rad).
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities applied during the last step (rad/s).
    pub qdot: [f64; MAX_JOINTS],
    /// Ground truth of the simulation, for the camera and the recorder only
    /// (where the joints do not fix the platform): `(x, y, z, φ1, φ2, φ3)` (m, rad).
    pub true_pose: [f64; MAX_JOINTS],
}

impl StateSample {
    /// A state of any robot: its joints, and the true pose where the
    /// joints do not fix it (six numbers).
    pub fn from_joints(stamp_ns: u64, sequence: u64, q: &[f64], qdot: &[f64], true_pose: Option<&[f64]>) -> Self {
        Self {
            stamp_ns,
            sequence,
            joints: q.len().min(MAX_JOINTS) as u32,
            has_true_pose: u32::from(true_pose.is_some()),
            robot: 0,
            reserved: 0,
            q: pad(q),
            qdot: pad(qdot),
            true_pose: true_pose.map_or([0.0; MAX_JOINTS], pad),
        }
    }

    /// The joints of an `N`-joint robot and, when `with_pose`, the true pose:
    /// the count, the unused slots and the pose flag checked.
    #[allow(clippy::type_complexity)]
    pub fn decode_joints<const N: usize>(
        &self,
        with_pose: bool,
    ) -> Result<([f64; N], [f64; N], Option<[f64; MAX_JOINTS]>), DecodeError> {
        let s = self;
        let n = check_count("state.joints", s.joints, N)?;
        check_slots("state.q", &s.q, n)?;
        check_slots("state.qdot", &s.qdot, n)?;
        let has = crate::decode_flag("state.has_true_pose", s.has_true_pose)?;
        if has != with_pose {
            return Err(DecodeError::WrongCount {
                field: "state.has_true_pose",
                expected: usize::from(with_pose),
                found: s.has_true_pose,
            });
        }
        check_slots("state.true_pose", &s.true_pose, if with_pose { MAX_JOINTS } else { 0 })?;
        let head = |v: &[f64; MAX_JOINTS]| std::array::from_fn(|i| v[i]);
        Ok((head(&s.q), head(&s.qdot), with_pose.then_some(s.true_pose)))
    }
}

/// The controller's joint velocities (service [`Topic::Command`](crate::Topic::Command)).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.CommandSample.v2")]
pub struct CommandSample {
    /// Stamp of the plant state this command was computed from.
    pub state_stamp_ns: u64,
    pub sequence: u64,
    /// When the controller issued it (ns of the run's clock).
    pub issued_ns: u64,
    pub joints: u32,
    /// The robot's id, checked on decoding.
    pub robot: u32,
    /// Joint velocities to hold until the next command (rad/s).
    pub qdot: [f64; MAX_JOINTS],
}

impl CommandSample {
    /// Joint velocities of any robot.
    pub fn from_joints(state_stamp_ns: u64, sequence: u64, issued_ns: u64, qdot: &[f64]) -> Self {
        Self {
            state_stamp_ns,
            sequence,
            issued_ns,
            joints: qdot.len().min(MAX_JOINTS) as u32,
            robot: 0,
            qdot: pad(qdot),
        }
    }

    /// The joint velocities of an `N`-joint robot, count and unused slots checked.
    pub fn decode_joints<const N: usize>(&self) -> Result<[f64; N], DecodeError> {
        let n = check_count("command.joints", self.joints, N)?;
        check_slots("command.qdot", &self.qdot, n)?;
        Ok(std::array::from_fn(|i| self.qdot[i]))
    }
}

/// User header of a frame (service [`Topic::Frame`](crate::Topic::Frame));
/// the payload is the 8-bit grey image, row-major, `width` bytes a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.FrameHeader.v3")]
pub struct FrameHeader {
    pub sequence: u64,
    /// Stamp of the plant state the frame was rendered from.
    pub state_stamp_ns: u64,
    pub render_start_ns: u64,
    pub render_end_ns: u64,
    pub width: u32,
    pub height: u32,
    /// When the renderer's CPU part ended and its device work was
    /// submitted (between start and end), or 0: a renderer that does not
    /// split its time (the CPU reference).
    pub shade_start_ns: u64,
    /// What drawing it took: the samples shaded, the pixels listed (0 for
    /// a renderer that does not say), and the pixels it holds (its windows'
    /// or every pixel).
    pub samples_shaded: u64,
    pub pixels_listed: u32,
    pub pixels_held: u32,
    /// The windows the frame holds (a whole frame: every pixel); outside
    /// them its pixels are not the scene's.
    pub windows: WireWindows,
}

/// A frame header that has been checked against its payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameInfo {
    pub sequence: u64,
    pub state_stamp_ns: u64,
    pub render_start_ns: u64,
    pub render_end_ns: u64,
    pub width: u32,
    pub height: u32,
    pub shade_start_ns: Option<u64>,
    pub samples_shaded: u64,
    pub pixels_listed: u32,
    pub pixels_held: u32,
    pub windows: WireWindows,
}

impl From<&FrameInfo> for FrameHeader {
    fn from(f: &FrameInfo) -> Self {
        Self {
            sequence: f.sequence,
            state_stamp_ns: f.state_stamp_ns,
            render_start_ns: f.render_start_ns,
            render_end_ns: f.render_end_ns,
            width: f.width,
            height: f.height,
            shade_start_ns: f.shade_start_ns.unwrap_or(0),
            samples_shaded: f.samples_shaded,
            pixels_listed: f.pixels_listed,
            pixels_held: f.pixels_held,
            windows: f.windows,
        }
    }
}

impl FrameHeader {
    /// Checks the header against the received payload length: sides in
    /// `2..=MAX_IMAGE_SIDE`, exactly `width × height` bytes, render end not
    /// before render start.
    pub fn check(&self, payload_len: usize) -> Result<FrameInfo, DecodeError> {
        let side_ok = |s: u32| (2..=MAX_IMAGE_SIDE).contains(&s);
        if !side_ok(self.width) || !side_ok(self.height) || payload_len != self.width as usize * self.height as usize {
            return Err(DecodeError::ImageSize {
                width: self.width,
                height: self.height,
                payload_len,
                max_side: MAX_IMAGE_SIDE,
            });
        }
        let order = |start_field, start_ns: u64, end_field, end_ns: u64| {
            if end_ns < start_ns {
                Err(DecodeError::TimeOrder { start_field, start_ns, end_field, end_ns })
            } else {
                Ok(())
            }
        };
        order("frame.render_start_ns", self.render_start_ns, "frame.render_end_ns", self.render_end_ns)?;
        let shade_start_ns = (self.shade_start_ns != 0).then_some(self.shade_start_ns);
        if let Some(shade) = shade_start_ns {
            order("frame.render_start_ns", self.render_start_ns, "frame.shade_start_ns", shade)?;
            order("frame.shade_start_ns", shade, "frame.render_end_ns", self.render_end_ns)?;
        }
        Ok(FrameInfo {
            sequence: self.sequence,
            state_stamp_ns: self.state_stamp_ns,
            render_start_ns: self.render_start_ns,
            render_end_ns: self.render_end_ns,
            width: self.width,
            height: self.height,
            shade_start_ns,
            samples_shaded: self.samples_shaded,
            pixels_listed: self.pixels_listed,
            pixels_held: self.pixels_held,
            windows: self.windows,
        })
    }
}

/// Which process a heartbeat comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StageId {
    Plant = 1,
    Camera = 2,
    Estimator = 3,
    Controller = 4,
    Supervisor = 5,
}

impl TryFrom<u32> for StageId {
    type Error = DecodeError;

    fn try_from(value: u32) -> Result<Self, DecodeError> {
        Ok(match value {
            1 => Self::Plant,
            2 => Self::Camera,
            3 => Self::Estimator,
            4 => Self::Controller,
            5 => Self::Supervisor,
            _ => return Err(DecodeError::UnknownStage { value }),
        })
    }
}

/// What a stage reports about itself, decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Heartbeat {
    pub stage: StageId,
    pub pid: u32,
    pub sequence: u64,
    /// When it was sent (ns of the run's clock).
    pub stamp_ns: u64,
    /// Work cycles (samples processed) since the stage started.
    pub cycles: u64,
    /// Work time of the last cycle and the largest since the previous heartbeat (ns).
    pub last_work_ns: u64,
    pub max_work_ns: u64,
    /// Deadlines missed and received samples rejected by decoding, since start.
    pub missed_deadlines: u64,
    pub rejected_samples: u64,
    /// Ticks it held the robot still for want of a fresh input, since start
    /// (the controller: lines or state too old; the plant: no fresh command).
    pub held_ticks: u64,
    /// What the sender was built from (a hash of its sources; the
    /// supervisor refuses a stage whose id differs from its own).
    pub source_id: u64,
    /// The supervisor's order to hold the robot still now (a stage sends
    /// `false`): the plant commands zero velocity from its next tick.
    pub hold: bool,
}

/// Heartbeat and timing statistics of one stage (service [`Topic::Heartbeat`](crate::Topic::Heartbeat)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("legservo.HeartbeatSample.v4")]
pub struct HeartbeatSample {
    /// A [`StageId`] as number.
    pub stage: u32,
    pub pid: u32,
    pub sequence: u64,
    pub stamp_ns: u64,
    pub cycles: u64,
    pub last_work_ns: u64,
    pub max_work_ns: u64,
    pub missed_deadlines: u64,
    pub rejected_samples: u64,
    pub held_ticks: u64,
    pub source_id: u64,
    /// 1: hold still now (the supervisor's order); 0 otherwise.
    pub hold: u32,
    /// Always 0.
    pub reserved: u32,
}

impl From<&Heartbeat> for HeartbeatSample {
    fn from(h: &Heartbeat) -> Self {
        Self {
            stage: h.stage as u32,
            pid: h.pid,
            sequence: h.sequence,
            stamp_ns: h.stamp_ns,
            cycles: h.cycles,
            last_work_ns: h.last_work_ns,
            max_work_ns: h.max_work_ns,
            missed_deadlines: h.missed_deadlines,
            rejected_samples: h.rejected_samples,
            held_ticks: h.held_ticks,
            source_id: h.source_id,
            hold: u32::from(h.hold),
            reserved: 0,
        }
    }
}

impl TryFrom<&HeartbeatSample> for Heartbeat {
    type Error = DecodeError;

    fn try_from(s: &HeartbeatSample) -> Result<Self, DecodeError> {
        if s.max_work_ns < s.last_work_ns {
            return Err(DecodeError::TimeOrder {
                start_field: "heartbeat.last_work_ns",
                start_ns: s.last_work_ns,
                end_field: "heartbeat.max_work_ns",
                end_ns: s.max_work_ns,
            });
        }
        if s.hold > 1 {
            return Err(DecodeError::BadFlag { field: "heartbeat.hold", value: s.hold });
        }
        Ok(Self {
            stage: StageId::try_from(s.stage)?,
            pid: s.pid,
            sequence: s.sequence,
            stamp_ns: s.stamp_ns,
            cycles: s.cycles,
            last_work_ns: s.last_work_ns,
            max_work_ns: s.max_work_ns,
            missed_deadlines: s.missed_deadlines,
            rejected_samples: s.rejected_samples,
            held_ticks: s.held_ticks,
            source_id: s.source_id,
            hold: s.hold == 1,
        })
    }
}

// The layouts have no implicit padding: each size is the sum of its fields.
const _: () = assert!(core::mem::size_of::<StateSample>() == 4 * 8 + 3 * MAX_JOINTS * 8);
const _: () = assert!(core::mem::size_of::<CommandSample>() == 4 * 8 + MAX_JOINTS * 8);
const _: () = assert!(core::mem::size_of::<FrameHeader>() == 6 * 8 + 4 * 4 + core::mem::size_of::<WireWindows>());
const _: () = assert!(core::mem::size_of::<HeartbeatSample>() == 2 * 4 + 9 * 8 + 2 * 4);

/// `values` followed by zeros up to [`MAX_JOINTS`] (callers pass at most that many).
fn pad(values: &[f64]) -> [f64; MAX_JOINTS] {
    let mut out = [0.0; MAX_JOINTS];
    for (o, v) in out.iter_mut().zip(values) {
        *o = *v;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> StateSample {
        StateSample::from_joints(7, 3, &[0.1, -0.2], &[1.0, 2.0], None)
    }

    #[test]
    fn state_survives_encoding() {
        let s = state();
        assert_eq!(s.decode_joints::<2>(false), Ok(([0.1, -0.2], [1.0, 2.0], None)));
        let pose = [0.01, -0.02, 0.18, -0.7, 0.01, 0.02];
        let with_pose = StateSample::from_joints(7, 3, &[0.0; 6], &[0.0; 6], Some(&pose));
        assert_eq!(with_pose.decode_joints::<6>(true).map(|d| d.2), Ok(Some(pose)));
    }

    #[test]
    fn nan_joint_is_rejected() {
        let mut s = state();
        s.q[1] = f64::NAN;
        assert!(matches!(s.decode_joints::<2>(false), Err(DecodeError::NonFinite { field: "state.q", index: 1, .. })));
    }

    #[test]
    fn joint_count_must_match_the_stage_type() {
        let mut s = state();
        s.joints = 6;
        assert!(matches!(s.decode_joints::<2>(false), Err(DecodeError::WrongCount { expected: 2, found: 6, .. })));
        assert!(matches!(
            state().decode_joints::<2>(true),
            Err(DecodeError::WrongCount { field: "state.has_true_pose", .. })
        ));
    }

    #[test]
    fn garbage_past_the_count_is_rejected() {
        let mut c = CommandSample::from_joints(1, 0, 2, &[0.0, 0.0]);
        c.qdot[4] = 1e300;
        assert!(matches!(c.decode_joints::<2>(), Err(DecodeError::UnusedSlotNotZero { index: 4, .. })));
    }

    #[test]
    fn frame_header_must_match_its_payload() {
        let h = FrameHeader {
            sequence: 1,
            state_stamp_ns: 2,
            render_start_ns: 3,
            render_end_ns: 4,
            width: 4,
            height: 3,
            shade_start_ns: 0,
            ..FrameHeader::default()
        };
        assert_eq!(h.check(12).map(|f| (f.width, f.height)), Ok((4, 3)));
        assert!(matches!(h.check(11), Err(DecodeError::ImageSize { .. })));
        let huge = FrameHeader { width: u32::MAX, height: u32::MAX, ..h };
        assert!(matches!(huge.check(0), Err(DecodeError::ImageSize { .. })));
        let backwards = FrameHeader { render_end_ns: 2, ..h };
        assert!(matches!(backwards.check(12), Err(DecodeError::TimeOrder { .. })));
        // the split of the render, when there is one, lies inside it
        let wide = FrameHeader { render_end_ns: 10, ..h };
        assert_eq!(wide.check(12).map(|f| f.shade_start_ns), Ok(None));
        let split = FrameHeader { shade_start_ns: 7, ..wide };
        assert_eq!(split.check(12).map(|f| f.shade_start_ns), Ok(Some(7)));
        for outside in [2, 11] {
            let bad = FrameHeader { shade_start_ns: outside, ..wide };
            assert!(matches!(bad.check(12), Err(DecodeError::TimeOrder { .. })), "{outside}");
        }
    }

    #[test]
    fn unknown_stage_is_rejected() {
        let h = Heartbeat {
            stage: StageId::Camera,
            pid: 1,
            sequence: 2,
            stamp_ns: 3,
            cycles: 4,
            last_work_ns: 5,
            max_work_ns: 6,
            missed_deadlines: 0,
            rejected_samples: 0,
            held_ticks: 8,
            source_id: 7,
            hold: false,
        };
        let mut s = HeartbeatSample::from(&h);
        assert_eq!(Heartbeat::try_from(&s), Ok(h));
        s.hold = 1;
        assert_eq!(Heartbeat::try_from(&s), Ok(Heartbeat { hold: true, ..h }));
        s.hold = 2;
        assert_eq!(Heartbeat::try_from(&s), Err(DecodeError::BadFlag { field: "heartbeat.hold", value: 2 }));
        s.hold = 0;
        s.stage = 99;
        assert_eq!(Heartbeat::try_from(&s), Err(DecodeError::UnknownStage { value: 99 }));
    }
}
