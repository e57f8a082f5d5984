//! `--record FILE.mcap` and `supervisor replay`: a lockstep recording read
//! back with the `mcap` reader (topics, counts, log times, image sizes,
//! attachments), a cut-off file read up to its last chunk, and the replay
//! bit for bit (rendered frames and exact edges, every robot), with changed
//! settings, and refusals.

use crate::common;

use std::path::Path;

use common::{json, supervisor, temp_dir, text};
use foxglove::messages::{ImageAnnotations, RawImage};
use foxglove::Decode;
use legservo::record::{topic, SCENARIO_ATTACHMENT, SUMMARY_ATTACHMENT};
use messages::{FrameHeader, Wire};

/// `scenarios/NAME.toml` shortened to `seconds`, written into `dir`.
fn short_scenario(dir: &Path, name: &str, seconds: f64, noise: &str) -> String {
    let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml")))
        .unwrap()
        .replace("duration_s = 3.0", &format!("duration_s = {seconds}"))
        .replace("noise = \"rendered\"", &format!("noise = \"{noise}\""));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, base).unwrap();
    path.display().to_string()
}

/// Runs `scenario` in lockstep with `--record`; the recording's path and the summary.
fn record(dir: &Path, scenario: &str, extra: &[&str]) -> (String, serde_json::Value) {
    let (mcap, out) = (dir.join("run.mcap"), dir.join("out"));
    let (mcap, out) = (mcap.display().to_string(), out.display().to_string());
    let mut args = vec!["run", scenario, "--lockstep", "--record", &mcap, "--out", &out];
    args.extend_from_slice(extra);
    let o = supervisor(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("recording: "), "{}", text(&o));
    (mcap, json(&Path::new(&out).join("summary.json")))
}

fn replay(args: &[&str]) -> (bool, Option<i32>, String) {
    let mut all = vec!["replay"];
    all.extend_from_slice(args);
    let o = supervisor(&all);
    (o.status.success(), o.status.code(), text(&o))
}

