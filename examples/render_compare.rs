//! Render the default five-bar scene on the GPU and the CPU, report the
//! difference and the GPU frame time: `cargo run --release --example render_compare`.
use camera::{cpu, GpuRenderer, Shading};
use kinematics::{CameraModel, Intrinsics};
use nalgebra::{Vector2, Vector3};
use robots::fivebar::model::FiveBar;
use robots::fivebar::scene::{fivebar_scene, FivebarLook};
use std::time::Instant;

fn main() {
    let (w, h) = (1280, 1024);
    let cam = CameraModel::from_axes(
        Intrinsics::centred(w, h, 1000.0, 1000.0),
        &Vector3::new(0.0, 0.15, 1.0),
        &Vector3::x(),
        &Vector3::new(0.0, 0.0, -1.0),
    )
    .unwrap();
    let robot = FiveBar::thesis();
    let c = Vector2::new(0.0, 0.196);
    let q = robot.ik(&c).unwrap();
    let scene = fivebar_scene(&robot, &q, &c, &cam, &FivebarLook::default(), Shading::default());
    let t = Instant::now();
    for c in scene.cylinders() {
        let q = camera::scene::proxy_quad(c, &cam.intrinsics).unwrap();
        println!("proxy area {:.0} px", quad_area(&q));
    }
    let n: u32 = std::env::args().nth(1).map(|v| v.parse().unwrap()).unwrap_or(4);
    let empty = std::env::args().nth(2).is_some();
    let scene = if empty { camera::Scene::new(Shading::default()) } else { scene };
    let mut gpu = match GpuRenderer::new(cam.intrinsics, n) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!("setup {:?} on {:?}", t.elapsed(), gpu.adapter());
    let mut a = vec![0u8; (w * h) as usize];
    let mut times = vec![];
    let frames: usize = std::env::var("FRAMES").ok().and_then(|v| v.parse().ok()).unwrap_or(50);
    for _ in 0..frames {
        let t = Instant::now();
        gpu.render_into(&scene, &mut a).unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(|x, y| x.partial_cmp(y).unwrap());
    println!("gpu frame median {:.2} ms p90 {:.2} ms", times[times.len() / 2], times[times.len() * 9 / 10]);
    let mut b = vec![0u8; (w * h) as usize];
    let t = Instant::now();
    cpu::render(&scene, &cam.intrinsics, 4, &mut b).unwrap();
    println!("cpu frame {:?}", t.elapsed());
    let diff: Vec<i32> = a.iter().zip(&b).map(|(x, y)| i32::from(*x) - i32::from(*y)).collect();
    let maxd = diff.iter().map(|d| d.abs()).max().unwrap();
    let n1 = diff.iter().filter(|d| d.abs() >= 1).count();
    println!("max |diff| {maxd}, pixels differing {n1}");
    for (i, d) in diff.iter().enumerate() {
        if d.abs() > 2 {
            println!("  ({}, {}) gpu {} cpu {}", i % w as usize, i / w as usize, a[i], b[i]);
        }
    }
    std::fs::write("/tmp/gpu.pgm", [format!("P5 {w} {h} 255\n").as_bytes(), &a].concat()).unwrap();
}

#[allow(dead_code)]
fn quad_area(q: &[nalgebra::Vector2<f64>; 4]) -> f64 {
    let mut a = 0.0;
    for i in 0..4 {
        let (p, r) = (q[i], q[(i + 1) % 4]);
        a += p.x * r.y - p.y * r.x;
    }
    a.abs() / 2.0
}
