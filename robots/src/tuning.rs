//! A scenario's `[estimator.detector]` over a robot's detector defaults.

use estimator::{DetectorConfig, EdgeLocator};
use scenario::{EstimatorSection, Locator};

/// `base` with every key the scenario's `[estimator.detector]` gives.
pub fn detector(base: DetectorConfig, section: &Option<EstimatorSection>) -> DetectorConfig {
    let Some(d) = section.as_ref().and_then(|e| e.detector) else { return base };
    DetectorConfig {
        search_px: d.search_px.unwrap_or(base.search_px),
        recovery_search_px: d.recovery_search_px.unwrap_or(base.recovery_search_px),
        step_px: d.step_px.unwrap_or(base.step_px),
        end_margin: d.end_margin.unwrap_or(base.end_margin),
        min_gradient: d.min_gradient.unwrap_or(base.min_gradient),
        min_points: d.min_points.map_or(base.min_points, |n| n as usize),
        max_residual_px: d.max_residual_px.unwrap_or(base.max_residual_px),
        polarity: base.polarity,
        locator: d.locator.map_or(base.locator, |l| match l {
            Locator::PixelArea => EdgeLocator::PixelArea,
            Locator::Area => EdgeLocator::Area,
            Locator::LevelCrossing => EdgeLocator::LevelCrossing,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::DetectorSection;

    #[test]
    fn given_keys_replace_the_defaults_and_only_those() {
        let base = DetectorConfig::default();
        assert_eq!(detector(base, &None), base);
        assert_eq!(detector(base, &Some(EstimatorSection { detector: None })), base);
        let section = DetectorSection {
            search_px: Some(2.5),
            min_points: Some(30),
            locator: Some(Locator::LevelCrossing),
            ..DetectorSection::default()
        };
        let tuned = detector(base, &Some(EstimatorSection { detector: Some(section) }));
        assert_eq!((tuned.search_px, tuned.min_points, tuned.locator), (2.5, 30, EdgeLocator::LevelCrossing));
        assert_eq!(
            DetectorConfig { search_px: base.search_px, min_points: base.min_points, locator: base.locator, ..tuned },
            base
        );
    }
}
