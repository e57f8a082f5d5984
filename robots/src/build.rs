//! What building any robot's stages from its validated scenario shares: the
//! errors that name what was being built ([`stage_err`], [`teach_err`]),
//! teaching by showing ([`shown`]), the actuators of a
//! scenario's `[plant]` ([`actuators!`](crate::build::actuators)) and the
//! `impl Build` of each stage by the function that builds it
//! ([`builds!`](crate::build::builds)). The camera is
//! [`crate::render::camera`].

use std::fmt::Display;

use camera::{CameraError, CameraStage};
use estimator::EstimatorStage;
use nalgebra::SVector;

use crate::robot::BuildError;
use crate::servo::{Desired, Servo, ServoConfig, ServoModel};
use crate::stage::JointState;

/// A stage error naming `what` was being built, for `map_err`.
pub fn stage_err<E: Display>(what: &'static str) -> impl Fn(E) -> BuildError {
    move |e| BuildError::stage(what)(&e)
}

/// Why the desired features could not be measured at the target (teaching
/// by showing, `desired = "image"`).
pub fn teach_err<E: Display>(e: E) -> BuildError {
    BuildError::TeachByShowing { message: e.to_string() }
}

/// Teaching by showing: the lines `estimator` measures in what `camera`
/// sees with the true robot at rest at joints `q` (a state stamped 0).
pub fn shown<C, E, const J: usize>(
    camera: &mut C,
    q: SVector<f64, J>,
    estimator: &mut E,
) -> Result<E::Lines, CameraError>
where
    C: CameraStage<State = JointState<J>>,
    E: EstimatorStage<Edges = C::Edges>,
{
    crate::run::measure(camera, &JointState::new(0, q, SVector::zeros()), 0, estimator, &mut Vec::new())
}

/// The [`plant::Actuators`] of a scenario's `[plant]` section (its
/// `max_joint_speed_rad_s`, `actuator_lag_s` and `substeps`).
macro_rules! actuators {
    ($section:expr) => {
        plant::Actuators {
            max_joint_speed_rad_s: $section.max_joint_speed_rad_s,
            actuator_lag_s: $section.actuator_lag_s,
            substeps: $section.substeps,
        }
    };
}
pub(crate) use actuators;

/// `impl Build<$scenario>` for each stage type, by the function that builds
/// it from the scenario: `builds!(Scenario { Plant => plant, ... });`.
macro_rules! builds {
    ($scenario:ty { $($stage:ty => $build:expr),* $(,)? }) => {
        $(
            impl $crate::robot::Build<$scenario> for $stage {
                fn build(s: &$scenario) -> Result<Self, $crate::robot::BuildError> {
                    $build(s)
                }
            }
        )*
    };
}
pub(crate) use builds;

