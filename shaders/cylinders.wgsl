// Analytic ray–cylinder rendering of capped cylinders on screen-space proxies.
//
// One proxy quad per cylinder (built on the CPU, in pixel coordinates) covers
// the cylinder's image; the CPU cuts it into pieces (camera/src/pieces.rs)
// and lists every pixel they shade (camera/src/atlas.rs): the pixels of the
// core pieces (wholly inside one cylinder's interior, no other cylinder
// near: shaded once), and those of every other piece (the rims), classified
// by the rule both renderers share (camera/src/rule.rs: candidates, and one
// or m = N² supersamples on a rank-1 lattice, camera/src/scene.rs
// `sample_lattice`). The list, grouped by candidate set and sample count, is
// shaded densely in an off-screen atlas (`fs_list*`): each sample ray is
// intersected with all the pixel's candidates and the nearest hit is shaded
// (Lambertian + ambient), so overlaps are exact: visibility is resolved
// analytically (nearest hit per sample), and no depth buffer is needed. The
// CPU writes the atlas texels over a frame filled with the background.
//
// Pixel convention (docs/frames.md): the centre of pixel (i, j) is at
// (u, v) = (i, j); a fragment's @builtin(position).xy is that centre + 0.5.
// This file mirrors camera/src/scene.rs (`intersect`, `shade`), the CPU
// reference the tests compare against.

struct Params {
    // rows of K⁻¹ (xyz used)
    k_inv0: vec4<f32>,
    k_inv1: vec4<f32>,
    k_inv2: vec4<f32>,
    // background, ambient, diffuse, w unused
    shade: vec4<f32>,
    // unit direction towards the light (camera frame), w unused
    light: vec4<f32>,
    // x, y: the atlas width and height (texels)
    atlas: vec4<u32>,
};

struct Cylinder {
    // p0 (camera frame, m), radius
    p0_radius: vec4<f32>,
    // unit axis a, length
    axis_len: vec4<f32>,
    // g = a × p0, albedo
    g_albedo: vec4<f32>,
    // p0·a, |p0|², |p0|² − (p0·a)² − r², unused (the CPU culls: camera/src/rule.rs)
    consts: vec4<f32>,
    // p0·L, a·L, 1/r, r² (L: the light direction)
    lit: vec4<f32>,
    // p0·a + len, |p1|²
    ends: vec4<f32>,
    // the limb lines (pixel lines, unit normals, the cylinder on the negative side)
    limb0: vec4<f32>,
    limb1: vec4<f32>,
};

struct Cylinders {
    items: array<Cylinder, 16>,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> cylinders: Cylinders;
// What one draw call covers: one group of the list: its candidate set (bit
// i = cylinder i, the first `own`) and sample count. Uniform per draw, so loops over the set and indexing by it stay
// scalar in llvmpipe (a per-fragment index would gather).
struct Draw {
    mask: u32,
    own: u32,
    // the second candidate (fs_list_two), and the third (fs_list_three)
    second: u32,
    third: u32,
};
@group(1) @binding(0) var<uniform> draw: Draw;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
};

// Nearest hit of the ray t·d with cylinder c: (t, normal) with t < 0 for a
// miss. Same formulation as `scene::intersect` (camera/src/scene.rs): the
// silhouette test uses the ray–axis distance |d·(a × p0)| / |d × a|, which
// stays accurate for thin, distant cylinders.
fn intersect(d: vec3<f32>, c: Cylinder) -> vec4<f32> {
    let p0 = c.p0_radius.xyz;
    let r = c.p0_radius.w;
    let a = c.axis_len.xyz;
    let len = c.axis_len.w;
    let pa = c.consts.x;
    let p0sq = c.consts.y;
    let da = dot(d, a);
    let dd = dot(d, d);
    let dp = dot(d, p0);
    let n2 = dd - da * da;
    var best = vec4<f32>(-1.0, 0.0, 0.0, 0.0);
    if (n2 > 1e-20) {
        let num = dot(d, c.g_albedo.xyz);
        if (num * num <= r * r * n2) {
            let qb = 2.0 * (pa * da - dp);
            let disc = max(qb * qb - 4.0 * n2 * c.consts.z, 0.0);
            let t = (-qb - sqrt(disc)) / (2.0 * n2);
            let s = t * da - pa;
            if (t > 0.0 && s >= 0.0 && s <= len) {
                best = vec4<f32>(t, (d * t - p0 - a * s) / r);
            }
        }
    }
    if (abs(da) > 1e-12) {
        // caps at p0 (normal −a) and p1 = p0 + len·a (normal +a)
        let t0 = pa / da;
        let q0 = t0 * t0 * dd - 2.0 * t0 * dp + p0sq;
        if (t0 > 0.0 && (best.x < 0.0 || t0 < best.x) && q0 <= r * r) {
            best = vec4<f32>(t0, -a);
        }
        let t1 = (pa + len) / da;
        let dp1 = dp + len * da;
        let p1sq = p0sq + 2.0 * len * pa + len * len;
        let q1 = t1 * t1 * dd - 2.0 * t1 * dp1 + p1sq;
        if (t1 > 0.0 && (best.x < 0.0 || t1 < best.x) && q1 <= r * r) {
            best = vec4<f32>(t1, a);
        }
    }
    return best;
}

