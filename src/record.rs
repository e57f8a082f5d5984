//! `--record FILE.mcap`: one recorder for every robot, in lockstep and in
//! real time.
//!
//! Raw channels (`/raw/…`) carry every sample's wire bytes, as the stages
//! exchange them (`messages::wire`), which `supervisor replay` reads back.
//! Viewing channels carry the same run in Foxglove's schemas: the frames
//! (`/camera/image`, mono8, every `--record-every`-th), the calibration
//! beside them, the estimated leg axes and, in lockstep, the edge points
//! the fits kept and rejected and the fitted edges over them (`/camera/legs`, `ImageAnnotations`), the legs' lines in 3-D (`/legs`, `SceneUpdate` in the
//! camera frame), the base → camera, true and estimated end-effector frames
//! (`/tf`), and JSON series a plot panel reads (`/run/tick`: joints,
//! commands, errors, feature error; `/run/latency` in real time).
//! The effective scenario is attached at the start, the summary at the end.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use crate::record_scene::clip_image_line;
use estimator::EstimatorStage;
use foxglove::messages::{
    line_primitive, points_annotation, CameraCalibration, Color, FrameTransform, FrameTransforms, ImageAnnotations,
    LinePrimitive, Point2, Point3, PointsAnnotation, Quaternion, RawImage, SceneEntity, SceneUpdate, Timestamp,
    Vector3 as FgVector3,
};
use kinematics::Intrinsics;
use messages::wire::{layout, to_bytes, Wire};
use messages::{CommandSample, EdgesSample, FrameHeader, HeartbeatSample, LinesSample, StateSample};
use nalgebra::{Isometry3, Vector3};
use processes::recorder::Raw;
use recording::{JsonSchema, RecordError, Recorder};
use robots::{Robot, Sample, MAX_COORDS};

/// The raw topics, one per wire type.
pub mod topic {
    pub const STATE: &str = "/raw/state";
    pub const FRAME: &str = "/raw/frame";
    pub const EDGES: &str = "/raw/edges";
    pub const LINES: &str = "/raw/lines";
    pub const COMMAND: &str = "/raw/command";
    pub const HEARTBEAT: &str = "/raw/heartbeat";
    pub const IMAGE: &str = "/camera/image";
    pub const CALIBRATION: &str = "/camera/calibration";
    pub const LEG_AXES: &str = "/camera/legs";
    pub const LEGS_3D: &str = "/legs";
    pub const TF: &str = "/tf";
    pub const TICK: &str = "/run/tick";
    pub const LATENCY: &str = "/run/latency";
}

/// `--record FILE.mcap [--record-every N] [--live [--live-port P]]`.
#[derive(Debug, Clone)]
pub struct Record {
    /// The MCAP file (`None`: a live view only).
    pub path: Option<std::path::PathBuf>,
    pub every: u64,
    /// Serve the channels on a local Foxglove WebSocket at this port.
    pub live: Option<u16>,
}

impl Record {
    /// Every sample into `path`.
    pub fn file(path: std::path::PathBuf) -> Self {
        Self { path: Some(path), every: 1, live: None }
    }

    /// What the run's outputs say about it.
    pub fn describe(&self) -> String {
        let file = self.path.as_ref().map(|p| p.display().to_string());
        let live = self.live.map(|port| format!("live view on ws://127.0.0.1:{port}"));
        file.into_iter().chain(live).collect::<Vec<_>>().join(", ")
    }

    /// The recorder of a run of `s` in `mode` (`lockstep` or `realtime`).
    pub fn create<R: Robot>(&self, s: &R::Scenario, mode: &str) -> Result<RunRecorder<R>, RecordError> {
        let label = self.path.clone().unwrap_or_else(|| "live view".into());
        let toml = R::to_toml(s).map_err(|message| RecordError::Encode {
            path: label,
            topic: SCENARIO_ATTACHMENT.into(),
            message,
        })?;
        let live = self.live.map(recording::Live::start).transpose()?;
        let rec = match (&self.path, live) {
            (Some(path), live) => {
                let rec = Recorder::create(path)?;
                match live {
                    Some(l) => rec.with_live(l),
                    None => rec,
                }
            }
            (None, Some(live)) => Recorder::live_only(live),
            (None, None) => {
                return Err(RecordError::Live { message: "neither a file nor a live view was asked for".into() })
            }
        };
        if let Some(url) = rec.live_url() {
            eprintln!("live view: {url} (Foxglove: Open connection → Foxglove WebSocket)");
        }
        RunRecorder::with_recorder(rec, s, &toml, mode, self.every)
    }
}

