//! `summary.json` of any robot's run and what `supervisor run` prints of it,
//! written once. A robot's own numbers (the five-bar's `q1 − q2`, the
//! Delta's hidden-robot measure) are data (`Robot::summary_fields`), and a
//! robot with an orientation gets its error and tolerance. Field order is fixed, so equal runs give equal bytes.

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

use crate::run::{RunRecord, Sample};
use crate::settings::Settings;

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub robot: String,
    pub scenario: String,
    /// The law's name.
    pub controller: String,
    /// The noise word of the command line.
    pub noise: String,
    /// `lockstep` or `realtime`.
    pub mode: String,
    /// The pose coordinates (the robot's `POSE`: m, rad).
    pub start: Vec<f64>,
    pub target: Vec<f64>,
    /// The true final pose.
    pub final_position: Vec<f64>,
    /// The estimator's view of the final pose (from the lines).
    pub final_position_estimated: Option<Vec<f64>>,
    /// `|p(t_f) − p_d|` (m).
    pub final_error_m: f64,
    /// Angle of `R_dᵀ R(t_f)` (rad), for a robot with an orientation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_orientation_error_rad: Option<f64>,
    pub feature_error_final: f64,
    /// The final joints, written `final_q_<unit>` (`final_q_rad`).
    #[serde(flatten)]
    pub final_q: Joints,
    /// The robot's own numbers about the final sample.
    #[serde(flatten)]
    pub fields: Fields,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub duration_s: f64,
    pub ticks: u64,
    /// Every final error within its tolerance, whatever ended the run
    /// (`stop_reason` says what did).
    pub converged: bool,
    pub tolerance_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance_rad: Option<f64>,
    pub saturated_ticks: u64,
    /// Ticks where the estimator or the controller failed (zero commanded).
    pub invalid_ticks: u64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

/// Joint values with their unit, written as one key `final_q_<unit>`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Joints {
    pub unit: &'static str,
    pub values: Vec<f64>,
}

impl Serialize for Joints {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(1))?;
        map.serialize_entry(&format!("final_q_{}", self.unit), &self.values)?;
        map.end()
    }
}

/// A robot's own summary numbers, by name, in its order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fields(pub Vec<(&'static str, f64)>);

