// f32 orientation classification (mirror of src/screen/cpu/hull.rs; same names, same steps; the
// rigour argument for SCREEN_MARGIN is in that file's module doc).

const CLASS_FAIL: u32 = 0u;
const CLASS_PASS: u32 = 1u;
const CLASS_UNCERTAIN: u32 = 2u;
const HINT_INSIDE: u32 = 15u;
// Both are crate::core::tolerance's; a test in src/screen/shader/mod.rs compares every constant here.
const SCREEN_MARGIN: f32 = 1e-5;
const SCREEN_MIN_D2: f32 = 1e-12;

struct Closest {
    w: vec3<f32>,
    region: u32,
}

// Point of triangle abc nearest to the origin (Ericson §5.1.5): convex weights and vertex mask.
fn closest_on_triangle(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> Closest {
    let ab = b - a;
    let ac = c - a;
    let d1 = dot(ab, -a);
    let d2 = dot(ac, -a);
    if (d1 <= 0.0 && d2 <= 0.0) {
        return Closest(vec3<f32>(1.0, 0.0, 0.0), 1u);
    }
    let d3 = dot(ab, -b);
    let d4 = dot(ac, -b);
    if (d3 >= 0.0 && d4 <= d3) {
        return Closest(vec3<f32>(0.0, 1.0, 0.0), 2u);
    }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        let v = d1 / (d1 - d3);
        return Closest(vec3<f32>(1.0 - v, v, 0.0), 3u);
    }
    let d5 = dot(ab, -c);
    let d6 = dot(ac, -c);
    if (d6 >= 0.0 && d5 <= d6) {
        return Closest(vec3<f32>(0.0, 0.0, 1.0), 4u);
    }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        let w = d2 / (d2 - d6);
        return Closest(vec3<f32>(1.0 - w, 0.0, w), 5u);
    }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return Closest(vec3<f32>(0.0, 1.0 - w, w), 6u);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    return Closest(vec3<f32>(1.0 - v - w, v, w), 7u);
}

// Classification word: class in bits 0..2, hint mask (bit i = normal i) in bits 2..6.
fn classify_set(n: array<vec3<f32>, 4>, s: f32) -> u32 {
    let c23 = cross(n[2], n[3]);
    let l0 = dot(n[1], c23);
    let l1 = -dot(n[0], c23);
    let l2 = dot(n[0], cross(n[1], n[3]));
    let l3 = -dot(n[0], cross(n[1], n[2]));
    let lo = min(min(l0, l1), min(l2, l3));
    let hi = max(max(l0, l1), max(l2, l3));
    if (lo > SCREEN_MARGIN || hi < -SCREEN_MARGIN) {
        return CLASS_PASS | (HINT_INSIDE << 2u);
    }
    let facets = array<vec3<u32>, 4>(vec3<u32>(1u, 2u, 3u), vec3<u32>(0u, 2u, 3u), vec3<u32>(0u, 1u, 3u), vec3<u32>(0u, 1u, 2u));
    var best_q = n[0];
    var best_d2 = dot(n[0], n[0]);
    var best_wsum = 1.0;
    var best_mask = 1u;
    for (var i = 0u; i < 4u; i++) {
        let f = facets[i];
        let cl = closest_on_triangle(n[f.x], n[f.y], n[f.z]);
        let w = max(cl.w, vec3<f32>(0.0));
        let q = w.x * n[f.x] + w.y * n[f.y] + w.z * n[f.z];
        let d2 = dot(q, q);
        if (d2 < best_d2) {
            best_q = q;
            best_d2 = d2;
            best_wsum = w.x + w.y + w.z;
            best_mask = ((cl.region & 1u) << f.x) | (((cl.region >> 1u) & 1u) << f.y) | (((cl.region >> 2u) & 1u) << f.z);
        }
    }
    let hint = best_mask << 2u;
    let sm = s - SCREEN_MARGIN;
    if (best_wsum > 0.5 && sm > 0.0 && best_d2 < sm * sm * (best_wsum * best_wsum)) {
        return CLASS_PASS | hint;
    }
    let t = min(min(dot(best_q, n[0]), dot(best_q, n[1])), min(dot(best_q, n[2]), dot(best_q, n[3])));
    let sp = s + SCREEN_MARGIN;
    if (best_d2 > SCREEN_MIN_D2 && t > 0.0 && t * t > sp * sp * best_d2) {
        return CLASS_FAIL | hint;
    }
    return CLASS_UNCERTAIN | hint;
}
