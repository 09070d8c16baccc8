// Orientation screen: a set survives unless the f32 classification certifies that it fails.
// Needs combin.wgsl, hull.wgsl and ranks.wgsl (concatenated by the host); its CPU twin is
// src/screen/cpu/orientation.rs.

fn word_of(s: vec4<u32>) -> u32 {
    return orientation_word(s);
}
