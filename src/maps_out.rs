//! What a convergence map writes — `map.json`, `table.md`, a figure per law
//! (`map-<law>.png` and `.svg`) and the effective `scenario.toml` — and
//! `experiment merge`, which assembles shards into the same bytes.
//!
//! Every output derives from the sorted points and the scenario only, so a
//! merge of shards writes exactly what one unsharded run writes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plot::{Figure, Series, Style};
use robots::registry;
use robots::{MapSlice, OutputError, Robot, MAX_COORDS};
use scenario::ScenarioError;

use crate::error::RunError;
use crate::maps::{self, Class, Map};

/// A slice's singularity loci and workspace boundary (points in its two
/// coordinates).
struct Loci {
    singular: Vec<(f64, f64)>,
    boundary: Vec<(f64, f64)>,
}

/// Colours of the classes in the figures.
fn colour(c: Class) -> [u8; 3] {
    match c {
        Class::Converged => [46, 160, 67],
        Class::Stalled => [230, 126, 34],
        Class::Misled => [155, 89, 182],
        Class::Moving => [241, 196, 15],
        Class::Stopped => [192, 57, 43],
        Class::Unreachable => [215, 215, 215],
    }
}

/// Writes a whole map's outputs (or, for a shard, `map.json` and
/// `scenario.toml` only: a merge writes the rest). Returns the table.
pub fn write<R: Robot>(map: &Map, s: &R::Scenario, out: &Path) -> Result<String, OutputError> {
    robots::output::create_dir(out)?;
    crate::files::write_effective_scenario::<R>(out, s)?;
    robots::write_json(&out.join("map.json"), map)?;
    let table = table(map);
    if map.shard.is_some() {
        return Ok(table);
    }
    let path = out.join("table.md");
    std::fs::write(&path, &table).map_err(OutputError::io(&path))?;
    let (slices, _) = R::map_slices(s);
    let loci: Vec<Loci> = slices.iter().map(|slice| loci::<R>(s, slice, (4 * map.grid).min(401))).collect();
    for law in &map.laws {
        let figs: Vec<Figure> = slices.iter().zip(&loci).map(|(slice, l)| figure(map, slice, law, l)).collect();
        let path = out.join(format!("map-{law}.png"));
        plot::save_grid_png(&figs, figs.len(), &path).map_err(OutputError::plot(&path))?;
    }
    Ok(table)
}

/// The singularity loci and the workspace boundary of a slice, from the
/// model's aspects on an `n × n` grid: cells whose right or upper neighbour
/// has another aspect, or is unreachable while they are not.
fn loci<R: Robot>(s: &R::Scenario, slice: &MapSlice, n: usize) -> Loci {
    let grid = maps::aspect_grid::<R>(s, slice, n);
    let (mut singular, mut boundary) = (Vec::new(), Vec::new());
    let xy = |t: [f64; MAX_COORDS]| (t[slice.axes[0]], t[slice.axes[1]]);
    for j in 0..n {
        for i in 0..n {
            for (a, b) in [(i + 1, j), (i, j + 1)] {
                if a >= n || b >= n {
                    continue;
                }
                let (p, q) = (grid[j][i], grid[b][a]);
                let mid = {
                    let (x0, y0) = xy(slice.target(i, j, n));
                    let (x1, y1) = xy(slice.target(a, b, n));
                    (0.5 * (x0 + x1), 0.5 * (y0 + y1))
                };
                match (p, q) {
                    (Some(p), Some(q)) if p != q => singular.push(mid),
                    (Some(_), None) | (None, Some(_)) => boundary.push(mid),
                    _ => {}
                }
            }
        }
    }
    Loci { singular, boundary }
}

fn figure(map: &Map, slice: &MapSlice, law: &str, loci: &Loci) -> Figure {
    let info = map.slices.iter().find(|i| i.name == slice.name);
    let (xl, yl) = info.map_or(("", ""), |i| (i.axes[0].as_str(), i.axes[1].as_str()));
    let mut fig = Figure::new(&format!("{} {}: {law}, from the start", map.robot, slice.name), xl, yl)
        .with_size(900, 900)
        .with_equal_aspect(true);
    let radius = (330 / map.grid.max(1)).clamp(1, 12) as u32;
    for class in Class::ALL {
        let pts: Vec<(f64, f64)> = map
            .points
            .iter()
            .filter(|p| p.slice == slice.name && p.law == law && p.class == class)
            .map(|p| (p.target[slice.axes[0]], p.target[slice.axes[1]]))
            .collect();
        if !pts.is_empty() {
            fig = fig.with_series(Series::new(class.name(), pts, colour(class), Style::Points { radius_px: radius }));
        }
    }
    for (name, pts, colour) in
        [("singularities", &loci.singular, [20, 20, 20]), ("workspace boundary", &loci.boundary, [120, 120, 120])]
    {
        if !pts.is_empty() {
            fig = fig.with_series(Series::new(name, pts.clone(), colour, Style::Points { radius_px: 1 }));
        }
    }
    let start = (map.start[slice.axes[0]], map.start[slice.axes[1]]);
    fig.with_series(Series::markers("start", vec![start], [0, 0, 0]))
}

