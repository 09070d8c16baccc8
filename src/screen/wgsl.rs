//! WGSL sources of the GPU kernels, with their shared includes concatenated in (WGSL has no
//! `#include`). Kept outside the `gpu` feature so that the shaders are validated in every build.

/// u64 rank arithmetic on two u32, unrank/rank/next (mirror of `crate::combin`).
pub const COMBIN: &str = include_str!("../../shaders/include/combin.wgsl");
/// f32 classification (mirror of `super::kernel`).
pub const HULL: &str = include_str!("../../shaders/include/hull.wgsl");

/// The orientation screen kernel (entry point `screen`).
pub fn orientation_source() -> String {
    [COMBIN, HULL, include_str!("../../shaders/orientation.wgsl")].concat()
}

/// The rank round-trip test kernel (entry point `unrank_check`).
pub fn combin_debug_source() -> String {
    [COMBIN, include_str!("../../shaders/combin_debug.wgsl")].concat()
}

/// Invocations per workgroup and consecutive ranks per invocation of `screen` (as in the WGSL).
pub const WORKGROUP: u32 = 64;
pub const PER_THREAD: u32 = 32;

#[cfg(test)]
mod tests {
    use super::*;

    fn validate(name: &str, src: &str) -> naga::Module {
        let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        module
    }

    #[test]
    fn every_shader_parses_and_validates() {
        let m = validate("orientation", &orientation_source());
        let ep = m
            .entry_points
            .iter()
            .find(|e| e.name == "screen")
            .expect("entry point screen");
        assert_eq!(ep.workgroup_size, [WORKGROUP, 1, 1]);
        let per_thread = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some("PER_THREAD"))
            .map(|(_, c)| c.init)
            .expect("PER_THREAD");
        match m.global_expressions[per_thread] {
            naga::Expression::Literal(naga::Literal::U32(v)) => assert_eq!(v, PER_THREAD),
            ref e => panic!("PER_THREAD is {e:?}"),
        }
        let d = validate("combin_debug", &combin_debug_source());
        assert!(d.entry_points.iter().any(|e| e.name == "unrank_check"));
    }
}
