//! `[estimator.detector]` (optional, every robot's, every key optional): the
//! edge detector's settings where a scenario changes the robot's defaults.
//! The tuning knob of `supervisor replay … --set estimator.detector.KEY=V`.

use serde::{Deserialize, Serialize};

use crate::validate::Checker;
use crate::ScenarioError;

/// `[estimator]`.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detector: Option<DetectorSection>,
}

/// `[estimator.detector]`: what is given replaces the robot's default.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DetectorSection {
    /// Half-length of the search along each edge's normal (px).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search_px: Option<f64>,
    /// The same once tracking was lost (px).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recovery_search_px: Option<f64>,
    /// Spacing of the sample points along an edge (px).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_px: Option<f64>,
    /// Fraction of a leg's length left out at each end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_margin: Option<f64>,
    /// Smallest gradient peak taken for an edge (grey levels per px).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_gradient: Option<f64>,
    /// Fewest inliers of a valid edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_points: Option<u32>,
    /// Largest RMS distance of the inliers to their line (px).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_residual_px: Option<f64>,
    /// How an edge is located to sub-pixel accuracy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locator: Option<Locator>,
}

/// The edge locators (`estimator::EdgeLocator`).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Locator {
    /// The partial-area rule on the raw pixels of a row or column.
    PixelArea,
    /// The partial-area rule on a bilinearly sampled profile.
    Area,
    /// The mid-level crossing of a bilinearly sampled profile.
    LevelCrossing,
}

impl Checker<'_> {
    /// The ranges of `[estimator.detector]`.
    pub fn estimator(&self, e: &Option<EstimatorSection>) -> Result<(), ScenarioError> {
        let Some(d) = e.as_ref().and_then(|e| e.detector) else { return Ok(()) };
        for (key, v, lo, hi, inclusive) in [
            ("estimator.detector.search_px", d.search_px, 0.0, 200.0, false),
            ("estimator.detector.recovery_search_px", d.recovery_search_px, 0.0, 1000.0, false),
            ("estimator.detector.step_px", d.step_px, 0.0, 100.0, false),
            ("estimator.detector.end_margin", d.end_margin, 0.0, 0.45, true),
            ("estimator.detector.min_gradient", d.min_gradient, 0.0, 255.0, false),
            ("estimator.detector.max_residual_px", d.max_residual_px, 0.0, 50.0, false),
        ] {
            if let Some(v) = v {
                self.range(key, v, lo, hi, inclusive)?;
            }
        }
        if let Some(n) = d.min_points {
            if !(2..=100_000).contains(&n) {
                return Err(self.fail("estimator.detector.min_points", n, "must be 2..=100000"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    #[derive(Debug, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        estimator: Option<EstimatorSection>,
    }

    fn check(text: &str) -> Result<Doc, ScenarioError> {
        let doc: Doc = crate::from_toml(text, Path::new("s.toml"))?;
        Checker { origin: Path::new("s.toml") }.estimator(&doc.estimator)?;
        Ok(doc)
    }

    #[test]
    fn the_section_parses_round_trips_and_refuses_bad_values() {
        let doc =
            check("[estimator.detector]\nsearch_px = 2.5\nmin_points = 20\nlocator = \"level-crossing\"\n").unwrap();
        let d = doc.estimator.and_then(|e| e.detector).unwrap();
        assert_eq!((d.search_px, d.min_points, d.locator), (Some(2.5), Some(20), Some(Locator::LevelCrossing)));
        assert_eq!(d.step_px, None);
        let again = check(&toml::to_string(&doc).unwrap()).unwrap();
        assert_eq!(again.estimator, doc.estimator);
        assert!(check("").unwrap().estimator.is_none());
        for (text, key) in [
            ("[estimator.detector]\nsearch_px = 0.0\n", "estimator.detector.search_px"),
            ("[estimator.detector]\nend_margin = 0.5\n", "estimator.detector.end_margin"),
            ("[estimator.detector]\nmin_points = 1\n", "estimator.detector.min_points"),
            ("[estimator.detector]\nmax_residual_px = nan\n", "estimator.detector.max_residual_px"),
            ("[estimator.detector]\nsearch = 2.0\n", "search"),
            ("[estimator.detector]\nlocator = \"sobel\"\n", "sobel"),
        ] {
            let e = check(text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("s.toml"), "{text}: {e}");
        }
    }
}
