//! The GPU renderer's list of the pixels it shades, packed densely.
//!
//! llvmpipe shades 4×4 blocks of pixels in SIMD lanes, and a loop runs until
//! its last lane is done: in the frame, a block on a limb holds a few pixels
//! that need all supersamples next to pixels that need one or none, and the
//! block pays for the slowest; a thin piece leaves most lanes of its blocks
//! idle. So every pixel the renderer shades is listed here, on the CPU: the
//! pixels of the proxies' rims (every piece of pieces.rs but the cores),
//! classified by the rule both renderers share ([`PixelRule`]), and the
//! pixels of the core pieces, which the rule shades once with their only
//! cylinder. The list is grouped by candidate set and sample count; the GPU
//! shades it in a small off-screen "atlas" (texel `n` = the list's `n`-th
//! pixel), one draw per group, so every lane of a block does the same work
//! on the same cylinders; the renderer then writes the atlas texels over a
//! frame filled with the background. No pixel outside the list is drawn:
//! the frame itself (97 % background in the default scene) never goes
//! through the GPU.
//!
//! Nothing here changes a pixel's value: the rule is the CPU reference
//! renderer's, and a pixel lies in one piece at least whose set holds all
//! its candidates (pieces.rs). A pixel in several pieces is listed once; the
//! rims are listed first, so a pixel on a seam between a core and a rim
//! takes the rule's verdict.
//!
//! Listing is the CPU's share of a frame, done before the device starts:
//! where there is a second CPU, a persistent helper thread lists a band of
//! image rows (each thread keeps its own bitmap, so a pixel is listed once
//! per band and the bands are disjoint); the band's edge moves a step after
//! each frame towards where both threads finish together.

use std::ops::Range;
use std::sync::{mpsc, Arc};
use std::time::Instant;

use nalgebra::{Matrix3, Vector2, Vector3};

use kinematics::RowSpans;

use crate::pieces::Piece;
use crate::rule::PixelRule;
use crate::scan::for_each_pixel;

/// Texels per atlas row at least (a multiple of wgpu's 256-byte copy row
/// alignment); the renderer widens it where the device's largest texture
/// could not hold a whole frame's pixels.
pub const ATLAS_WIDTH: u32 = 256;

/// The pixels of one candidate set and sample count: list entries
/// `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Group {
    pub mask: u32,
    pub samples: u32,
    pub start: u32,
    pub end: u32,
}

/// One bit per frame pixel: listed this frame; all zero between frames.
#[derive(Debug, Clone)]
struct Listed {
    bits: Vec<u64>,
    touched: Vec<u32>,
}

impl Listed {
    /// Marks the pixel at `index`; false when it was marked already.
    #[inline]
    fn mark(&mut self, index: usize) -> bool {
        let (word, bit) = (index / 64, 1u64 << (index % 64));
        let w = &mut self.bits[word];
        if *w & bit != 0 {
            return false;
        }
        if *w == 0 {
            self.touched.push(word as u32);
        }
        *w |= bit;
        true
    }

    /// Marks the pixels `first..=last` (indices), calling `f` with each that
    /// was not marked already, in order.
    #[inline]
    fn mark_span(&mut self, first: usize, last: usize, mut f: impl FnMut(usize)) {
        for word in first / 64..=last / 64 {
            let lo = if word == first / 64 { first % 64 } else { 0 };
            let hi = if word == last / 64 { last % 64 } else { 63 };
            let span = (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
            let w = &mut self.bits[word];
            let mut new = span & !*w;
            if *w == 0 && new != 0 {
                self.touched.push(word as u32);
            }
            *w |= span;
            while new != 0 {
                f(word * 64 + new.trailing_zeros() as usize);
                new &= new - 1;
            }
        }
    }

    fn clear(&mut self) {
        for &w in &self.touched {
            self.bits[w as usize] = 0;
        }
        self.touched.clear();
    }
}

/// What one thread lists: the pixels of a band of image rows.
#[derive(Debug, Clone)]
struct Lister {
    listed: Listed,
    /// (candidates, samples) of each key.
    keys: Vec<(u32, u32)>,
    /// Per key, its pixels (`x | y << 16`) in the order found; the first
    /// `keys.len()` are this frame's, the rest kept for their capacity.
    found: Vec<Vec<u32>>,
}

impl Lister {
    fn new(pixels: usize) -> Self {
        Self {
            listed: Listed { bits: vec![0; pixels.div_ceil(64)], touched: Vec::new() },
            keys: Vec::new(),
            found: Vec::new(),
        }
    }

