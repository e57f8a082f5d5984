//! The five-bar's stage values on the wire: `messages`' fixed-capacity
//! samples (2 of 6 joints, 2 of 6 legs, no true pose: its joints fix the end
//! effector), every check of their decoders applied, plus its own: it never
//! sends a pose, only the end-effector point when both legs are measured.

use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector2;

use super::stage::{EdgeObservation, JointCommand, LegLines, PlantState, FIVEBAR_LEGS};

pub fn encode_state(s: &PlantState, sequence: u64) -> StateSample {
    StateSample::from_joints(s.stamp_ns, sequence, s.q.as_slice(), s.qdot.as_slice(), None)
}

pub fn decode_state(w: &StateSample) -> Result<PlantState, DecodeError> {
    let (q, qdot, _) = w.decode_joints::<FIVEBAR_LEGS>(false)?;
    Ok(PlantState { stamp_ns: w.stamp_ns, q: Vector2::from(q), qdot: Vector2::from(qdot) })
}

pub fn encode_edges(obs: &EdgeObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
    EdgesSample::from_legs(obs.state_stamp_ns, &obs.legs, sequence, start_ns, end_ns)
}

pub fn decode_edges(w: &EdgesSample) -> Result<EdgeObservation, DecodeError> {
    Ok(EdgeObservation { state_stamp_ns: w.state_stamp_ns, legs: w.decode_legs::<FIVEBAR_LEGS>()? })
}

pub fn encode_lines(lines: &LegLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
    let end_effector = lines.end_effector_b.map(Into::into);
    LinesSample::from_legs(lines.state_stamp_ns, sequence, (start_ns, end_ns), &lines.legs, end_effector, None)
}

pub fn decode_lines(w: &LinesSample) -> Result<LegLines, DecodeError> {
    let legs = w.decode_legs::<FIVEBAR_LEGS>()?;
    let end_effector_b = w.decode_end_effector()?;
    if w.decode_pose()?.is_some() {
        return Err(DecodeError::WrongCount { field: "lines.has_pose", expected: 0, found: 1 });
    }
    Ok(LegLines { state_stamp_ns: w.state_stamp_ns, legs, end_effector_b })
}

pub fn encode_command(c: &JointCommand, sequence: u64, issued_ns: u64) -> CommandSample {
    CommandSample::from_joints(c.state_stamp_ns, sequence, issued_ns, c.qdot.as_slice())
}

pub fn decode_command(w: &CommandSample) -> Result<JointCommand, DecodeError> {
    Ok(JointCommand { state_stamp_ns: w.state_stamp_ns, qdot: Vector2::from(w.decode_joints::<FIVEBAR_LEGS>()?) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::stage::{LegEdges, LegEstimate};
    use kinematics::Line;
    use nalgebra::Vector3;

    #[test]
    fn state_and_command_survive_encoding_and_are_checked() {
        let s = PlantState { stamp_ns: 7, q: Vector2::new(0.1, -0.2), qdot: Vector2::new(1.0, 2.0) };
        let w = encode_state(&s, 3);
        assert_eq!((decode_state(&w), w.sequence), (Ok(s), 3));
        let mut with_pose = w;
        with_pose.has_true_pose = 1;
        assert!(matches!(decode_state(&with_pose), Err(DecodeError::WrongCount { field: "state.has_true_pose", .. })));
        let c = JointCommand { state_stamp_ns: 7, qdot: Vector2::new(-0.5, 0.25) };
        let w = encode_command(&c, 4, 9);
        assert_eq!((decode_command(&w), w.issued_ns), (Ok(c), 9));
        let mut three = w;
        three.joints = 3;
        assert!(matches!(decode_command(&three), Err(DecodeError::WrongCount { expected: 2, found: 3, .. })));
    }

    #[test]
    fn edges_survive_encoding_with_a_missing_leg() {
        let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
        let leg = LegEdges { edges_px: [e(0.3, -100.0), e(0.31, -120.0)], residual_px: 0.2, points: 40 };
        let obs = EdgeObservation { state_stamp_ns: 5, legs: [Some(leg), None] };
        let w = encode_edges(&obs, 2, 10, 20);
        assert_eq!(decode_edges(&w), Ok(obs));
        assert_eq!((w.observe_start_ns, w.observe_end_ns), (10, 20));
    }

    #[test]
    fn lines_survive_encoding_and_a_pose_is_refused() {
        let line = |x: f64| Line::through_points(&Vector3::new(x, 0.0, 1.0), &Vector3::new(x, 1.0, 1.0)).unwrap();
        let est = |x: f64| LegEstimate { line_c: line(x), valid: true, residual_px: 0.25, points: 40 };
        let lines = LegLines {
            state_stamp_ns: 5,
            legs: [est(0.0), est(0.1)],
            end_effector_b: Some(Vector3::new(0.0, 0.2, 0.0)),
        };
        let w = encode_lines(&lines, 1, 10, 20);
        assert_eq!(decode_lines(&w), Ok(lines));
        let mut with_pose = w;
        with_pose.has_pose = 1;
        assert!(matches!(decode_lines(&with_pose), Err(DecodeError::WrongCount { field: "lines.has_pose", .. })));
    }
}
