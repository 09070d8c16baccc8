// The best-first search's bound pass: a set survives unless the f32 orientation classification
// certifies that it fails or an f32 upper bound on its score is below the floor. The bound is the set
// level of src/search/bounds.rs (its f64 twin: Steiner and cluster volume, the centroid-distance range),
// each quantity pushed outward by FILTER_MARGIN relative and FILTER_MARGIN·scale^k absolute, far above
// f32 rounding of these few dozen operations on inputs of size ≤ scale; so a set dropped here has an f64
// bound below the floor too, and the host decides every survivor again in f64.
// Needs combin.wgsl, hull.wgsl and ranks.wgsl (concatenated by the host).

struct BoundParams {
    mode: u32,           // 0: V_c, 1: d_c, 2: Q
    m: u32,              // face clusters
    dc_flat: u32,        // Q: q1 is 1
    pad: u32,
    floor: f32,          // rounded down
    v_max: f32,          // Q: rounded down
    dc_max: f32,         // Q: rounded up
    length_tol: f32,     // Q: rounded up
    q3_max: f32,         // Q: rounded up
    scale: f32,          // ≥ |c_f − c_m| + r_f for every face, rounded up
    pad2: vec2<u32>,
}

@group(0) @binding(4) var<uniform> bound: BoundParams;
// Per face: centroid − c_m (xyz), radius r (w, rounded up).
@group(0) @binding(5) var<storage, read> faces: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> cluster_of: array<u32>;
// V_c bound of every quadruple of clusters (rounded up), indexed ((a·m + b)·m + c)·m + d.
@group(0) @binding(7) var<storage, read> cluster_v: array<f32>;
// Per face and axis of AXES (bounds.rs): the least and largest e·(v − c_m) over its vertices, rounded
// outward, at 9·face + axis.
@group(0) @binding(8) var<storage, read> extent: array<vec2<f32>>;

const FILTER_MARGIN: f32 = 1e-4;
// Normals with a larger dot product may be parallel for bounds.rs (1 − PARALLEL_NORMALS), widened by
// 1e-5 against rounding: the frames are used here only where the f64 bounds use them.
const FLAT_DOT: f32 = 0.99899;

fn up(x: f32, abs_margin: f32) -> f32 {
    return x * (1.0 + FILTER_MARGIN) + abs_margin;
}

fn down(x: f32, abs_margin: f32) -> f32 {
    return x * (1.0 - FILTER_MARGIN) - abs_margin;
}

