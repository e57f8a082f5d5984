//! How near each way of integrating a pixel comes to the truth on a
//! robot's default frame at its start: every 25th single-limb pixel (a pixel
//! crossed by one limb line of its only cylinder, away from its ends) is
//! integrated by brute force (300 × 300 cells, each read at its centre), and
//! against it the exact coverage, the 32 × 32 rank-1 lattice (the reference
//! of `supervisor bench coverage`) and 4 × 4 (unquantised, grey levels);
//! then the GPU's exact frame against the f64 CPU's on every such pixel.
//!
//! `cargo run --release --example coverage_truth [-- scenarios/delta.toml]`

use camera::rule::{exact_limb, PixelRule};
use camera::scene::{sample_lattice, sample_offset, shade_candidates};
use camera::{cpu, Coverage, GpuRenderer};
use nalgebra::{Vector2, Vector3};
use plant::PlantStage;
use robots::frame::{Frames, Scenes};
use robots::registry::Scene as RobotScene;
use robots::with_scenario;

fn truth<R: Frames>(s: R::Scenario) -> Result<(), Box<dyn std::error::Error>> {
    let k = R::settings(&s).intrinsics;
    let state = R::plant(&s)?.state();
    let scene = R::camera(&s)?.scene_at(&state)?;
    let samples = R::camera_mut(&mut s.clone()).render.samples_per_axis;
    let rule = PixelRule::with_coverage(&scene, &k, samples, Coverage::Exact);
    let (k_inv, sh) = (k.k_inv(), scene.shading);
    let lattice = |p: &Vector2<f64>, mask: u32, n: u32| {
        let (m, g) = sample_lattice(n);
        let at = |i| {
            let (du, dv) = sample_offset(i, m, g);
            shade_candidates(&(k_inv * Vector3::new(p.x + du, p.y + dv, 1.0)), &rule.prepared, rule.count, &sh, mask)
        };
        (0..m).map(at).sum::<f64>() / f64::from(m)
    };
    let brute = |p: &Vector2<f64>, mask: u32| {
        const N: u32 = 300;
        let mut acc = 0.0;
        for i in 0..N {
            for j in 0..N {
                let (du, dv) = ((f64::from(i) + 0.5) / f64::from(N) - 0.5, (f64::from(j) + 0.5) / f64::from(N) - 0.5);
                let d = k_inv * Vector3::new(p.x + du, p.y + dv, 1.0);
                acc += shade_candidates(&d, &rule.prepared, rule.count, &sh, mask);
            }
        }
        acc / f64::from(N * N)
    };
    let n = (k.width_px * k.height_px) as usize;
    let (mut gpu, mut reference) = (vec![0u8; n], vec![0u8; n]);
    let mut g = GpuRenderer::new(k, samples)?;
    g.set_coverage(Coverage::Exact);
    g.render_into(&scene, &mut gpu)?;
    cpu::render_with(&scene, &k, samples, Coverage::Exact, &mut reference)?;
    // (mean signed, largest |·|) against the brute force: exact, 32 × 32, 4 × 4
    let mut stats = [(0.0f64, 0.0f64); 3];
    let (mut pixels, mut checked, mut gpu_off) = (0usize, 0usize, [0usize; 3]);
    for y in 0..k.height_px {
        for x in 0..k.width_px {
            let p = Vector2::new(f64::from(x), f64::from(y));
            let (mask, count) = rule.classify(&p, &(k_inv * Vector3::new(p.x, p.y, 1.0)), u32::MAX);
            let Some(limb) = exact_limb(count) else { continue };
            let i = (y * k.width_px + x) as usize;
            gpu_off[(i32::from(gpu[i]) - i32::from(reference[i])).unsigned_abs().min(2) as usize] += 1;
            pixels += 1;
            if pixels % 25 != 0 {
                continue;
            }
            let only = mask.trailing_zeros() as usize;
            let (Some(int), Some(c)) = (rule.interiors[only], rule.prepared[only]) else { continue };
            let t = brute(&p, mask);
            let values = [
                camera::coverage::exact_limb_value(&p, &int.lines[limb], &k_inv, &c, &sh),
                lattice(&p, mask, 32),
                lattice(&p, mask, 4),
            ];
            for (stat, v) in stats.iter_mut().zip(values) {
                let e = (v - t) * 255.0;
                *stat = (stat.0 + e, stat.1.max(e.abs()));
            }
            checked += 1;
        }
    }
    let n = checked.max(1) as f64;
    println!("{}: {pixels} single-limb pixels, {checked} against a 300 × 300 brute force (grey levels):", R::NAME);
    for (name, (sum, max)) in ["exact coverage", "32 × 32 lattice", "4 × 4 lattice"].iter().zip(stats) {
        println!("  {name:<16} mean {:+.4}, largest |error| {max:.4}", sum / n);
    }
    println!(
        "  GPU exact frame against the CPU's: {} equal, {} one grey level off, {} more",
        gpu_off[0], gpu_off[1], gpu_off[2]
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    camera::set_mesa_runtime_dir();
    let path = std::env::args().nth(1).map(std::path::PathBuf::from);
    with_scenario!(RobotScene::read_or_default(path.as_deref())?, R, s => truth::<R>(s))?
}
