//! The Delta's stage values on the wire: `messages`' fixed-capacity samples
//! (3 of 6 joints, 3 of 6 legs, no true pose: its joints fix the platform in
//! its assembly mode), every check of their decoders applied, plus its own:
//! the platform point is sent exactly when all three forearms are measured,
//! and never a pose.

use messages::{CommandSample, DecodeError, EdgesSample, LinesSample, StateSample};
use nalgebra::Vector3;

use super::model::ARMS;
use super::stage::{DeltaCommand, DeltaLines, DeltaObservation, DeltaState};

pub fn encode_state(s: &DeltaState, sequence: u64) -> StateSample {
    StateSample::from_joints(s.stamp_ns, sequence, s.q.as_slice(), s.qdot.as_slice(), None)
}

pub fn decode_state(w: &StateSample) -> Result<DeltaState, DecodeError> {
    let (q, qdot, _) = w.decode_joints::<ARMS>(false)?;
    Ok(DeltaState { stamp_ns: w.stamp_ns, q: Vector3::from(q), qdot: Vector3::from(qdot) })
}

pub fn encode_edges(obs: &DeltaObservation, sequence: u64, start_ns: u64, end_ns: u64) -> EdgesSample {
    EdgesSample::from_legs(obs.state_stamp_ns, &obs.forearms, sequence, start_ns, end_ns)
}

pub fn decode_edges(w: &EdgesSample) -> Result<DeltaObservation, DecodeError> {
    Ok(DeltaObservation { state_stamp_ns: w.state_stamp_ns, forearms: w.decode_legs::<ARMS>()? })
}

pub fn encode_lines(lines: &DeltaLines, sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
    let platform = lines.platform_b.map(Into::into);
    LinesSample::from_legs(lines.state_stamp_ns, sequence, (start_ns, end_ns), &lines.forearms, platform, None)
}

pub fn decode_lines(w: &LinesSample) -> Result<DeltaLines, DecodeError> {
    let forearms = w.decode_legs::<ARMS>()?;
    let platform_b = w.decode_end_effector()?;
    if w.decode_pose()?.is_some() {
        return Err(DecodeError::WrongCount { field: "lines.has_pose", expected: 0, found: 1 });
    }
    if platform_b.is_some() != forearms.iter().all(|l| l.valid) {
        return Err(DecodeError::WrongCount {
            field: "lines.has_end_effector",
            expected: usize::from(forearms.iter().all(|l| l.valid)),
            found: w.has_end_effector,
        });
    }
    Ok(DeltaLines { state_stamp_ns: w.state_stamp_ns, forearms, platform_b })
}

pub fn encode_command(c: &DeltaCommand, sequence: u64, issued_ns: u64) -> CommandSample {
    CommandSample::from_joints(c.state_stamp_ns, sequence, issued_ns, c.qdot.as_slice())
}

pub fn decode_command(w: &CommandSample) -> Result<DeltaCommand, DecodeError> {
    Ok(DeltaCommand { state_stamp_ns: w.state_stamp_ns, qdot: Vector3::from(w.decode_joints::<ARMS>()?) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::stage::{LegEdges, LegEstimate};
    use kinematics::Line;

    fn lines() -> DeltaLines {
        let line = |x: f64| Line::through_points(&Vector3::new(x, 0.0, 1.0), &Vector3::new(x, 1.0, 1.2)).unwrap();
        let est = |x: f64| LegEstimate { line_c: line(x), valid: true, residual_px: 0.25, points: 40 };
        DeltaLines {
            state_stamp_ns: 5,
            forearms: [est(0.0), est(0.1), est(0.2)],
            platform_b: Some(Vector3::new(0.01, -0.02, -0.6)),
        }
    }

    #[test]
    fn state_and_command_survive_encoding_and_counts_are_checked() {
        let s = DeltaState { stamp_ns: 7, q: Vector3::new(0.1, -0.2, 0.3), qdot: Vector3::new(1.0, 2.0, -1.0) };
        let w = encode_state(&s, 3);
        assert_eq!(decode_state(&w), Ok(s));
        assert!(crate::fivebar::wire::decode_state(&w).is_err(), "three joints are not the five-bar's two");
        let c = DeltaCommand { state_stamp_ns: 7, qdot: Vector3::new(-0.5, 0.25, 0.0) };
        assert_eq!(decode_command(&encode_command(&c, 4, 9)), Ok(c));
        let two = crate::fivebar::wire::encode_command(&crate::fivebar::stage::JointCommand::zero(1), 0, 0);
        assert!(matches!(decode_command(&two), Err(DecodeError::WrongCount { expected: 3, found: 2, .. })));
    }

    #[test]
    fn forearm_edges_survive_encoding_with_a_missing_one() {
        let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
        let leg = Some(LegEdges { edges_px: [e(0.3, -100.0), e(0.31, -120.0)], residual_px: 0.1, points: 30 });
        let obs = DeltaObservation { state_stamp_ns: 5, forearms: [leg, None, leg] };
        assert_eq!(decode_edges(&encode_edges(&obs, 2, 10, 20)), Ok(obs));
    }

    #[test]
    fn lines_survive_encoding_and_the_platform_goes_with_all_three() {
        let l = lines();
        assert_eq!(decode_lines(&encode_lines(&l, 1, 10, 20)), Ok(l));
        let mut one_lost = l;
        one_lost.forearms[2] = LegEstimate { valid: false, residual_px: f64::NAN, points: 0, ..l.forearms[2] };
        assert!(decode_lines(&encode_lines(&one_lost, 1, 10, 20)).is_err(), "a platform point from two forearms");
        one_lost.platform_b = None;
        let back = decode_lines(&encode_lines(&one_lost, 1, 10, 20)).unwrap();
        assert!(!back.forearms[2].valid && back.platform_b.is_none());
        let mut with_pose = encode_lines(&l, 1, 10, 20);
        with_pose.has_pose = 1;
        assert!(decode_lines(&with_pose).is_err());
    }
}