/// The attachment names.
pub const SCENARIO_ATTACHMENT: &str = "scenario.toml";
pub const SUMMARY_ATTACHMENT: &str = "summary.json";

const TICK_SCHEMA: JsonSchema = JsonSchema {
    name: "legservo.Tick",
    schema: r#"{"type":"object","title":"legservo.Tick","properties":{
"t_s":{"type":"number","description":"run time (s)"},
"joints":{"type":"array","items":{"type":"string"}},
"q":{"type":"array","items":{"type":"number"},"description":"measured joint positions (rad)"},
"qdot_cmd":{"type":"array","items":{"type":"number"},"description":"commanded joint velocities (rad/s)"},
"pose":{"type":"array","items":{"type":"number"},"description":"true pose (robot's coordinates)"},
"estimate":{"type":["array","null"],"items":{"type":"number"},"description":"pose from the lines"},
"error_m":{"type":"number","description":"true position error from the target (m)"},
"orientation_error_rad":{"type":["number","null"]},
"feature_error":{"type":["number","null"],"description":"norm of the law's feature error"},
"saturated":{"type":"boolean"},"valid":{"type":"boolean"}}}"#,
};

const LATENCY_SCHEMA: JsonSchema = JsonSchema {
    name: "legservo.Latency",
    schema: r#"{"type":"object","title":"legservo.Latency","properties":{
"state_stamp_ns":{"type":"integer"},
"state_to_lines_ms":{"type":"number","description":"plant state → lines published (ms)"},
"state_to_command_ms":{"type":"number","description":"plant state → command issued (ms)"}}}"#,
};

#[derive(serde::Serialize)]
struct Tick<'a> {
    t_s: f64,
    joints: &'a [&'a str],
    q: &'a [f64],
    qdot_cmd: &'a [f64],
    pose: &'a [f64],
    estimate: Option<&'a [f64]>,
    error_m: f64,
    orientation_error_rad: Option<f64>,
    feature_error: Option<f64>,
    saturated: bool,
    valid: bool,
}

#[derive(serde::Serialize)]
struct Latency {
    state_stamp_ns: u64,
    state_to_lines_ms: Option<f64>,
    state_to_command_ms: Option<f64>,
}

fn stamp(ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32))
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A run's recording; the first write error stops it (the run goes on,
/// and `finish` reports the error).
pub struct RunRecorder<R: Robot> {
    rec: Option<Recorder<BufWriter<File>>>,
    error: Option<RecordError>,
    every: u64,
    frames: u64,
    show_next_lines: bool,
    intrinsics: Intrinsics,
    c_from_b: Option<Isometry3<f64>>,
    /// The edge points of the frame whose lines come next (kept, rejected),
    /// and its fitted edges as segments across the image.
    points: (Vec<Point2>, Vec<Point2>),
    edges: Vec<Point2>,
    /// The scenario (the true robot and camera draw `/legs`' cylinders).
    scenario: R::Scenario,
    /// The newest state recorded.
    state: Option<StateSample>,
    /// In real time, with rendered frames: the robot's estimator run here on
    /// each shown frame, for the edge points its fits use (they do not
    /// cross the wire).
    detector: Option<R::Estimator>,
    /// The windows a shown frame holds, and their pixels (what its
    /// detection may read).
    windows: kinematics::Windows,
    spans: kinematics::RowSpans,
}

