//! Where the edge locator's error comes from, on a robot's default frame at
//! its start: along the middle of every limb line, each pixel row (column)
//! across it gives a 9-pixel profile; the partial-area locator reads it as
//! the renderer makes it and as brute-force area integrals (48 × 48 cells),
//! unquantised, and the located crossing is compared with the limb line.
//!
//! Profiles that another cylinder's candidate region reaches are left out
//! (`OTHERS=1`: only those, against the brute force of every cylinder).
//! Each column: the mean and the rms of the offsets over the rows of a limb
//! line; "area" is what a perfect renderer gives, the rest the renderer's
//! own pixel rules (interior pixels shaded once at the centre).
//!
//! `cargo run --release --example locator_bias [-- scenarios/delta.toml]`

use camera::rule::{exact_limb, PixelRule};
use camera::scene::{sample_lattice, sample_offset, shade_candidates, Interior};
use camera::Coverage;
use nalgebra::{Vector2, Vector3};
use plant::PlantStage;
use robots::frame::{Frames, Scenes};
use robots::registry::Scene as RobotScene;
use robots::with_scenario;

fn bias<R: Frames>(s: R::Scenario) -> Result<(), Box<dyn std::error::Error>> {
    let k = R::settings(&s).intrinsics;
    let state = R::plant(&s)?.state();
    let scene = R::camera(&s)?.scene_at(&state)?;
    let k_inv = k.k_inv();
    let sh = scene.shading;
    let others = std::env::var_os("OTHERS").is_some();
    let rules: Vec<(&str, PixelRule)> = vec![
        ("4x4", PixelRule::with_coverage(&scene, &k, 4, Coverage::Supersampled)),
        ("8x8", PixelRule::with_coverage(&scene, &k, 8, Coverage::Supersampled)),
        ("32x32", PixelRule::with_coverage(&scene, &k, 32, Coverage::Supersampled)),
        ("4x4+exact", PixelRule::with_coverage(&scene, &k, 4, Coverage::Exact)),
    ];
    let base = &rules[0].1;
    let shade = |p: &Vector2<f64>, mask: u32| {
        shade_candidates(&(k_inv * Vector3::new(p.x, p.y, 1.0)), &base.prepared, base.count, &sh, mask)
    };
    let lattice = |p: &Vector2<f64>, mask: u32, n: u32| {
        let (m, g) = sample_lattice(n);
        (0..m)
            .map(|i| {
                let (du, dv) = sample_offset(i, m, g);
                shade(&Vector2::new(p.x + du, p.y + dv), mask)
            })
            .sum::<f64>()
            / f64::from(m)
    };
    let brute = |p: &Vector2<f64>, mask: u32| {
        const N: u32 = 48;
        let mut acc = 0.0;
        for i in 0..N {
            for j in 0..N {
                let (du, dv) = ((f64::from(i) + 0.5) / f64::from(N) - 0.5, (f64::from(j) + 0.5) / f64::from(N) - 0.5);
                acc += shade(&Vector2::new(p.x + du, p.y + dv), mask);
            }
        }
        acc / f64::from(N * N)
    };
    let ruled = |rule: &PixelRule, p: &Vector2<f64>| {
        let (mask, count) = rule.classify(p, &(k_inv * Vector3::new(p.x, p.y, 1.0)), u32::MAX);
        if mask == 0 {
            return sh.background;
        }
        if let Some(limb) = exact_limb(count) {
            let only = mask.trailing_zeros() as usize;
            let (int, c) = (rule.interiors[only].unwrap(), rule.prepared[only].unwrap());
            return camera::coverage::exact_limb_value(p, &int.lines[limb], &k_inv, &c, &sh);
        }
        if count == 1 {
            shade(p, mask)
        } else {
            lattice(p, mask, (f64::from(rule.m)).sqrt().round() as u32)
        }
    };
    let names: Vec<String> = ["area (brute)".to_string(), "area, quantised".to_string()]
        .into_iter()
        .chain(rules.iter().flat_map(|r| [format!("{}, quantised", r.0), r.0.to_string()]))
        .collect();
    println!("{}: signed point offset from the limb (px, outward +), mean / rms over rows", R::NAME);
    println!("cyl limb  rows  n.L@limb  {}", names.iter().map(|n| format!("{n:>20}")).collect::<String>());
    for (ci, cyl) in scene.cylinders().iter().enumerate() {
        let Some(int) = Interior::of(cyl, &k) else { continue };
        for (li, l) in int.lines.iter().enumerate() {
            let rows = l.x.abs() >= l.y.abs();
            let (major, minor) = if rows { (l.x, l.y) } else { (l.y, l.x) };
            let outward = major.signum();
            let t = minor / major;
            let (s0, s1) = (int.s_min, int.s_max);
            let (a, b) = (int.origin + int.dir * (s0 + 0.2 * (s1 - s0)), int.origin + int.dir * (s1 - 0.2 * (s1 - s0)));
            let (c0, c1) = if rows { (a.y.min(b.y), a.y.max(b.y)) } else { (a.x.min(b.x), a.x.max(b.x)) };
            let mut errs: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
            let mut lit = 0.0;
            let mut c = c0.ceil();
            while c <= c1 {
                let x_p = -(minor * c + l.z) / major;
                let i0 = x_p.round();
                let at = |kk: i32| {
                    let along = i0 + outward * f64::from(kk - 4);
                    if rows {
                        Vector2::new(along, c)
                    } else {
                        Vector2::new(c, along)
                    }
                };
                let pts: Vec<Vector2<f64>> = (0..9).map(at).collect();
                c += 1.0;
                // only profiles that see this cylinder alone
                let clean = pts.iter().all(|p| {
                    let (m, _) = base.classify(p, &(k_inv * Vector3::new(p.x, p.y, 1.0)), u32::MAX);
                    m == 0 || m == 1 << ci
                });
                if clean == others {
                    continue;
                }
                let mask = if clean { 1u32 << ci } else { u32::MAX };
                let mut profiles: Vec<Vec<f64>> = Vec::new();
                let area: Vec<f64> = pts.iter().map(|p| 255.0 * brute(p, mask)).collect();
                profiles.push(area.clone());
                profiles.push(area.iter().map(|v| v.round()).collect());
                for (_, rule) in &rules {
                    let v: Vec<f64> = pts.iter().map(|p| 255.0 * ruled(rule, p)).collect();
                    profiles.push(v.iter().map(|v| v.round()).collect());
                    profiles.push(v);
                }
                let foot = if rows { Vector2::new(x_p, c - 1.0) } else { Vector2::new(c - 1.0, x_p) };
                lit += shade(&(foot - Vector2::new(l.x, l.y) * 0.02), mask);
                for (e, p) in errs.iter_mut().zip(&profiles) {
                    let pol = if p[0] > p[8] { 1.0 } else { -1.0 };
                    if let Some(sub) = estimator::detector::locate_pixels(p, 4, t * t, pol) {
                        let along = i0 + outward * sub;
                        let q = if rows { Vector2::new(along, c - 1.0) } else { Vector2::new(c - 1.0, along) };
                        e.push(l.x * q.x + l.y * q.y + l.z);
                    }
                }
            }
            let n = errs[0].len();
            if n == 0 {
                continue;
            }
            let cols: String = errs
                .iter()
                .map(|e| {
                    let m = e.iter().sum::<f64>() / e.len().max(1) as f64;
                    let r = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
                    format!("{:>10.5}/{:<9.5}", m, r)
                })
                .collect();
            println!("{ci:>3} {li:>4} {n:>5} {:>9.1}  {cols}", 255.0 * lit / n as f64);
        }
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).map(std::path::PathBuf::from);
    with_scenario!(RobotScene::read_or_default(path.as_deref())?, R, s => bias::<R>(s))?
}
