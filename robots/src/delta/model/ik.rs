//! Inverse kinematics arm by arm, the points of a configuration, the
//! forearms' directions and lines, and segments for a renderer (`docs/delta.md`,
//! "Kinematics").

use nalgebra::{Isometry3, Vector3};

use super::{ensure_finite, wrap_angle, Delta, DeltaError, ElbowMode, ARMS};
use kinematics::Line;

/// A segment `(start, end)` in the base frame (m), for a renderer.
pub type Segment = (Vector3<f64>, Vector3<f64>);

/// Everything the inverse kinematics computes on the way to the joints
/// (base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles `θ_i` (rad, `(−π, π]`), in the model's working modes.
    pub theta: Vector3<f64>,
    /// Elbows `B_i` (m).
    pub elbows_b: [Vector3<f64>; ARMS],
    /// Forearm attachments `C_i = p + Rz(φ_i)[r_p, 0, 0]` (m).
    pub attachments_b: [Vector3<f64>; ARMS],
    /// Forearm unit directions `u_i = (C_i − B_i)/l_b`.
    pub forearm_u_b: [Vector3<f64>; ARMS],
}

impl Delta {
    /// `Ok(())` for an arm index `0..3`, otherwise an error naming it.
    pub fn check_arm(&self, arm: usize) -> Result<(), DeltaError> {
        if arm < ARMS {
            Ok(())
        } else {
            Err(DeltaError::ArmIndex { index: arm })
        }
    }

    /// The platform point in arm `i`'s frame, shifted so the joint circle's
    /// centre is the origin: `q = Rz(−φ_i) p + [r_p − r_b, 0, 0]` (m). In
    /// these coordinates the elbow is `l_a (cos θ, 0, −sin θ)` and `q` is the
    /// centre of the sphere of radius `l_b` the elbow must lie on.
    pub fn arm_frame_point(&self, arm: usize, p_b: &Vector3<f64>) -> Result<Vector3<f64>, DeltaError> {
        self.check_arm(arm)?;
        let g = &self.geometry;
        Ok(g.arm_rotation(arm).inverse() * p_b + Vector3::new(g.platform_radius_m - g.base_radius_m, 0.0, 0.0))
    }

    /// Both roots of arm `arm`'s inverse kinematics, `[Out, In]` (rad,
    /// wrapped to `(−π, π]`). With `q = (x, y, z)` of
    /// [`Delta::arm_frame_point`], `|C_i − B_i|² = l_b²` reads
    /// `E cos θ + F sin θ = G`, `E = −2 l_a x`, `F = 2 l_a z`,
    /// `G = l_b² − l_a² − x² − y² − z²`; with `α = atan2(F, E)`,
    /// `θ = α ± acos(G / √(E² + F²))`. `Out` is the root with the larger
    /// `cos θ` (on a tie, `α + acos`). Unreachable when
    /// `|G| > √(E² + F²)` (or `E = F = 0`).
    pub fn arm_ik_roots(&self, arm: usize, p_b: &Vector3<f64>) -> Result<[f64; 2], DeltaError> {
        ensure_finite(p_b.iter(), "platform point p")?;
        let q = self.arm_frame_point(arm, p_b)?;
        let g = &self.geometry;
        let (la, lb) = (g.upper_arm_m, g.forearm_m);
        let e = -2.0 * la * q.x;
        let f = 2.0 * la * q.z;
        let gg = lb * lb - la * la - q.norm_squared();
        let rho = e.hypot(f);
        if !(gg.abs() <= rho) || !(rho > 0.0) {
            return Err(DeltaError::Unreachable {
                arm: arm + 1,
                x_m: p_b.x,
                y_m: p_b.y,
                z_m: p_b.z,
                g_m2: gg,
                ef_m2: rho,
            });
        }
        let alpha = f.atan2(e);
        let beta = (gg / rho).clamp(-1.0, 1.0).acos();
        let (plus, minus) = (wrap_angle(alpha + beta), wrap_angle(alpha - beta));
        Ok(if minus.cos() > plus.cos() { [minus, plus] } else { [plus, minus] })
    }

    /// Arm `arm`'s joint angle for platform point `p` in working mode `mode`.
    pub fn arm_ik(&self, arm: usize, p_b: &Vector3<f64>, mode: ElbowMode) -> Result<f64, DeltaError> {
        let [out, inner] = self.arm_ik_roots(arm, p_b)?;
        Ok(match mode {
            ElbowMode::Out => out,
            ElbowMode::In => inner,
        })
    }

    /// Inverse kinematics in the model's working modes: `θ` (rad).
    pub fn ik(&self, p_b: &Vector3<f64>) -> Result<Vector3<f64>, DeltaError> {
        let mut theta = Vector3::zeros();
        for (i, mode) in self.working.iter().enumerate() {
            theta[i] = self.arm_ik(i, p_b, *mode)?;
        }
        Ok(theta)
    }