/// `table.md`: per slice and law, each class's share of the grid's targets,
/// and the converged share of the reachable targets in the start's aspect.
pub fn table(map: &Map) -> String {
    let mut t = format!(
        "# Convergence map: {} ({} edges, {}×{} targets per slice, {} s runs)\n\n",
        map.robot, map.noise, map.grid, map.grid, map.duration_s
    );
    if let Some([i, n]) = map.shard {
        let _ = writeln!(t, "Shard {i} of {n}: merge the shards for the whole map.\n");
    }
    t.push_str("| slice | law |");
    for c in Class::ALL {
        let _ = write!(t, " {} |", c.name());
    }
    t.push_str(" converged in the start's aspect |\n|---|---|");
    t.push_str(&"---:|".repeat(Class::ALL.len() + 1));
    t.push('\n');
    for slice in &map.slices {
        for law in &map.laws {
            let pts: Vec<&maps::Point> = map.points.iter().filter(|p| p.slice == slice.name && &p.law == law).collect();
            let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
            for p in &pts {
                *counts.entry(p.class.name()).or_default() += 1;
            }
            let _ = write!(t, "| {} | {law} |", slice.name);
            for c in Class::ALL {
                let k = counts.get(c.name()).copied().unwrap_or(0);
                let _ = write!(t, " {} |", share(k, pts.len()));
            }
            let inside: Vec<_> = pts.iter().filter(|p| p.in_start_aspect).collect();
            let ok = inside.iter().filter(|p| p.class == Class::Converged).count();
            let _ = writeln!(t, " {} ({ok}/{}) |", share(ok, inside.len()), inside.len());
        }
    }
    t
}

fn share(k: usize, total: usize) -> String {
    if total == 0 {
        "–".into()
    } else {
        format!("{:.1} %", 100.0 * k as f64 / total as f64)
    }
}

fn invalid(path: &Path, key: &str, value: String, reason: String) -> RunError {
    RunError::Scenario(ScenarioError::Invalid { path: path.to_path_buf(), key: key.into(), value, reason })
}

/// Reads a shard's `map.json`.
fn read_map(dir: &Path) -> Result<Map, RunError> {
    let path = dir.join("map.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| invalid(&path, "map.json", String::new(), format!("cannot read a shard's map: {e}")))?;
    serde_json::from_str(&text).map_err(|e| invalid(&path, "map.json", String::new(), format!("not a map: {e}")))
}

/// `supervisor experiment merge DIR… --out DIR`: checks that the
/// directories hold the `N` shards of one map, each once, and writes the
/// whole map's outputs; returns the table.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, RunError> {
    let Some(first) = dirs.first() else {
        return Err(invalid(
            Path::new("(command line)"),
            "DIR",
            String::new(),
            "merge needs the shards' folders".into(),
        ));
    };
    let mut whole = read_map(first)?;
    let Some([_, count]) = whole.shard else {
        return Err(invalid(&first.join("map.json"), "shard", "none".into(), "not a shard's map".into()));
    };
    let mut seen = vec![false; count];
    let mut points = Vec::new();
    for dir in dirs {
        let mut m = read_map(dir)?;
        let path = dir.join("map.json");
        let Some([i, n]) = m.shard else {
            return Err(invalid(&path, "shard", "none".into(), "not a shard's map".into()));
        };
        if n != count || !(1..=n).contains(&i) || seen[i - 1] {
            let reason = format!("each of the {count} shards must come once");
            return Err(invalid(&path, "shard", format!("{i}/{n}"), reason));
        }
        seen[i - 1] = true;
        points.append(&mut m.points);
        m.shard = whole.shard;
        whole.points.clear();
        if m != whole {
            return Err(invalid(&path, "map.json", String::new(), "a shard of another map (other header)".into()));
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        let reason = format!("shard {} of {count} is missing", missing + 1);
        return Err(invalid(Path::new("(command line)"), "DIR", String::new(), reason));
    }
    whole.points = points;
    whole.shard = None;
    maps::sort_points(&mut whole);
    let scenario = first.join("scenario.toml");
    let (kind, text) = registry::read(&scenario)?;
    robots::with_robot!(kind, R => Ok(write::<R>(&whole, &R::parse(&text, &scenario)?, out)?))
}
