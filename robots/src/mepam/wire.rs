//! MEPaM's stage values on the wire: `messages`' fixed-capacity samples
//! (6 joints, 3 of 6 legs, the six-number pose), every check of their
//! decoders applied, plus MEPaM's own: a valid estimate has every rod
//! valid, its pose and the pose's position as the end effector.

use kinematics::stage::LegEstimate;
use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector6;

use super::model::{Pose, ARMS};
use super::stage::{MepamJointCommand, MepamLines, MepamObservation, MepamPlantState, MepamTrueState};

pub fn encode_state(s: &MepamTrueState, sequence: u64) -> StateSample {
    let pose = s.true_pose.to_vector();
    StateSample::from_joints(
        s.state.stamp_ns,
        sequence,
        s.state.q.as_slice(),
        s.state.qdot.as_slice(),
        Some(pose.as_slice()),
    )
}

pub fn decode_state(w: &StateSample) -> Result<MepamTrueState, DecodeError> {
    let (q, qdot, pose) = w.decode_joints::<6>(true)?;
    let pose = pose.ok_or(DecodeError::WrongCount { field: "state.has_true_pose", expected: 1, found: 0 })?;
    Ok(MepamTrueState {
        state: MepamPlantState { stamp_ns: w.stamp_ns, q: Vector6::from(q), qdot: Vector6::from(qdot) },
        true_pose: Pose::from_vector(&Vector6::from(pose)),
    })
}

pub fn encode_edges(obs: &MepamObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
    EdgesSample::from_legs(obs.state_stamp_ns, &obs.rods, sequence, start_ns, end_ns)
}

pub fn decode_edges(w: &EdgesSample) -> Result<MepamObservation, DecodeError> {
    Ok(MepamObservation { state_stamp_ns: w.state_stamp_ns, rods: w.decode_legs::<ARMS>()? })
}

/// The three rods' lines, valid (with the end effector and the pose) when
/// the estimate succeeded, else the prediction.
pub fn encode_lines(lines: &MepamLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
    let valid = lines.pose.is_some();
    let legs = lines.lines_c.map(|line_c| LegEstimate { line_c, valid, residual_px: lines.residual_px, points: 0 });
    let end_effector = lines.pose.map(|p| p.position_m.into());
    let pose = lines.pose.map(|p| p.to_vector().into());
    LinesSample::from_legs(lines.state_stamp_ns, sequence, (start_ns, end_ns), &legs, end_effector, pose)
}

pub fn decode_lines(w: &LinesSample) -> Result<MepamLines, DecodeError> {
    let legs = w.decode_legs::<ARMS>()?;
    let end_effector = w.decode_end_effector()?;
    let pose = w.decode_pose()?.map(|p| Pose::from_vector(&Vector6::from(p)));
    let valid = pose.is_some();
    let consistent = legs.iter().all(|l| l.valid == valid)
        && end_effector.is_some() == valid
        && pose.is_none_or(|p| end_effector.is_some_and(|e| e == p.position_m));
    if !consistent {
        return Err(DecodeError::WrongCount { field: "lines.legs.valid", expected: ARMS, found: w.leg_count });
    }
    Ok(MepamLines {
        state_stamp_ns: w.state_stamp_ns,
        lines_c: legs.map(|l| l.line_c),
        pose,
        residual_px: legs[0].residual_px,
    })
}

pub fn encode_command(c: &MepamJointCommand, sequence: u64, issued_ns: u64) -> CommandSample {
    CommandSample::from_joints(c.state_stamp_ns, sequence, issued_ns, c.qdot.as_slice())
}

pub fn decode_command(w: &CommandSample) -> Result<MepamJointCommand, DecodeError> {
    Ok(MepamJointCommand { state_stamp_ns: w.state_stamp_ns, qdot: Vector6::from(w.decode_joints::<6>()?) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fivebar::stage::EdgeObservation;
    use kinematics::stage::LegEdges;
    use kinematics::Line;
    use nalgebra::Vector3;

    #[test]
    fn mepam_state_and_command_survive_encoding_and_are_checked() {
        let state = MepamPlantState {
            stamp_ns: 9,
            q: Vector6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6),
            qdot: Vector6::new(-1.0, 1.0, 0.0, 2.0, 0.0, 0.5),
        };
        let truth = MepamTrueState { state, true_pose: Pose::new(0.01, -0.02, 0.18, -0.7, 0.01, 0.02) };
        let s = encode_state(&truth, 4);
        let back = decode_state(&s).unwrap();
        assert_eq!(back.state, truth.state);
        assert!((back.true_pose.to_vector() - truth.true_pose.to_vector()).norm() < 1e-15);
        assert!(crate::fivebar::wire::decode_state(&s).is_err(), "a MEPaM state is not a five-bar one");
        let mut bad = s;
        bad.true_pose[3] = f64::NAN;
        assert!(decode_state(&bad).is_err());
        let mut no_pose = s;
        no_pose.has_true_pose = 0;
        assert!(decode_state(&no_pose).is_err());
        let c = MepamJointCommand { state_stamp_ns: 9, qdot: state.qdot };
        assert_eq!(decode_command(&encode_command(&c, 1, 10)), Ok(c));
        assert!(crate::fivebar::wire::decode_command(&encode_command(&c, 1, 10)).is_err());
    }

    #[test]
    fn mepam_rod_edges_survive_encoding_and_counts_are_checked() {
        let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
        let leg = Some(LegEdges { edges_px: [e(0.3, -100.0), e(0.31, -120.0)], residual_px: 0.0, points: 0 });
        let m = MepamObservation { state_stamp_ns: 5, rods: [leg, None, leg] };
        let s = encode_edges(&m, 2, 10, 20);
        assert_eq!(decode_edges(&s), Ok(m));
        assert!(crate::fivebar::wire::decode_edges(&s).is_err(), "three rods are not two legs");
        let five =
            crate::fivebar::wire::encode_edges(&EdgeObservation { state_stamp_ns: 5, legs: [leg, None] }, 1, 10, 20);
        assert!(matches!(decode_edges(&five), Err(DecodeError::WrongCount { expected: 3, .. })));
    }

    #[test]
    fn mepam_lines_survive_encoding_and_are_checked() {
        let line = |x: f64| Line::through_points(&Vector3::new(x, 0.0, 1.0), &Vector3::new(x, 1.0, 1.0)).unwrap();
        let pose = Pose::new(0.01, -0.02, 0.2, -0.7, 0.01, 0.3);
        let m = MepamLines {
            state_stamp_ns: 5,
            lines_c: [line(0.0), line(0.1), line(0.2)],
            pose: Some(pose),
            residual_px: 0.0,
        };
        let s = encode_lines(&m, 1, 10, 20);
        let back = decode_lines(&s).unwrap();
        assert_eq!((back.lines_c, back.residual_px), (m.lines_c, m.residual_px));
        assert!((back.pose.unwrap().to_vector() - pose.to_vector()).norm() < 1e-15);
        assert!(crate::fivebar::wire::decode_lines(&s).is_err(), "MEPaM lines are not five-bar lines");
        let failed = MepamLines { pose: None, residual_px: f64::NAN, ..m };
        let decoded = decode_lines(&encode_lines(&failed, 2, 10, 20)).unwrap();
        assert_eq!((decoded.pose, decoded.lines_c), (None, m.lines_c));
        let mut bad = s;
        bad.pose[4] = f64::NAN;
        assert!(decode_lines(&bad).is_err());
        let mut bad = s;
        bad.legs[2].valid = 0;
        assert!(decode_lines(&bad).is_err(), "a valid pose needs every rod");
    }
}
