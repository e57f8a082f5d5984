//! What `supervisor render` and `supervisor bench camera` need of MEPaM
//! ([`crate::frame`]): where its start is, and how a frame's rods and pose
//! estimate are told.

use estimator::{EstimatorStage, GreyImage};

use super::build::Estimator;
use super::model::Pose;
use super::robot::Mepam;
use super::schema::MepamScenario;
use crate::frame::Frames;
use crate::run::MAX_COORDS;

impl Frames for Mepam {
    const LEG: &'static str = "rod";
    const PLACED: &'static str = "platform";

    fn start_at(s: &MepamScenario, pose: &[f64; MAX_COORDS]) -> MepamScenario {
        let mut s = s.clone();
        s.plant.start_position_m = [pose[0], pose[1], pose[2]];
        s.plant.start_rpy_rad = [pose[3], pose[4], pose[5]];
        s
    }

    /// The rods' edge points, and the pose estimate's error and path (or
    /// why there is none).
    fn read_frame(estimator: &mut Estimator, image: &GreyImage<'_>, pose: &[f64; MAX_COORDS]) -> String {
        let truth = Pose::from_array(*pose);
        let estimate = estimator.estimator.update_from_image(image, &mut estimator.detector, estimator.trace.get_mut());
        let mut text = String::new();
        for (i, (points, lines)) in estimator.edge_points().iter().zip(estimator.fitted_edges()).enumerate() {
            let kept = |e: usize| points[e].iter().filter(|(_, k)| *k).count();
            let found = if lines.iter().all(Option::is_some) { "" } else { ", not found" };
            text += &format!("  rod {}        {} + {} edge points{found}\n", i + 1, kept(0), kept(1));
        }
        text += &match &estimate {
            Ok(e) => format!(
                "  estimate     error {:.4} mm, {:.4} mrad ({:?} path)\n",
                (e.fk.pose.position_m - truth.position_m).norm() * 1e3,
                truth.orientation_error_rad(&e.fk.pose) * 1e3,
                e.path
            ),
            Err(e) => format!("  estimate     none: {e}\n"),
        };
        text
    }
}
