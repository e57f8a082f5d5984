//! Static accuracy of the Delta's rendered measurement in the default scene:
//! at platform points stepped from a start, render the true robot, detect
//! the forearms' edges, estimate the lines and the platform point, and print
//! each forearm's edge offsets and width error (px, outward +), its depth
//! error (mm, along the viewing ray through the fitted stretch's middle) and
//! the platform's error (mm, base frame).
//! `cargo run --release --example delta_accuracy [x,y,z] [dx,dy,dz] [steps] [samples]`
//! (default: T4 of the experiment, 10 µm steps along x, 10 steps, 8×8).
use std::path::Path;

use camera::GpuRenderer;
use estimator::GreyImage;
use kinematics::{edges_of_cylinder, Line};
use nalgebra::{Vector2, Vector3};
use robots::delta::estimate::{DetectionTrace, Estimator, EstimatorConfig, FIT_WINDOW};
use robots::delta::model::Delta;
use robots::delta::scene::{delta_dome_shading, delta_scene, DeltaLook};
use robots::Robot;

fn vec3(s: Option<String>, default: [f64; 3]) -> Vector3<f64> {
    let Some(s) = s else { return Vector3::from(default) };
    let v: Vec<f64> = s.split(',').map(|t| t.trim().parse().expect("x,y,z in metres")).collect();
    assert_eq!(v.len(), 3, "three components: x,y,z");
    Vector3::new(v[0], v[1], v[2])
}

