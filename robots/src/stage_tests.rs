//! The generic codecs, checked once for the sizes of the three robots: the
//! five-bar (`Sizes<2, 2>`, id 1, [`Monitor::Point`]), the MEPaM
//! (`Sizes<6, 3>`, id 2, a true pose, [`Monitor::Pose`]) and the Delta
//! (`Sizes<3, 3>`, id 3, [`Monitor::PointWhenValid`]).

use kinematics::Line;

use super::*;

/// What a decoder is told of a robot besides its sizes.
#[derive(Debug, Clone, Copy)]
struct Robot {
    id: u32,
    monitor: Monitor,
    true_pose: bool,
}

const FIVE_BAR: Robot = Robot { id: 1, monitor: Monitor::Point, true_pose: false };
const MEPAM: Robot = Robot { id: 2, monitor: Monitor::Pose, true_pose: true };
const DELTA: Robot = Robot { id: 3, monitor: Monitor::PointWhenValid, true_pose: false };

type FiveBarSizes = Sizes<2, 2>;
type MepamSizes = Sizes<6, 3>;
type DeltaSizes = Sizes<3, 3>;

/// Runs a check generic over `<J, L>` for the three robots.
macro_rules! each_robot {
    ($check:ident) => {
        $check::<2, 2>(FIVE_BAR);
        $check::<6, 3>(MEPAM);
        $check::<3, 3>(DELTA);
    };
}

const POSE: [f64; 6] = [0.01, -0.02, 0.18, -0.7, 0.01, 0.02];

fn state<const J: usize>(true_pose: Option<[f64; 6]>) -> JointState<J> {
    let q = SVector::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
    let qdot = SVector::from_fn(|i, _| 1.0 - 0.75 * i as f64);
    JointState { stamp_ns: 7, q, qdot, true_pose }
}

fn command<const J: usize>() -> JointCommand<J> {
    JointCommand { state_stamp_ns: 8, qdot: SVector::from_fn(|i, _| 0.25 - 0.5 * i as f64) }
}

/// Every leg in view but the second.
fn edges<const L: usize>() -> Edges<L> {
    let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
    let leg = |k: usize| {
        let a = 0.3 + 0.2 * k as f64;
        LegEdges { edges_px: [e(a, -100.0), e(a + 0.01, -120.0)], residual_px: 0.1 * k as f64, points: 30 }
    };
    Edges { state_stamp_ns: 5, legs: std::array::from_fn(|k| (k != 1).then(|| leg(k))) }
}

/// Lines as robot `r` sends them, every leg valid or the last one lost,
/// with the point and pose its rule asks for.
fn lines<const L: usize>(r: Robot, valid: bool) -> Lines<L> {
    let leg = |k: usize| {
        let x = 0.1 * k as f64;
        let line_c = Line::through_points(&Vector3::new(x, 0.0, 1.0), &Vector3::new(x, 1.0, 1.2)).unwrap();
        if valid || k + 1 < L {
            LegEstimate { line_c, valid: true, residual_px: 0.25 + x, points: 40 }
        } else {
            LegEstimate { line_c, valid: false, residual_px: f64::NAN, points: 3 }
        }
    };
    let pose = (r.monitor == Monitor::Pose && valid).then_some(POSE);
    let point = pose.map_or(Vector3::new(0.01, -0.02, -0.6), |p| Vector3::new(p[0], p[1], p[2]));
    Lines { state_stamp_ns: 6, legs: std::array::from_fn(leg), point_b: valid.then_some(point), pose }
}

