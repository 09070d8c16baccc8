// Test kernel for combin.wgsl: for rank base + i, the unranked set and its rank again.
// Needs combin.wgsl (concatenated by the host).

struct DebugParams {
    base: vec2<u32>,
    total: vec2<u32>,
    count: u32,
    n: u32,
    _pad: vec2<u32>,
}

@group(0) @binding(0) var<uniform> params: DebugParams;
// Per rank: the set (4 words), its rank again (2 words), the successor's first face and last face.
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn unrank_check(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.count) {
        return;
    }
    let s = unrank_set(params.n, params.total, add64(params.base, vec2<u32>(id.x, 0u)));
    let r = rank_set(params.n, params.total, s);
    let t = next_set(params.n, s);
    let o = id.x * 8u;
    out[o] = s.x;
    out[o + 1u] = s.y;
    out[o + 2u] = s.z;
    out[o + 3u] = s.w;
    out[o + 4u] = r.x;
    out[o + 5u] = r.y;
    out[o + 6u] = t.x;
    out[o + 7u] = t.w;
}
