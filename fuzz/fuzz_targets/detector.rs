//! Every robot's estimator on arbitrary frames: the first four bytes give
//! the frame's width and height (so frames of the wrong size come too), the
//! rest its pixels, repeated to fill it. Nothing may panic, and a valid
//! leg's line is finite.

#![no_main]

use std::path::Path;

use estimator::{EstimatorStage, GreyImage};
use libfuzzer_sys::fuzz_target;
use robots::{with_robot, Kind};
use robots::Robot;

fn detect<R: Robot>(data: &[u8]) {
        let [a, b, c, d, rest @ ..] = data else { return };
        let (w, h) = (u32::from(u16::from_le_bytes([*a, *b])) % 2048, u32::from(u16::from_le_bytes([*c, *d])) % 2048);
        if rest.is_empty() {
            return;
        }
        let pixels: Vec<u8> = rest.iter().copied().cycle().take((w * h) as usize).collect();
        let Some(image) = GreyImage::new(&pixels, w, h) else { return };
        let mut s = R::parse(R::DEFAULT_SCENARIO, Path::new(&R::default_scenario_path())).expect("the default scene");
        R::set_noise(&mut s, scenario::Noise::Rendered);
        let mut estimator = R::estimator(&s).expect("the estimator");
        let lines = estimator.update_from_image(&image, 1);
        let wire = R::encode_lines(&lines, 1, 0, 0);
        for leg in &wire.legs[..wire.leg_count as usize] {
            assert!(leg.valid == 0 || leg.u.iter().chain(&leg.h).all(|v| v.is_finite()), "{leg:?}");
        }
}

fuzz_target!(|data: &[u8]| {
    for kind in Kind::ALL {
        with_robot!(kind, R => detect::<R>(data));
    }
});
