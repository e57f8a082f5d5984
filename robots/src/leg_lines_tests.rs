//! The estimator on a toy part: two legs of radius 1 cm seen by a camera
//! looking down, exact edges, the point of the lines their first leg's
//! closest point to the camera (only so that the hooks can be seen).

use super::*;
use kinematics::{edges_of_cylinder, Intrinsics};

#[derive(Debug, Clone)]
struct Toy {
    camera: CameraModel,
    /// The stamps `point_b` was asked at and the lines `resume` was given.
    points_at: Vec<u64>,
    resumed: Option<u64>,
}

impl LegModel<2> for Toy {
    fn camera(&self) -> &CameraModel {
        &self.camera
    }

    fn leg_radius_m(&self) -> f64 {
        0.01
    }

    fn detect(
        &self,
        finder: &mut LegFinder<'_, 2>,
        image: &GreyImage<'_>,
        prediction_c: &[Line; 2],
    ) -> [Option<LegEdges>; 2] {
        // leg 1 around its prediction (a blank image: nothing found), leg 2
        // as its exact edges
        let (from_px, to_px) = (Vector2::new(100.0, 100.0), Vector2::new(100.0, 400.0));
        let search = LegSearch { line_c: prediction_c[0], radius_m: 0.01, from_px, to_px };
        let first = finder.leg_edges(0, image, &search, |_, _, _| true);
        [first, exact_edges(&prediction_c[1])]
    }

    fn point_b(&mut self, legs: &[LegEstimate; 2], state_stamp_ns: u64) -> Option<Vector3<f64>> {
        self.points_at.push(state_stamp_ns);
        legs[0].valid.then(|| legs[0].line_c.closest_point_to_origin())
    }

    fn resume(&mut self, lines: &Lines<2>) {
        self.resumed = Some(lines.state_stamp_ns);
    }
}