fn round_trips<const J: usize, const L: usize>(r: Robot) {
    for true_pose in [None, Some(POSE)] {
        let s = state::<J>(true_pose);
        let w = Sizes::<J, L>::encode_state(&s, 3, r.id);
        assert_eq!((w.sequence, w.robot), (3, r.id));
        assert_eq!(Sizes::<J, L>::decode_state(&w, r.id, true_pose.is_some()), Ok(s));
    }
    let e = edges::<L>();
    let w = Sizes::<J, L>::encode_edges(&e, 2, 10, 20, r.id);
    assert_eq!((w.sequence, w.observe_start_ns, w.observe_end_ns, w.robot), (2, 10, 20, r.id));
    assert_eq!(Sizes::<J, L>::decode_edges(&w, r.id), Ok(e));
    for valid in [true, false] {
        let l = lines::<L>(r, valid);
        let w = Sizes::<J, L>::encode_lines(&l, 1, 11, 21, r.id);
        assert_eq!((w.sequence, w.estimate_start_ns, w.estimate_end_ns, w.robot), (1, 11, 21, r.id));
        let back = Sizes::<J, L>::decode_lines(&w, r.id, r.monitor);
        if valid {
            assert_eq!(back, Ok(l));
        } else {
            // a lost leg's residual is NaN on both sides, which `==` never
            // equates: the debug text compares every number, NaN included
            assert_eq!(format!("{back:?}"), format!("{:?}", Ok::<_, DecodeError>(l)));
        }
    }
    let c = command::<J>();
    let w = Sizes::<J, L>::encode_command(&c, 4, 9, r.id);
    assert_eq!((w.sequence, w.issued_ns, w.robot), (4, 9, r.id));
    assert_eq!(Sizes::<J, L>::decode_command(&w, r.id), Ok(c));
}

#[test]
fn every_value_survives_encoding_bit_for_bit() {
    each_robot!(round_trips);
}

fn reads<const J: usize, const L: usize>(r: Robot) {
    type V<const J: usize, const L: usize> = Sizes<J, L>;
    assert_eq!((V::<J, L>::JOINTS, V::<J, L>::LEGS), (J, L));
    let s = state::<J>(Some(POSE));
    assert_eq!(
        (V::<J, L>::state_stamp_ns(&s), V::<J, L>::q(&s), V::<J, L>::qdot(&s)),
        (7, s.q.as_slice(), s.qdot.as_slice())
    );
    assert_eq!(V::<J, L>::true_pose(&s), Some(POSE));
    assert_eq!(V::<J, L>::edges_stamp_ns(&edges::<L>()), 5);
    let (valid, lost) = (lines::<L>(r, true), lines::<L>(r, false));
    assert_eq!(
        (V::<J, L>::lines_stamp_ns(&valid), V::<J, L>::lines_valid(&valid), V::<J, L>::lines_valid(&lost)),
        (6, true, false)
    );
    assert_eq!((V::<J, L>::point_b(&valid), V::<J, L>::pose(&valid)), (valid.point_b, valid.pose));
    let c = command::<J>();
    assert_eq!((V::<J, L>::command_stamp_ns(&c), V::<J, L>::command_qdot(&c)), (8, c.qdot.as_slice()));
    assert_eq!(V::<J, L>::zero_command(4), JointCommand::zero(4));
}

#[test]
fn the_vocabulary_reads_the_values() {
    each_robot!(reads);
}

fn wrong_robot<const J: usize, const L: usize>(r: Robot) {
    let other = r.id % 3 + 1;
    let refused = |topic| Some(DecodeError::WrongRobot { topic, expected: other, found: r.id });
    let s = Sizes::<J, L>::encode_state(&state::<J>(r.true_pose.then_some(POSE)), 0, r.id);
    assert_eq!(Sizes::<J, L>::decode_state(&s, other, r.true_pose).err(), refused("state"));
    let e = Sizes::<J, L>::encode_edges(&edges::<L>(), 0, 10, 20, r.id);
    assert_eq!(Sizes::<J, L>::decode_edges(&e, other).err(), refused("edges"));
    let l = Sizes::<J, L>::encode_lines(&lines::<L>(r, true), 0, 10, 20, r.id);
    assert_eq!(Sizes::<J, L>::decode_lines(&l, other, r.monitor).err(), refused("lines"));
    let c = Sizes::<J, L>::encode_command(&command::<J>(), 0, 10, r.id);
    assert_eq!(Sizes::<J, L>::decode_command(&c, other).err(), refused("command"));
}

