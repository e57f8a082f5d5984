//! The one list of robots. Everything that must pick a robot by name (a
//! scenario's `robot` key, a wire id, the CLI's help) asks here; each
//! binary resolves the robot once and runs the code monomorphised for it.
//!
//! Adding a robot: its module, a variant of [`Kind`] and its arm in
//! [`with_robot!`].

use std::path::{Path, PathBuf};

use scenario::ScenarioError;

use crate::robot::Robot;

/// The robots legservo drives, one variant each; [`with_robot!`] is the one
/// place that turns a variant into its type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Fivebar,
    Mepam,
    Delta,
    Gough,
}

/// Runs `$body` with `$R` the type of robot kind `$kind`, monomorphised
/// once per robot: `with_robot!(kind, R => run::<R>(&args))`.
#[macro_export]
macro_rules! with_robot {
    ($kind:expr, $R:ident => $body:expr) => {
        match $kind {
            $crate::registry::Kind::Fivebar => {
                type $R = $crate::fivebar::Fivebar;
                $body
            }
            $crate::registry::Kind::Mepam => {
                type $R = $crate::mepam::Mepam;
                $body
            }
            $crate::registry::Kind::Delta => {
                type $R = $crate::delta::Delta;
                $body
            }
            $crate::registry::Kind::Gough => {
                type $R = $crate::gough::Gough;
                $body
            }
        }
    };
}

impl Kind {
    /// Every robot; the first is the default.
    pub const ALL: [Kind; 4] = [Kind::Fivebar, Kind::Mepam, Kind::Delta, Kind::Gough];

    /// Its scenario `robot` key.
    pub fn name(self) -> &'static str {
        with_robot!(self, R => R::NAME)
    }

    /// The robot whose `robot` key is `name`.
    pub fn named(name: &str) -> Option<Kind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The robot whose wire id is `id`.
    pub fn with_id(id: u32) -> Option<Kind> {
        Self::ALL.into_iter().find(|k| with_robot!(*k, R => R::ID) == id)
    }
}

/// The default robot (the first).
pub const DEFAULT: Kind = Kind::ALL[0];

/// The robots' names as a message lists them: `"fivebar", "mepam", "delta"`.
pub fn known() -> String {
    Kind::ALL.iter().map(|k| format!("\"{}\"", k.name())).collect::<Vec<_>>().join(", ")
}