impl<R: Robot> RunRecorder<R> {
    /// Creates `path` (owner-only permissions) with the effective scenario
    /// `scenario_toml` attached; `mode` is `lockstep` or `realtime`;
    /// images every `every`-th frame (raw frames all the same).
    pub fn create(
        path: &Path,
        s: &R::Scenario,
        scenario_toml: &str,
        mode: &str,
        every: u64,
    ) -> Result<Self, RecordError> {
        Self::with_recorder(Recorder::create(path)?, s, scenario_toml, mode, every)
    }

    /// As [`RunRecorder::create`], into `rec` (a file, a live view or both).
    pub fn with_recorder(
        mut rec: Recorder<BufWriter<File>>,
        s: &R::Scenario,
        scenario_toml: &str,
        mode: &str,
        every: u64,
    ) -> Result<Self, RecordError> {
        let settings = R::settings(s);
        rec.attach(SCENARIO_ATTACHMENT, "application/toml", 0, scenario_toml.as_bytes())?;
        let meta = BTreeMap::from([
            ("robot".to_string(), R::NAME.to_string()),
            ("mode".to_string(), mode.to_string()),
            ("scenario".to_string(), settings.name.to_string()),
            ("law".to_string(), settings.law.to_string()),
            ("period_s".to_string(), format!("{}", settings.period_s)),
            ("joints".to_string(), R::JOINTS.join(",")),
            ("pose".to_string(), R::POSE.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(",")),
            ("legservo".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ]);
        rec.metadata("run", meta)?;
        Ok(Self {
            rec: Some(rec),
            error: None,
            every: every.max(1),
            frames: 0,
            show_next_lines: false,
            intrinsics: settings.intrinsics,
            c_from_b: settings.c_from_b,
            points: (Vec::new(), Vec::new()),
            edges: Vec::new(),
            scenario: s.clone(),
            state: None,
            detector: (mode == "realtime" && settings.noise == kinematics::NoiseModel::Rendered)
                .then(|| R::estimator(s).ok())
                .flatten()
                .map(|mut e| {
                    e.keep_edge_points(true);
                    e
                }),
            windows: kinematics::Windows::full(),
            spans: kinematics::RowSpans::default(),
        })
    }

    fn with(&mut self, f: impl FnOnce(&mut Recorder<BufWriter<File>>) -> Result<(), RecordError>) {
        if let Some(rec) = self.rec.as_mut() {
            if let Err(e) = f(rec) {
                self.error = Some(e);
                self.rec = None;
            }
        }
    }

    fn raw<T: Wire>(&mut self, topic: &str, log_ns: u64, publish_ns: u64, sample: &T, tail: &[u8]) {
        self.with(|r| r.raw(topic, T::NAME, layout::<T>, log_ns, publish_ns, &[to_bytes(sample), tail]));
    }

    pub fn state(&mut self, log_ns: u64, w: &StateSample) {
        self.raw(topic::STATE, log_ns, w.stamp_ns, w, &[]);
        self.state = Some(*w);
    }

    pub fn edges(&mut self, log_ns: u64, w: &EdgesSample) {
        self.raw(topic::EDGES, log_ns, w.observe_end_ns, w, &[]);
        self.show_next_lines = true;
        // exact edges: shown as the fitted ones are
        let (width, height) = (f64::from(self.intrinsics.width_px), f64::from(self.intrinsics.height_px));
        self.edges.clear();
        for leg in w.legs.iter().take(w.leg_count as usize).filter(|l| l.present == 1) {
            for e in &leg.edges_px {
                if let Some([a, b]) = clip_image_line(&Vector3::from(*e), width, height) {
                    self.edges.extend([Point2 { x: a[0], y: a[1] }, Point2 { x: b[0], y: b[1] }]);
                }
            }
        }
    }

    /// A real-time frame: recorded, and where it is shown, its edge points
    /// found again by this recorder's own estimator.
    fn frame_detected(&mut self, log_ns: u64, header: &FrameHeader, pixels: &[u8]) {
        self.frame(log_ns, header, pixels);
        if !self.show_next_lines {
            return;
        }
        let Some(mut detector) = self.detector.take() else { return };
        if header.windows.decode_into(&mut self.windows).is_ok() {
            self.spans.build(&self.windows, header.width, header.height);
            let image = estimator::GreyImage::new(pixels, header.width, header.height);
            if let Some(image) = image.and_then(|i| i.windowed(&self.spans)) {
                detector.update_from_image(&image, header.state_stamp_ns);
                self.edge_points(detector.edge_points(), detector.fitted_edges());
            }
        }
        self.detector = Some(detector);
    }

    pub fn heartbeat(&mut self, log_ns: u64, w: &HeartbeatSample) {
        self.raw(topic::HEARTBEAT, log_ns, w.stamp_ns, w, &[]);
    }

    pub fn command(&mut self, log_ns: u64, w: &CommandSample) {
        self.raw(topic::COMMAND, log_ns, w.issued_ns, w, &[]);
    }

    /// A frame: raw always; as an image (with the calibration) every `every`-th.
    pub fn frame(&mut self, log_ns: u64, header: &FrameHeader, pixels: &[u8]) {
        self.raw(topic::FRAME, log_ns, header.render_end_ns, header, pixels);
        self.show_next_lines = self.frames.is_multiple_of(self.every);
        self.frames += 1;
        if !self.show_next_lines {
            return;
        }
        let (w, h) = (header.width, header.height);
        let image = RawImage {
            timestamp: stamp(log_ns),
            frame_id: "camera".into(),
            width: w,
            height: h,
            encoding: "mono8".into(),
            step: w,
            data: pixels.to_vec().into(),
        };
        let k = &self.intrinsics;
        let calibration = CameraCalibration {
            timestamp: stamp(log_ns),
            frame_id: "camera".into(),
            width: w,
            height: h,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: vec![k.fx, k.skew, k.u0, 0.0, k.fy, k.v0, 0.0, 0.0, 1.0],
            r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: vec![k.fx, k.skew, k.u0, 0.0, 0.0, k.fy, k.v0, 0.0, 0.0, 0.0, 1.0, 0.0],
        };
        self.with(|r| {
            r.message(topic::IMAGE, log_ns, &image)?;
            r.message(topic::CALIBRATION, log_ns, &calibration)
        });
    }

    /// The edge points the estimator's fits used in the frame just
    /// recorded (shown with its lines; a lockstep run keeps them).
    pub fn edge_points(&mut self, legs: &[[estimator::EdgePoints; 2]], fitted: &[[Option<Vector3<f64>>; 2]]) {
        let (width, height) = (f64::from(self.intrinsics.width_px), f64::from(self.intrinsics.height_px));
        self.edges.clear();
        for l in fitted.iter().flatten().flatten() {
            if let Some([a, b]) = clip_image_line(l, width, height) {
                self.edges.extend([Point2 { x: a[0], y: a[1] }, Point2 { x: b[0], y: b[1] }]);
            }
        }
        let (kept, rejected) = &mut self.points;
        kept.clear();
        rejected.clear();
        for (p, ok) in legs.iter().flatten().flatten() {
            let point = Point2 { x: p.x, y: p.y };
            if *ok {
                kept.push(point);
            } else {
                rejected.push(point);
            }
        }
    }

    /// Lines: raw always; the leg axes over the image and the lines in
    /// 3-D with each shown frame (every set of exact edges).
    pub fn lines(&mut self, log_ns: u64, w: &LinesSample) {
        self.raw(topic::LINES, log_ns, w.estimate_end_ns, w, &[]);
        if !std::mem::take(&mut self.show_next_lines) {
            return;
        }
        let k_inv_t = self.intrinsics.k().try_inverse().map(|m| m.transpose());
        let (width, height) = (f64::from(self.intrinsics.width_px), f64::from(self.intrinsics.height_px));
        let mut axes = Vec::new();
        let mut lines_3d = Vec::new();
        let legs = (w.leg_count as usize).min(w.legs.len());
        for leg in &w.legs[..legs] {
            let (u, h) = (Vector3::from(leg.u), Vector3::from(leg.h));
            let colour = if leg.valid == 1 { (0.1, 0.9, 0.3) } else { (0.9, 0.2, 0.2) };
            if let Some(ends) = k_inv_t.and_then(|m| clip_image_line(&(m * h), width, height)) {
                axes.push(PointsAnnotation {
                    timestamp: stamp(log_ns),
                    r#type: points_annotation::Type::LineList as i32,
                    points: ends.iter().map(|p| Point2 { x: p[0], y: p[1] }).collect(),
                    outline_color: Some(Color { r: colour.0, g: colour.1, b: colour.2, a: 1.0 }),
                    thickness: 1.5,
                    ..Default::default()
                });
            }
            // the foot of the line from the camera centre, ±0.3 m along it
            let foot = u.cross(&h);
            for s in [-0.3, 0.3] {
                let p = foot + u * s;
                lines_3d.push(Point3 { x: p.x, y: p.y, z: p.z });
            }
        }
        let (kept, rejected) = std::mem::take(&mut self.points);
        for (points, colour) in [(kept, (0.0, 0.9, 0.25)), (rejected, (1.0, 0.15, 0.15))] {
            if !points.is_empty() {
                axes.push(PointsAnnotation {
                    timestamp: stamp(log_ns),
                    r#type: points_annotation::Type::Points as i32,
                    points,
                    outline_color: Some(Color { r: colour.0, g: colour.1, b: colour.2, a: 1.0 }),
                    fill_color: Some(Color { r: colour.0, g: colour.1, b: colour.2, a: 1.0 }),
                    thickness: 2.0,
                    ..Default::default()
                });
            }
        }
        if !self.edges.is_empty() {
            axes.push(PointsAnnotation {
                timestamp: stamp(log_ns),
                r#type: points_annotation::Type::LineList as i32,
                points: std::mem::take(&mut self.edges),
                outline_color: Some(Color { r: 1.0, g: 0.86, b: 0.0, a: 1.0 }),
                thickness: 1.0,
                ..Default::default()
            });
        }
        let annotations = ImageAnnotations { timestamp: stamp(log_ns), points: axes, ..Default::default() };
        // the robot as the camera saw it at the newest state
        let cylinders = self
            .state
            .as_ref()
            .and_then(|w| R::decode_state(w).ok())
            .and_then(|state| R::cylinders(&self.scenario, &state))
            .unwrap_or_default();
        let scene = SceneUpdate {
            entities: vec![
                crate::record_scene::robot_entity(stamp(log_ns), &cylinders),
                SceneEntity {
                    timestamp: stamp(log_ns),
                    frame_id: "camera".into(),
                    id: "leg-lines".into(),
                    lines: vec![LinePrimitive {
                        r#type: line_primitive::Type::LineList as i32,
                        thickness: 2.0,
                        scale_invariant: true,
                        points: lines_3d,
                        color: Some(Color { r: 0.1, g: 0.9, b: 0.3, a: 1.0 }),
                        ..Default::default()
                    }],
                    ..Default::default()
                },
            ],
            ..Default::default()
        };
        self.with(|r| {
            r.message(topic::LEG_AXES, log_ns, &annotations)?;
            r.message(topic::LEGS_3D, log_ns, &scene)
        });
    }

    /// One control tick as plot series, and the frames of the camera and
    /// of the true and estimated end effector.
    pub fn tick(&mut self, log_ns: u64, sample: &Sample) {
        let n = R::JOINTS.len();
        let m = R::POSE.len().min(MAX_COORDS);
        let tick = Tick {
            t_s: sample.t_s,
            joints: R::JOINTS,
            q: &sample.q[..n],
            qdot_cmd: &sample.qdot_cmd[..n],
            pose: &sample.pose[..m],
            estimate: sample.estimate.as_ref().map(|e| &e[..m]),
            error_m: sample.error_m,
            orientation_error_rad: finite(sample.orientation_error_rad),
            feature_error: finite(sample.feature_error),
            saturated: sample.saturated,
            valid: sample.valid,
        };
        let mut transforms = Vec::new();
        if let Some(c_from_b) = self.c_from_b {
            transforms.push(transform(log_ns, "base", "camera", &c_from_b.inverse()));
        }
        transforms.push(transform(
            log_ns,
            "base",
            "end_effector",
            &Isometry3::translation(
                position::<R>(&sample.pose).x,
                position::<R>(&sample.pose).y,
                position::<R>(&sample.pose).z,
            ),
        ));
        if let Some(e) = &sample.estimate {
            let p = position::<R>(e);
            transforms.push(transform(log_ns, "base", "end_effector_estimate", &Isometry3::translation(p.x, p.y, p.z)));
        }
        self.with(|r| {
            r.json(topic::TICK, TICK_SCHEMA, log_ns, &tick)?;
            r.message(topic::TF, log_ns, &FrameTransforms { transforms })
        });
    }

    /// A real-time latency point.
    pub fn latency(&mut self, log_ns: u64, state_stamp_ns: u64, lines_end_ns: Option<u64>, command_ns: Option<u64>) {
        let ms = |t: Option<u64>| t.map(|t| t.saturating_sub(state_stamp_ns) as f64 * 1e-6);
        let value =
            Latency { state_stamp_ns, state_to_lines_ms: ms(lines_end_ns), state_to_command_ms: ms(command_ns) };
        self.with(|r| r.json(topic::LATENCY, LATENCY_SCHEMA, log_ns, &value));
    }

    /// Blocks until a viewer is connected, where the run is served live (a
    /// lockstep run is over in seconds).
    pub fn wait_for_viewer(&self) {
        if let Some(rec) = &self.rec {
            if let Some(url) = rec.live_url() {
                eprintln!("waiting for a viewer on {url} (Ctrl-C to give up)");
                rec.wait_for_viewer();
            }
        }
    }

    /// A sample the real-time supervisor received, logged at `now_ns`: raw
    /// always; a state also as the plot tick `tick_of` makes of it (where
    /// it decodes), lines and commands also as latency points.
    pub fn received(&mut self, now_ns: u64, raw: Raw<'_>, tick_of: impl FnOnce(&StateSample) -> Option<Sample>) {
        match raw {
            Raw::State(w) => {
                self.state(now_ns, w);
                if let Some(tick) = tick_of(w) {
                    self.tick(now_ns, &tick);
                }
            }
            Raw::Frame(header, pixels) => self.frame_detected(now_ns, header, pixels),
            Raw::Edges(w) => self.edges(now_ns, w),
            Raw::Lines(w) => {
                self.lines(now_ns, w);
                self.latency(now_ns, w.state_stamp_ns, Some(w.estimate_end_ns), None);
            }
            Raw::Command(w) => {
                self.command(now_ns, w);
                self.latency(now_ns, w.state_stamp_ns, None, Some(w.issued_ns));
            }
            Raw::Heartbeat(w) => self.heartbeat(now_ns, w),
        }
    }

    /// Attaches the summary and closes the file: the messages written, or
    /// the first error met.
    pub fn finish(mut self, log_ns: u64, summary_json: &[u8]) -> Result<u64, RecordError> {
        self.with(|r| r.attach(SUMMARY_ATTACHMENT, "application/json", log_ns, summary_json));
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        match self.rec.take() {
            Some(rec) => rec.finish(),
            None => Ok(0),
        }
    }
}

/// The position part of a pose in the robot's coordinates (`x`, `y`, `z`
/// by name; a planar robot's plane is `z = 0`).
fn position<R: Robot>(pose: &[f64; MAX_COORDS]) -> Vector3<f64> {
    let mut p = Vector3::zeros();
    for (i, (name, _)) in R::POSE.iter().enumerate().take(MAX_COORDS) {
        match *name {
            "x" => p.x = pose[i],
            "y" => p.y = pose[i],
            "z" => p.z = pose[i],
            _ => {}
        }
    }
    p
}

fn transform(log_ns: u64, parent: &str, child: &str, parent_from_child: &Isometry3<f64>) -> FrameTransform {
    let t = parent_from_child.translation.vector;
    let q = parent_from_child.rotation;
    FrameTransform {
        timestamp: stamp(log_ns),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: Some(FgVector3 { x: t.x, y: t.y, z: t.z }),
        rotation: Some(Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }),
    }
}
