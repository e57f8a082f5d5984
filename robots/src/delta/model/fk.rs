//! Forward kinematics in closed form (`docs/delta.md`, "Kinematics").
//!
//! `|C_i − B_i| = l_b` with `C_i = p + d_i`, `d_i = Rz(φ_i)[r_p, 0, 0]`, says
//! that `p` lies on the sphere of radius `l_b` centred at `S_i = B_i − d_i`.
//! Subtracting the sphere equations pairwise leaves two linear equations,
//! `2 (S_j − S_0)ᵀ p = |S_j|² − |S_0|²`: the line through the circumcentre
//! `c` of the triangle `S_0 S_1 S_2` along its normal `n = a × b`
//! (`a = S_1 − S_0`, `b = S_2 − S_0`). With
//! `c = S_0 + (|a|² (b × n) + |b|² (n × a)) / (2 |n|²)` (the circumcentre in
//! closed form, no linear solve) and the circumradius `ρ = |c − S_0|`, the two
//! solutions are `p = c ± √(l_b² − ρ²) n̂`, `n̂` oriented upwards (`n̂_z ≥ 0`).
//! They are real when `ρ ≤ l_b`; they merge at `ρ = l_b`, where the forearms
//! are coplanar (a Type 2 singularity).

use nalgebra::Vector3;

use super::{AssemblyMode, Delta, DeltaError, ARMS};

/// Smallest `|a × b| / (|a| |b|)` (sine of the centres' triangle angle at
/// `S_0`) for which [`Delta::fk_both`] is computed.
pub const MIN_CENTRES_SINE: f64 = 1e-9;

/// `l_b² − ρ²` down to `−FK_MERGE_TOL · l_b²` is taken as zero (the two
/// solutions merged) instead of an error: round-off at a Type 2 singularity.
pub const FK_MERGE_TOL: f64 = 1e-12;

impl Delta {
    /// Sphere centres `S_i = B_i − Rz(φ_i)[r_p, 0, 0]` (base frame, m).
    pub fn sphere_centres_b(&self, theta: &Vector3<f64>) -> Result<[Vector3<f64>; ARMS], DeltaError> {
        let b = self.elbows_b(theta)?;
        let d = self.geometry.platform_offsets_b();
        Ok(std::array::from_fn(|i| b[i] - d[i]))
    }

    /// Both forward-kinematics solutions, `[Below, Above]` (smaller `z`
    /// first), by the closed form of the module docs. Errors when the centres
    /// are collinear ([`MIN_CENTRES_SINE`]) or the spheres do not meet
    /// (`ρ > l_b`, the residual `l_b² − ρ²` is named).
    pub fn fk_both(&self, theta: &Vector3<f64>) -> Result<[Vector3<f64>; 2], DeltaError> {
        let s = self.sphere_centres_b(theta)?;
        let (a, b) = (s[1] - s[0], s[2] - s[0]);
        let n = a.cross(&b);
        let n2 = n.norm_squared();
        let sine = n.norm() / (a.norm() * b.norm());
        if !(sine > MIN_CENTRES_SINE) {
            return Err(DeltaError::CollinearCentres { sine });
        }
        let c = s[0] + (a.norm_squared() * b.cross(&n) + b.norm_squared() * n.cross(&a)) / (2.0 * n2);
        let lb = self.geometry.forearm_m;
        let rho2 = (c - s[0]).norm_squared();
        let h2 = lb * lb - rho2;
        if !(h2 >= -FK_MERGE_TOL * lb * lb) {
            return Err(DeltaError::NotAssemblable {
                theta0: theta[0],
                theta1: theta[1],
                theta2: theta[2],
                circumradius_m: rho2.sqrt(),
                forearm_m: lb,
                residual_m2: h2,
            });
        }
        let n_hat = if n.z < 0.0 { -n / n2.sqrt() } else { n / n2.sqrt() };
        let h = h2.max(0.0).sqrt();
        Ok([c - h * n_hat, c + h * n_hat])
    }

    /// Forward kinematics in a given assembly mode.
    pub fn fk(&self, theta: &Vector3<f64>, mode: AssemblyMode) -> Result<Vector3<f64>, DeltaError> {
        let [below, above] = self.fk_both(theta)?;
        Ok(match mode {
            AssemblyMode::Below => below,
            AssemblyMode::Above => above,
        })
    }

    /// The forward-kinematics solution nearest `previous_b` (e.g. the last
    /// estimate), with its assembly mode. On a tie, `Below`.
    pub fn fk_closest(
        &self,
        theta: &Vector3<f64>,
        previous_b: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, AssemblyMode), DeltaError> {
        super::ensure_finite(previous_b.iter(), "previous platform point")?;
        let [below, above] = self.fk_both(theta)?;
        Ok(if (above - previous_b).norm_squared() < (below - previous_b).norm_squared() {
            (above, AssemblyMode::Above)
        } else {
            (below, AssemblyMode::Below)
        })
    }

    /// The assembly mode of a configuration `(p, θ)`: the side of the
    /// centres' plane `p` lies on (`Below` when `(p − c)ᵀ n̂ ≤ 0`, the
    /// upward normal `n̂` of the module docs).
    pub fn assembly_mode_of(&self, p_b: &Vector3<f64>, theta: &Vector3<f64>) -> Result<AssemblyMode, DeltaError> {
        super::ensure_finite(p_b.iter(), "platform point p")?;
        let s = self.sphere_centres_b(theta)?;
        let n = (s[1] - s[0]).cross(&(s[2] - s[0]));
        let n_up = if n.z < 0.0 { -n } else { n };
        Ok(if (p_b - s[0]).dot(&n_up) <= 0.0 { AssemblyMode::Below } else { AssemblyMode::Above })
    }
}
