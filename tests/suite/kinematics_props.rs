//! Property tests of every robot's kinematics (proptest, seeded, 10 000
//! cases each) with random and singular inputs: IK, FK and `J⁺` either
//! answer with finite numbers that agree with each other, or refuse with an
//! error; nothing panics and nothing comes back NaN.

use nalgebra::{Vector2, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robots::delta::model::AssemblyMode;
use robots::mepam::model::Pose;

const CASES: u32 = 10_000;

fn runner(seed: u8) -> TestRunner {
    let config = Config { cases: CASES, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// A coordinate: mostly in `[-span, span]`, sometimes a value no input
/// should carry.
fn coordinate(span: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -span..span,
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-f64::INFINITY), Just(1e300), Just(0.0), Just(-1e-300)],
    ]
}

/// Counts the cases that reached a check, so a property cannot hold only
/// because every input was refused.
#[derive(Default)]
struct Reached(std::sync::atomic::AtomicUsize);

impl Reached {
    fn hit(&self) {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    fn at_least(&self, n: usize, what: &str) {
        let got = self.0.load(std::sync::atomic::Ordering::Relaxed);
        assert!(got >= n, "only {got} cases reached {what}");
    }
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

#[test]
fn five_bar_ik_fk_and_jacobian_answer_or_refuse() {
    let model = robots::fivebar::model::FiveBar::thesis();
    let g = model.geometry;
    // end-effector points, some on the Type 1 circles (a leg stretched or folded)
    let singular = (0..2usize, any::<bool>(), -3.2..3.2f64).prop_map(move |(i, stretched, a)| {
        let r = if stretched { g.proximal_m[i] + g.distal_m[i] } else { (g.proximal_m[i] - g.distal_m[i]).abs() };
        g.base_m[i] + r * Vector2::new(a.cos(), a.sin())
    });
    let point =
        prop_oneof![3 => (coordinate(0.8), coordinate(0.8)).prop_map(|(x, y)| Vector2::new(x, y)), 1 => singular];
    let joints = (coordinate(7.0), coordinate(7.0)).prop_map(|(a, b)| Vector2::new(a, b));
    let (ik, fk) = (Reached::default(), Reached::default());
    runner(11)
        .run(&(point, joints), |(c, q)| {
            if let Ok(qc) = model.ik(&c) {
                ik.hit();
                prop_assert!(finite(qc.as_slice()), "IK of {c:?} gave {qc:?}");
                // one of the two assembly modes gives the point back
                let back = model.fk_both(&qc).expect("FK of an IK solution");
                let off = back.iter().map(|b| (b - c).norm()).fold(f64::INFINITY, f64::min);
                prop_assert!(off < 1e-9, "FK(IK({c:?})) is {off} m off");
                if let Ok(j) = model.inverse_jacobian(&qc, &c) {
                    prop_assert!(finite(j.as_slice()), "J⁺ at {c:?}: {j:?}");
                }
            }
            if let Ok(c) = model.fk(&q) {
                fk.hit();
                prop_assert!(finite(c.as_slice()), "FK of {q:?} gave {c:?}");
                if let Ok(j) = model.inverse_jacobian(&q, &c) {
                    prop_assert!(finite(j.as_slice()), "J⁺ at {q:?}: {j:?}");
                }
            }
            Ok(())
        })
        .unwrap();
    ik.at_least(1000, "the five-bar's IK");
    fk.at_least(1000, "the five-bar's FK");
}

#[test]
fn delta_ik_fk_and_jacobian_answer_or_refuse() {
    let model = robots::delta::model::Delta {
        geometry: robots::delta::model::DeltaGeometry::default_delta(),
        working: [robots::delta::model::ElbowMode::Out; 3],
    };
    // platform points, some at the edge of the reach along a random direction
    let reach = model.geometry.upper_arm_m + model.geometry.forearm_m;
    let edge = (-3.2..3.2f64, -1.6..0.0f64, 0.9..1.1f64)
        .prop_map(move |(az, el, k)| k * reach * Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()));
    let point = prop_oneof![
        3 => (coordinate(1.0), coordinate(1.0), coordinate(1.0)).prop_map(|(x, y, z)| Vector3::new(x, y, z)),
        1 => edge,
    ];
    let joints = (coordinate(7.0), coordinate(7.0), coordinate(7.0)).prop_map(|(a, b, c)| Vector3::new(a, b, c));
    let (ik, fk) = (Reached::default(), Reached::default());
    runner(12)
        .run(&(point, joints), |(p, theta)| {
            if let Ok(t) = model.ik(&p) {
                ik.hit();
                prop_assert!(finite(t.as_slice()), "IK of {p:?} gave {t:?}");
                let back = model.fk_both(&t).expect("FK of an IK solution");
                let off = back.iter().map(|b| (b - p).norm()).fold(f64::INFINITY, f64::min);
                prop_assert!(off < 1e-8, "FK(IK({p:?})) is {off} m off");
                if let Ok(j) = model.inverse_jacobian(&p) {
                    prop_assert!(finite(j.as_slice()), "J⁺ at {p:?}: {j:?}");
                }
            }
            for mode in [AssemblyMode::Below, AssemblyMode::Above] {
                if let Ok(p) = model.fk(&theta, mode) {
                    fk.hit();
                    prop_assert!(finite(p.as_slice()), "FK of {theta:?} gave {p:?}");
                }
            }
            Ok(())
        })
        .unwrap();
    ik.at_least(500, "the Delta's IK");
    fk.at_least(1000, "the Delta's FK");
}

#[test]
fn mepam_ik_fk_and_jacobian_answer_or_refuse() {
    let model = robots::mepam::model::Mepam::thesis();
    let pose =
        ((coordinate(0.3), coordinate(0.3), coordinate(0.4)), (coordinate(1.6), coordinate(1.6), coordinate(1.6)))
            .prop_map(|((x, y, z), (a, b, c))| Pose {
                position_m: Vector3::new(x, y, z),
                rpy_rad: Vector3::new(a, b, c),
            });
    // near the thesis's start, where IK succeeds, with a small random move
    let near = (-0.05..0.05f64, -0.05..0.05f64, -0.05..0.05f64, -0.3..0.3f64)
        .prop_map(|(x, y, z, a)| Pose { position_m: Vector3::new(x, y, 0.18 + z), rpy_rad: Vector3::new(a, 0.0, 0.0) });
    let poses = prop_oneof![1 => pose, 1 => near];
    let (reached_ik, reached_fk) = (Reached::default(), Reached::default());
    runner(13)
        .run(&poses, |pose| {
            let Ok(ik) = model.ik_full(&pose) else { return Ok(()) };
            reached_ik.hit();
            prop_assert!(finite(ik.q.as_slice()) && finite(ik.slides_m.as_slice()), "IK of {pose:?}: {ik:?}");
            if let Ok(j) = model.inverse_jacobian(&pose) {
                prop_assert!(finite(j.as_slice()), "J⁺ at {pose:?}: {j:?}");
            }
            // FK from the arms, starting next to the pose, comes back to it
            let guess = Pose { position_m: pose.position_m + Vector3::new(1e-3, 0.0, 0.0), ..pose };
            if let Ok(fk) = model.fk_closest(&ik.arm_points_m, &guess) {
                reached_fk.hit();
                prop_assert!(finite(fk.pose.position_m.as_slice()) && finite(fk.pose.rpy_rad.as_slice()));
                let off = (fk.pose.position_m - pose.position_m).norm();
                let vertices = model.vertices_b(&pose);
                let same = fk.vertices_b.iter().zip(&vertices).all(|(a, b)| (a - b).norm() < 1e-6);
                prop_assert!(off < 1e-6 || !same, "FK(IK({pose:?})) is {off} m off with the same vertices");
            }
            Ok(())
        })
        .unwrap();
    reached_ik.at_least(1000, "MEPaM's IK");
    reached_fk.at_least(1000, "MEPaM's FK");
}
