use nalgebra::Vector2;
use plant::PlantStage;

use super::*;

/// A toy robot: two joints, assemblable inside the unit disc but for a slit
/// `0.3 < q1 < 0.4`; its pose counts the assemblies since the start (so a
/// test sees how often the plant assembles it).
#[derive(Debug)]
struct Disc<const EVERY: bool>;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Count(u32);

impl Tracked for Count {
    fn to_state(&self) -> Option<[f64; 6]> {
        Some([f64::from(self.0), 0.0, 0.0, 0.0, 0.0, 0.0])
    }

    fn from_state(true_pose: Option<[f64; 6]>) -> Option<Self> {
        true_pose.map(|p| Count(p[0] as u32))
    }
}

impl<const EVERY: bool> Assembly<2> for Disc<EVERY> {
    type Pose = Count;
    const EVERY_SUBSTEP: bool = EVERY;

    fn assemble(&self, q: &Vector2<f64>, previous: &Count) -> Result<Count, GeometryError> {
        if q.norm() > 1.0 {
            Err(GeometryError::Invalid { what: "|q|", value: q.norm() })
        } else if 0.3 < q[0] && q[0] < 0.4 {
            Err(GeometryError::Invalid { what: "q1 in the slit", value: q[0] })
        } else {
            Ok(Count(previous.0 + 1))
        }
    }

    fn refused_joints(q: &[f64; 2], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "outside the disc at {q:?}")
    }
}

/// The same disc, its joints fixing it (nothing tracked).
#[derive(Debug)]
struct Fixed;

impl Assembly<2> for Fixed {
    type Pose = ();

    fn assemble(&self, q: &Vector2<f64>, (): &()) -> Result<(), GeometryError> {
        Disc::<false>.assemble(q, &Count(0)).map(drop)
    }

    fn refused_command(qdot: &[f64; 2], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "no finite command in {qdot:?}")
    }

    fn refused_joints(q: &[f64; 2], f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Disc::<false>::refused_joints(q, f)
    }
}

const ACTUATORS: Actuators = Actuators { max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 1 };

fn q0() -> Vector2<f64> {
    Vector2::new(0.1, -0.2)
}

fn fixed(actuators: Actuators) -> Plant<Fixed, 2> {
    Plant::new(Fixed, actuators, q0()).unwrap()
}

fn tracked<const EVERY: bool>(actuators: Actuators) -> Plant<Disc<EVERY>, 2> {
    Plant::start(Disc::<EVERY>, actuators, |_| Ok((q0(), Count(0)))).unwrap()
}

fn command(qdot: Vector2<f64>) -> JointCommand<2> {
    JointCommand { state_stamp_ns: 0, qdot }
}

#[test]
fn starts_at_rest_where_it_is_told_once_its_actuators_are_checked() {
    let p = fixed(ACTUATORS);
    assert_eq!(p.state(), JointState::new(0, q0(), Vector2::zeros()));
    let far = Plant::new(Fixed, ACTUATORS, Vector2::new(1.0, 1.0)).unwrap_err();
    assert!(matches!(far.refusal, Refusal::NotAssemblable { q: [1.0, 1.0], .. }), "{far:?}");
    let bad = Actuators { substeps: 0, ..ACTUATORS };
    let e = Plant::new(Fixed, bad, Vector2::new(1.0, 1.0)).unwrap_err();
    assert_eq!(e.refusal, Refusal::Config { what: "substeps", value: 0.0 });
    let mut asked = false;
    let e = Plant::start(Disc::<true>, bad, |_| {
        asked = true;
        Ok((q0(), Count(0)))
    });
    assert!(e.is_err() && !asked, "the actuators are checked before the start");
}

#[test]
fn integrates_a_constant_velocity_exactly() {
    let mut p = fixed(ACTUATORS);
    let v = Vector2::new(0.1, -0.2);
    for k in 1..=100 {
        p.step(&command(v), 0.001, k * 1_000_000).unwrap();
    }
    assert!((p.state().q - (q0() + v * 0.1)).norm() < 1e-14);
    assert_eq!((p.state().qdot, p.state().stamp_ns), (v, 100_000_000));
}

#[test]
fn speed_limit_clamps_each_joint() {
    let mut p = fixed(ACTUATORS);
    p.step(&command(Vector2::new(5.0, -0.5)), 0.01, 1).unwrap();
    // each joint on its own: the direction of the command is not kept
    assert_eq!(p.state().qdot, Vector2::new(2.0, -0.5));
    assert_eq!(p.state().q, q0() + Vector2::new(2.0, -0.5) * 0.01);
}

