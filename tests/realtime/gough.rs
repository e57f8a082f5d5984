//! The Gough–Stewart platform through the four processes in real time:
//! exact edges with the line-joint law, rendered frames with the line law.
//!
//! Guarded by a timeout (a hang guard, generous); no test asserts a time.

use std::path::Path;
use std::time::Duration;

use crate::common::realtime::{assert_clean, options, out_dir, run_name, with_timeout, SERIAL};
use legservo::realtime::run_realtime_with;
use robots::gough::{Gough, GoughScenario};
use robots::Robot;
use scenario::Noise;

fn default_scene() -> GoughScenario {
    GoughScenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/gough.toml"))
        .expect("the default scene loads")
}

#[test]
fn the_gough_converges_through_the_processes() {
    with_timeout(Duration::from_secs(240), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for (noise, law, tag) in [(Noise::Ideal, "line-joint", "gideal"), (Noise::Rendered, "line", "grend")] {
            let (run, out) = (run_name(tag), out_dir(tag));
            let mut s = default_scene();
            s.measurement.noise = noise;
            Gough::set_law(&mut s, law).unwrap();
            s.validate().unwrap();
            let result = run_realtime_with::<Gough>(&s, &out, &options(&run), |_| ());
            assert_clean(&run);
            let m = result.unwrap().summary;
            assert_eq!((m.robot.as_str(), m.mode.as_str()), ("gough", "realtime"));
            assert!(m.stop_reason.is_none(), "{:?}", m.stop_reason);
            let (e, a) = (m.final_error_m, m.final_orientation_error_rad.unwrap());
            eprintln!("{tag}: {e:.3e} m, {a:.3e} rad, {} invalid ticks", m.invalid_ticks);
            // lockstep: 2e-8 m (ideal), 2e-6 m and 5e-5 rad (rendered, measured
            // 2.9e-6 m and 4.9e-5 rad in real time); real time loses the
            // start-up and, rendered, sees a frame every 20-30 ms
            let (pos, rot) = if noise == Noise::Ideal { (1e-6, 1e-5) } else { (3e-5, 5e-4) };
            assert!(e < pos && a < rot, "{tag}: {m:?}");
        }
    });
}