impl Fields {
    /// The value named `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

impl Serialize for Fields {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// What a summary needs to know of its robot.
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    /// Its scenario `robot` key.
    pub robot: &'static str,
    /// Its pose coordinates and joints.
    pub pose: usize,
    pub joints: usize,
    pub joint_unit: &'static str,
    /// Whether its pose has an orientation.
    pub orientation: bool,
}

impl Summary {
    /// The summary of run `r` of a robot of `shape` with `settings`;
    /// `fields` gives the robot's own numbers about the final sample.
    pub fn new(
        shape: Shape,
        settings: &Settings<'_>,
        r: &RunRecord<'_>,
        fields: impl FnOnce(&Sample) -> Vec<(&'static str, f64)>,
    ) -> Self {
        let n = shape.pose;
        let head = |v: &[f64]| v[..n].to_vec();
        let nan = || vec![f64::NAN; n];
        let last = r.trajectory.last().copied();
        let final_error_m = last.map_or(f64::NAN, |l| l.error_m);
        let orientation = shape.orientation.then(|| last.map_or(f64::NAN, |l| l.orientation_error_rad));
        let tolerance_rad = settings.tolerance_rad.filter(|_| shape.orientation);
        let converged =
            final_error_m <= settings.tolerance_m && orientation.zip(tolerance_rad).is_none_or(|(e, tol)| e <= tol);
        Self {
            robot: shape.robot.to_string(),
            scenario: settings.name.to_string(),
            controller: r.law.to_string(),
            noise: settings.noise.name().to_string(),
            mode: r.mode.to_string(),
            start: head(&settings.start),
            target: head(&settings.target),
            final_position: last.map_or_else(nan, |l| head(&l.pose)),
            final_position_estimated: last.and_then(|l| l.estimate).map(|p| head(&p)),
            final_error_m,
            final_orientation_error_rad: orientation,
            feature_error_final: r.feature_error_final,
            final_q: Joints {
                unit: shape.joint_unit,
                values: last.map_or_else(|| vec![f64::NAN; shape.joints], |l| l.q[..shape.joints].to_vec()),
            },
            fields: Fields(last.map_or_else(Vec::new, |l| fields(&l))),
            lambda_per_s: settings.lambda_per_s,
            period_s: settings.period_s,
            duration_s: last.map_or(0.0, |l| l.t_s),
            ticks: r.counts.ticks,
            converged,
            tolerance_m: settings.tolerance_m,
            tolerance_rad,
            saturated_ticks: r.counts.saturated,
            invalid_ticks: r.counts.invalid,
            stop_reason: r.stop_reason.map(str::to_string),
        }
    }

    /// What `supervisor run` prints about the result: the pose written by
    /// unit (`pose`: the robot's coordinates), `ticks` what its ticks are called.
    pub fn report(&self, pose: &[(&str, &str)], ticks: &str) -> String {
        let mut text = format!(
            "{} · {} law · {} noise · {} · λ = {} 1/s\n",
            self.scenario, self.controller, self.noise, self.mode, self.lambda_per_s
        );
        text += &format!("  start        {}\n", by_unit(pose, &self.start, 4));
        text += &format!("  target       {}\n", by_unit(pose, &self.target, 4));
        text += &format!(
            "  final        {} after {:.3} s ({} {ticks})\n",
            by_unit(pose, &self.final_position, 6),
            self.duration_s,
            self.ticks
        );
        let orientation = self.final_orientation_error_rad.map_or(String::new(), |e| format!(", {e:.3e} rad"));
        text += &format!(
            "  final error  {:.3e} m{orientation}   feature error {:.3e}\n",
            self.final_error_m, self.feature_error_final
        );
        let tolerances = match self.tolerance_rad {
            Some(rad) => format!("tolerances {} m, {rad} rad", self.tolerance_m),
            None => format!("tolerance {} m", self.tolerance_m),
        };
        text += &format!("  converged    {} ({tolerances})", if self.converged { "yes" } else { "no" });
        if self.invalid_ticks > 0 {
            text += &format!("\n  invalid      {} ticks without an estimate (zero commanded)", self.invalid_ticks);
        }
        text
    }

    /// One line of an experiment's progress.
    pub fn progress(&self) -> String {
        match self.final_orientation_error_rad {
            Some(rad) => format!("final error {:.3e} m, {rad:.3e} rad", self.final_error_m),
            None => format!("final error {:.3e} m", self.final_error_m),
        }
    }
}

/// `(x, y, z) m, (φ1, φ2, φ3) rad`: consecutive coordinates of one unit in
/// one group, `decimals` each.
fn by_unit(pose: &[(&str, &str)], values: &[f64], decimals: usize) -> String {
    let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
    for ((_, unit), v) in pose.iter().zip(values) {
        let v = format!("{v:.decimals$}");
        match groups.last_mut() {
            Some((u, vs)) if u == unit => vs.push(v),
            _ => groups.push((unit, vec![v])),
        }
    }
    groups.iter().map(|(unit, vs)| format!("({}) {unit}", vs.join(", "))).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_is_written_by_unit() {
        let pose = [("x", "m"), ("y", "m"), ("z", "m"), ("phi1", "rad"), ("phi2", "rad"), ("phi3", "rad")];
        let v = [0.1, -0.2, 0.18, -0.7, 0.0, 1.0];
        assert_eq!(by_unit(&pose, &v, 2), "(0.10, -0.20, 0.18) m, (-0.70, 0.00, 1.00) rad");
        assert_eq!(by_unit(&pose[..2], &v, 1), "(0.1, -0.2) m");
    }

    #[test]
    fn a_robots_fields_sit_in_order_where_it_puts_them() {
        #[derive(Serialize)]
        struct S {
            a: f64,
            #[serde(flatten)]
            f: Fields,
            b: f64,
        }
        let s = S { a: 1.0, f: Fields(vec![("z", 2.0), ("y", f64::NAN)]), b: 3.0 };
        assert_eq!(serde_json::to_string(&s).unwrap(), r#"{"a":1.0,"z":2.0,"y":null,"b":3.0}"#);
        assert_eq!(s.f.get("z"), Some(2.0));
        assert_eq!(s.f.get("x"), None);
    }
}