#[test]
fn a_rendered_lockstep_recording_reads_back_and_replays_bit_for_bit() {
    let dir = temp_dir("record-fivebar");
    let scenario = short_scenario(&dir, "fivebar", 0.4, "rendered");
    let (mcap, summary) = record(&dir, &scenario, &["--record-every", "2"]);
    let ticks = summary["ticks"].as_u64().unwrap() as usize;
    assert_eq!(ticks, 400);

    let bytes = std::fs::read(&mcap).unwrap();
    let rec = recording::read(&bytes).unwrap();
    assert!(rec.complete && rec.cut_off.is_none(), "{:?}", rec.cut_off);
    assert_eq!(rec.profile, "legservo");
    let counts = rec.counts();
    assert!(counts.len() >= 5, "{counts:?}");
    // every tick's state, frame and lines, and the final state's; a command per tick
    for (t, n) in [(topic::STATE, ticks + 1), (topic::FRAME, ticks + 1), (topic::LINES, ticks + 1)] {
        assert_eq!(counts.get(t), Some(&n), "{t}: {counts:?}");
    }
    assert_eq!(counts.get(topic::COMMAND), Some(&ticks));
    assert_eq!(counts.get(topic::TICK), Some(&(ticks + 1)));
    assert_eq!(counts.get(topic::IMAGE), Some(&(ticks / 2 + 1)), "every second frame as an image");
    assert!(rec.messages.windows(2).all(|w| w[0].log_time_ns <= w[1].log_time_ns), "log times go forward");
    assert_eq!(rec.messages.last().unwrap().log_time_ns, 400_000_000, "log time is the simulated time");
    let header_len = std::mem::size_of::<FrameHeader>();
    for m in rec.topic(topic::FRAME) {
        assert_eq!(m.schema, FrameHeader::NAME);
        assert_eq!(m.data.len(), header_len + 1280 * 1024);
    }
    let images: Vec<_> = rec.topic(topic::IMAGE).collect();
    assert_eq!(images[0].schema, "foxglove.RawImage");
    let image = RawImage::decode(&images[0].data[..]).unwrap();
    assert_eq!(
        (image.width, image.height, image.encoding.as_str(), image.data.len()),
        (1280, 1024, "mono8", 1280 * 1024)
    );
    assert!(rec.schemas[FrameHeader::NAME].starts_with(b"legservo.FrameHeader.v3"));
    // over each shown frame: the two legs' axes and the edge points the fits used
    let legs = ImageAnnotations::decode(&rec.topic(topic::LEG_AXES).next().unwrap().data[..]).unwrap();
    assert_eq!(rec.topic(topic::LEG_AXES).count(), ticks / 2 + 1);
    let kind =
        |t: foxglove::messages::points_annotation::Type| legs.points.iter().filter(move |p| p.r#type == t as i32);
    use foxglove::messages::points_annotation::Type;
    let lines: Vec<_> = kind(Type::LineList).collect();
    assert_eq!(lines.len(), 3, "two axes and one list of fitted edges: {legs:?}");
    assert_eq!(lines[2].points.len(), 2 * 4, "two fitted edges per leg");
    assert!(kind(Type::Points).map(|p| p.points.len()).sum::<usize>() > 500, "edge points");
    // in 3-D: the robot's cylinders as the camera drew them (four links, two
    // base joints), and the estimated lines
    let scene = foxglove::messages::SceneUpdate::decode(&rec.topic(topic::LEGS_3D).next().unwrap().data[..]).unwrap();
    let robot = scene.entities.iter().find(|e| e.id == "robot").expect("a robot entity");
    assert!(robot.cylinders.len() >= 4, "{robot:?}");
    let distal = robot.cylinders.iter().filter(|c| (c.size.unwrap().x - 0.02).abs() < 1e-12).count();
    assert!(distal >= 2, "the distal legs, 1 cm in radius: {robot:?}");
    assert!(scene.entities.iter().any(|e| e.id == "leg-lines" && e.lines[0].points.len() == 4));
    let attached = String::from_utf8(rec.attachments[SCENARIO_ATTACHMENT].clone()).unwrap();
    assert!(attached.contains("duration_s = 0.4"), "{attached}");
    let written = std::fs::read(dir.join("out/summary.json")).unwrap();
    assert_eq!(rec.attachments[SUMMARY_ATTACHMENT], written, "the summary as written");
    assert_eq!(rec.metadata["run"]["robot"], "fivebar");
    assert_eq!(rec.metadata["run"]["mode"], "lockstep");

    // the replay: bit for bit
    let csv = dir.join("replay");
    let (ok, _, out) = replay(&[&mcap, "--out", &csv.display().to_string()]);
    assert!(ok, "{out}");
    assert!(out.contains("lines:    401 of 401 identical") && out.contains("commands: 400 of 400 identical"), "{out}");
    assert!(out.contains("bit-exact"), "{out}");
    let rows = std::fs::read_to_string(csv.join("replay.csv")).unwrap();
    assert_eq!(rows.lines().count(), 402);

    // another gain: the same lines (the frames are the recorded ones), other commands
    let (ok, _, out) = replay(&[&mcap, "--set", "controller.lambda_per_s=2", "--out", &csv.display().to_string()]);
    assert!(ok, "{out}");
    assert!(out.contains("lines:    401 of 401 identical") && !out.contains("commands: 400 of 400"), "{out}");
    assert!(out.contains("largest changes") && out.contains("differs"), "{out}");

    // a file cut off by a crash: read and replayed up to its last chunk
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let part = recording::read(&std::fs::read(&cut).unwrap()).unwrap();
    assert!(!part.complete && part.cut_off.is_some());
    let n = part.topic(topic::LINES).count();
    assert!(n > 100 && n < ticks, "{n}");
    assert!(part.messages.windows(2).all(|w| w[0].log_time_ns <= w[1].log_time_ns));
    let (ok, _, out) = replay(&[&cut.display().to_string(), "--out", &csv.display().to_string()]);
    assert!(ok && out.contains("cut off") && out.contains("bit-exact"), "{out}");

    // refusals: not a recording, a bad setting, a scenario of another robot
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap();
    let (ok, code, out) = replay(&[&junk.display().to_string()]);
    assert!(!ok && code == Some(2) && out.contains("junk.mcap") && out.contains("not an MCAP file"), "{out}");
    let (_, code, out) = replay(&[&mcap, "--set", "controller.lambda_per_s"]);
    assert!(code == Some(2) && out.contains("KEY=VALUE"), "{out}");
    let (_, code, out) = replay(&[&mcap, "--set", "controller.no_such_key=1"]);
    assert!(code == Some(2) && out.contains("no_such_key"), "{out}");
    let (_, code, out) = replay(&[&mcap, "--scenario", "scenarios/mepam.toml"]);
    assert!(code == Some(2) && out.contains("recorded with robot \"fivebar\""), "{out}");
}

#[test]
fn exact_edge_recordings_of_every_robot_replay_bit_for_bit() {
    for robot in ["fivebar", "mepam", "delta"] {
        let dir = temp_dir(&format!("edges-{robot}"));
        let scenario = short_scenario(&dir, robot, 0.3, "thesis-rounding");
        let (mcap, summary) = record(&dir, &scenario, &[]);
        let ticks = summary["ticks"].as_u64().unwrap() as usize;
        let rec = recording::read(&std::fs::read(&mcap).unwrap()).unwrap();
        assert_eq!(rec.counts().get(topic::EDGES), Some(&(ticks + 1)), "{robot}");
        assert_eq!(rec.counts().get(topic::FRAME), None, "{robot}");
        let (ok, _, out) = replay(&[&mcap, "--out", &dir.display().to_string()]);
        assert!(ok && out.contains("bit-exact"), "{robot}: {out}");
        assert!(out.contains(&format!("commands: {ticks} of {ticks} identical")), "{robot}: {out}");
    }
}

/// `rec`'s raw messages, `order`ed, with `scenario` attached, written to
/// `path` as a recording of its own (the run metadata kept).
fn rewrite(
    rec: &recording::Recording,
    path: &Path,
    scenario: &[u8],
    order: impl Fn(&mut Vec<&recording::RecordedMessage>),
) {
    let mut r = recording::Recorder::create(path).unwrap();
    r.attach(SCENARIO_ATTACHMENT, "application/toml", 0, scenario).unwrap();
    r.metadata("run", rec.metadata["run"].clone()).unwrap();
    let mut raw: Vec<&recording::RecordedMessage> =
        rec.messages.iter().filter(|m| m.topic.starts_with("/raw/")).collect();
    order(&mut raw);
    for m in raw {
        let layout = String::from_utf8(rec.schemas[&m.schema].clone()).unwrap();
        r.raw(&m.topic, &m.schema, || layout, m.log_time_ns, m.publish_time_ns, &[&m.data]).unwrap();
    }
    r.finish().unwrap();
}

/// The offset of the `n`-th chunk record (opcode 0x06) of an MCAP file and its length.
fn chunk(bytes: &[u8], n: usize) -> (usize, usize) {
    let (mut at, mut seen) = (8, 0);
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            if seen == n {
                return (at, 9 + len);
            }
            seen += 1;
        }
        at += 9 + len;
    }
    panic!("fewer than {} chunks", n + 1)
}

