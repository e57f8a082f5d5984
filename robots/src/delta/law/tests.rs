//! The two laws in closed loop on an ideal plant (`θ += θ̇ dt`, exact lines
//! of the model at `FK(θ)`), their first-order behaviour, their errors, and
//! the direction law's hidden-robot singularity.

use super::*;
use crate::delta::model::laws::direction_features;
use crate::delta::model::start_position_m;
use crate::stage::{JointState, Lines};
use kinematics::stage::LegEstimate;
use kinematics::CameraModel;
use kinematics::Intrinsics;
use nalgebra::DVector;

/// The plant's and the controller's period (s).
const DT_S: f64 = 1e-3;
const LAMBDA: f64 = 5.0;

/// The working-box target of the convergence tests (base frame, m).
fn target() -> Vector3<f64> {
    Vector3::new(0.05, -0.03, -0.70)
}

/// The hidden robot's singular point: every `θ_i = 0`, on the `z` axis at
/// `z = −√(l_b² − (r_b + l_a − r_p)²)` (model `laws.rs`).
fn hidden_singular_point() -> Vector3<f64> {
    let g = model().geometry;
    let reach = g.base_radius_m + g.upper_arm_m - g.platform_radius_m;
    Vector3::new(0.0, 0.0, -(g.forearm_m.powi(2) - reach.powi(2)).sqrt())
}

/// In front of the robot, slightly above the working box, looking at its
/// centre; image x horizontal (a proper rotation: `y = z × x`).
fn cam() -> CameraModel {
    let pos = Vector3::new(0.0, -1.6, -0.45);
    let look_at = Vector3::new(0.0, 0.0, -0.6);
    CameraModel::from_axes(Intrinsics::centred(1280, 1024, 1000.0, 1000.0), &pos, &Vector3::x(), &(look_at - pos))
        .unwrap()
}

fn model() -> Delta {
    Delta::default_delta()
}

/// The ideal plant's platform point and exact forearm lines (camera frame).
fn plant_at(theta: &Vector3<f64>) -> (Vector3<f64>, [Line; ARMS]) {
    let m = model();
    let p = m.fk(theta, AssemblyMode::Below).unwrap();
    (p, m.forearm_lines_c(&p, theta, &cam().c_from_b).unwrap())
}

fn delta_lines(lines: [Line; ARMS]) -> Lines<3> {
    let est = |line_c| LegEstimate { line_c, valid: true, residual_px: 0.0, points: 0 };
    Lines { state_stamp_ns: 5, legs: lines.map(est), point_b: None, pose: None }
}

fn state(theta: Vector3<f64>) -> JointState<3> {
    JointState::new(5, theta, Vector3::zeros())
}

fn controller(law: Law, target: &Vector3<f64>, max_joint_speed_rad_s: f64) -> Controller {
    let config = ControllerConfig { law, lambda_per_s: LAMBDA, max_joint_speed_rad_s, model: model(), camera: cam() };
    Controller::new(config, Desired::from_model(&model(), &cam(), target).unwrap()).unwrap()
}

/// A closed-loop run: the platform point and the feature error at each
/// tick (before its command), and how many commands were saturated.
struct Run {
    points: Vec<Vector3<f64>>,
    errors: Vec<f64>,
    saturated: usize,
}

impl Run {
    /// Time (s) of the first tick within `tol_m` of `p`.
    fn reached(&self, p: &Vector3<f64>, tol_m: f64) -> Option<f64> {
        self.points.iter().position(|q| (q - p).norm() <= tol_m).map(|k| k as f64 * DT_S)
    }

    fn closest_approach_m(&self, p: &Vector3<f64>) -> f64 {
        self.points.iter().map(|q| (q - p).norm()).fold(f64::INFINITY, f64::min)
    }
}

fn simulate(ctrl: &Controller, p0: &Vector3<f64>, seconds: f64) -> Run {
    let mut theta = model().ik(p0).unwrap();
    let mut run = Run { points: vec![], errors: vec![], saturated: 0 };
    for _ in 0..(seconds / DT_S).round() as usize {
        let (p, lines) = plant_at(&theta);
        let out = ctrl.step(&state(theta), &delta_lines(lines)).unwrap();
        run.points.push(p);
        run.errors.push(out.feature_error);
        run.saturated += usize::from(out.saturated);
        theta += out.command.qdot * DT_S;
    }
    run.points.push(plant_at(&theta).0);
    run
}