fn main() {
    camera::set_mesa_runtime_dir();
    let arg = |i: usize| std::env::args().nth(i);
    let start = vec3(arg(1), [-0.12, -0.12, -0.58]);
    let step = vec3(arg(2), [1e-5, 0.0, 0.0]);
    let steps: usize = arg(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let samples: u32 = arg(4).and_then(|s| s.parse().ok()).unwrap_or(8);
    let scenario = robots::delta::Delta::parse(robots::delta::Delta::DEFAULT_SCENARIO, Path::new("delta.toml"))
        .expect("the default scenario");
    let mut cam = scenario.camera_model().expect("its camera");
    // SCALE=s: a camera with s times the pixels and focal length, same field of view
    if let Ok(scale) = std::env::var("SCALE").map(|s| s.parse::<f64>().expect("SCALE")) {
        let k = cam.intrinsics;
        let (w, h) = ((f64::from(k.width_px) * scale).round() as u32, (f64::from(k.height_px) * scale).round() as u32);
        cam.intrinsics = kinematics::Intrinsics::centred(w, h, k.fx * scale, k.fy * scale);
    }
    let window = match std::env::var("WINDOW") {
        Ok(s) => {
            let v: Vec<f64> = s.split(',').map(|t| t.parse().expect("WINDOW=a,b")).collect();
            (v[0], v[1])
        }
        Err(_) => FIT_WINDOW,
    };
    let robot = Delta::default_delta();
    let radius = robot.geometry.forearm_radius_m;
    if std::env::var("VIEW").is_ok() {
        view_over_the_box(&robot, &cam);
        return;
    }
    let mut renderer = GpuRenderer::new(cam.intrinsics, samples).expect("a renderer");
    let mut frame = vec![0u8; (cam.intrinsics.width_px * cam.intrinsics.height_px) as usize];
    let mut sum2 = 0.0;
    let mut render_s = vec![];
    let mut mean = Vector3::zeros();
    println!("point (m) | per forearm: edge offsets (px) width (px) depth (mm) | platform error (mm)");
    for k in 0..steps {
        let p = start + step * k as f64;
        let theta = robot.ik(&p).expect("a reachable point");
        let truth: [Line; 3] = robot.forearm_lines_c(&p, &theta, &cam.c_from_b).expect("forearm lines");
        let scene = delta_scene(&robot, &p, &theta, &cam, &DeltaLook::default(), delta_dome_shading()).expect("scene");
        let t0 = std::time::Instant::now();
        renderer.render_into(&scene, &mut frame).expect("a frame");
        render_s.push(t0.elapsed().as_secs_f64());
        let cfg = EstimatorConfig { window, ..EstimatorConfig::new(cam, robot) };
        let mut est = Estimator::new(cfg, p).expect("an estimator");
        let mut trace = DetectionTrace::default();
        let image = GreyImage::new(&frame, cam.intrinsics.width_px, cam.intrinsics.height_px).expect("image");
        let lines = est.update_from_image(&image, 0, Some(&mut trace));
        print!("({:+.6}, {:+.6}, {:+.6}) |", p.x, p.y, p.z);
        for (leg, line) in truth.iter().enumerate() {
            let exact =
                edges_of_cylinder(line, radius).unwrap().map(|n| cam.intrinsics.image_line_from_normal(&n).unwrap());
            let kept: Vec<Vector2<f64>> = trace.points[leg].iter().flatten().filter(|p| p.1).map(|p| p.0).collect();
            let mid = kept.iter().fold(Vector2::zeros(), |a, p| a + p) / kept.len().max(1) as f64;
            let mut width = 0.0;
            print!(" ");
            for fit in trace.lines[leg].iter().map(|f| f.expect("an edge")) {
                // the exact edge nearest to this fit, oriented like it (leg on the negative side)
                let e = *exact
                    .iter()
                    .min_by(|a, b| {
                        let d = |x: &Vector3<f64>| (fit - x).norm().min((fit + x).norm());
                        d(a).total_cmp(&d(b))
                    })
                    .unwrap();
                let e = if e.dot(&fit) < 0.0 { -e } else { e };
                // the fit's point nearest to the stretch's middle, its signed distance from the exact edge
                let on_fit = mid - Vector2::new(fit.x, fit.y) * fit.dot(&Vector3::new(mid.x, mid.y, 1.0));
                let d = e.dot(&Vector3::new(on_fit.x, on_fit.y, 1.0));
                width += d;
                print!("{d:+.4} ");
            }
            let est = lines.legs[leg];
            // each axis' point nearest to a viewing ray (its distance along the ray)
            let depth_of = |l: &Line, ray: &Vector3<f64>| {
                let q = l.u.cross(&l.h);
                let c = ray.dot(&l.u);
                (ray.dot(&q) - c * l.u.dot(&q)) / (1.0 - c * c)
            };
            let mid_ray = cam.intrinsics.ray(&mid).normalize();
            // the ray through the forearm's platform end (camera frame)
            let c_end = cam.c_from_b * nalgebra::Point3::from(p + robot.geometry.platform_offsets_b()[leg]);
            let end_ray = c_end.coords.normalize();
            let (depth, depth_end) = match est.valid {
                true => (
                    (depth_of(&est.line_c, &mid_ray) - depth_of(line, &mid_ray)) * 1e3,
                    (depth_of(&est.line_c, &end_ray) - depth_of(line, &end_ray)) * 1e3,
                ),
                false => (f64::NAN, f64::NAN),
            };
            print!("w {width:+.4} d {depth:+.3} end {depth_end:+.3} |");
        }
        match lines.point_b {
            Some(q) => {
                sum2 += (q - p).norm_squared();
                mean += (q - p) / steps as f64;
                println!(" ({:+.3}, {:+.3}, {:+.3})", (q - p).x * 1e3, (q - p).y * 1e3, (q - p).z * 1e3)
            }
            None => println!(" none"),
        }
    }
    render_s.sort_by(f64::total_cmp);
    println!(
        "platform error RMS {:.4} mm, mean ({:+.4}, {:+.4}, {:+.4}) mm over {steps} points; render median {:.1} ms",
        (sum2 / steps as f64).sqrt() * 1e3,
        mean.x * 1e3,
        mean.y * 1e3,
        mean.z * 1e3,
        render_s[render_s.len() / 2] * 1e3
    );
}

/// `VIEW=1`: over an 11×11×11 grid of the working box, each forearm's
/// smallest distance (px) from the image border, its shortest image, and
/// its smallest angle to the viewing ray through its middle.
fn view_over_the_box(robot: &Delta, cam: &kinematics::CameraModel) {
    let k = cam.intrinsics;
    let (mut border, mut length, mut angle) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for i in 0..=10 {
        for j in 0..=10 {
            for l in 0..=10 {
                let p =
                    Vector3::new(-0.2 + 0.04 * f64::from(i), -0.2 + 0.04 * f64::from(j), -0.85 + 0.04 * f64::from(l));
                let theta = robot.ik(&p).expect("the box is reachable");
                for [_, (b, c)] in robot.segments_b(&p, &theta).unwrap() {
                    let (pb, pc) = (cam.project_b(&b).unwrap(), cam.project_b(&c).unwrap());
                    for q in [pb, pc] {
                        let d = (q.x + 0.5)
                            .min(q.y + 0.5)
                            .min(f64::from(k.width_px) - 0.5 - q.x)
                            .min(f64::from(k.height_px) - 0.5 - q.y);
                        border = border.min(d);
                    }
                    length = length.min((pc - pb).norm());
                    let mid_c = cam.c_from_b * nalgebra::Point3::from((b + c) / 2.0);
                    let ray = mid_c.coords.normalize();
                    let dir = (cam.c_from_b.rotation * (c - b)).normalize();
                    angle = angle.min(ray.dot(&dir).abs().acos().to_degrees());
                }
            }
        }
    }
    println!("over the box: border >= {border:.1} px, forearm images >= {length:.1} px long, >= {angle:.1} deg off the viewing ray");
}