// `intersect` without branches, returning (t, n·L) (L the light direction,
// `dl` = d·L): the same tests in the same order, as selects (llvmpipe runs
// both sides of an `if` anyway, and selects spare it masked stores).
fn intersect_lit(d: vec3<f32>, dl: f32, c: Cylinder) -> vec2<f32> {
    let a = c.axis_len.xyz;
    let len = c.axis_len.w;
    let pa = c.consts.x;
    let r2 = c.lit.w;
    let da = dot(d, a);
    let dd = dot(d, d);
    let dp = dot(d, c.p0_radius.xyz);
    let n2 = dd - da * da;
    let num = dot(d, c.g_albedo.xyz);
    let qb = 2.0 * (pa * da - dp);
    let disc = max(qb * qb - 4.0 * n2 * c.consts.z, 0.0);
    let t = (-qb - sqrt(disc)) / (2.0 * max(n2, 1e-20));
    let s = t * da - pa;
    let side = n2 > 1e-20 && num * num <= r2 * n2 && t > 0.0 && s >= 0.0 && s <= len;
    var best = select(-1.0, t, side);
    var nl = (t * dl - c.lit.x - s * c.lit.y) * c.lit.z;
    // caps at p0 (normal −a) and p1 = p0 + len·a (normal +a)
    let flat_ray = abs(da) <= 1e-12;
    let da_safe = select(da, 1.0, flat_ray);
    let t0 = pa / da_safe;
    let q0 = t0 * t0 * dd - 2.0 * t0 * dp + c.consts.y;
    let cap0 = !flat_ray && t0 > 0.0 && (best < 0.0 || t0 < best) && q0 <= r2;
    best = select(best, t0, cap0);
    nl = select(nl, -c.lit.y, cap0);
    let t1 = c.ends.x / da_safe;
    let dp1 = dp + len * da;
    let q1 = t1 * t1 * dd - 2.0 * t1 * dp1 + c.ends.y;
    let cap1 = !flat_ray && t1 > 0.0 && (best < 0.0 || t1 < best) && q1 <= r2;
    best = select(best, t1, cap1);
    nl = select(nl, c.lit.y, cap1);
    return vec2<f32>(best, nl);
}

// The intensity of a hit (t, n·L) of `intersect_lit`, or the background.
fn shade_lit(hit: vec2<f32>, albedo: f32) -> f32 {
    return select(params.shade.x, albedo * (params.shade.y + params.shade.z * max(hit.y, 0.0)), hit.x > 0.0);
}

fn ray(p: vec2<f32>) -> vec3<f32> {
    let h = vec3<f32>(p, 1.0);
    return vec3<f32>(dot(params.k_inv0.xyz, h), dot(params.k_inv1.xyz, h), dot(params.k_inv2.xyz, h));
}

struct FragOut {
    @location(0) grey: vec4<f32>,
};

fn shade(t: f32, n: vec3<f32>, albedo: f32) -> f32 {
    if (t > 0.0) {
        return albedo * (params.shade.y + params.shade.z * max(dot(n, params.light.xyz), 0.0));
    }
    return params.shade.x;
}

// llvmpipe runs fragments in SIMD lanes and executes both sides of every
// `if` under a mask; only loops end early (when every lane is done). Hence
// the list: in it, every lane of a block runs the same sample loop.

// ---------------------------------------------------------------------------
// The list (camera/src/atlas.rs): each texel of a group's bands of the
// atlas (camera/src/gpu.rs `band_texel`) shades one pixel of the list,
// whose frame coordinates the lookup texture holds (x | y << 16).
// One draw per group: its candidate set and sample count are uniform, so
// every lane of a block runs the same loop over the same cylinders.