/// The robot scenario text names in its `robot` key, checked against the registry.
pub fn robot_of(text: &str, origin: &Path) -> Result<Kind, ScenarioError> {
    let table: toml::Table = toml::from_str(text).map_err(|e: toml::de::Error| ScenarioError::Parse {
        path: origin.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let invalid = |value: String, reason: String| ScenarioError::Invalid {
        path: origin.to_path_buf(),
        key: "robot".into(),
        value,
        reason,
    };
    match table.get("robot") {
        None => Err(invalid("(missing)".into(), format!("every scenario names its robot: one of {}", known()))),
        Some(toml::Value::String(r)) => {
            Kind::named(r).ok_or_else(|| invalid(format!("\"{r}\""), format!("unknown robot (known: {})", known())))
        }
        Some(v) => Err(invalid(v.to_string(), format!("unknown robot (known: {})", known()))),
    }
}

/// A scenario's text, where it came from and the robot it names: parse
/// it with that robot's schema through [`with_scenario!`].
#[derive(Debug, Clone)]
pub struct Scene {
    pub kind: Kind,
    pub text: String,
    pub origin: PathBuf,
}

impl Scene {
    /// The scenario file at `path`.
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let (kind, text) = read(path)?;
        Ok(Self { kind, text, origin: path.to_path_buf() })
    }

    /// The file at `path`, or without one the default robot's built-in scene.
    pub fn read_or_default(path: Option<&Path>) -> Result<Self, ScenarioError> {
        path.map_or_else(|| Ok(Self::built_in(DEFAULT)), Self::read)
    }

    /// `kind`'s default scene, built into the binary.
    pub fn built_in(kind: Kind) -> Self {
        with_robot!(kind, R => Self {
            kind,
            text: R::DEFAULT_SCENARIO.to_string(),
            origin: PathBuf::from(format!("{} (built in)", R::default_scenario_path())),
        })
    }
}

/// Parses `$scene` with its robot's schema and runs `$body` with `$R` the
/// robot's type and `$s` the scenario: `Result<body, ScenarioError>`.
#[macro_export]
macro_rules! with_scenario {
    ($scene:expr, $R:ident, $s:ident => $body:expr) => {{
        let scene: &$crate::registry::Scene = &$scene;
        $crate::with_robot!(scene.kind, $R => {
            match $crate::registry::parse_as::<$R>(scene) {
                Ok($s) => Ok($body),
                Err(e) => Err(e),
            }
        })
    }};
}

/// Parses `scene` with robot `R`'s schema. A key that schema does not know
/// but another robot's scenarios have is named as that robot's (a file
/// copied from another robot's scene and half edited).
pub fn parse_as<R: Robot>(scene: &Scene) -> Result<R::Scenario, ScenarioError> {
    R::parse(&scene.text, &scene.origin).map_err(|e| foreign_key::<R>(&scene.text, &scene.origin, &e).unwrap_or(e))
}

/// The first `[section] key` of `text` that `refused` calls unknown and
/// another robot's default scene has.
fn foreign_key<R: Robot>(text: &str, origin: &Path, refused: &ScenarioError) -> Option<ScenarioError> {
    let refused = refused.to_string();
    let table: toml::Table = toml::from_str(text).ok()?;
    for (section, keys) in table.iter().filter_map(|(s, v)| Some((s, v.as_table()?))) {
        for (key, value) in keys.iter().filter(|(k, _)| refused.contains(&format!("unknown field `{k}`"))) {
            let has = |scene: &str| {
                toml::from_str::<toml::Table>(scene).is_ok_and(|t| t.get(section).and_then(|s| s.get(key)).is_some())
            };
            let Some(owner) =
                Kind::ALL.into_iter().find(|k| k.name() != R::NAME && with_robot!(*k, O => has(O::DEFAULT_SCENARIO)))
            else {
                continue;
            };
            return Some(ScenarioError::Invalid {
                path: origin.to_path_buf(),
                key: format!("{section}.{key}"),
                value: value.to_string(),
                reason: format!(
                    "is a key of the {}'s scenarios, not of the {}'s: {} has each of its keys",
                    with_robot!(owner, O => O::TITLE),
                    R::TITLE,
                    R::default_scenario_path()
                ),
            });
        }
    }
    None
}

/// A scenario file's text and the robot it names: parse it with that
/// robot's schema inside [`with_robot!`] (`R::parse(&text, path)`).
pub fn read(path: &Path) -> Result<(Kind, String), ScenarioError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
    Ok((robot_of(&text, path)?, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What parsing text with the robot it names gives: the robot's name
    /// and the scenario's.
    fn seen(text: &str, origin: &Path) -> Result<(&'static str, String), ScenarioError> {
        let kind = robot_of(text, origin)?;
        let scene = Scene { kind, text: text.to_string(), origin: origin.to_path_buf() };
        with_scenario!(scene, R, s => (R::NAME, R::settings(&s).name.to_string()))
    }

    #[test]
    fn every_kind_resolves_to_its_robot_and_the_ids_differ() {
        let mut ids = Vec::new();
        for kind in Kind::ALL {
            let (n, id) = with_robot!(kind, R => (R::NAME, R::ID));
            assert_eq!(n, kind.name());
            assert_eq!(Kind::named(n), Some(kind));
            assert_eq!(Kind::with_id(id), Some(kind));
            assert!(!ids.contains(&id), "{n}: id {id} used twice");
            ids.push(id);
        }
        assert!(Kind::named("delta-wing").is_none());
        assert_eq!(DEFAULT, Kind::Fivebar);
    }

    #[test]
    fn the_robot_key_picks_the_schema_and_bad_files_are_named() {
        let p = Path::new("x.toml");
        let five = crate::fivebar::Fivebar::DEFAULT_SCENARIO;
        let six = crate::mepam::Mepam::DEFAULT_SCENARIO;
        assert_eq!(seen(five, p).unwrap().0, "fivebar");
        assert_eq!(seen(six, p).unwrap().0, "mepam");
        assert_eq!(seen(crate::delta::Delta::DEFAULT_SCENARIO, p).unwrap().0, "delta");
        let m = seen(&six.replace("robot = \"mepam\"", "robot = \"quattro\""), p).unwrap_err().to_string();
        assert!(
            m.contains("x.toml") && m.contains("`robot`") && m.contains("quattro") && m.contains("unknown robot"),
            "{m}"
        );
        // a MEPaM file that says it is a Delta is read, and refused, by the Delta's schema
        let e = seen(&six.replace("robot = \"mepam\"", "robot = \"delta\""), p).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { .. }) && e.to_string().contains("x.toml"), "{e}");
        let m = seen("robot = 3\n", p).unwrap_err().to_string();
        assert!(m.contains("`robot`") && m.contains('3'), "{m}");
        assert!(seen("robot = [", p).unwrap_err().to_string().contains("x.toml"));
        let m = read(Path::new("/nonexistent/m.toml")).unwrap_err().to_string();
        assert!(m.contains("/nonexistent/m.toml"), "{m}");
        // a five-bar key in a MEPaM file is named as the five-bar's
        let m = seen(&six.replace("seed = 0", "seed = 0\ntarget_m = [0.0, 0.1]"), p).unwrap_err().to_string();
        assert!(m.contains("run.target_m") && m.contains("five-bar's scenarios") && m.contains("x.toml"), "{m}");
    }

    #[test]
    fn a_key_of_another_robot_is_named_as_that_robot_s() {
        let p = Path::new("x.toml");
        let (five, six) = (crate::fivebar::Fivebar::DEFAULT_SCENARIO, crate::mepam::Mepam::DEFAULT_SCENARIO);
        let delta = crate::delta::Delta::DEFAULT_SCENARIO;
        for (text, from, to, key, owner) in [
            (
                six,
                "rod_radius_m = 0.006",
                "rod_radius_m = 0.006\nleg_radius_m = 0.01",
                "model.leg_radius_m",
                "five-bar",
            ),
            (six, "substeps = 1", "substeps = 1\nstart_m = [0.0, 0.196]", "plant.start_m", "five-bar"),
            (five, "seed = 0", "seed = 0\ntarget_rpy_rad = [0.0, 0.0, 0.0]", "run.target_rpy_rad", "MEPaM"),
            (delta, "seed = 0", "seed = 0\ntarget_position_m = [0.0, 0.0, 0.2]", "run.target_position_m", "MEPaM"),
        ] {
            assert!(text.contains(from), "{from}");
            let m = seen(&text.replacen(from, to, 1), p).unwrap_err().to_string();
            assert!(m.contains(key) && m.contains(&format!("{owner}'s scenarios")), "{key}: {m}");
        }
        // a key no robot has stays the schema's own refusal
        let m = seen(&six.replace("seed = 0", "seed = 0\nsede = 1"), p).unwrap_err().to_string();
        assert!(m.contains("sede") && !m.contains("scenarios, not"), "{m}");
    }

    #[test]
    fn the_robot_key_is_read_first_and_unknown_ones_are_named() {
        let p = Path::new("x.toml");
        assert_eq!(robot_of("robot = \"mepam\"\n[other]\nk = 1", p).unwrap(), Kind::Mepam);
        let e = robot_of("robot = \"hexapod\"", p).unwrap_err().to_string();
        assert!(e.contains("robot") && e.contains("hexapod") && e.contains("\"fivebar\", \"mepam\", \"delta\""), "{e}");
        let e = robot_of("name = \"x\"", p).unwrap_err().to_string();
        assert!(e.contains("(missing)"), "{e}");
    }
}