/// The servo engine on `model` towards `desired` with the scenario's
/// `[controller]` gains; `sub_goals = false` runs the plain law (no
/// sub-goals).
pub fn servo<M: ServoModel<L, J>, const L: usize, const J: usize>(
    c: &scenario::ControllerSection,
    model: M,
    camera: kinematics::CameraModel,
    mut desired: Desired<L, J>,
) -> Result<Servo<M, L, J>, BuildError> {
    if c.sub_goals == Some(false) {
        desired.joints = None;
    }
    let config = ServoConfig {
        law: c.law.into(),
        lambda_per_s: c.lambda_per_s,
        max_joint_speed_rad_s: c.max_joint_speed_rad_s,
        model,
        camera,
    };
    Servo::new(config, desired).map_err(stage_err("controller"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Build;

    struct Section {
        max_joint_speed_rad_s: f64,
        actuator_lag_s: f64,
        substeps: u32,
    }

    /// A scenario of two numbers, and two stages built from it.
    struct Scenario(f64, f64);
    #[derive(Debug, PartialEq)]
    struct Half(f64);
    #[derive(Debug, PartialEq)]
    struct Root(f64);

    fn root(s: &Scenario) -> Result<Root, BuildError> {
        let r = if s.1 >= 0.0 { Ok(s.1.sqrt()) } else { Err(format!("{} has no real root", s.1)) };
        r.map(Root).map_err(stage_err("root"))
    }

    builds!(Scenario { Half => |s: &Scenario| Ok(Half(s.0 / 2.0)), Root => root });

    #[test]
    fn stage_errors_name_what_was_being_built() {
        let e = Err::<(), _>(kinematics::GeometryError::NotFinite { what: "q" }).map_err(stage_err("plant start"));
        assert_eq!(e.unwrap_err().to_string(), "plant start: non-finite value in q");
    }

    #[test]
    fn each_stage_is_built_by_its_function() {
        assert_eq!(Half::build(&Scenario(3.0, 4.0)).unwrap(), Half(1.5));
        assert_eq!(Root::build(&Scenario(3.0, 4.0)).unwrap(), Root(2.0));
        let e = Root::build(&Scenario(3.0, -4.0)).unwrap_err();
        assert!(matches!(&e, BuildError::Stage { what: "root", message } if message == "-4 has no real root"), "{e:?}");
    }

    /// A body whose edges are its state's stamp, joint and velocity, and an
    /// estimator that reads them back as its lines, once a leg is visible.
    struct Shown;
    struct Reader;

    impl camera::Body for Shown {
        type State = JointState<1>;
        type Edges = [f64; 3];

        fn scene(
            &self,
            _: &JointState<1>,
            _: &kinematics::CameraModel,
            _: camera::Shading,
        ) -> Result<camera::Scene, CameraError> {
            Err(CameraError::NeedsRenderer("none"))
        }

        fn edges(
            &self,
            s: &JointState<1>,
            _: &kinematics::CameraModel,
            _: kinematics::NoiseModel,
        ) -> Result<[f64; 3], CameraError> {
            match s.q[0] {
                q if q < 0.0 => Err(CameraError::Robot(kinematics::GeometryError::NotFinite { what: "the leg" })),
                q => Ok([s.stamp_ns as f64, q, s.qdot[0]]),
            }
        }
    }

    impl EstimatorStage for Reader {
        type Edges = [f64; 3];
        type Lines = [f64; 3];

        fn update(&mut self, edges: &[f64; 3]) -> [f64; 3] {
            *edges
        }

        fn update_from_image(&mut self, _: &estimator::GreyImage<'_>, _: u64) -> [f64; 3] {
            [f64::NAN; 3]
        }

        fn resume(&mut self, _: &[f64; 3]) {}
    }

    #[test]
    fn teaching_by_showing_measures_the_true_robot_at_rest_at_the_target() {
        let model = kinematics::CameraModel {
            intrinsics: kinematics::Intrinsics::centred(64, 48, 50.0, 50.0),
            c_from_b: nalgebra::Isometry3::identity(),
        };
        let mut camera = camera::Camera::edges(Shown, model, kinematics::NoiseModel::Ideal).unwrap();
        let q = nalgebra::Vector1::new(0.25);
        assert_eq!(shown(&mut camera, q, &mut Reader).unwrap(), [0.0, 0.25, 0.0]);
        let e = shown(&mut camera, -q, &mut Reader).map_err(teach_err).unwrap_err();
        let cause = CameraError::Robot(kinematics::GeometryError::NotFinite { what: "the leg" });
        let words = format!("the desired features could not be measured at the target: {cause}");
        assert!(matches!(e, BuildError::TeachByShowing { .. }) && e.to_string() == words, "{e}");
    }

    #[test]
    fn the_actuators_are_the_plant_section_s() {
        let section = Section { max_joint_speed_rad_s: 2.5, actuator_lag_s: 0.01, substeps: 3 };
        let a = actuators!(section);
        assert_eq!(a, plant::Actuators { max_joint_speed_rad_s: 2.5, actuator_lag_s: 0.01, substeps: 3 });
    }
}