@group(0) @binding(2) var lookup: texture_2d<u32>;

// A corner of a rectangle of texels (texel centres at integers) → clip space.
@vertex
fn vs_atlas(@location(0) texel: vec2<f32>) -> VertexOut {
    let size = vec2<f32>(f32(params.atlas.x), f32(params.atlas.y));
    var out: VertexOut;
    out.clip = vec4<f32>((texel.x + 0.5) / size.x * 2.0 - 1.0, 1.0 - (texel.y + 0.5) / size.y * 2.0, 0.0, 1.0);
    return out;
}

// The pixel's samples: `SAMPLES` = m and the lattice generator are set when
// the pipeline is made (camera/src/gpu.rs), so the loop has a constant trip
// count and constant sample offsets (folded when the pipeline is made).
override SAMPLES: u32 = 16u;
override LATTICE_G: u32 = 1u;

// The nearest hit among the draw's candidates along d, shaded.
fn shade_nearest(d: vec3<f32>) -> f32 {
    var best_t = -1.0;
    var best_n = vec3<f32>(0.0, 0.0, 0.0);
    var best_albedo = 0.0;
    var b = draw.mask;
    while (b != 0u) {
        let i = firstTrailingBit(b);
        b = b & (b - 1u);
        let c = cylinders.items[i];
        let hit = intersect(d, c);
        let nearer = hit.x > 0.0 && (best_t < 0.0 || hit.x < best_t);
        best_t = select(best_t, hit.x, nearer);
        best_n = select(best_n, hit.yzw, nearer);
        best_albedo = select(best_albedo, c.g_albedo.w, nearer);
    }
    return shade(best_t, best_n, best_albedo);
}

fn list_centre(v: VertexOut) -> vec2<f32> {
    let packed = textureLoad(lookup, vec2<u32>(v.clip.xy), 0).x;
    return vec2<f32>(f32(packed & 0xffffu), f32(packed >> 16u));
}

// The ray of sample 0 of the pixel centred at `centre` (m = SAMPLES on the
// lattice): its corner sample, at ((½)/m − ½, (½)/m − ½) from the centre.
fn first_sample(centre: vec2<f32>) -> vec3<f32> {
    return ray(centre + vec2<f32>(0.5 / f32(SAMPLES) - 0.5, 0.5 / f32(SAMPLES) - 0.5));
}

// The ray of sample s, from sample 0's (`d0`): K⁻¹ is linear, so the offset
// (s, s·g mod m) / m moves it along K⁻¹'s first two columns.
fn list_sample(d0: vec3<f32>, s: u32) -> vec3<f32> {
    let o = vec2<f32>(f32(s), f32((s * LATTICE_G) % SAMPLES)) * (1.0 / f32(SAMPLES));
    let col0 = vec3<f32>(params.k_inv0.x, params.k_inv1.x, params.k_inv2.x);
    let col1 = vec3<f32>(params.k_inv0.y, params.k_inv1.y, params.k_inv2.y);
    return d0 + o.x * col0 + o.y * col1;
}

// Groups of pixels with one candidate (`own`) that take all m samples: the
// cylinder is read once, outside the loop (llvmpipe's loop over a set's
// bits costs as much as the intersection).
@fragment
fn fs_list_one(v: VertexOut) -> FragOut {
    let d0 = first_sample(list_centre(v));
    let c = cylinders.items[draw.own];
    var acc = 0.0;
    for (var s = 0u; s < SAMPLES; s = s + 1u) {
        let d = list_sample(d0, s);
        acc = acc + shade_lit(intersect_lit(d, dot(d, params.light.xyz), c), c.g_albedo.w);
    }
    var out: FragOut;
    out.grey = vec4<f32>(acc / f32(SAMPLES), 0.0, 0.0, 1.0);
    return out;
}

// Groups with two candidates (`own`, `second`), all m samples.
@fragment
fn fs_list_two(v: VertexOut) -> FragOut {
    let d0 = first_sample(list_centre(v));
    let c1 = cylinders.items[draw.own];
    let c2 = cylinders.items[draw.second];
    var acc = 0.0;
    for (var s = 0u; s < SAMPLES; s = s + 1u) {
        let d = list_sample(d0, s);
        let dl = dot(d, params.light.xyz);
        let h1 = intersect_lit(d, dl, c1);
        let h2 = intersect_lit(d, dl, c2);
        // the nearer hit; the first on a tie, as in the loop over the set
        let second = h2.x > 0.0 && (h1.x <= 0.0 || h2.x < h1.x);
        acc = acc + shade_lit(select(h1, h2, second), select(c1.g_albedo.w, c2.g_albedo.w, second));
    }
    var out: FragOut;
    out.grey = vec4<f32>(acc / f32(SAMPLES), 0.0, 0.0, 1.0);
    return out;
}

