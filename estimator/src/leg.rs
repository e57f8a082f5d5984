//! One observed leg, as every robot's estimator sees it: its two image
//! edges found around its predicted cylinder ([`EdgeDetector::leg_edges`]),
//! and its line from its two edges ([`leg_line`]: edges → interpretation-
//! plane normals `h̲ ∝ Kᵀ ℓ_p` (eq. 3.5) → the cylinder's axis, eqs. 3.8,
//! 3.12, 3.13 corrected), oriented like its prediction.

use kinematics::stage::LegEdges;
use kinematics::{axis_from_edges, edges_of_cylinder, GeometryError, Intrinsics, Line};
use nalgebra::{Vector2, Vector3};

use crate::detector::{EdgeDetector, EdgeFit, GreyImage};
use crate::{EdgePoints, FittedEdge};

/// A leg's line (camera frame) from its two pixel edges, for legs of radius
/// `radius_m`, directed to agree with `prediction`. Its coordinates may
/// still be non-finite (edges from an untrusted source): the caller checks.
pub fn leg_line(
    k: &Intrinsics,
    edges_px: &[Vector3<f64>; 2],
    radius_m: f64,
    prediction: &Line,
) -> Result<Line, GeometryError> {
    let n1 = k.normal_from_image_line(&edges_px[0])?;
    let n2 = k.normal_from_image_line(&edges_px[1])?;
    let line = axis_from_edges(&n1, &n2, radius_m)?;
    Ok(if line.u.dot(&prediction.u) < 0.0 { line.reversed() } else { line })
}

/// Where a leg's edges are looked for: its predicted axis (camera frame)
/// and radius, and the predicted image positions of the stretch's two ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSearch {
    pub line_c: Line,
    pub radius_m: f64,
    pub from_px: Vector2<f64>,
    pub to_px: Vector2<f64>,
}

/// Where one leg's detection goes in a frame's trace: per edge its points
/// and its fitted line.
pub type LegTrace<'a> = (&'a mut [EdgePoints; 2], &'a mut [FittedEdge; 2]);

impl EdgeDetector {
    /// The leg's two edges in `image`: each predicted edge of its cylinder
    /// (`edges_of_cylinder`, eqs. 3.6–3.7, then `ℓ_p ∝ K⁻ᵀ h̲`) tracked, and
    /// searched for again more widely where tracking finds nothing, sampling
    /// where `keep(centre, reach, n)` holds (`n` the predicted edge's normal,
    /// the others as for [`EdgeDetector::detect_where`]). `None` unless both
    /// are found; the residual is the RMS over both fits' inliers. `trace`,
    /// when given, receives the edge points and fitted lines.
    pub fn leg_edges(
        &mut self,
        image: &GreyImage<'_>,
        k: &Intrinsics,
        search: &LegSearch,
        keep: impl Fn(&Vector2<f64>, f64, &Vector2<f64>) -> bool,
        mut trace: Option<LegTrace<'_>>,
    ) -> Option<LegEdges> {
        let normals = edges_of_cylinder(&search.line_c, search.radius_m).ok()?;
        let mut fits: [Option<EdgeFit>; 2] = [None; 2];
        for (j, normal) in normals.iter().enumerate() {
            let Ok(predicted) = k.image_line_from_normal(normal) else { continue };
            let n = Vector2::new(predicted.x, predicted.y);
            let mut fit = None;
            for recovery in [false, true] {
                fit = self
                    .detect_where(image, &predicted, &search.from_px, &search.to_px, recovery, |c, r| keep(c, r, &n));
                if fit.is_some() {
                    break;
                }
            }
            if let Some((points, lines)) = trace.as_mut() {
                points[j] = self.last_points().collect();
                lines[j] = fit.map(|f| f.line_px);
            }
            fits[j] = fit;
        }
        let [Some(a), Some(b)] = fits else { return None };
        let points = a.inliers + b.inliers;
        let sum_sq = a.residual_px.powi(2) * f64::from(a.inliers) + b.residual_px.powi(2) * f64::from(b.inliers);
        let residual_px = (sum_sq / f64::from(points.max(1))).sqrt();
        Some(LegEdges { edges_px: [a.line_px, b.line_px], residual_px, points })
    }
}

#[cfg(test)]
#[path = "leg_tests.rs"]
mod tests;
