//! A windowed readout is exact: in lockstep, every robot's default scene
//! run on frames read out in the estimator's windows gives, bit for bit,
//! the trajectory and `summary.json` of the same run on whole frames, with
//! every pixel outside the windows set to a poison grey the estimator must
//! never read.

use legservo::lockstep;
use robots::readout::Readout;
use robots::{with_robot, Kind, Robot};

/// Greys outside the windows: the leg's brightness and black, either of
/// which a read would take for an edge of its own.
const POISONS: [u8; 2] = [255, 0];

fn windows_are_exact<R: Robot>(seconds: f64, poison: u8) {
    let mut s = R::parse(R::DEFAULT_SCENARIO, std::path::Path::new("default")).unwrap();
    R::set_duration(&mut s, seconds);
    let mut whole = s.clone();
    R::camera_mut(&mut whole).render.readout = scenario::ReadoutName::Full;
    assert_eq!(R::settings(&s).readout, Readout::Windows, "{}: the default readout", R::NAME);
    let a = lockstep::run::<R>(&whole).unwrap();
    let b = lockstep::run_poisoned::<R>(&s, poison).unwrap();
    let (ca, cb) = (a.readout.unwrap(), b.readout.unwrap());
    assert_eq!(ca.windowed, 0, "{}: a full readout reads no windows", R::NAME);
    let ticks = a.trajectory.len() as u64;
    // every frame but the first in windows: a search that wants a pixel
    // outside them is rare (the robot moves less than the windows' growth)
    assert!(cb.windowed + 1 >= ticks && cb.read_again <= 2 && cb.whole_asked <= 2, "{}: {cb:?}", R::NAME);
    let full_pixels = {
        let k = R::camera(&s).unwrap();
        camera::CameraStage::frame_len(&k).unwrap() as f64
    };
    let share = cb.window_pixels as f64 / cb.windowed as f64 / full_pixels;
    assert!(share < 0.1, "{}: windows hold {:.1} % of a frame", R::NAME, 100.0 * share);
    assert_eq!(a.trajectory.len(), b.trajectory.len());
    for (i, (x, y)) in a.trajectory.iter().zip(&b.trajectory).enumerate() {
        assert_eq!(format!("{x:?}"), format!("{y:?}"), "{}: tick {i} differs (poison {poison})", R::NAME);
    }
    assert_eq!(
        legservo::summary_json::<R>(&a.summary),
        legservo::summary_json::<R>(&b.summary),
        "{}: summary.json",
        R::NAME
    );
}

#[test]
fn windowed_lockstep_runs_are_the_whole_frames_runs_bit_for_bit() {
    for (kind, poison) in Kind::ALL.into_iter().zip(POISONS.into_iter().cycle()) {
        with_robot!(kind, R => windows_are_exact::<R>(0.25, poison));
    }
}