#[test]
fn a_sample_of_another_robot_is_refused_on_every_topic() {
    each_robot!(wrong_robot);
}

#[test]
fn counts_must_match_the_sizes() {
    let count = |field, expected, found| Some(DecodeError::WrongCount { field, expected, found });
    let two = FiveBarSizes::encode_state(&state::<2>(None), 0, 1);
    assert_eq!(DeltaSizes::decode_state(&two, 1, false).err(), count("state.joints", 3, 2));
    let three = DeltaSizes::encode_state(&state::<3>(None), 0, 1);
    assert_eq!(FiveBarSizes::decode_state(&three, 1, false).err(), count("state.joints", 2, 3));
    let six = MepamSizes::encode_state(&state::<6>(Some(POSE)), 0, 1);
    assert_eq!(FiveBarSizes::decode_state(&six, 1, true).err(), count("state.joints", 2, 6));
    assert_eq!(DeltaSizes::decode_state(&six, 1, true).err(), count("state.joints", 3, 6));

    let two = FiveBarSizes::encode_command(&command::<2>(), 0, 0, 1);
    assert_eq!(DeltaSizes::decode_command(&two, 1).err(), count("command.joints", 3, 2));
    let three = DeltaSizes::encode_command(&command::<3>(), 0, 0, 1);
    assert_eq!(FiveBarSizes::decode_command(&three, 1).err(), count("command.joints", 2, 3));
    let six = MepamSizes::encode_command(&command::<6>(), 0, 0, 1);
    assert_eq!(FiveBarSizes::decode_command(&six, 1).err(), count("command.joints", 2, 6));

    let two = FiveBarSizes::encode_edges(&edges::<2>(), 0, 10, 20, 1);
    assert_eq!(DeltaSizes::decode_edges(&two, 1).err(), count("edges.leg_count", 3, 2));
    let three = DeltaSizes::encode_edges(&edges::<3>(), 0, 10, 20, 1);
    assert_eq!(FiveBarSizes::decode_edges(&three, 1).err(), count("edges.leg_count", 2, 3));

    let two = FiveBarSizes::encode_lines(&lines::<2>(FIVE_BAR, true), 0, 10, 20, 1);
    assert_eq!(DeltaSizes::decode_lines(&two, 1, Monitor::PointWhenValid).err(), count("lines.leg_count", 3, 2));
    let three = DeltaSizes::encode_lines(&lines::<3>(DELTA, true), 0, 10, 20, 1);
    assert_eq!(FiveBarSizes::decode_lines(&three, 1, Monitor::Point).err(), count("lines.leg_count", 2, 3));
}

/// `Err(NonFinite)` of `field[index]` holding NaN.
fn non_finite<T: Debug>(got: Result<T, DecodeError>, field: &str, index: usize) {
    let ok = matches!(&got, Err(DecodeError::NonFinite { field: f, index: i, value }) if *f == field && *i == index && value.is_nan());
    assert!(ok, "NaN in {field}[{index}]: {got:?}");
}

/// `Err(NonFiniteLeg)` of leg `leg`'s `field[index]` holding NaN.
fn non_finite_leg<T: Debug>(got: Result<T, DecodeError>, leg: usize, field: &str, index: usize) {
    let ok = matches!(&got, Err(DecodeError::NonFiniteLeg { leg: l, field: f, index: i, value })
        if *l == leg && *f == field && *i == index && value.is_nan());
    assert!(ok, "NaN in leg {leg} {field}[{index}]: {got:?}");
}

