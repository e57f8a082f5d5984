//! What every robot of the registry must satisfy: its default scene reads
//! back from its own TOML unchanged (the effective scenario file the stage
//! processes run), its samples carry its id and another robot's decoder
//! refuses them, and its trajectory columns match its joints and pose.

use std::path::Path;

use messages::DecodeError;
use robots::fivebar::Fivebar;
use robots::mepam::Mepam;
use robots::Robot;
use robots::{with_robot, Kind};

fn round_trip<R: Robot>() {
    let origin = &std::path::PathBuf::from(R::default_scenario_path());
    let s = R::parse(R::DEFAULT_SCENARIO, origin).expect("the default scene parses");
    let text = R::to_toml(&s).expect("it serialises");
    let back = R::parse(&text, origin).unwrap_or_else(|e| panic!("{}: {e}\n{text}", R::NAME));
    assert_eq!(format!("{back:?}"), format!("{s:?}"), "{}: the scenario changed on its way through TOML", R::NAME);
    // an override survives the trip too
    let mut changed = s.clone();
    R::set_noise(&mut changed, scenario::Noise::Ideal);
    R::set_duration(&mut changed, 1.25);
    let back = R::parse(&R::to_toml(&changed).unwrap(), origin).unwrap();
    assert_eq!(R::settings(&back).duration_s, 1.25);
    assert_eq!(R::settings(&back).noise, kinematics::NoiseModel::Ideal);
    assert_eq!(R::COLUMNS.joints.len(), R::JOINTS.len());
    assert!(!R::LAWS.is_empty() && !R::experiments().is_empty(), "{}", R::NAME);
}

#[test]
fn every_robot_s_default_scene_survives_its_own_toml() {
    for kind in Kind::ALL {
        with_robot!(kind, R => round_trip::<R>());
    }
}

fn wrong_robot<T: std::fmt::Debug>(r: Result<T, DecodeError>, expected: u32, found: u32) {
    match r {
        Err(DecodeError::WrongRobot { expected: e, found: f, .. }) => assert_eq!((e, f), (expected, found)),
        other => panic!("expected a wrong-robot refusal, got {other:?}"),
    }
}

#[test]
fn a_sample_of_another_robot_is_refused_by_its_id_first() {
    let origin = Path::new("fivebar.toml");
    let s = Fivebar::parse(Fivebar::DEFAULT_SCENARIO, origin).unwrap();
    let plant = Fivebar::plant(&s).unwrap();
    let state = plant::PlantStage::state(&plant);
    let mut w = Fivebar::encode_state(&state, 3);
    assert_eq!(w.robot, Fivebar::ID);
    assert_eq!(Fivebar::decode_state(&w).unwrap(), state);
    // the same bytes, claimed by another robot: refused for the id, whatever the counts say
    w.robot = Mepam::ID;
    wrong_robot(Fivebar::decode_state(&w), Fivebar::ID, Mepam::ID);
    let command = Fivebar::zero_command(5);
    let mut c = Fivebar::encode_command(&command, 1, 9);
    assert_eq!(Fivebar::decode_command(&c).unwrap(), command);
    c.robot = 0;
    wrong_robot(Fivebar::decode_command(&c), Fivebar::ID, 0);

    let mut m = Mepam::parse(Mepam::DEFAULT_SCENARIO, Path::new("mepam.toml")).unwrap();
    Mepam::set_noise(&mut m, scenario::Noise::Ideal);
    let mplant = Mepam::plant(&m).unwrap();
    let mstate = plant::PlantStage::state(&mplant);
    let w = Mepam::encode_state(&mstate, 1);
    wrong_robot(Fivebar::decode_state(&w), Fivebar::ID, Mepam::ID);
    assert!(Mepam::decode_state(&w).is_ok());
    let cam = Mepam::camera(&m).unwrap();
    let edges = camera::CameraStage::observe(&cam, &mstate).unwrap();
    let mut e = Mepam::encode_edges(&edges, 1, 2, 3);
    assert!(Mepam::decode_edges(&e).is_ok());
    e.robot = Fivebar::ID;
    wrong_robot(Mepam::decode_edges(&e), Mepam::ID, Fivebar::ID);
    let mut est = Mepam::estimator(&m).unwrap();
    let lines = estimator::EstimatorStage::update(&mut est, &edges);
    let mut l = Mepam::encode_lines(&lines, 1, 3, 4);
    assert!(Mepam::decode_lines(&l).is_ok());
    l.robot = Fivebar::ID;
    wrong_robot(Mepam::decode_lines(&l), Mepam::ID, Fivebar::ID);
}