/// The law's feature error vector `e` for the given lines.
fn error_vector(law: Law, lines: &[Line; ARMS], desired: &[Line; ARMS]) -> DVector<f64> {
    match law {
        Law::Direction => {
            let (s, s_d) = (direction_features(lines), direction_features(desired));
            let u = |s: &DirectionFeatures| std::array::from_fn(|i| s.fixed_rows::<3>(3 * i).into_owned());
            DVector::from_column_slice(direction_error(&u(&s), &u(&s_d)).as_slice())
        }
        Law::Line | Law::LineJoint => {
            DVector::from_column_slice((line_features(lines) - line_features(desired)).as_slice())
        }
    }
}

#[test]
fn every_law_reaches_the_target_within_3_s() {
    for law in Law::ALL {
        let run = simulate(&controller(law, &target(), 2.0), &start_position_m(), 3.0);
        let at = run.reached(&target(), 1e-6);
        let end = (run.points.last().unwrap() - target()).norm();
        println!("{law:?}: within 1 µm at {at:?} s, {end:.2e} m after 3 s, {} saturated ticks", run.saturated);
        // measured: 2.29 s (direction), 2.34 s (line); 3e-8 m, 4e-8 m after 3 s
        assert!(at.is_some_and(|t| t < 2.8) && end <= 1e-6, "{law:?}: {at:?}, {end:e}");
    }
}

#[test]
fn line_law_feature_error_decreases_monotonically() {
    let run = simulate(&controller(Law::Line, &target(), 2.0), &start_position_m(), 3.0);
    assert!(run.saturated > 0, "the run covers saturated ticks too");
    for (k, w) in run.errors.windows(2).enumerate() {
        assert!(w[1] <= w[0], "|e| grew at tick {k}: {} → {}", w[0], w[1]);
    }
    assert!(run.errors[run.errors.len() - 1] < 1e-6 * run.errors[0]);
}

#[test]
fn unsaturated_commands_give_exponential_decrease_to_first_order() {
    // Near the target δ = p − p_d is small. Direction: e = Nᵀ δ + O(δ²) and
    // ė = Nᵀ τ = −λ Nᵀ Nᵀ⁺ e. Line: e = L δ + O(δ²) (L the exact line
    // interaction matrix), τ = −λ ∂g/∂l e and ∂g/∂l L = I. Either way
    // ė = −λ e + O(δ²). ė by central differences of e along the commanded
    // motion θ ± θ̇ h.
    let dir = Vector3::new(1.0, -0.5, 0.8).normalize();
    let h = 1e-5;
    for law in [Law::Direction, Law::Line] {
        let ctrl = controller(law, &target(), 1e3);
        let desired = ctrl.desired().lines_c;
        let mut last = f64::INFINITY;
        for step_m in [1e-2, 1e-3, 1e-4] {
            let theta = model().ik(&(target() + dir * step_m)).unwrap();
            let out = ctrl.step(&state(theta), &delta_lines(plant_at(&theta).1)).unwrap();
            assert!(!out.saturated);
            let qdot = out.command.qdot;
            let e = error_vector(law, &plant_at(&theta).1, &desired);
            assert!((out.feature_error - e.norm()).abs() < 1e-15);
            let e_dot = (error_vector(law, &plant_at(&(theta + qdot * h)).1, &desired)
                - error_vector(law, &plant_at(&(theta - qdot * h)).1, &desired))
                / (2.0 * h);
            let ratio = (&e_dot + LAMBDA * &e).norm() / (LAMBDA * e.norm());
            println!("{law:?} at {step_m} m: |ė + λe| / |λe| = {ratio:.2e}");
            // measured: ratio ≈ 0.55 step/m (direction), 2.2 step/m (line)
            assert!(ratio < 5.0 * step_m && ratio < last, "{law:?} at {step_m} m: {ratio:e}");
            last = ratio;
        }
    }
}