// Groups of pixels that take all m samples, any number of candidates.
@fragment
fn fs_list(v: VertexOut) -> FragOut {
    let d0 = first_sample(list_centre(v));
    var acc = 0.0;
    for (var s = 0u; s < SAMPLES; s = s + 1u) {
        acc = acc + shade_nearest(list_sample(d0, s));
    }
    var out: FragOut;
    out.grey = vec4<f32>(acc / f32(SAMPLES), 0.0, 0.0, 1.0);
    return out;
}

// The nearest hit along d of the candidates c1, c2, c3 (in the order of
// their bits), shaded: `shade_nearest` over a set of three, with the loop
// over its bits unrolled (llvmpipe's loop costs as much as an intersection).
fn shade_nearest_three(d: vec3<f32>, c1: Cylinder, c2: Cylinder, c3: Cylinder) -> f32 {
    var best_t = -1.0;
    var best_n = vec3<f32>(0.0, 0.0, 0.0);
    var best_albedo = 0.0;
    let h1 = intersect(d, c1);
    let nearer1 = h1.x > 0.0 && (best_t < 0.0 || h1.x < best_t);
    best_t = select(best_t, h1.x, nearer1);
    best_n = select(best_n, h1.yzw, nearer1);
    best_albedo = select(best_albedo, c1.g_albedo.w, nearer1);
    let h2 = intersect(d, c2);
    let nearer2 = h2.x > 0.0 && (best_t < 0.0 || h2.x < best_t);
    best_t = select(best_t, h2.x, nearer2);
    best_n = select(best_n, h2.yzw, nearer2);
    best_albedo = select(best_albedo, c2.g_albedo.w, nearer2);
    let h3 = intersect(d, c3);
    let nearer3 = h3.x > 0.0 && (best_t < 0.0 || h3.x < best_t);
    best_t = select(best_t, h3.x, nearer3);
    best_n = select(best_n, h3.yzw, nearer3);
    best_albedo = select(best_albedo, c3.g_albedo.w, nearer3);
    return shade(best_t, best_n, best_albedo);
}

// Groups with three candidates (`own`, `second`, `third`), all m samples:
// `fs_list`'s values, the cylinders read once, outside the loop.
@fragment
fn fs_list_three(v: VertexOut) -> FragOut {
    let d0 = first_sample(list_centre(v));
    let c1 = cylinders.items[draw.own];
    let c2 = cylinders.items[draw.second];
    let c3 = cylinders.items[draw.third];
    var acc = 0.0;
    for (var s = 0u; s < SAMPLES; s = s + 1u) {
        acc = acc + shade_nearest_three(list_sample(d0, s), c1, c2, c3);
    }
    var out: FragOut;
    out.grey = vec4<f32>(acc / f32(SAMPLES), 0.0, 0.0, 1.0);
    return out;
}

// Groups of pixels of one candidate (`own`) shaded once, at their centre:
// the core pieces, mostly.
@fragment
fn fs_list_centre_one(v: VertexOut) -> FragOut {
    let own = cylinders.items[draw.own];
    let hit = intersect(ray(list_centre(v)), own);
    var out: FragOut;
    out.grey = vec4<f32>(shade(hit.x, hit.yzw, own.g_albedo.w), 0.0, 0.0, 1.0);
    return out;
}

// Groups of pixels shaded once, at their centre.
@fragment
fn fs_list_centre(v: VertexOut) -> FragOut {
    var out: FragOut;
    out.grey = vec4<f32>(shade_nearest(ray(list_centre(v))), 0.0, 0.0, 1.0);
    return out;
}

// ---------------------------------------------------------------------------
// Exact coverage (camera/src/coverage.rs `exact_limb_value`, in f32): pixels
// crossed by one limb line (`second`: which) of their only candidate
// (`own`), away from its ends. With t the depth (px) into the cylinder from
// the line, the pixel's integral is ∫ L(t) I(t) dt, L the square's chord
// along {t = const}, I read at the chord's midpoint; in τ = √t, three-point
// Gauss–Legendre on each stretch between the corners' depths.