    /// The key of (candidates, samples).
    fn key(&mut self, verdict: (u32, u32)) -> usize {
        match self.keys.iter().position(|&k| k == verdict) {
            Some(k) => k,
            None => {
                self.keys.push(verdict);
                match self.found.get_mut(self.keys.len() - 1) {
                    Some(f) => f.clear(),
                    None => self.found.push(Vec::new()),
                }
                self.keys.len() - 1
            }
        }
    }

    /// Lists the pixels of the image rows `rows` (see [`Atlas::build`]).
    fn list(&mut self, job: &Job, rows: Range<u32>) {
        let windows = job.windowed.then_some(&job.windows);
        self.keys.clear();
        let k_inv = &job.k_inv;
        let (cx, cy, c0) = (k_inv.column(0).into_owned(), k_inv.column(1).into_owned(), k_inv.column(2).into_owned());
        let (width, height) = job.size;
        let w = width as usize;
        // the last key found, so that a run of one group finds its key at once
        let mut last: Option<((u32, u32), usize)> = None;
        for piece in job.pieces.iter().filter(|p| !p.core) {
            for_each_pixel(piece.poly.points(), width, height, &rows, windows, |y, xs| {
                let row: Vector3<f64> = cy * f64::from(y) + c0;
                for x in xs {
                    if !self.listed.mark(y as usize * w + x as usize) {
                        continue;
                    }
                    let centre = cx * f64::from(x) + row;
                    let verdict = job.rule.classify(&Vector2::new(f64::from(x), f64::from(y)), &centre, piece.mask);
                    if verdict.1 == 0 {
                        continue;
                    }
                    let key = match last {
                        Some((v, k)) if v == verdict => k,
                        _ => {
                            let k = self.key(verdict);
                            last = Some((verdict, k));
                            k
                        }
                    };
                    self.found[key].push(x | y << 16);
                }
            });
        }
        for piece in job.pieces.iter().filter(|p| p.core) {
            let key = self.key((piece.mask, 1));
            let (found, listed) = (&mut self.found[key], &mut self.listed);
            for_each_pixel(piece.poly.points(), width, height, &rows, windows, |y, xs| {
                let base = y as usize * w;
                listed.mark_span(base + *xs.start() as usize, base + *xs.end() as usize, |i| {
                    found.push((i - base) as u32 | y << 16);
                });
            });
        }
        self.listed.clear();
    }
}

/// One frame's input to the listers (owned: the helper thread outlives a
/// frame's borrows; kept between frames, so that refilling it allocates
/// nothing once its piece list has grown).
#[derive(Debug, Clone)]
struct Job {
    pieces: Vec<Piece>,
    rule: PixelRule,
    k_inv: Matrix3<f64>,
    size: (u32, u32),
    /// Whether only the pixels of `windows` are listed.
    windowed: bool,
    windows: RowSpans,
}

/// Work (rim pixels at [`RIM_COST`], core pixels at 1, estimated from the
/// pieces' areas) below which one thread lists the whole frame: handing a
/// band to the helper costs a wake-up (tens of µs).
const PARALLEL_WORK: f64 = 8000.0;
/// What classifying a rim pixel costs against listing a core pixel.
const RIM_COST: f64 = 4.0;
/// A wait for the helper shorter than this counts as finishing together.
const BALANCED_S: f64 = 10e-6;
/// How far the share of work moves per frame.
const SHARE_STEP: f64 = 0.01;

/// A band of rows of a frame to list, with the lister to list it.
type Request = (Arc<Job>, Range<u32>, Lister);

/// A persistent helper thread that lists a band of rows on request: each
/// request carries the frame and a lister; the reply gives the lister back.
#[derive(Debug)]
struct Helper {
    to: Option<mpsc::Sender<Request>>,
    from: mpsc::Receiver<Lister>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Helper {
    fn start() -> Option<Self> {
        let (to, requests) = mpsc::channel::<Request>();
        let (replies, from) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("atlas lister".into())
            .spawn(move || {
                for (job, rows, mut lister) in requests {
                    lister.list(&job, rows);
                    // let go of the frame before the reply: the caller then
                    // refills it in place
                    drop(job);
                    if replies.send(lister).is_err() {
                        return;
                    }
                }
            })
            .ok()?;
        Some(Self { to: Some(to), from, thread: Some(thread) })
    }
}

impl Drop for Helper {
    fn drop(&mut self) {
        self.to = None; // the helper's loop ends
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Reusable per-frame pixel lists for one image size (no allocation per
/// frame once they have grown to the scene's size).
#[derive(Debug)]
pub struct Atlas {
    width: u32,
    height: u32,
    /// This thread's lister, and the helper's while it is home.
    main: Lister,
    spare: Option<Lister>,
    /// The last frame's input, refilled in place (see [`Job`]).
    job: Option<Arc<Job>>,
    helper: Option<Helper>,
    /// Whether to use a helper thread at all (more than one CPU).
    parallel: bool,
    parallel_work: f64,
    /// The share of the estimated work this thread keeps: moved a step
    /// after each frame towards where both threads finish together (the
    /// estimate from areas is rough, and the helper starts late by a
    /// wake-up).
    share: f64,
    /// Per image row, the change of the work per row there (a running sum
    /// gives each row's work, which sets the bands).
    row_work: Vec<f64>,
    keys: Vec<(u32, u32)>,
    /// Pixels (`x | y << 16`) in group order.
    pub pixels: Vec<u32>,
    pub groups: Vec<Group>,
}

impl Atlas {
    /// Lists for a `width × height` image, on two threads where the machine
    /// has more than one CPU and the frame is busy enough.
    pub fn new(width: u32, height: u32) -> Self {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self::with_threads(width, height, cpus.min(2))
    }

    /// As [`Atlas::new`], on `threads` threads (1 or 2; the list does not
    /// depend on it but for the order of pixels within a group).
    pub fn with_threads(width: u32, height: u32, threads: usize) -> Self {
        let pixels = width as usize * height as usize;
        Self {
            width,
            height,
            main: Lister::new(pixels),
            spare: (threads > 1).then(|| Lister::new(pixels)),
            job: None,
            helper: None,
            parallel: threads > 1,
            parallel_work: PARALLEL_WORK,
            share: 0.5,
            row_work: vec![0.0; height as usize + 1],
            keys: Vec::new(),
            pixels: Vec::new(),
            groups: Vec::new(),
        }
    }

    /// List every pixel the renderer shades, grouped by (candidates,
    /// samples): the rim pieces' pixels that the rule does not leave to the
    /// background, then the core pieces' (pieces.rs) not listed already,
    /// shaded once with their cylinder. On two threads, each lists a band
    /// of image rows holding about half the work.
    ///
    /// With `windows`, only the pixels they hold are listed (each with the
    /// verdict it has in the whole frame).
    pub fn build(&mut self, pieces: &[Piece], rule: &PixelRule, k_inv: &Matrix3<f64>, windows: Option<&RowSpans>) {
        let size = (self.width, self.height);
        let windows = windows.filter(|w| !w.is_full());
        let fresh = || {
            Arc::new(Job {
                pieces: pieces.to_vec(),
                rule: rule.clone(),
                k_inv: *k_inv,
                size,
                windowed: windows.is_some(),
                windows: windows.cloned().unwrap_or_default(),
            })
        };
        let job = match self.job.take() {
            Some(mut job) => match Arc::get_mut(&mut job) {
                Some(j) => {
                    j.pieces.clear();
                    j.pieces.extend_from_slice(pieces);
                    j.rule = rule.clone();
                    j.k_inv = *k_inv;
                    j.windowed = windows.is_some();
                    if let Some(w) = windows {
                        j.windows.assign(w);
                    }
                    job
                }
                // the helper died holding it
                None => fresh(),
            },
            None => fresh(),
        };
        self.job = Some(Arc::clone(&job));
        let split = if self.parallel { self.split(&job) } else { None };
        let mut other = None;
        match split {
            Some(split) => {
                let sent = self.send(&job, split);
                self.main.list(&job, 0..split);
                let done = Instant::now();
                let back = if sent { self.helper.as_ref().and_then(|h| h.from.recv().ok()) } else { None };
                // waited for the helper: keep more next time; else give it more
                let waited = done.elapsed().as_secs_f64() > BALANCED_S;
                self.share = (self.share + if waited { SHARE_STEP } else { -SHARE_STEP }).clamp(0.1, 0.9);
                let back = back.unwrap_or_else(|| {
                    // no helper (it could not start, or died): this thread lists its band too
                    self.helper = None;
                    let mut l = Lister::new(self.width as usize * self.height as usize);
                    l.list(&job, split..self.height);
                    l
                });
                other = Some(back);
            }
            None => self.main.list(&job, 0..self.height),
        }
        self.gather(other.as_ref());
        if other.is_some() {
            self.spare = other;
        }
    }

    /// Hands the rows from `split` down to the helper (started on first use).
    fn send(&mut self, job: &Arc<Job>, split: u32) -> bool {
        if self.helper.is_none() {
            self.helper = Helper::start();
        }
        let (Some(helper), Some(lister)) = (&self.helper, self.spare.take()) else { return false };
        helper.to.as_ref().is_some_and(|to| to.send((Arc::clone(job), split..self.height, lister)).is_ok())
    }

    /// Where the helper's band starts, or `None` to list on one thread.
    fn split(&mut self, job: &Job) -> Option<u32> {
        // each piece's work, spread evenly over its rows
        self.row_work.iter_mut().for_each(|w| *w = 0.0);
        let mut total = 0.0;
        let h = f64::from(self.height);
        for piece in &job.pieces {
            let pts = piece.poly.points();
            let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
            let (lo, hi) = (lo.clamp(0.0, h - 1.0), hi.clamp(0.0, h - 1.0));
            let work = if piece.core { 1.0 } else { RIM_COST } * polygon_area(pts);
            let per_row = work / (hi - lo + 1.0);
            self.row_work[lo as usize] += per_row;
            self.row_work[hi as usize + 1] -= per_row;
            total += work;
        }
        if !(total >= self.parallel_work) || self.height < 2 {
            return None;
        }
        let (mut rate, mut sum) = (0.0, 0.0);
        for y in 0..self.height - 1 {
            rate += self.row_work[y as usize];
            sum += rate;
            if sum >= self.share * total {
                return Some(y + 1);
            }
        }
        None
    }

    /// Merges the listers' finds into groups (keys in the order the
    /// listers met them; within a group, this thread's pixels first).
    fn gather(&mut self, other: Option<&Lister>) {
        self.keys.clear();
        for l in [Some(&self.main), other].into_iter().flatten() {
            for &k in &l.keys {
                if !self.keys.contains(&k) {
                    self.keys.push(k);
                }
            }
        }
        self.groups.clear();
        self.pixels.clear();
        for &(mask, samples) in &self.keys {
            let start = self.pixels.len() as u32;
            for l in [Some(&self.main), other].into_iter().flatten() {
                if let Some(k) = l.keys.iter().position(|&lk| lk == (mask, samples)) {
                    self.pixels.extend_from_slice(&l.found[k]);
                }
            }
            self.groups.push(Group { mask, samples, start, end: self.pixels.len() as u32 });
        }
    }
}

/// The area of a convex polygon.
fn polygon_area(pts: &[Vector2<f64>]) -> f64 {
    let n = pts.len();
    0.5 * (0..n).map(|i| pts[i].perp(&pts[(i + 1) % n])).sum::<f64>().abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pieces::{build, ProxyRect};
    use crate::scene::{Cylinder, Interior, Scene, Shading};
    use kinematics::Intrinsics;

    fn scene() -> Scene {
        let mut s = Scene::new(Shading::default());
        let c = |p0: [f64; 3], p1: [f64; 3], r: f64| Cylinder {
            p0: Vector3::from(p0),
            p1: Vector3::from(p1),
            radius_m: r,
            albedo: 0.8,
        };
        s.push(c([-0.2, -0.1, 1.0], [0.15, 0.05, 1.1], 0.01));
        s.push(c([0.15, 0.05, 1.1], [0.1, 0.2, 0.95], 0.012));
        s.push(c([-0.2, -0.1, 1.0], [-0.2, -0.1, 0.98], 0.025));
        s.push(c([0.5, 0.4, 1.0], [0.9, 0.5, 1.0], 0.01));
        s
    }

    /// Every pixel the rule shades is listed once, in the group of its
    /// candidates and sample count (core pixels too: one sample of their
    /// only cylinder), or lies beyond a limb where no sample hits; the
    /// build is repeatable.
    #[test]
    fn shaded_pixels_are_listed_once_with_their_rule() {
        let k = Intrinsics::centred(322, 241, 250.0, 250.0);
        let scene = scene();
        let rule = PixelRule::new(&scene, &k, 4);
        let rects: Vec<_> = scene.cylinders().iter().map(|c| ProxyRect::of(c, &k)).collect();
        let ints: Vec<_> = scene.cylinders().iter().map(|c| Interior::of(c, &k)).collect();
        let mut pieces = Vec::new();
        build(&rects, &ints, &mut pieces);
        assert!(pieces.iter().any(|p| p.core) && pieces.iter().any(|p| !p.core));
        let (w, h) = (k.width_px as usize, k.height_px as usize);
        // each pixel's group, on one thread and on two (each over a band of
        // rows; the bands move between frames, and with them the order of
        // pixels within a group, never a pixel's group)
        let listing = |threads: usize| {
            let mut atlas = Atlas::with_threads(k.width_px, k.height_px, threads);
            atlas.parallel_work = 0.0;
            let mut frames = Vec::new();
            for _ in 0..3 {
                atlas.build(&pieces, &rule, &k.k_inv(), None);
                assert_eq!(atlas.groups.last().unwrap().end as usize, atlas.pixels.len());
                let mut listed = vec![None; w * h];
                for g in &atlas.groups {
                    assert!(g.samples == 1 || g.samples == 16);
                    for &p in &atlas.pixels[g.start as usize..g.end as usize] {
                        let (x, y) = ((p & 0xffff) as usize, (p >> 16) as usize);
                        assert!(x < w && y < h);
                        assert!(listed[y * w + x].is_none(), "({x}, {y}) listed twice");
                        listed[y * w + x] = Some((g.mask, g.samples));
                    }
                }
                frames.push(listed);
            }
            assert!(frames.windows(2).all(|f| f[0] == f[1]), "not repeatable");
            frames.pop().unwrap()
        };
        let listed = listing(1);
        assert!(listed == listing(2), "two threads list other pixels than one");
        let inside = |piece: &crate::pieces::Piece, p: &Vector2<f64>| {
            let q = piece.poly.points();
            let n = q.len();
            let side = |i: usize| (q[(i + 1) % n] - q[i]).perp(&(p - q[i]));
            (0..n).all(|i| side(i) >= 0.0) || (0..n).all(|i| side(i) <= 0.0)
        };
        let k_inv = k.k_inv();
        let (mut shaded, mut multi, mut cores, mut beyond) = (0, 0, 0, 0);
        for y in 0..h {
            for x in 0..w {
                let p = Vector2::new(x as f64, y as f64);
                let centre = k_inv * Vector3::new(x as f64, y as f64, 1.0);
                let want = rule.classify(&p, &centre, u32::MAX);
                // the proxy quads hold every pixel a sample can hit (with a
                // margin): outside them, candidates see nothing
                let in_quad = rects.iter().flatten().any(|r| {
                    let c = r.corners(0.0);
                    let q = [c[0], c[1], c[2], c[0], c[2], c[3]];
                    let tri = |t: &[Vector2<f64>]| {
                        let s = |a: Vector2<f64>, b: Vector2<f64>| (b - a).perp(&(p - a));
                        let (d0, d1, d2) = (s(t[0], t[1]), s(t[1], t[2]), s(t[2], t[0]));
                        (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
                    };
                    tri(&q[..3]) || tri(&q[3..])
                });
                if want.1 == 0 || !in_quad {
                    if want.1 == 0 {
                        assert!(listed[y * w + x].is_none(), "background pixel ({x}, {y}) listed");
                    }
                    continue;
                }
                shaded += 1;
                cores += usize::from(pieces.iter().any(|t| t.core && inside(t, &p)));
                match listed[y * w + x] {
                    Some(got) => {
                        assert_eq!(got, want, "pixel ({x}, {y})");
                        multi += usize::from(got.0.count_ones() > 1);
                    }
                    None => {
                        // beyond a limb (pieces.rs leaves it to the background): no sample hits
                        for s in 0..16 {
                            let (du, dv) = crate::scene::sample_offset(s, 16, crate::scene::sample_lattice(4).1);
                            let d = k_inv * Vector3::new(x as f64 + du, y as f64 + dv, 1.0);
                            let v = crate::scene::shade_candidates(&d, &rule.prepared, 4, &scene.shading, want.0);
                            assert_eq!(v, scene.shading.background, "pixel ({x}, {y}) in no piece");
                        }
                        beyond += 1;
                    }
                }
            }
        }
        assert!(
            shaded > 1000 && multi > 20 && cores > 300,
            "{shaded} shaded, {multi} with two candidates, {cores} in cores, {beyond} beyond a limb"
        );
    }
}