#[test]
fn at_the_target_both_laws_command_nothing() {
    let theta = model().ik(&target()).unwrap();
    for law in [Law::Direction, Law::Line] {
        let out = controller(law, &target(), 2.0).step(&state(theta), &delta_lines(plant_at(&theta).1)).unwrap();
        assert!(out.command.qdot.norm() < 1e-9 && out.feature_error < 1e-12, "{law:?}: {out:?}");
    }
}

#[test]
fn model_errors_arrive_as_control_errors_and_taught_lines_are_the_models() {
    let theta = model().ik(&start_position_m()).unwrap();
    let valid = delta_lines(plant_at(&theta).1);
    for law in Law::ALL {
        let nan = state(Vector3::new(f64::NAN, 0.0, 0.0));
        let err = controller(law, &target(), 2.0).step(&nan, &valid);
        assert!(matches!(err, Err(ControlError::Model(GeometryError::NotFinite { .. }))), "{law:?}: {err:?}");
    }
    let taught = Desired::from_lines(&valid).unwrap();
    let modelled = Desired::from_model(&model(), &cam(), &start_position_m()).unwrap();
    let diff = line_features(&taught.lines_c) - line_features(&modelled.lines_c);
    assert!(diff.amax() < 1e-12, "{diff}");
    assert_eq!(modelled.joints, Some(theta));
    let far = Desired::from_model(&model(), &cam(), &Vector3::new(0.0, 0.0, -2.0));
    assert!(matches!(far, Err(GeometryError::Invalid { value, .. }) if value > 0.0));
}

#[test]
fn direction_law_loses_rank_at_the_hidden_singularity_line_law_does_not() {
    // All θ_i = 0: every ∂B_i/∂θ_i is vertical, so M_iᵀ ẑ = 0 and Nᵀ ẑ = 0
    // for any u_d. σ_min/σ_max of Nᵀ grows like the distance (measured:
    // 0 at the point, 3.7e-4 at 0.1 mm, 3.7e-3 at 1 mm, 3.8e-2 at 1 cm);
    // the line law's M_lᵀ keeps 0.51 there.
    let m = model();
    let r_cb = cam().c_from_b.rotation;
    let desired = Desired::from_model(&m, &cam(), &target()).unwrap().lines_c;
    let ratio = |sv: Vector3<f64>| sv.min() / sv.max();
    let at = |dz: f64| {
        let p = hidden_singular_point() + Vector3::new(0.0, 0.0, dz);
        let theta = m.ik(&p).unwrap();
        let lines = m.forearm_lines_c(&p, &theta, &cam().c_from_b).unwrap();
        let dir = DirectionLaw::new(&lines, &desired, &m.direction_interaction_c(&p, &theta, &r_cb).unwrap());
        let line = LineLaw::new(&lines, &desired, &m.platform_offsets_c(&r_cb)).unwrap();
        (theta, ratio(dir.n_t.singular_values()), ratio(line.m_t.singular_values()))
    };
    let (theta, dir, line) = at(0.0);
    println!("at the point: θ = {:?}, Nᵀ {dir:.2e}, M_lᵀ {line:.3}", theta.as_slice());
    assert!(theta.amax() < 1e-12);
    assert!(dir < 1e-12, "{dir:e}");
    assert!(line > 0.4, "{line}");
    for dz in [1e-4, 1e-3, 1e-2] {
        let (_, dir, line) = at(dz);
        println!("{dz} m above: Nᵀ {dir:.2e}, M_lᵀ {line:.3}");
        assert!(dir > 1.0 * dz && dir < 5.0 * dz, "{dz}: {dir:e}");
        assert!(line > 0.4, "{dz}: {line}");
    }
}