// The side's intensity where the ray d meets it (the tangent point when it
// passes just outside, by rounding).
fn side_intensity(d: vec3<f32>, c: Cylinder) -> f32 {
    let a = c.axis_len.xyz;
    let pa = c.consts.x;
    let da = dot(d, a);
    let n2 = max(dot(d, d) - da * da, 1e-20);
    let qb = 2.0 * (pa * da - dot(d, c.p0_radius.xyz));
    let disc = max(qb * qb - 4.0 * n2 * c.consts.z, 0.0);
    let t = (-qb - sqrt(disc)) / (2.0 * n2);
    let s = t * da - pa;
    let nl = (t * dot(d, params.light.xyz) - c.lit.x - s * c.lit.y) * c.lit.z;
    return c.g_albedo.w * (params.shade.y + params.shade.z * max(nl, 0.0));
}

// The chord of the pixel square (centred at the origin) along the line
// through o in direction d (unit): (length, the midpoint's offset along d).
fn square_chord(o: vec2<f32>, d: vec2<f32>) -> vec2<f32> {
    var lo = -1e30;
    var hi = 1e30;
    var out = false;
    if (abs(d.x) > 1e-12) {
        let a = (-0.5 - o.x) / d.x;
        let b = (0.5 - o.x) / d.x;
        lo = max(lo, min(a, b));
        hi = min(hi, max(a, b));
    } else {
        out = out || abs(o.x) > 0.5;
    }
    if (abs(d.y) > 1e-12) {
        let a = (-0.5 - o.y) / d.y;
        let b = (0.5 - o.y) / d.y;
        lo = max(lo, min(a, b));
        hi = min(hi, max(a, b));
    } else {
        out = out || abs(o.y) > 0.5;
    }
    return select(vec2<f32>(max(hi - lo, 0.0), 0.5 * (lo + hi)), vec2<f32>(0.0, 0.0), out || !(hi > lo));
}

// One Gauss node at depth √t = tau: its weight times (I − background).
fn exact_node(p: vec2<f32>, n: vec2<f32>, d: vec2<f32>, t_p: f32, tau: f32, c: Cylinder) -> f32 {
    let o = n * (t_p - tau * tau);
    let ch = square_chord(o, d);
    let at = p + o + d * ch.y;
    return select(0.0, 2.0 * tau * ch.x * (side_intensity(ray(at), c) - params.shade.x), ch.x > 0.0);
}

// The stretch between depths √a..√b (a ≤ b): three-point Gauss–Legendre in τ.
fn exact_stretch(p: vec2<f32>, n: vec2<f32>, d: vec2<f32>, t_p: f32, a: f32, b: f32, c: Cylinder) -> f32 {
    let lo = sqrt(a);
    let hi = sqrt(b);
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let x = 0.7745966692414834 * half;
    let sum = 0.5555555555555556 * (exact_node(p, n, d, t_p, mid - x, c) + exact_node(p, n, d, t_p, mid + x, c))
        + 0.8888888888888888 * exact_node(p, n, d, t_p, mid, c);
    return select(0.0, half * sum, hi > lo);
}

@fragment
fn fs_list_exact(v: VertexOut) -> FragOut {
    let p = list_centre(v);
    let c = cylinders.items[draw.own];
    let line = select(c.limb0, c.limb1, draw.second == 1u);
    let n = line.xy;
    let d = vec2<f32>(-n.y, n.x);
    let t_p = -(dot(n, p) + line.z);
    // the corners' depths, at least 0, sorted (a five-comparator network)
    let k0 = max(t_p + 0.5 * n.x + 0.5 * n.y, 0.0);
    let k1 = max(t_p - 0.5 * n.x + 0.5 * n.y, 0.0);
    let k2 = max(t_p - 0.5 * n.x - 0.5 * n.y, 0.0);
    let k3 = max(t_p + 0.5 * n.x - 0.5 * n.y, 0.0);
    let a0 = min(k0, k1);
    let a1 = max(k0, k1);
    let a2 = min(k2, k3);
    let a3 = max(k2, k3);
    let s0 = min(a0, a2);
    let s3 = max(a1, a3);
    let b1 = max(a0, a2);
    let b2 = min(a1, a3);
    let s1 = min(b1, b2);
    let s2 = max(b1, b2);
    let acc = exact_stretch(p, n, d, t_p, s0, s1, c) + exact_stretch(p, n, d, t_p, s1, s2, c)
        + exact_stretch(p, n, d, t_p, s2, s3, c);
    var out: FragOut;
    out.grey = vec4<f32>(params.shade.x + acc, 0.0, 0.0, 1.0);
    return out;
}
