use super::*;

use std::f64::consts::FRAC_PI_4;

use crate::mepam::estimate::MepamEstimatorConfig;
use crate::mepam::scene::mepam_default_camera;
use crate::mepam::scene::{mepam_dome_shading, mepam_scene, MepamLook};
use camera::{Backend, Renderer};

fn x0() -> Pose {
    Pose::new(0.0, 0.0, 0.180, -FRAC_PI_4, 0.0, 0.0)
}

#[test]
fn a_blank_image_gives_no_rod_and_no_guess() {
    let camera = mepam_default_camera();
    let mut est = MepamEstimator::new(MepamEstimatorConfig::new(camera, Mepam::thesis()), &x0()).unwrap();
    let k = camera.intrinsics;
    let frame = vec![20u8; (k.width_px * k.height_px) as usize];
    let image = GreyImage::new(&frame, k.width_px, k.height_px).unwrap();
    let mut detector = MepamRodDetector::new(MepamDetectorConfig::default());
    let mut trace = MepamDetectionTrace::default();
    assert_eq!(detector.detect(&image, &est, Some(&mut trace)), [None; ARMS]);
    assert!(trace.lines.iter().flatten().all(Option::is_none));
    let before = *est.pose();
    let err = est.update_from_image(&image, &mut detector, None).unwrap_err();
    assert!(matches!(err, MepamEstimateError::RodMissing { rod: 1 }), "{err}");
    assert_eq!(est.pose(), &before);
}

/// A rendered frame at X0 (CPU reference renderer, 8 × 8 supersamples, the
/// default scene): the rods' edges within a thousandth of a pixel or so,
/// the pose within 0.05 mm and 1 mrad (measured: 0.02 mm, 0.3 mrad).
#[test]
fn a_rendered_frame_at_x0_gives_the_pose_to_hundredths_of_a_millimetre() {
    let camera = mepam_default_camera();
    let robot = Mepam::thesis();
    let k = camera.intrinsics;
    let scene = mepam_scene(&robot, &x0(), &camera, &MepamLook::default(), mepam_dome_shading()).unwrap();
    let mut frame = vec![0u8; k.width_px as usize * k.height_px as usize];
    Renderer::new(k, Backend::Cpu, 8, camera::Coverage::Supersampled).unwrap().render_into(&scene, &mut frame).unwrap();
    let image = GreyImage::new(&frame, k.width_px, k.height_px).unwrap();
    let mut est = MepamEstimator::new(MepamEstimatorConfig::new(camera, robot), &x0()).unwrap();
    let mut detector = MepamRodDetector::new(MepamDetectorConfig::default());
    let mut trace = MepamDetectionTrace::default();
    let out = est.update_from_image(&image, &mut detector, Some(&mut trace)).unwrap();
    for (rod, points) in trace.points.iter().enumerate() {
        for (edge, p) in points.iter().enumerate() {
            let kept = p.iter().filter(|(_, kept)| *kept).count();
            assert!(kept >= 150, "rod {} edge {edge}: {kept} points", rod + 1);
        }
    }
    let dp = (out.fk.pose.position_m - x0().position_m).norm();
    let dr = (x0().rotation().inverse() * out.fk.pose.rotation()).angle();
    assert!(dp < 5e-5 && dr < 1e-3, "position error {dp} m, orientation error {dr} rad");
}
