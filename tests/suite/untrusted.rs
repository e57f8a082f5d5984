//! Property tests on what comes from outside (proptest, seeded, 10 000 cases
//! each): samples from other processes or from a recording (arbitrary
//! bytes into every robot's decoders) and scenario files (mutations of each
//! robot's default scene). Nothing may panic, and what is accepted is
//! finite; what is refused says why (a scenario error names the file).

use std::path::Path;

use camera::CameraStage;
use estimator::EstimatorStage;
use messages::{from_bytes, CommandSample, EdgesSample, FrameHeader, LinesSample, StateSample, Wire};
use plant::PlantStage;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robots::registry::{self, Kind};
use robots::with_robot;
use robots::Robot;

const CASES: u32 = 10_000;

fn runner(seed: u8) -> TestRunner {
    let config = Config { cases: CASES, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// Bytes of exactly `T`'s size, arbitrary, or a valid-looking sample with
/// a few bytes changed or one 8-byte field made NaN, ±∞, huge or −0 (to
/// reach past the first checks).
fn sample_bytes<T: Wire>(valid: T) -> impl Strategy<Value = Vec<u8>> {
    let n = std::mem::size_of::<T>();
    let base = messages::to_bytes(&valid).to_vec();
    let floats = base.clone();
    let special = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e308), Just(-0.0)];
    prop_oneof![
        proptest::collection::vec(any::<u8>(), n..=n),
        proptest::collection::vec((0..n, any::<u8>()), 1..6).prop_map(move |edits| {
            let mut b = base.clone();
            for (i, v) in edits {
                b[i] = v;
            }
            b
        }),
        // a non-finite or huge number in place of any 8-byte field
        (0..n / 8, special).prop_map(move |(k, v)| {
            let mut b = floats.clone();
            b[8 * k..8 * k + 8].copy_from_slice(&v.to_le_bytes());
            b
        }),
    ]
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn decoders<R: Robot>() {
    let mut s =
        R::parse(R::DEFAULT_SCENARIO, Path::new(&R::default_scenario_path())).expect("the default scene parses");
    R::set_noise(&mut s, scenario::Noise::Ideal);
    let state = R::plant(&s).expect("the default plant builds").state();
    let edges = R::camera(&s).expect("the camera builds").observe(&state).expect("the legs are in view");
    let lines = R::estimator(&s).expect("the estimator builds").update(&edges);
    let wire_state = R::encode_state(&state, 1);
    let command = R::zero_command(R::state_stamp_ns(&state));
    let wire_command = R::encode_command(&command, 1, 5);
    // the samples the edits start from are valid
    let base = (R::decode_state(&wire_state).err(), R::decode_command(&wire_command).err());
    assert!(base.0.is_none() && base.1.is_none(), "{}: {base:?}", R::NAME);
    // a runner runs its cases once: each decoder gets a fresh one
    let mut seeds = 100u8..;
    let mut r = || runner(seeds.next().expect("seeds"));
    let accepted = std::cell::Cell::new(0u32);
    let took = |ok: bool| accepted.set(accepted.get() + u32::from(ok));
    // each decoder takes some of the cases (edits of a valid sample that
    // keep it valid: a stamp, a residual) and refuses most (the strategy
    // is half arbitrary bytes): both sides are reached, and nothing panics
    let counted = |what: &str, accepted: &std::cell::Cell<u32>| {
        let n = accepted.replace(0);

        assert!(n > 50 && n < CASES / 2 + CASES / 4, "{}: {what}: {n} of {CASES} accepted", R::NAME);
    };
    r().run(&sample_bytes(wire_state), |b| {
        let decoded = R::decode_state(&from_bytes::<StateSample>(&b).expect("exact size"));
        if let Ok(d) = &decoded {
            prop_assert!(finite(&R::joints(d).0) && finite(&R::joints(d).1));
        }
        took(decoded.is_ok());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{}: state: {e}", R::NAME));
    counted("state", &accepted);
    r().run(&sample_bytes(wire_command), |b| {
        let decoded = R::decode_command(&from_bytes::<CommandSample>(&b).expect("exact size"));
        if let Ok(c) = &decoded {
            prop_assert!(finite(&R::command_joints(c)));
        }
        took(decoded.is_ok());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{}: command: {e}", R::NAME));
    counted("command", &accepted);
    r().run(&sample_bytes(R::encode_lines(&lines, 1, 2, 3)), |b| {
        let decoded = R::decode_lines(&from_bytes::<LinesSample>(&b).expect("exact size"));
        if let Ok(l) = &decoded {
            if let Some(p) = R::estimated_pose(l) {
                prop_assert!(finite(&p));
            }
        }
        took(decoded.is_ok());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{}: lines: {e}", R::NAME));
    counted("lines", &accepted);
    r().run(&sample_bytes(R::encode_edges(&edges, 1, 2, 3)), |b| {
        took(R::decode_edges(&from_bytes::<EdgesSample>(&b).expect("exact size")).is_ok());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{}: edges: {e}", R::NAME));
    counted("edges", &accepted);
    // the windows an estimator asks the camera for: every accepted one
    // rasterises within the image
    let mut asked = kinematics::Windows::default();
    let n = kinematics::nalgebra::Vector2::new(0.6, 0.8);
    asked.push(kinematics::windows::band(&[40.0, 30.0].into(), &[300.0, -165.0].into(), &n, 6.5, 1.0));
    asked.push(kinematics::windows::band(&[500.0, 400.0].into(), &[520.0, 900.0].into(), &[1.0, 0.0].into(), 9.0, 2.0));
    let buffers = std::cell::RefCell::new((kinematics::Windows::default(), kinematics::RowSpans::default()));
    let (w, h) = (1280, 1024);
    r().run(&sample_bytes(messages::WindowsSample::new(R::ID, 1, &asked)), |b| {
        let sample = from_bytes::<messages::WindowsSample>(&b).expect("exact size");
        let (windows, spans) = &mut *buffers.borrow_mut();
        let decoded = sample.decode_into(R::ID, windows);
        if decoded.is_ok() {
            spans.build(windows, w, h);
            prop_assert!(spans.pixels() <= u64::from(w * h));
            prop_assert!(windows.quads.iter().flatten().all(|p| p.x.is_finite() && p.y.is_finite()));
        }
        took(decoded.is_ok());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{}: windows: {e}", R::NAME));
    counted("windows", &accepted);
}

#[test]
fn every_decoder_takes_arbitrary_bytes_without_panicking() {
    for kind in Kind::ALL {
        with_robot!(kind, R => decoders::<R>());
    }
    // a wrong length is refused by name, whatever the bytes
    runner(2)
        .run(&proptest::collection::vec(any::<u8>(), 0..400), |b| {
            for err in [
                from_bytes::<StateSample>(&b).err().map(|e| (e, StateSample::NAME, std::mem::size_of::<StateSample>())),
                from_bytes::<FrameHeader>(&b).err().map(|e| (e, FrameHeader::NAME, std::mem::size_of::<FrameHeader>())),
            ]
            .into_iter()
            .flatten()
            {
                prop_assert!(b.len() != err.2 && err.0.to_string().contains(err.1));
            }
            Ok(())
        })
        .unwrap();
}

/// One edit of a scenario's text.
#[derive(Debug, Clone)]
enum Edit {
    DeleteLine(usize),
    DuplicateLine(usize),
    /// Replace the `k`-th number with a value.
    Number(usize, String),
    /// Replace the `k`-th quoted string.
    Text(usize, String),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let number = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-0.0".to_string()),
        Just("0".to_string()),
        (-10i64..10).prop_map(|v| v.to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
    ];
    prop_oneof![
        (0..200usize).prop_map(Edit::DeleteLine),
        (0..200usize).prop_map(Edit::DuplicateLine),
        (0..400usize, number).prop_map(|(k, v)| Edit::Number(k, v)),
        (0..40usize, "[a-z+-]{0,12}").prop_map(|(k, v)| Edit::Text(k, v)),
        (0..8000usize).prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, e: &Edit) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match e {
        Edit::DeleteLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            lines.iter().enumerate().filter(|(k, _)| *k != i).map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
        }
        Edit::DuplicateLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            let mut out: Vec<&str> = lines.clone();
            out.insert(i, lines[i]);
            out.join("\n")
        }
        Edit::Number(k, v) => {
            let re_like: Vec<(usize, usize)> = number_spans(text);
            match re_like.get(k % re_like.len().max(1)) {
                Some(&(a, b)) => format!("{}{v}{}", &text[..a], &text[b..]),
                None => text.to_string(),
            }
        }
        Edit::Text(k, v) => {
            let quotes: Vec<usize> = text.match_indices('"').map(|(i, _)| i).collect();
            let pairs: Vec<(usize, usize)> = quotes.chunks(2).filter(|c| c.len() == 2).map(|c| (c[0], c[1])).collect();
            match pairs.get(k % pairs.len().max(1)) {
                Some(&(a, b)) => format!("{}\"{v}\"{}", &text[..a], &text[b + 1..]),
                None => text.to_string(),
            }
        }
        Edit::Truncate(n) => text.chars().take(*n).collect(),
        _ => text.to_string(),
    }
}

/// Byte spans of the numbers in `text` (outside comments).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let starts = (b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
            if starts {
                let j = (i + 1..b.len())
                    .find(|&j| !(b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E' | b'-' | b'+')))
                    .unwrap_or(b.len());
                out.push((offset + i, offset + j));
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    out
}

/// Whether every setting of a validated scenario is finite and in range:
/// what validation lets through must be usable by every stage.
fn check<R: Robot>(s: R::Scenario) -> Result<(), String> {
    R::validate(&s).map_err(|e| e.to_string())?;
    let st = R::settings(&s);
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let k = st.intrinsics;
    let sup = st.supervision;
    let pose_ok = st.c_from_b.is_some_and(|iso| {
        let (t, q) = (iso.translation.vector, iso.rotation.coords);
        t.iter().chain(q.iter()).all(|v| v.is_finite()) && (q.norm() - 1.0).abs() < 1e-9
    });
    let checks: [(&str, bool); 14] = [
        ("period_s", positive(st.period_s) && st.period_s <= 1.0),
        ("duration_s", positive(st.duration_s) && st.duration_s >= st.period_s),
        ("max_joint_speed", positive(st.max_joint_speed_rad_s)),
        ("lambda_per_s", positive(st.lambda_per_s)),
        ("tolerance_m", positive(st.tolerance_m)),
        ("tolerance_rad", st.tolerance_rad.is_none_or(positive)),
        ("focal lengths", positive(k.fx) && positive(k.fy) && k.skew.is_finite()),
        ("image size", k.width_px > 0 && k.height_px > 0 && k.width_px <= 16384 && k.height_px <= 16384),
        ("principal point", k.u0.is_finite() && k.v0.is_finite()),
        ("camera pose", pose_ok),
        ("frame rate", st.frame_rate_hz.is_none_or(positive)),
        (
            "supervision ages",
            positive(sup.max_lines_age_s) && positive(sup.max_state_age_s) && positive(sup.command_timeout_s),
        ),
        ("hang timeout", positive(sup.hang_timeout_s)),
        ("start and target", finite(&st.start) && finite(&st.target)),
    ];
    match checks.iter().find(|(_, ok)| !ok) {
        Some((what, _)) => Err(format!("validated but {what} is unusable: {st:?}")),
        None => Ok(()),
    }
}

#[test]
fn mutated_scenario_files_are_refused_by_name_or_usable() {
    let origin = Path::new("mutated.toml");
    for (i, kind) in Kind::ALL.into_iter().enumerate() {
        let (name, text) = with_robot!(kind, R => (R::NAME, R::DEFAULT_SCENARIO));
        let edits = proptest::collection::vec(edit(), 1..4);
        let (accepted, refused) = (std::cell::Cell::new(0u32), std::cell::Cell::new(0u32));
        runner(10 + i as u8)
            .run(&edits, |edits| {
                let mutated = edits.iter().fold(text.to_string(), |t, e| apply(&t, e));
                let parsed = registry::robot_of(&mutated, origin).and_then(|kind| {
                    let scene = registry::Scene { kind, text: mutated.clone(), origin: origin.to_path_buf() };
                    robots::with_scenario!(scene, R, s => check::<R>(s))
                });
                match parsed {
                    Err(e) => prop_assert!(e.to_string().contains("mutated.toml"), "{e}"),
                    Ok(Err(e)) => prop_assert!(e.contains("mutated.toml"), "{e}"),
                    Ok(Ok(())) => accepted.set(accepted.get() + 1),
                }
                refused.set(refused.get() + 1);
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // the edits reach both sides: harmless ones (a comment, a value in
        // range) and refused ones
        let (a, all) = (accepted.get(), refused.get());
        assert!(a > 100 && all - a > 1000, "{name}: {a} accepted of {all}");
    }
}