// Upper bound on the set's score in `bound.mode` (NaN keeps the set: the host compares `< floor`).
fn set_bound(s: vec4<u32>) -> f32 {
    let f = array<vec4<f32>, 4>(faces[s.x], faces[s.y], faces[s.z], faces[s.w]);
    let c = array<vec3<f32>, 4>(f[0].xyz, f[1].xyz, f[2].xyz, f[3].xyz);
    let r = max(max(f[0].w, f[1].w), max(f[2].w, f[3].w));
    let l1 = bound.scale * FILTER_MARGIN;
    let l3 = l1 * bound.scale * bound.scale;
    // Centroid tetrahedron T: volume, surface area, edge length; vol(T ⊕ B(r)) − V_T (Steiner).
    let e01 = c[1] - c[0];
    let e02 = c[2] - c[0];
    let e03 = c[3] - c[0];
    let e12 = c[2] - c[1];
    let e13 = c[3] - c[1];
    let e23 = c[3] - c[2];
    let n012 = cross(e01, e02);
    let vt = abs(dot(n012, e03)) / 6.0;
    let area = (length(n012) + length(cross(e01, e03)) + length(cross(e02, e03)) + length(cross(e12, e13))) / 2.0;
    let edges = length(e01) + length(e02) + length(e03) + length(e12) + length(e13) + length(e23);
    let shell = up(area * r + 1.5707964 * edges * r * r + 4.1887903 * r * r * r, l3);
    let m = bound.m;
    let cluster = cluster_v[((cluster_of[s.x] * m + cluster_of[s.y]) * m + cluster_of[s.z]) * m + cluster_of[s.w]];
    let v_up = min(up(vt, l3) + shell, cluster);
    if (bound.mode == 0u) {
        return v_up;
    }
    // d_c: |g − g_T| ≤ ΔV·far/(V_T + ΔV), which grows with ΔV and falls with V_T.
    let g = (c[0] + c[1] + c[2] + c[3]) / 4.0;
    let far = up(max(max(length(c[0] - g), length(c[1] - g)), max(length(c[2] - g), length(c[3] - g))) + r, l1);
    let vt_down = max(down(vt, l3), 0.0);
    let dv = min(shell, max(cluster - vt_down, 0.0));
    var ratio = 1.0;
    if (vt_down + dv > 0.0) {
        ratio = min(up(dv / (vt_down + dv), 0.0), 1.0);
    }
    let e = up(far * ratio, 0.0);
    let pbar = length(g);
    let radon = up(max(max(length(0.75 * c[0] + 0.25 * g), length(0.75 * c[1] + 0.25 * g)),
                       max(length(0.75 * c[2] + 0.25 * g), length(0.75 * c[3] + 0.25 * g))) + r, l1);
    let frames = radon_frames(s, l1);
    if (bound.mode == 1u) {
        return min(min(up(pbar, l1) + e, radon), frames.y);
    }
    // Q = q1·q2·q3 with q1 from the least d_c (1 below the length tolerance), q2 from V_c.
    let lo = max(down(pbar, l1) - e, frames.x);
    var q1 = 1.0;
    if (bound.dc_flat == 0u && lo >= bound.length_tol) {
        q1 = min(max(1.0 - lo / bound.dc_max, 0.0), 1.0);
    }
    let q2 = min(v_up / bound.v_max, 1.0) * bound.q3_max;
    return up(q1 * q2, 0.0);
}

// Least and largest d_c of set s from its extent along the axes of four orthonormal frames
// (Minkowski–Radon, as in bounds.rs), pushed outward; (0, inf) where the set may be flat.
fn radon_frames(s: vec4<u32>, l1: f32) -> vec2<f32> {
    let n0 = normals[s.x].xyz;
    if (dot(n0, normals[s.y].xyz) > FLAT_DOT && dot(n0, normals[s.z].xyz) > FLAT_DOT && dot(n0, normals[s.w].xyz) > FLAT_DOT) {
        return vec2<f32>(0.0, bitcast<f32>(0x7f800000u));
    }
    var iv: array<vec2<f32>, 9>;
    for (var a = 0u; a < 9u; a++) {
        let x = extent[9u * s.x + a];
        let y = extent[9u * s.y + a];
        let z = extent[9u * s.z + a];
        let w = extent[9u * s.w + a];
        let lo = min(min(x.x, y.x), min(z.x, w.x));
        let hi = max(max(x.y, y.y), max(z.y, w.y));
        iv[a] = vec2<f32>((3.0 * lo + hi) / 4.0 - l1, (lo + 3.0 * hi) / 4.0 + l1);
    }
    let frames = array<vec3<u32>, 4>(vec3<u32>(0u, 1u, 2u), vec3<u32>(3u, 4u, 2u), vec3<u32>(5u, 6u, 1u), vec3<u32>(7u, 8u, 0u));
    var least = 0.0;
    var largest = bitcast<f32>(0x7f800000u);
    for (var f = 0u; f < 4u; f++) {
        var d2 = 0.0;
        var u2 = 0.0;
        for (var k = 0u; k < 3u; k++) {
            let v = iv[frames[f][k]];
            u2 += max(v.x * v.x, v.y * v.y);
            var near = 0.0;
            if (v.x > 0.0) {
                near = v.x;
            } else if (v.y < 0.0) {
                near = -v.y;
            }
            d2 += near * near;
        }
        least = max(least, down(sqrt(d2), l1));
        largest = min(largest, up(sqrt(u2), l1));
    }
    return vec2<f32>(least, largest);
}

fn word_of(s: vec4<u32>) -> u32 {
    let word = orientation_word(s);
    if ((word & 3u) == CLASS_FAIL || set_bound(s) < bound.floor) {
        return CLASS_FAIL;
    }
    return word;
}