    /// Inverse kinematics with the points and directions it implies.
    pub fn ik_full(&self, p_b: &Vector3<f64>) -> Result<IkSolution, DeltaError> {
        let theta = self.ik(p_b)?;
        let elbows_b = self.elbows_b(&theta)?;
        let attachments_b = self.attachments_b(p_b)?;
        let lb = self.geometry.forearm_m;
        let forearm_u_b = std::array::from_fn(|i| (attachments_b[i] - elbows_b[i]) / lb);
        Ok(IkSolution { theta, elbows_b, attachments_b, forearm_u_b })
    }

    /// Elbows `B_i = Rz(φ_i) [r_b + l_a cos θ_i, 0, −l_a sin θ_i]` (m).
    pub fn elbows_b(&self, theta: &Vector3<f64>) -> Result<[Vector3<f64>; ARMS], DeltaError> {
        ensure_finite(theta.iter(), "joint angles θ")?;
        let g = &self.geometry;
        let (rb, la) = (g.base_radius_m, g.upper_arm_m);
        Ok(std::array::from_fn(|i| {
            let (s, c) = theta[i].sin_cos();
            g.arm_rotation(i) * Vector3::new(rb + la * c, 0.0, -la * s)
        }))
    }

    /// Elbow velocities per unit joint rate,
    /// `∂B_i/∂θ_i = Rz(φ_i) [−l_a sin θ_i, 0, −l_a cos θ_i]` (m/rad).
    pub fn elbow_derivatives_b(&self, theta: &Vector3<f64>) -> Result<[Vector3<f64>; ARMS], DeltaError> {
        ensure_finite(theta.iter(), "joint angles θ")?;
        let g = &self.geometry;
        let la = g.upper_arm_m;
        Ok(std::array::from_fn(|i| {
            let (s, c) = theta[i].sin_cos();
            g.arm_rotation(i) * Vector3::new(-la * s, 0.0, -la * c)
        }))
    }

    /// Forearm attachments `C_i = p + Rz(φ_i) [r_p, 0, 0]` (m).
    pub fn attachments_b(&self, p_b: &Vector3<f64>) -> Result<[Vector3<f64>; ARMS], DeltaError> {
        ensure_finite(p_b.iter(), "platform point p")?;
        Ok(self.geometry.platform_offsets_b().map(|d| p_b + d))
    }

    /// `|C_i − B_i| − l_b` (m): how far `(p, θ)` is from a configuration of
    /// the robot (zero at one).
    pub fn closure_errors_m(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<[f64; ARMS], DeltaError> {
        let (b, c) = (self.elbows_b(theta)?, self.attachments_b(p_b)?);
        Ok(std::array::from_fn(|i| (c[i] - b[i]).norm() - self.geometry.forearm_m))
    }

    /// Forearm unit directions `u_i`, from `B_i` towards `C_i`. Computed as
    /// `(C_i − B_i)/|C_i − B_i|`, which is `(C_i − B_i)/l_b` at a
    /// configuration and stays a unit vector off one.
    pub fn forearm_directions_b(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
    ) -> Result<[Vector3<f64>; ARMS], DeltaError> {
        Ok(self.forearm_lines_b(p_b, theta)?.map(|l| l.u))
    }

    /// Forearm lines in the base frame: through `B_i` towards `C_i`,
    /// `h_i = B_i × u_i = C_i × u_i`.
    pub fn forearm_lines_b(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<[Line; ARMS], DeltaError> {
        let (b, c) = (self.elbows_b(theta)?, self.attachments_b(p_b)?);
        Ok([
            Line::through_points(&b[0], &c[0])?,
            Line::through_points(&b[1], &c[1])?,
            Line::through_points(&b[2], &c[2])?,
        ])
    }

    /// Forearm lines in the camera frame: `u_c = R u`, `h_c = R h + t × R u`
    /// with `c_from_b = (R, t)` (`docs/frames.md`).
    pub fn forearm_lines_c(
        &self,
        p_b: &Vector3<f64>,
        theta: &Vector3<f64>,
        c_from_b: &Isometry3<f64>,
    ) -> Result<[Line; ARMS], DeltaError> {
        Ok(self.forearm_lines_b(p_b, theta)?.map(|l| l.transformed(c_from_b)))
    }

    /// The links of each arm as segments, `[A_i → B_i (upper arm),
    /// B_i → C_i (forearm, the observed cylinder of radius R)]` (base frame).
    pub fn segments_b(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<[[Segment; 2]; ARMS], DeltaError> {
        let (b, c) = (self.elbows_b(theta)?, self.attachments_b(p_b)?);
        let a = self.geometry.joint_points_b();
        Ok(std::array::from_fn(|i| [(a[i], b[i]), (b[i], c[i])]))
    }
}
