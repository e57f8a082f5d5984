// Analytic ray–cylinder rendering of capped cylinders on screen-space proxies.
//
// One proxy quad per cylinder (built on the CPU, in pixel coordinates) covers
// the cylinder's image. Every fragment of a proxy integrates its pixel area
// with m = N² supersamples on a rank-1 lattice (camera/src/scene.rs
// `sample_lattice`); each sample ray is intersected with *all* cylinders
// of the scene and the nearest hit is shaded (Lambertian + ambient), so a
// pixel's value does not depend on which proxy drew it, and overlaps are
// exact: visibility is resolved analytically (nearest hit per sample), so no
// depth buffer is needed.
//
// Pixel convention (shared/spec/geometry.md): the centre of pixel (i, j) is at
// (u, v) = (i, j); a fragment's @builtin(position).xy is that centre + 0.5.
// This file mirrors camera/src/scene.rs (`intersect`, `shade`), the CPU
// reference the tests compare against.

struct Params {
    // rows of K⁻¹ (xyz used)
    k_inv0: vec4<f32>,
    k_inv1: vec4<f32>,
    k_inv2: vec4<f32>,
    // background, ambient, diffuse, 1/far
    shade: vec4<f32>,
    // unit direction towards the light (camera frame), w unused
    light: vec4<f32>,
    // x: samples per pixel m, y: cylinder count, z: width, w: height
    counts: vec4<u32>,
    // x: lattice generator g (sample k at ((k + ½)/m, ((k·g mod m) + ½)/m))
    lattice: vec4<u32>,
};

struct Cylinder {
    // p0 (camera frame, m), radius
    p0_radius: vec4<f32>,
    // unit axis a, length
    axis_len: vec4<f32>,
    // g = a × p0, albedo
    g_albedo: vec4<f32>,
    // p0·a, |p0|², |p0|² − (p0·a)² − r², cull reach (see scene.rs `cull_reach`)
    consts: vec4<f32>,
    // scene.rs `Interior`: limb lines (a, b, c; l1.w = 1 when it exists),
    // axis origin and direction (px), slab (s_min, s_max)
    interior_l1: vec4<f32>,
    interior_l2: vec4<f32>,
    interior_axis: vec4<f32>,
    interior_slab: vec4<f32>,
};

struct Cylinders {
    items: array<Cylinder, 16>,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> cylinders: Cylinders;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_main(@location(0) pixel: vec2<f32>) -> VertexOut {
    let size = vec2<f32>(f32(params.counts.z), f32(params.counts.w));
    // pixel coordinates (centre convention) → normalised device coordinates
    let ndc = vec2<f32>((pixel.x + 0.5) / size.x * 2.0 - 1.0, 1.0 - (pixel.y + 0.5) / size.y * 2.0);
    var out: VertexOut;
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    return out;
}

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

fn ray(p: vec2<f32>) -> vec3<f32> {
    let h = vec3<f32>(p, 1.0);
    return vec3<f32>(dot(params.k_inv0.xyz, h), dot(params.k_inv1.xyz, h), dot(params.k_inv2.xyz, h));
}

struct FragOut {
    @location(0) grey: vec4<f32>,
};

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> FragOut {
    let m = params.counts.x;
    let g = params.lattice.x;
    let count = params.counts.y;
    let inv_m = 1.0 / f32(m);
    let centre = frag.xy - vec2<f32>(0.5, 0.5);
    // Cull: only cylinders whose axis passes near the pixel's centre ray can
    // be hit by one of its samples (conservative, so the result is exact).
    let pc = vec3<f32>(centre, 1.0);
    let dc = vec3<f32>(dot(params.k_inv0.xyz, pc), dot(params.k_inv1.xyz, pc), dot(params.k_inv2.xyz, pc));
    var mask = 0u;
    var cand: array<u32, 16>;
    var ncand = 0u;
    for (var i = 0u; i < count; i = i + 1u) {
        let c = cylinders.items[i];
        let da = dot(dc, c.axis_len.xyz);
        let n2 = dot(dc, dc) - da * da;
        let rho = select(0.0, abs(dot(dc, c.g_albedo.xyz)) / sqrt(max(n2, 1e-30)), n2 > 1e-20);
        if (rho <= c.p0_radius.w + c.consts.w * length(dc)) {
            mask = mask | (1u << i);
            cand[ncand] = i;
            ncand = ncand + 1u;
        }
    }
    var out: FragOut;
    if (mask == 0u) {
        out.grey = vec4<f32>(params.shade.x, 0.0, 0.0, 1.0);
        return out;
    }
    // a pixel wholly inside one cylinder's smooth side: shade its centre once
    var m_lane = m;
    if (ncand == 1u && m > 1u) {
        let c = cylinders.items[cand[0]];
        let sa = dot(centre - c.interior_axis.xy, c.interior_axis.zw);
        let h = vec3<f32>(centre, 1.0);
        if (c.interior_l1.w > 0.5 && sa >= c.interior_slab.x && sa <= c.interior_slab.y
            && dot(c.interior_l1.xyz, h) <= -0.75 && dot(c.interior_l2.xyz, h) <= -0.75) {
            m_lane = 1u;
        }
    }
    var acc = 0.0;
    for (var s = 0u; s < m_lane; s = s + 1u) {
        {
            let lattice = vec2<f32>(f32(s), f32((s * g) % m)) + vec2<f32>(0.5, 0.5);
            let uv = select(centre + lattice * inv_m - vec2<f32>(0.5, 0.5), centre, m_lane == 1u);
            let p = vec3<f32>(uv, 1.0);
            let d = vec3<f32>(dot(params.k_inv0.xyz, p), dot(params.k_inv1.xyz, p), dot(params.k_inv2.xyz, p));
            var best_t = -1.0;
            var best_n = vec3<f32>(0.0, 0.0, 0.0);
            var best_albedo = 0.0;
            for (var k = 0u; k < ncand; k = k + 1u) {
                let i = cand[k];
                let hit = intersect(d, cylinders.items[i]);
                if (hit.x > 0.0 && (best_t < 0.0 || hit.x < best_t)) {
                    best_t = hit.x;
                    best_n = hit.yzw;
                    best_albedo = cylinders.items[i].g_albedo.w;
                }
            }
            if (best_t > 0.0) {
                acc = acc + best_albedo * (params.shade.y + params.shade.z * max(dot(best_n, params.light.xyz), 0.0));
            } else {
                acc = acc + params.shade.x;
            }
        }
    }
    out.grey = vec4<f32>(acc / f32(m_lane), 0.0, 0.0, 1.0);
    return out;
}
