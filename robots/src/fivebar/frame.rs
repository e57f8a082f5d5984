//! What `supervisor render` and `supervisor bench camera` need of the
//! five-bar ([`crate::frame`]): where its start is, and the configurations
//! the camera is benchmarked at.

use nalgebra::Vector2;

use super::model::FiveBar;
use super::robot::Fivebar;
use super::schema::Scenario;
use crate::frame::Frames;
use crate::run::MAX_COORDS;

impl Frames for Fivebar {
    fn start_at(s: &Scenario, pose: &[f64; MAX_COORDS]) -> Scenario {
        let mut s = s.clone();
        s.plant.start_m = [pose[0], pose[1]];
        s
    }

    /// 40 end-effector positions over the workspace, in the model's working
    /// and assembly modes.
    fn bench_poses(s: &Scenario) -> Vec<[f64; MAX_COORDS]> {
        sweep(&s.model_robot(), 40).iter().map(|c| [c.x, c.y, 0.0, 0.0, 0.0, 0.0]).collect()
    }
}

/// `count` positions of a deterministic low-discrepancy walk over
/// x ∈ [−0.2, 0.2], y ∈ [0.0, 0.3] that `robot` reaches away from its
/// singularities.
fn sweep(robot: &FiveBar, count: usize) -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    let mut k = 0u32;
    while out.len() < count && k < 10_000 {
        let (fx, fy) = ((f64::from(k) * 0.618_034).fract(), (f64::from(k) * 0.414_214).fract());
        let c = Vector2::new(-0.2 + 0.4 * fx, 0.3 * fy);
        k += 1;
        let Ok(q) = robot.ik(&c) else { continue };
        if robot.fk(&q).is_ok_and(|b| (b - c).norm() < 1e-9) && robot.inverse_jacobian(&q, &c).is_ok() {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_covers_the_workspace_where_the_robot_reaches() {
        let robot = FiveBar::thesis();
        let c = sweep(&robot, 40);
        assert_eq!(c.len(), 40);
        assert!(c.iter().all(|c| (-0.2..=0.2).contains(&c.x) && (0.0..=0.3).contains(&c.y)));
        assert!(c.iter().any(|c| c.x < -0.1) && c.iter().any(|c| c.x > 0.1));
        // deterministic: a shorter sweep is its start
        assert_eq!(sweep(&robot, 16)[..], c[..16]);
    }
}
