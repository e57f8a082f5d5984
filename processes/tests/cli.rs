//! The stage binaries' command lines: help, bad input exits with code 2 and
//! names the problem. (The process set itself is tested end to end in the
//! root crate's `tests/realtime.rs`, which spawns these binaries; this test
//! target also makes `cargo test` build them.)

use std::process::Command;

const BINARIES: [&str; 4] = [
    env!("CARGO_BIN_EXE_legservo-plant"),
    env!("CARGO_BIN_EXE_legservo-camera"),
    env!("CARGO_BIN_EXE_legservo-estimator"),
    env!("CARGO_BIN_EXE_legservo-controller"),
];

fn scenario() -> String {
    format!("{}/../scenarios/fivebar.toml", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_stage_explains_its_options() {
    for bin in BINARIES {
        let out = Command::new(bin).arg("--help").output().expect("the binary runs");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{bin}: {text}");
        for option in ["--scenario", "--run", "--heartbeat-ms"] {
            assert!(text.contains(option), "{bin} --help lacks {option}:\n{text}");
        }
    }
}

#[test]
fn a_bad_run_name_is_bad_input() {
    for bin in BINARIES {
        let out = Command::new(bin)
            .args(["--scenario", &scenario(), "--run", "Not/A/Name"])
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bin}: {err}");
        assert!(err.contains("Not/A/Name"), "{bin}: {err}");
    }
}

#[test]
fn a_missing_scenario_is_bad_input_and_named() {
    for bin in BINARIES {
        let out = Command::new(bin)
            .args(["--scenario", "/nonexistent/s.toml", "--run", "x1"])
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bin}: {err}");
        assert!(err.contains("/nonexistent/s.toml"), "{bin}: {err}");
    }
}

/// A scenario file next to the test's others, removed at the end.
fn write_scenario(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("legservo-stage-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_scenario_file_that_fails_validation_or_names_no_robot_is_bad_input() {
    let base = std::fs::read_to_string(scenario()).unwrap();
    let unreachable = write_scenario("unreachable.toml", &base.replace("target_m = [", "target_m = [5.0, 5.0] # ["));
    let hexapod = write_scenario("hexapod.toml", &base.replace("robot = \"fivebar\"", "robot = \"hexapod\""));
    for bin in BINARIES {
        for (path, needle) in [(&unreachable, "target"), (&hexapod, "\"fivebar\", \"mepam\"")] {
            let out = Command::new(bin)
                .args(["--scenario", path.to_str().unwrap(), "--run", "x2"])
                .output()
                .expect("the binary runs");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{bin}: {err}");
            assert!(err.contains(needle) && err.contains(path.to_str().unwrap()), "{bin}: {err}");
        }
    }
    let _ = std::fs::remove_dir_all(unreachable.parent().unwrap());
}

#[test]
fn the_old_override_flags_are_gone_the_file_is_the_scenario() {
    for bin in BINARIES {
        let out = Command::new(bin)
            .args(["--scenario", &scenario(), "--run", "x3", "--target", "0,0.2"])
            .output()
            .expect("the binary runs");
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--target"));
    }
}
