//! Where a frame's time goes: `cargo run --release --example render_cost`.
//!
//! Prints the GPU renderer's work for the default scene at C_d3 (the pieces
//! of camera/src/pieces.rs, the pixel list of camera/src/atlas.rs by
//! candidates and samples, and the CPU time to list it), then render +
//! readback times of scenes with 0, 1, …, 6 of its cylinders at 1×1 and 4×4 supersamples, as wall-clock percentiles and
//! as CPU time of the whole process per frame (llvmpipe's threads included;
//! steadier than wall time on a shared machine). `ONLY=text` keeps the
//! scenes whose name contains `text`; `AXES=1` or `4` the runs at 1×1 or
//! 4×4 supersamples; `FRAMES=n` (default 45) frames each;
//! `WGPU_BACKEND=gl|vulkan` picks the backend.
use camera::scene::Scene;
use camera::{GpuRenderer, Shading};
use kinematics::{CameraModel, Intrinsics};
use nalgebra::{Vector2, Vector3};
use robots::fivebar::model::FiveBar;
use robots::fivebar::scene::{fivebar_scene, FivebarLook};
use std::time::Instant;

fn main() {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let cam = CameraModel::from_axes(
        Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap();
    let robot = FiveBar::thesis();
    let c = Vector2::new(0.036, 0.082);
    let q = robot.ik(&c).unwrap();
    let full = fivebar_scene(&robot, &q, &c, &cam, &FivebarLook::default(), Shading::default());
    let empty = Scene::new(Shading::default());
    let mut buf = vec![0u8; 1280 * 1024];
    {
        // where the work is: the list of the core pieces' and the rims'
        // pixels (by candidates and samples) shaded in the atlas
        use camera::atlas::Atlas;
        use camera::pieces::{build, ProxyRect};
        use camera::rule::PixelRule;
        let k = cam.intrinsics;
        let rects: Vec<_> = full.cylinders().iter().map(|c| ProxyRect::of(c, &k)).collect();
        let ints: Vec<_> = full.cylinders().iter().map(|c| camera::scene::Interior::of(c, &k)).collect();
        let mut pieces = Vec::new();
        let reps: u32 = std::env::var("REPS").ok().and_then(|v| v.parse().ok()).unwrap_or(50);
        let t0 = Instant::now();
        for _ in 0..reps {
            build(&rects, &ints, &mut pieces);
        }
        let pieces_ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(reps);
        let area = |p: &camera::pieces::Piece| {
            let q = p.poly.points();
            0.5 * (0..q.len()).map(|i| q[i].perp(&q[(i + 1) % q.len()])).sum::<f64>().abs()
        };
        let cores: Vec<_> = pieces.iter().filter(|p| p.core).collect();
        let core_area: f64 = cores.iter().map(|p| area(p)).sum();
        let rule = PixelRule::new(&full, &k, 4);
        let mut build_ms = [0.0; 2];
        let mut atlas = Atlas::with_threads(k.width_px, k.height_px, 1);
        for (threads, ms) in [1, 2].into_iter().zip(&mut build_ms) {
            atlas = Atlas::with_threads(k.width_px, k.height_px, threads);
            let t0 = Instant::now();
            for _ in 0..reps {
                atlas.build(&pieces, &rule, &k.k_inv(), None);
            }
            *ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(reps);
        }
        println!(
            "4x4: {} core pieces ({core_area:.0} px, one sample), {} rim pieces (cut in {pieces_ms:.2} ms) -> {} \
             listed pixels in {} groups (listed in {:.2} ms on one thread, {:.2} on two)",
            cores.len(),
            pieces.len() - cores.len(),
            atlas.pixels.len(),
            atlas.groups.len(),
            build_ms[0],
            build_ms[1],
        );
        let mut by: std::collections::BTreeMap<(u32, u32), u32> = Default::default();
        for g in &atlas.groups {
            *by.entry((g.samples, g.mask.count_ones())).or_default() += g.end - g.start;
        }
        for ((samples, candidates), n) in by {
            println!("  {n:>6} px with {candidates} candidate(s), {samples} sample(s)");
        }
    }
    // `AXES=n` keeps the n×n runs only
    let axes: Option<u32> = std::env::var("AXES").ok().and_then(|v| v.parse().ok());
    for n in [1u32, 4].into_iter().filter(|n| axes.is_none_or(|a| a == *n)) {
        let mut g = GpuRenderer::new(cam.intrinsics, n).unwrap();
        let mut scenes = vec![("empty".to_string(), empty)];
        for k in 1..=full.cylinders().len() {
            let mut s = Scene::new(Shading::default());
            for c in &full.cylinders()[..k] {
                s.push(*c);
            }
            scenes.push((format!("{k} cylinders"), s));
        }
        let mut tiny = Scene::new(Shading::default());
        let mut c0 = full.cylinders()[0];
        c0.p1 = c0.p0 + (c0.p1 - c0.p0) * 0.01;
        c0.radius_m = 0.001;
        tiny.push(c0);
        scenes.push(("tiny".to_string(), tiny));
        for (name, s) in &scenes {
            if let Ok(f) = std::env::var("ONLY") {
                if !name.contains(&f) {
                    continue;
                }
            }
            let mut t = Vec::new();
            let cpu0 = cpu_ms();
            let n_frames: usize = std::env::var("FRAMES").ok().and_then(|v| v.parse().ok()).unwrap_or(45);
            for i in 0..n_frames {
                let t0 = Instant::now();
                g.render_into(s, &mut buf).unwrap();
                if i >= 5 {
                    t.push(t0.elapsed().as_secs_f64() * 1e3);
                }
            }
            let cpu = (cpu_ms() - cpu0) / n_frames as f64;
            t.sort_by(f64::total_cmp);
            println!(
                "samples {n}x{n} {name}: p50 {:.2} ms p90 {:.2} ms, CPU {cpu:.2} ms/frame",
                t[t.len() / 2],
                t[t.len() * 9 / 10]
            );
        }
    }
}

/// CPU time of the whole process (all threads, llvmpipe's included), ms.
fn cpu_ms() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) * 10.0
}