#[test]
fn actuator_lag_approaches_the_command_and_substeps_agree() {
    let lagged = Actuators { actuator_lag_s: 0.02, ..ACTUATORS };
    let mut a = fixed(lagged);
    let mut b = fixed(Actuators { substeps: 10, ..lagged });
    let cmd = command(Vector2::new(1.0, 0.0));
    for k in 0..20 {
        a.step(&cmd, 0.001, k).unwrap();
        b.step(&cmd, 0.001, k).unwrap();
    }
    // after one time constant: 1 − e^{-1} of the command
    assert!((a.state().qdot[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    assert!((a.state().q - b.state().q).norm() < 1e-14);
}

#[test]
fn assembles_after_every_substep_or_once_a_step_as_the_robot_says() {
    let four = Actuators { substeps: 4, ..ACTUATORS };
    let (mut every, mut once) = (tracked::<true>(four), tracked::<false>(four));
    for k in 1..=3 {
        every.step(&command(Vector2::new(0.1, 0.0)), 0.01, k).unwrap();
        once.step(&command(Vector2::new(0.1, 0.0)), 0.01, k).unwrap();
    }
    assert_eq!((*every.pose(), *once.pose()), (Count(12), Count(3)));
    assert_eq!(every.state().q, once.state().q);
    assert_eq!(every.state().true_pose, Some([12.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(fixed(four).state().true_pose, None);
    // across the slit in one step: q1 = 0.225, 0.35, 0.475, 0.6 after each substep
    let across = command(Vector2::new(1.0, 0.0));
    let e = tracked::<true>(four).step(&across, 0.5, 1).unwrap_err();
    let Refusal::NotAssemblable { q, source: GeometryError::Invalid { value, .. } } = e.refusal else {
        panic!("{e:?}")
    };
    assert_eq!(q, <[f64; 2]>::from(q0()));
    assert!((value - 0.35).abs() < 1e-12, "{value}");
    tracked::<false>(four).step(&across, 0.5, 1).unwrap();
}

#[test]
fn a_step_out_of_the_assemblable_set_is_refused_where_it_was() {
    let mut p = tracked::<true>(ACTUATORS);
    p.step(&command(Vector2::new(0.5, 0.0)), 0.1, 1).unwrap();
    let before = p.state();
    let e = p.step(&command(Vector2::new(2.0, 0.0)), 1.0, 2).unwrap_err();
    assert_eq!(
        e.refusal,
        Refusal::NotAssemblable {
            q: before.q.into(),
            source: GeometryError::Invalid { what: "|q|", value: (before.q + Vector2::new(2.0, 0.0)).norm() }
        }
    );
    assert_eq!(
        e.to_string(),
        format!(
            "outside the disc at {:?}: invalid |q|: {}",
            <[f64; 2]>::from(before.q),
            (before.q + Vector2::new(2.0, 0.0)).norm()
        )
    );
    let after = p.state();
    assert_eq!(
        (after.q, after.true_pose, after.qdot, after.stamp_ns),
        (before.q, before.true_pose, Vector2::zeros(), 2)
    );
}

#[test]
fn non_finite_command_is_refused_and_zeroes_velocity() {
    let mut p = fixed(ACTUATORS);
    p.step(&command(Vector2::new(0.5, 0.0)), 0.01, 1).unwrap();
    let q = p.state().q;
    let e = p.step(&command(Vector2::new(f64::NAN, 0.0)), 0.001, 2).unwrap_err();
    assert!(matches!(e.refusal, Refusal::NonFiniteCommand { qdot: [v, 0.0] } if v.is_nan()), "{e:?}");
    assert_eq!(e.to_string(), "no finite command in [NaN, 0.0]");
    assert_eq!((p.state().q, p.state().qdot, p.state().stamp_ns), (q, Vector2::zeros(), 2));
    let e = tracked::<true>(ACTUATORS).step(&command(Vector2::new(0.0, f64::INFINITY)), 0.001, 2).unwrap_err();
    assert_eq!(e.to_string(), "command contains a non-finite joint velocity [0.0, inf] rad/s");
}

#[test]
fn resume_takes_a_published_state_at_rest_and_refuses_an_unassemblable_one() {
    let mut moved = tracked::<true>(ACTUATORS);
    for k in 1..=50 {
        moved.step(&command(Vector2::new(0.3, -0.2)), 0.001, k * 1_000_000).unwrap();
    }
    let mut fresh = tracked::<true>(ACTUATORS);
    fresh.resume(&moved.state()).unwrap();
    // assembled once more from the pose the state carries
    assert_eq!(*fresh.pose(), Count(51));
    assert_eq!((fresh.state().q, fresh.state().stamp_ns), (moved.state().q, moved.state().stamp_ns));
    assert_eq!(fresh.state().qdot, Vector2::zeros());
    let outside = JointState { q: Vector2::new(1.0, 1.0), ..moved.state() };
    assert!(matches!(fresh.resume(&outside).unwrap_err().refusal, Refusal::NotAssemblable { q: [1.0, 1.0], .. }));
    let resumed = fresh.state();
    let without_pose = JointState { true_pose: None, ..moved.state() };
    let e = fresh.resume(&without_pose).unwrap_err();
    assert_eq!(
        e.refusal,
        Refusal::NotAssemblable { q: moved.state().q.into(), source: GeometryError::NotFinite { what: "true pose" } }
    );
    assert_eq!(fresh.state(), resumed, "a refused state changes nothing");
    let mut joints_only = fixed(ACTUATORS);
    joints_only.resume(&JointState::new(7, Vector2::new(0.5, 0.5), Vector2::new(1.0, 1.0))).unwrap();
    assert_eq!(joints_only.state(), JointState::new(7, Vector2::new(0.5, 0.5), Vector2::zeros()));
}

#[test]
fn errors_read_in_the_robot_s_words_and_name_their_cause() {
    let e = |refusal| PlantError::<Fixed, 2>::from(refusal);
    let cause = GeometryError::NotFinite { what: "x" };
    assert_eq!(
        e(Refusal::Start { source: cause.clone() }).to_string(),
        "the start pose is not reachable by the plant's robot: non-finite value in x"
    );
    assert_eq!(
        e(Refusal::Config { what: "substeps", value: 0.0 }).to_string(),
        "invalid plant configuration: substeps = 0"
    );
    let source = std::error::Error::source(&e(Refusal::NotAssemblable { q: [0.0; 2], source: cause.clone() }))
        .map(|s| s.to_string());
    assert_eq!(source.as_deref(), Some("non-finite value in x"));
    assert!(std::error::Error::source(&e(Refusal::Config { what: "substeps", value: 0.0 })).is_none());
}
