// The rank loop every compacting kernel shares: each invocation takes PER_THREAD consecutive ranks of
// one chunk, asks the kernel's `word_of` (defined in the kernel's own file) for each set's word, and
// appends the sets whose class is not CLASS_FAIL to `out` through an atomic counter. The counter keeps
// counting past `capacity`, so the host sees an overflow and reruns the chunk (never truncates).
// Needs combin.wgsl and hull.wgsl (concatenated by the host); its CPU twin is the host's chunk loop in
// src/screen/gpu.rs (`RankKernel`).

struct Params {
    base: vec2<u32>,     // first rank of the chunk
    total: vec2<u32>,    // C(n, 4)
    count: u32,          // ranks in the chunk
    n: u32,              // faces
    sin_alpha: f32,
    capacity: u32,       // entries of `out`
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> counter: atomic<u32>;
// Survivor: x = a << 14 | b | class << 28, y = c << 18 | d << 4 | hint (faces < 2^14).
@group(0) @binding(3) var<storage, read_write> out: array<vec2<u32>>;

const WORKGROUP: u32 = 64u;
const PER_THREAD: u32 = 32u;

// The f32 orientation word of set s (class | hint << 2), from its four normals.
fn orientation_word(s: vec4<u32>) -> u32 {
    let q = array<vec3<f32>, 4>(normals[s.x].xyz, normals[s.y].xyz, normals[s.z].xyz, normals[s.w].xyz);
    return classify_set(q, params.sin_alpha);
}

@compute @workgroup_size(64)
fn screen(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
          @builtin(local_invocation_index) local: u32) {
    let thread = (wg.y * groups.x + wg.x) * WORKGROUP + local;
    let first = thread * PER_THREAD;
    if (first >= params.count) {
        return;
    }
    let steps = min(PER_THREAD, params.count - first);
    var s = unrank_set(params.n, params.total, add64(params.base, vec2<u32>(first, 0u)));
    for (var i = 0u; i < steps; i++) {
        let word = word_of(s);
        if ((word & 3u) != CLASS_FAIL) {
            let slot = atomicAdd(&counter, 1u);
            if (slot < params.capacity) {
                out[slot] = vec2<u32>((s.x << 14u) | s.y | ((word & 3u) << 28u), (s.z << 18u) | (s.w << 4u) | (word >> 2u));
            }
        }
        if (i + 1u < steps) {
            s = next_set(params.n, s);
        }
    }
}
