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
        for option in ["--scenario", "--run", "--noise", "--heartbeat-ms"] {
            assert!(text.contains(option), "{bin} --help lacks {option}:\n{text}");
        }
    }
}

#[test]
fn a_bad_run_name_is_bad_input() {
    for bin in BINARIES {
        let out = Command::new(bin)
            .args(["--scenario", &scenario(), "--run", "Not/A/Name", "--noise", "ideal"])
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

#[test]
fn an_override_that_breaks_the_scenario_is_bad_input() {
    // The target is out of reach: validation refuses it before anything starts.
    for bin in BINARIES {
        let out = Command::new(bin)
            .args(["--scenario", &scenario(), "--run", "x2", "--target", "5,5", "--noise", "ideal"])
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bin}: {err}");
        assert!(err.contains("target"), "{bin}: {err}");
    }
}