fn nan_refused<const J: usize, const L: usize>(r: Robot) {
    let (nan, id) = (f64::NAN, r.id);
    let good = Sizes::<J, L>::encode_state(&state::<J>(Some(POSE)), 0, id);
    let (mut q, mut qdot, mut pose) = (good, good, good);
    (q.q[J - 1], qdot.qdot[0], pose.true_pose[3]) = (nan, nan, nan);
    non_finite(Sizes::<J, L>::decode_state(&q, id, true), "state.q", J - 1);
    non_finite(Sizes::<J, L>::decode_state(&qdot, id, true), "state.qdot", 0);
    non_finite(Sizes::<J, L>::decode_state(&pose, id, true), "state.true_pose", 3);

    let mut c = Sizes::<J, L>::encode_command(&command::<J>(), 0, 0, id);
    c.qdot[J - 1] = nan;
    non_finite(Sizes::<J, L>::decode_command(&c, id), "command.qdot", J - 1);

    let mut e = Sizes::<J, L>::encode_edges(&edges::<L>(), 0, 10, 20, id);
    e.legs[0].edges_px[1][2] = nan;
    non_finite_leg(Sizes::<J, L>::decode_edges(&e, id), 0, "edges_px[1]", 2);

    let good = Sizes::<J, L>::encode_lines(&lines::<L>(r, true), 0, 10, 20, id);
    let (mut u, mut h, mut point, mut pose) = (good, good, good, good);
    (u.legs[L - 1].u[1], h.legs[0].h[2], point.end_effector_b[2]) = (nan, nan, nan);
    (pose.has_pose, pose.pose) = (1, POSE);
    pose.pose[4] = nan;
    non_finite_leg(Sizes::<J, L>::decode_lines(&u, id, r.monitor), L - 1, "u", 1);
    non_finite_leg(Sizes::<J, L>::decode_lines(&h, id, r.monitor), 0, "h", 2);
    non_finite(Sizes::<J, L>::decode_lines(&point, id, r.monitor), "lines.end_effector_b", 2);
    non_finite(Sizes::<J, L>::decode_lines(&pose, id, r.monitor), "lines.pose", 4);
}

#[test]
fn nan_is_refused_everywhere() {
    each_robot!(nan_refused);
}

fn true_pose_flag<const J: usize, const L: usize>(r: Robot) {
    let flag = |expected, found| Some(DecodeError::WrongCount { field: "state.has_true_pose", expected, found });
    let with = Sizes::<J, L>::encode_state(&state::<J>(Some(POSE)), 0, r.id);
    assert_eq!(Sizes::<J, L>::decode_state(&with, r.id, false).err(), flag(0, 1));
    let without = Sizes::<J, L>::encode_state(&state::<J>(None), 0, r.id);
    assert_eq!(Sizes::<J, L>::decode_state(&without, r.id, true).err(), flag(1, 0));
    let flagged = StateSample { has_true_pose: 1, ..without };
    assert_eq!(Sizes::<J, L>::decode_state(&flagged, r.id, false).err(), flag(0, 1));
}

#[test]
fn the_true_pose_is_there_exactly_when_expected() {
    each_robot!(true_pose_flag);
}

/// What robot `r`'s lines decoder says of `l`.
fn rule<const J: usize, const L: usize>(r: Robot, l: Lines<L>) -> Option<DecodeError> {
    let w = Sizes::<J, L>::encode_lines(&l, 0, 10, 20, r.id);
    Sizes::<J, L>::decode_lines(&w, r.id, r.monitor).err()
}

/// The refusal of a present (`found`) or absent point or pose.
fn flag(field: &'static str, expected: bool, found: bool) -> Option<DecodeError> {
    Some(DecodeError::WrongCount { field, expected: usize::from(expected), found: u32::from(found) })
}

#[test]
fn point_rule_the_point_only_with_every_leg_and_never_a_pose() {
    let (valid, lost) = (lines::<2>(FIVE_BAR, true), lines::<2>(FIVE_BAR, false));
    let says = |l| rule::<2, 2>(FIVE_BAR, l);
    assert_eq!(says(valid), None);
    assert_eq!(says(lost), None);
    assert_eq!(says(Lines { point_b: None, ..valid }), None, "parallel lines meet nowhere");
    assert_eq!(says(Lines { point_b: valid.point_b, ..lost }), flag("lines.has_end_effector", false, true));
    assert_eq!(says(Lines { pose: Some(POSE), ..valid }), flag("lines.has_pose", false, true));
    assert_eq!(says(Lines { pose: Some(POSE), ..lost }), flag("lines.has_pose", false, true));
}

