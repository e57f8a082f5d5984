//! The one list of robots. Everything that must pick a robot by name (a
//! scenario's `robot` key, a wire id, the CLI's help) asks here; each
//! binary resolves the robot once and runs the code monomorphised for it.
//!
//! Adding a robot: its module, and one line in [`with`] and [`NAMES`].

use std::path::Path;

use scenario::ScenarioError;

use crate::delta::Delta;
use crate::fivebar::Fivebar;
use crate::mepam::Mepam;
use crate::robot::Robot;

/// The robots, by their scenario `robot` key; the first is the default.
pub const NAMES: &[&str] = &[Fivebar::NAME, Mepam::NAME, Delta::NAME];

/// Something to do with a robot type.
pub trait Visit {
    type Output;
    fn visit<R: Robot>(self) -> Self::Output;
}

/// Something to do with a robot type and one of its scenarios.
pub trait VisitScenario {
    type Output;
    fn visit<R: Robot>(self, scenario: R::Scenario) -> Self::Output;
}

/// Runs `v` with the robot named `name`, or `None` for an unknown name.
pub fn with<V: Visit>(name: &str, v: V) -> Option<V::Output> {
    if name == Fivebar::NAME {
        Some(v.visit::<Fivebar>())
    } else if name == Mepam::NAME {
        Some(v.visit::<Mepam>())
    } else if name == Delta::NAME {
        Some(v.visit::<Delta>())
    } else {
        None
    }
}

/// The robots' names as a message lists them: `"fivebar", "mepam", "delta"`.
pub fn known() -> String {
    NAMES.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
}

/// The `robot` key of scenario text, checked against the registry.
pub fn robot_of(text: &str, origin: &Path) -> Result<&'static str, ScenarioError> {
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
        Some(toml::Value::String(r)) => NAMES
            .iter()
            .find(|n| *n == r)
            .copied()
            .ok_or_else(|| invalid(format!("\"{r}\""), format!("unknown robot (known: {})", known()))),
        Some(v) => Err(invalid(v.to_string(), format!("unknown robot (known: {})", known()))),
    }
}

/// Parses scenario text of whichever robot it names and runs `v` with it.
pub fn parse<V: VisitScenario>(text: &str, origin: &Path, v: V) -> Result<V::Output, ScenarioError> {
    struct Parse<'a, V> {
        text: &'a str,
        origin: &'a Path,
        v: V,
    }
    impl<V: VisitScenario> Visit for Parse<'_, V> {
        type Output = Result<V::Output, ScenarioError>;
        fn visit<R: Robot>(self) -> Self::Output {
            Ok(self.v.visit::<R>(R::parse(self.text, self.origin)?))
        }
    }
    let name = robot_of(text, origin)?;
    with(name, Parse { text, origin, v }).expect("robot_of returns a registered name")
}

/// Reads a scenario file of whichever robot it names and runs `v` with it.
pub fn load<V: VisitScenario>(path: &Path, v: V) -> Result<V::Output, ScenarioError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.to_path_buf(), source })?;
    parse(&text, path, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Name;
    impl Visit for Name {
        type Output = (&'static str, u32);
        fn visit<R: Robot>(self) -> Self::Output {
            (R::NAME, R::ID)
        }
    }

    #[test]
    fn every_name_resolves_to_its_robot_and_the_ids_differ() {
        let mut ids = Vec::new();
        for name in NAMES {
            let (n, id) = with(name, Name).unwrap();
            assert_eq!(n, *name);
            assert!(!ids.contains(&id), "{name}: id {id} used twice");
            ids.push(id);
        }
        assert!(with("delta-wing", Name).is_none());
    }

    /// What the visit saw: the robot's name and the scenario's name.
    struct Seen;
    impl VisitScenario for Seen {
        type Output = (&'static str, String);
        fn visit<R: Robot>(self, s: R::Scenario) -> Self::Output {
            (R::NAME, R::settings(&s).name.to_string())
        }
    }

    #[test]
    fn the_robot_key_picks_the_schema_and_bad_files_are_named() {
        let p = Path::new("x.toml");
        let five = crate::fivebar::Fivebar::DEFAULT_SCENARIO;
        let six = crate::mepam::Mepam::DEFAULT_SCENARIO;
        assert_eq!(parse(five, p, Seen).unwrap().0, "fivebar");
        assert_eq!(parse(six, p, Seen).unwrap().0, "mepam");
        assert_eq!(parse(crate::delta::Delta::DEFAULT_SCENARIO, p, Seen).unwrap().0, "delta");
        let m = parse(&six.replace("robot = \"mepam\"", "robot = \"quattro\""), p, Seen).unwrap_err().to_string();
        assert!(
            m.contains("x.toml") && m.contains("`robot`") && m.contains("quattro") && m.contains("unknown robot"),
            "{m}"
        );
        // a MEPaM file that says it is a Delta is read, and refused, by the Delta's schema
        let e = parse(&six.replace("robot = \"mepam\"", "robot = \"delta\""), p, Seen).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { .. }) && e.to_string().contains("x.toml"), "{e}");
        let m = parse("robot = 3\n", p, Seen).unwrap_err().to_string();
        assert!(m.contains("`robot`") && m.contains('3'), "{m}");
        assert!(parse("robot = [", p, Seen).unwrap_err().to_string().contains("x.toml"));
        let m = load(Path::new("/nonexistent/m.toml"), Seen).unwrap_err().to_string();
        assert!(m.contains("/nonexistent/m.toml"), "{m}");
        // a five-bar key in a MEPaM file is refused by the MEPaM schema, by name
        let m = parse(&six.replace("seed = 0", "seed = 0\ntarget_m = [0.0, 0.1]"), p, Seen).unwrap_err().to_string();
        assert!(m.contains("target_m"), "{m}");
    }

    #[test]
    fn the_robot_key_is_read_first_and_unknown_ones_are_named() {
        let p = Path::new("x.toml");
        assert_eq!(robot_of("robot = \"mepam\"\n[other]\nk = 1", p).unwrap(), "mepam");
        let e = robot_of("robot = \"hexapod\"", p).unwrap_err().to_string();
        assert!(e.contains("robot") && e.contains("hexapod") && e.contains("\"fivebar\", \"mepam\", \"delta\""), "{e}");
        let e = robot_of("name = \"x\"", p).unwrap_err().to_string();
        assert!(e.contains("(missing)"), "{e}");
    }
}
