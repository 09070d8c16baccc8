// Lexicographic ranks of 4-face sets (mirror of src/combin.rs). WGSL has no u64: a u64 is a
// vec2<u32> (x = low word, y = high word). Face counts are < 2^16, so every factor below fits u32.

fn add64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    return vec2<u32>(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

fn sub64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(a.x - b.x, a.y - b.y - select(0u, 1u, a.x < b.x));
}

fn le64(a: vec2<u32>, b: vec2<u32>) -> bool {
    return a.y < b.y || (a.y == b.y && a.x <= b.x);
}

// Full 64-bit product of two u32, through 16-bit halves.
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return vec2<u32>((p00 & 0xffffu) | (mid << 16u), p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u));
}

// C(x, k) for k <= 4 and x < 2^16: the k consecutive factors are divided exactly by k! first
// (one multiple of 4, another even one, one multiple of 3), leaving two u32 products.
fn binomial(x: u32, k: u32) -> vec2<u32> {
    if (x < k) {
        return vec2<u32>(0u, 0u);
    }
    if (k == 0u) {
        return vec2<u32>(1u, 0u);
    }
    if (k == 1u) {
        return vec2<u32>(x, 0u);
    }
    if (k == 2u) {
        return vec2<u32>((x * (x - 1u)) >> 1u, 0u);
    }
    var f = array<u32, 4>(x, x - 1u, x - 2u, 1u);
    if (k == 4u) {
        f[3] = x - 3u;
        for (var i = 0u; i < 4u; i++) {
            if (f[i] % 4u == 0u) {
                f[i] = f[i] / 4u;
                break;
            }
        }
    }
    for (var i = 0u; i < 4u; i++) {
        if (f[i] % 2u == 0u) {
            f[i] = f[i] / 2u;
            break;
        }
    }
    for (var i = 0u; i < 4u; i++) {
        if (f[i] % 3u == 0u) {
            f[i] = f[i] / 3u;
            break;
        }
    }
    return mul_wide(f[0] * f[1], f[2] * f[3]);
}

// Inverse of rank_set: the complement map e -> n-1-e turns lexicographic order into reversed
// co-lexicographic order, whose elements are found greedily (largest x with C(x, k) <= r).
fn unrank_set(n: u32, total: vec2<u32>, rank: vec2<u32>) -> vec4<u32> {
    var r = sub64(sub64(total, vec2<u32>(1u, 0u)), rank);
    var hi = n;
    var out = array<u32, 4>(0u, 0u, 0u, 0u);
    for (var slot = 0u; slot < 4u; slot++) {
        let k = 4u - slot;
        var lo = k - 1u;
        var top = hi - 1u;
        while (lo < top) {
            let mid = lo + (top - lo + 1u) / 2u;
            if (le64(binomial(mid, k), r)) {
                lo = mid;
            } else {
                top = mid - 1u;
            }
        }
        r = sub64(r, binomial(lo, k));
        hi = lo;
        out[slot] = n - 1u - lo;
    }
    return vec4<u32>(out[0], out[1], out[2], out[3]);
}

fn rank_set(n: u32, total: vec2<u32>, s: vec4<u32>) -> vec2<u32> {
    var colex = binomial(n - 1u - s.w, 1u);
    colex = add64(colex, binomial(n - 1u - s.z, 2u));
    colex = add64(colex, binomial(n - 1u - s.y, 3u));
    colex = add64(colex, binomial(n - 1u - s.x, 4u));
    return sub64(sub64(total, vec2<u32>(1u, 0u)), colex);
}

// Lexicographic successor (the last set has none; callers stop before it).
fn next_set(n: u32, s: vec4<u32>) -> vec4<u32> {
    var t = s;
    if (t.w < n - 1u) {
        t.w += 1u;
    } else if (t.z < n - 2u) {
        t.z += 1u;
        t.w = t.z + 1u;
    } else if (t.y < n - 3u) {
        t.y += 1u;
        t.z = t.y + 1u;
        t.w = t.z + 1u;
    } else {
        t.x += 1u;
        t.y = t.x + 1u;
        t.z = t.y + 1u;
        t.w = t.z + 1u;
    }
    return t;
}