fn cam() -> CameraModel {
    CameraModel::from_axes(
        Intrinsics::centred(640, 480, 500.0, 500.0),
        &Vector3::new(0.0, 0.0, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap()
}

/// Two legs in the camera frame, about 1 m away.
fn legs(shift: f64) -> [Line; 2] {
    let line = |p: [f64; 3], u: [f64; 3]| Line::from_point_direction(&Vector3::from(p), &Vector3::from(u)).unwrap();
    [line([-0.1 + shift, 0.0, 1.0], [0.1, 1.0, 0.2]), line([0.1, shift, 0.9], [1.0, -0.2, 0.1])]
}

fn exact_edges(line_c: &Line) -> Option<LegEdges> {
    let k = cam().intrinsics;
    let [n1, n2] = edges_of_cylinder(line_c, 0.01).ok()?;
    let (a, b) = (k.image_line_from_normal(&n1).ok()?, k.image_line_from_normal(&n2).ok()?);
    Some(LegEdges { edges_px: [a, b], residual_px: 0.1, points: 30 })
}

fn estimator(prediction_c: [Line; 2]) -> LegLines<Toy, 2> {
    let toy = Toy { camera: cam(), points_at: vec![], resumed: None };
    LegLines::start(toy, prediction_c, DetectorConfig::default())
}

fn edges(lines: &[Line; 2], stamp_ns: u64) -> Edges<2> {
    Edges { state_stamp_ns: stamp_ns, legs: lines.map(|l| exact_edges(&l)) }
}

#[test]
fn exact_edges_give_the_lines_which_become_the_predictions() {
    let (start, there) = (legs(0.0), legs(0.02));
    let mut est = estimator(start);
    let out = est.update(&edges(&there, 42));
    assert_eq!(out.state_stamp_ns, 42);
    for (leg, truth) in out.legs.iter().zip(&there) {
        assert!(leg.valid && leg.residual_px == 0.1 && leg.points == 30);
        assert!((leg.line_c.u - truth.u).norm() < 1e-9 && (leg.line_c.h - truth.h).norm() < 1e-9);
    }
    assert_eq!(est.prediction(), &out.legs.map(|l| l.line_c));
    assert_eq!(out.point_b, Some(out.legs[0].line_c.closest_point_to_origin()));
    assert_eq!(est.part().points_at, [42]);
}

#[test]
fn swapped_edges_are_oriented_by_the_prediction() {
    let truth = legs(0.0);
    let mut est = estimator(truth);
    let mut obs = edges(&truth, 0);
    obs.legs[1].as_mut().unwrap().edges_px.swap(0, 1);
    let out = est.update(&obs);
    assert!((out.legs[1].line_c.u - truth[1].u).norm() < 1e-9);
    // a prediction the other way round turns the line round
    let mut est = estimator([truth[0], truth[1].reversed()]);
    assert!((est.update(&edges(&truth, 0)).legs[1].line_c.u + truth[1].u).norm() < 1e-9);
}

#[test]
fn a_missing_leg_is_invalid_with_its_prediction_and_never_guessed() {
    let (start, there) = (legs(0.0), legs(0.02));
    let mut est = estimator(start);
    let mut obs = edges(&there, 1);
    obs.legs[0] = None;
    let out = est.update(&obs);
    assert!(!out.legs[0].valid && out.legs[1].valid && !out.all_valid());
    assert_eq!(out.legs[0].line_c, start[0]);
    assert!(out.legs[0].residual_px.is_nan() && out.point_b.is_none());
    assert_eq!(est.prediction()[0], start[0], "the prediction holds");
    // garbage edges (NaN) from an untrusted source are rejected too
    obs.legs[0] = Some(LegEdges { edges_px: [Vector3::new(f64::NAN, 0.0, 1.0); 2], residual_px: 0.0, points: 0 });
    assert!(!est.update(&obs).legs[0].valid);
}

#[test]
fn resume_takes_the_published_valid_lines_as_the_predictions() {
    let (start, there) = (legs(0.0), legs(0.02));
    let mut est = estimator(start);
    let estimate = |line_c, valid| LegEstimate { line_c, valid, residual_px: 0.0, points: 20 };
    // leg 1 measured there, leg 2 not: only leg 1's prediction moves
    let lines = Lines {
        state_stamp_ns: 7,
        legs: [estimate(there[0], true), estimate(there[1], false)],
        point_b: None,
        pose: None,
    };
    EstimatorStage::resume(&mut est, &lines);
    assert_eq!(est.prediction(), &[there[0], start[1]]);
    assert_eq!(est.part().resumed, Some(7), "the part resumes too");
}

#[test]
fn a_frame_is_detected_by_the_part_and_its_trace_kept_for_a_recording() {
    let there = legs(0.0);
    let mut est = estimator(there);
    let blank = vec![0u8; 640 * 480];
    let image = GreyImage::new(&blank, 640, 480).unwrap();
    let out = EstimatorStage::update_from_image(&mut est, &image, 9);
    assert_eq!(out.state_stamp_ns, 9);
    assert!(!out.legs[0].valid && out.legs[1].valid, "leg 1 is not in a blank image");
    assert!(EstimatorStage::edge_points(&est).is_empty(), "nothing kept unless asked");
    EstimatorStage::keep_edge_points(&mut est, true);
    EstimatorStage::update_from_image(&mut est, &image, 10);
    assert_eq!(EstimatorStage::fitted_edges(&est).len(), 2);
    assert_eq!(EstimatorStage::fitted_edges(&est)[0], [None, None]);
    let mut trace = DetectionTrace::<2>::default();
    trace.lines[0][0] = Some(Vector3::x());
    let obs = est.detect(&image, 11, &mut Some(&mut trace));
    assert_eq!((obs.state_stamp_ns, obs.legs[0]), (11, None));
    assert_eq!(trace.lines[0], [None, None], "the finder writes leg 1's detection into the trace");
    assert_eq!(est.part().points_at, [9, 10]);
}

/// A part whose lines give a pose (the first leg's closest point), unless
/// told to find none (as Gauss–Newton that does not settle).
#[derive(Debug, Clone)]
struct Posed {
    toy: Toy,
    refuse: bool,
    pose: Option<[f64; 6]>,
}

impl LegModel<2> for Posed {
    const GIVES_POSE: bool = true;
    fn camera(&self) -> &CameraModel {
        &self.toy.camera
    }
    fn leg_radius_m(&self) -> f64 {
        0.01
    }
    fn detect(&self, f: &mut LegFinder<'_, 2>, image: &GreyImage<'_>, p: &[Line; 2]) -> [Option<LegEdges>; 2] {
        self.toy.detect(f, image, p)
    }
    fn point_b(&mut self, legs: &[LegEstimate; 2], _: u64) -> Option<Vector3<f64>> {
        let p = legs[0].line_c.closest_point_to_origin();
        self.pose = (legs.iter().all(|l| l.valid) && !self.refuse).then_some([p.x, p.y, p.z, 0.0, 0.0, 0.0]);
        self.pose.map(|_| p)
    }
    fn pose(&self) -> Option<[f64; 6]> {
        self.pose
    }
}

#[test]
fn lines_that_give_no_pose_are_invalid_together_for_a_robot_whose_lines_give_one() {
    let toy = Toy { camera: cam(), points_at: vec![], resumed: None };
    let mut est = LegLines::start(Posed { toy, refuse: false, pose: None }, legs(0.0), DetectorConfig::default());
    let out = est.update(&edges(&legs(0.02), 1));
    let p = out.point_b.unwrap();
    assert_eq!(out.pose, Some([p.x, p.y, p.z, 0.0, 0.0, 0.0]));
    assert!(out.legs.iter().all(|l| l.valid));
    // both legs measured, but no pose: neither is valid, no point, and the
    // predictions stay the last valid lines
    est.part.refuse = true;
    let later = est.update(&edges(&legs(0.04), 2));
    assert!(later.legs.iter().all(|l| !l.valid) && later.point_b.is_none() && later.pose.is_none());
    assert_eq!(est.prediction(), &out.legs.map(|l| l.line_c));
    assert_eq!(later.legs.map(|l| l.line_c), out.legs.map(|l| l.line_c));
}

/// A part whose lines carry a point exactly when both legs are measured
/// (the Delta's rule), unless told to find none.
#[derive(Debug, Clone)]
struct Pointed {
    toy: Toy,
    refuse: bool,
}

impl LegModel<2> for Pointed {
    const POINT_WHEN_VALID: bool = true;
    fn camera(&self) -> &CameraModel {
        &self.toy.camera
    }
    fn leg_radius_m(&self) -> f64 {
        0.01
    }
    fn detect(&self, f: &mut LegFinder<'_, 2>, image: &GreyImage<'_>, p: &[Line; 2]) -> [Option<LegEdges>; 2] {
        self.toy.detect(f, image, p)
    }
    fn point_b(&mut self, legs: &[LegEstimate; 2], _: u64) -> Option<Vector3<f64>> {
        (legs.iter().all(|l| l.valid) && !self.refuse).then(|| legs[0].line_c.closest_point_to_origin())
    }
}

#[test]
fn lines_that_give_no_point_are_invalid_together_for_a_robot_whose_lines_carry_one_when_valid() {
    let toy = Toy { camera: cam(), points_at: vec![], resumed: None };
    let mut est = LegLines::start(Pointed { toy, refuse: false }, legs(0.0), DetectorConfig::default());
    let out = est.update(&edges(&legs(0.02), 1));
    assert!(out.point_b.is_some() && out.legs.iter().all(|l| l.valid) && out.pose.is_none());
    est.part.refuse = true;
    let later = est.update(&edges(&legs(0.04), 2));
    assert!(later.legs.iter().all(|l| !l.valid) && later.point_b.is_none());
    assert_eq!(est.prediction(), &out.legs.map(|l| l.line_c));
}