#[test]
fn through_the_hidden_singularity_direction_law_stops_at_the_mirror_line_law_arrives() {
    // Target straight above the start, past the hidden singular point. The
    // direction features cannot tell θ from −θ on the axis (each upper arm
    // mirrored about the horizontal moves its elbow vertically and keeps its
    // forearm's direction), so e = 0 also at FK(−θ_d), below the singular
    // point. Measured (λ = 5, 2 rad/s, 6 s): the direction law rises from
    // z = −0.600 to that mirror point z = −0.57647 (76 mm below the
    // target, 40 mm short of the singular point), |e| < 1e-6 at 1.86 s,
    // within 1 µm of the mirror at 2.05 s, then stays; no saturation.
    // The line law crosses the singular point (within 43 µm) and reaches
    // the target within 1 µm at 2.30 s.
    let goal = Vector3::new(0.0, 0.0, -0.50);
    let mirror = model().fk(&(-model().ik(&goal).unwrap()), AssemblyMode::Below).unwrap();
    let hidden = hidden_singular_point();
    let dir = simulate(&controller(Law::Direction, &goal, 2.0), &start_position_m(), 6.0);
    let (at, zmax) = (dir.reached(&mirror, 1e-6), dir.points.iter().map(|p| p.z).fold(f64::MIN, f64::max));
    let e_small = dir.errors.iter().position(|e| *e < 1e-6).map(|k| k as f64 * DT_S);
    println!(
        "direction: mirror {:?} within 1 µm at {at:?} s; |e| < 1e-6 at {e_small:?} s; highest z {zmax:.6}; \
         {:.1} mm from the singular point at best; final {:?}, |e| {:.1e}",
        mirror.as_slice(),
        1e3 * dir.closest_approach_m(&hidden),
        dir.points.last().unwrap().as_slice(),
        dir.errors.last().unwrap(),
    );
    assert!((mirror.z + 0.57647).abs() < 1e-5 && mirror.xy().norm() < 1e-12, "{mirror}");
    assert!(at.is_some_and(|t| t < 2.5), "{at:?}");
    assert!((dir.points.last().unwrap() - mirror).norm() < 1e-9);
    assert!(zmax < mirror.z + 1e-9, "never above the mirror point: {zmax}");
    assert!(dir.closest_approach_m(&hidden) > 0.035 && dir.errors.last().unwrap() < &1e-12);
    assert_eq!(dir.saturated, 0);
    let line = simulate(&controller(Law::Line, &goal, 2.0), &start_position_m(), 3.0);
    let at = line.reached(&goal, 1e-6);
    let pass = line.closest_approach_m(&hidden);
    println!("line: within 1 µm of the target at {at:?} s; {:.1} µm from the singular point at best", 1e6 * pass);
    assert!(at.is_some_and(|t| t < 2.8) && pass < 1e-3, "{at:?}, {pass:e}");
}

#[test]
fn joint_line_interaction_matches_finite_differences_of_the_lines_in_the_joints() {
    let m = model();
    let h = 1e-6;
    for p0 in [start_position_m(), target(), Vector3::new(-0.08, 0.06, -0.62)] {
        let theta = m.ik(&p0).unwrap();
        let l_q = joint_line_interaction(&m, &p0, &theta, &cam().c_from_b).unwrap();
        let l = |t: Vector3<f64>| line_features(&plant_at(&t).1);
        for dq in [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::new(0.5, -0.7, 0.3)] {
            let fd = (l(theta + dq * h) - l(theta - dq * h)) / (2.0 * h);
            let err = (fd - l_q * dq).norm();
            assert!(err < 1e-7 * (1.0 + fd.norm()), "p = {p0:?}, dq = {dq:?}: {err:e}");
        }
    }
}

#[test]
fn line_joint_aims_at_sub_goals_beyond_the_saturation_distance() {
    // δ = q̇_max / λ = 2 / 5 = 0.4 rad: 0.7 rad away the sub-goal is the
    // model's lines 0.4 rad along the joint-space segment
    let ctrl = controller(Law::LineJoint, &target(), 2.0);
    let taught = Controller::new(*ctrl.config(), Desired { lines_c: ctrl.desired().lines_c, joints: None }).unwrap();
    let theta = model().ik(&target()).unwrap() + Vector3::new(0.7, -0.2, 0.1);
    let (s, l) = (state(theta), delta_lines(plant_at(&theta).1));
    let (near, plain) = (ctrl.step(&s, &l).unwrap(), taught.step(&s, &l).unwrap());
    assert_ne!(near.command.qdot, plain.command.qdot);
    assert_eq!(near.feature_error, plain.feature_error, "the error reported is the target's");
    // and the run still arrives
    let run = simulate(&ctrl, &start_position_m(), 3.0);
    assert!(run.reached(&target(), 1e-6).is_some(), "closest {:e} m", run.closest_approach_m(&target()));
}