/// A recording that cannot be replayed as recorded ends with an exit code
/// and a message of its own: a damaged chunk (3; not taken for a cut-off
/// tail), messages out of order (4), a replay whose output differs (5).
#[test]
fn a_damaged_reordered_or_diverging_recording_fails_with_its_own_code() {
    let dir = temp_dir("replay-failures");
    let scenario = short_scenario(&dir, "fivebar", 0.3, "thesis-rounding");
    let (mcap, _) = record(&dir, &scenario, &[]);
    let bytes = std::fs::read(&mcap).unwrap();
    let rec = recording::read(&bytes).unwrap();
    let attached = rec.attachments[SCENARIO_ATTACHMENT].clone();
    let out = dir.join("replays").display().to_string();

    // one byte of the second chunk's compressed records flipped
    let (at, len) = chunk(&bytes, 1);
    let mut damaged = bytes.clone();
    damaged[at + len - 3] ^= 0x5a;
    let file = dir.join("damaged.mcap");
    std::fs::write(&file, &damaged).unwrap();
    let (_, code, text) = replay(&[&file.display().to_string(), "--out", &out]);
    assert_eq!(code, Some(3), "{text}");
    assert!(
        text.contains("damaged.mcap") && text.contains("damaged (not cut off)") && text.contains("chunk"),
        "{text}"
    );

    // the first lines before the first edges they come from
    let file = dir.join("reordered.mcap");
    rewrite(&rec, &file, &attached, |raw| {
        let edges = raw.iter().position(|m| m.topic == topic::EDGES).unwrap();
        let lines = raw.iter().position(|m| m.topic == topic::LINES).unwrap();
        raw.swap(edges, lines);
    });
    let (_, code, text) = replay(&[&file.display().to_string(), "--out", &out]);
    assert_eq!(code, Some(4), "{text}");
    assert!(text.contains(&format!("on {} comes before the frame or edges it needs", topic::LINES)), "{text}");

    // the same messages in order: bit-exact (the rewriting is not what fails)
    let file = dir.join("rewritten.mcap");
    rewrite(&rec, &file, &attached, |_| ());
    let (ok, code, text) = replay(&[&file.display().to_string(), "--out", &out]);
    assert!(ok && text.contains("bit-exact"), "{code:?}: {text}");

    // the code's output changed: the recorded scenario now says another gain
    let file = dir.join("diverging.mcap");
    let recorded = String::from_utf8(attached).unwrap();
    let other = recorded.replace("lambda_per_s = 5.0", "lambda_per_s = 5.5");
    assert_ne!(other, recorded, "the recorded scenario names its gain");
    rewrite(&rec, &file, other.as_bytes(), |_| ());
    let (_, code, text) = replay(&[&file.display().to_string(), "--out", &out]);
    assert_eq!(code, Some(5), "{text}");
    assert!(text.contains("the replay differs from the recording") && text.contains("commands"), "{text}");
}
