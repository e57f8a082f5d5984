//! Where the singularities are relative to the working box (default
//! geometry, elbows out, platform below): the scan that decides which
//! experiment targets are interesting.

use nalgebra::Vector3;

use super::tests::box_grid;
use super::*;

/// Smallest value of a measure over the grid and where it was taken.
#[derive(Debug, Clone, Copy)]
struct Minimum {
    value: f64,
    at: Vector3<f64>,
}

impl Minimum {
    fn new() -> Self {
        Self { value: f64::INFINITY, at: Vector3::zeros() }
    }

    fn update(&mut self, value: f64, at: &Vector3<f64>) {
        if value < self.value {
            *self = Self { value, at: *at };
        }
    }
}

#[test]
fn singularities_within_the_working_box() {
    // 41³ points, 1 cm apart in x, y and z; measures dimensionless:
    // hidden robot l_b σ_min(Nᵀ), Type 1 min |d_i|/l_a, Type 2 |det[u]|.
    let m = Delta::default_delta();
    let n = 41;
    let (mut hidden, mut type1, mut type2) = (Minimum::new(), Minimum::new(), Minimum::new());
    let mut near_hidden = 0usize;
    for p in box_grid(n) {
        let theta = m.ik(&p).expect("the box is reachable");
        assert_eq!(m.assembly_mode_of(&p, &theta).unwrap(), AssemblyMode::Below);
        let h = m.hidden_robot_measure(&p, &theta).unwrap().normalised;
        hidden.update(h, &p);
        near_hidden += usize::from(h < 0.05);
        let s = m.singularities(&p, &theta).unwrap();
        type1.update(s.type1_min_normalised(m.geometry.upper_arm_m), &p);
        type2.update(s.type2.abs(), &p);
    }
    let fraction = near_hidden as f64 / (n * n * n) as f64;
    println!(
        "hidden robot: min l_b σ_min = {:.3e} at {:?}; {:.2}% of the grid below 0.05",
        hidden.value,
        hidden.at,
        100.0 * fraction
    );
    println!("Type 1: min |d_i|/l_a = {:.3} at {:?}", type1.value, type1.at);
    println!("Type 2: min |det[u]| = {:.3} at {:?}", type2.value, type2.at);
    // The hidden robot's singular point (all θ_i = 0, on the z axis at
    // z = −√(l_b² − (r_b + l_a − r_p)²) = −0.5362) is inside the box; the
    // grid passes within 4 mm of it.
    assert!(hidden.at.xy().norm() < 1e-9 && (hidden.at.z + 0.5362).abs() < 0.006, "{hidden:?}");
    assert!(hidden.value < 0.05, "{hidden:?}");
    // The real robot stays well away from both of its singularity types.
    assert!(type1.value > 0.2, "{type1:?}");
    assert!(type2.value > 0.2, "{type2:?}");
}