#[test]
fn point_when_valid_rule_the_point_exactly_with_every_leg() {
    let (valid, lost) = (lines::<3>(DELTA, true), lines::<3>(DELTA, false));
    let says = |l| rule::<3, 3>(DELTA, l);
    assert_eq!((says(valid), says(lost)), (None, None));
    assert_eq!(says(Lines { point_b: None, ..valid }), flag("lines.has_end_effector", true, false));
    assert_eq!(says(Lines { point_b: valid.point_b, ..lost }), flag("lines.has_end_effector", false, true));
    assert_eq!(says(Lines { pose: Some(POSE), ..valid }), flag("lines.has_pose", false, true));
}

#[test]
fn pose_rule_the_pose_and_its_position_exactly_with_every_leg() {
    let (valid, lost) = (lines::<3>(MEPAM, true), lines::<3>(MEPAM, false));
    let says = |l| rule::<6, 3>(MEPAM, l);
    assert_eq!((says(valid), says(lost)), (None, None));
    assert_eq!(says(Lines { pose: None, ..valid }), flag("lines.has_pose", true, false));
    assert_eq!(says(Lines { pose: None, point_b: None, ..valid }), flag("lines.has_pose", true, false));
    assert_eq!(says(Lines { pose: Some(POSE), ..lost }), flag("lines.has_pose", false, true), "a pose needs every leg");
    assert_eq!(says(Lines { point_b: valid.point_b, ..lost }), flag("lines.has_end_effector", false, true));
    assert_eq!(says(Lines { point_b: None, ..valid }), flag("lines.has_end_effector", true, false));
    for i in 0..3 {
        let mut point = valid.point_b.unwrap();
        point[i] += 1e-9;
        let got = says(Lines { point_b: Some(point), ..valid });
        let refused = matches!(got, Some(DecodeError::WrongCount { field: "lines.end_effector_b", .. }));
        assert!(refused, "point off the pose's position in {i}: {got:?}");
    }
}

fn time_order<const J: usize, const L: usize>(r: Robot) {
    let order =
        |start_field, end_field| Some(DecodeError::TimeOrder { start_field, start_ns: 20, end_field, end_ns: 10 });
    let e = Sizes::<J, L>::encode_edges(&edges::<L>(), 0, 20, 10, r.id);
    assert_eq!(Sizes::<J, L>::decode_edges(&e, r.id).err(), order("edges.observe_start_ns", "edges.observe_end_ns"));
    let l = Sizes::<J, L>::encode_lines(&lines::<L>(r, true), 0, 20, 10, r.id);
    let got = Sizes::<J, L>::decode_lines(&l, r.id, r.monitor).err();
    assert_eq!(got, order("lines.estimate_start_ns", "lines.estimate_end_ns"));
    let e = Sizes::<J, L>::encode_edges(&edges::<L>(), 0, 15, 15, r.id);
    let l = Sizes::<J, L>::encode_lines(&lines::<L>(r, true), 0, 15, 15, r.id);
    assert!(Sizes::<J, L>::decode_edges(&e, r.id).is_ok() && Sizes::<J, L>::decode_lines(&l, r.id, r.monitor).is_ok());
}

#[test]
fn edges_and_lines_must_not_end_before_they_start() {
    each_robot!(time_order);
}

#[test]
fn constructors_and_all_valid() {
    let (q, qdot) = (SVector::from([0.1, -0.2, 0.3]), SVector::from([1.0, 2.0, -1.0]));
    assert_eq!(JointState::new(7, q, qdot), JointState { stamp_ns: 7, q, qdot, true_pose: None });
    assert_eq!(JointCommand::<6>::zero(5), JointCommand { state_stamp_ns: 5, qdot: SVector::zeros() });
    assert!(lines::<3>(DELTA, true).all_valid());
    assert!(!lines::<3>(DELTA, false).all_valid(), "the last leg lost");
    let mut first_lost = lines::<2>(FIVE_BAR, true);
    first_lost.legs[0].valid = false;
    assert!(!first_lost.all_valid(), "the first leg lost");
}
