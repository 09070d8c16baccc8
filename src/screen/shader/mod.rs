//! WGSL sources of the GPU kernels, each beside this loader and twinned by the file of the same name
//! in `screen/cpu/`, with their shared parts concatenated in (WGSL has no `#include`). Kept outside
//! the `gpu` feature so that the shaders are validated in every build, and the one place where the
//! constants they share with Rust are checked.

/// u64 rank arithmetic on two u32, unrank/rank/next (mirror of `crate::combin`).
pub const COMBIN: &str = include_str!("combin.wgsl");
/// f32 classification (mirror of [`super::cpu::hull`]).
pub const HULL: &str = include_str!("hull.wgsl");

/// The rank loop of the compacting kernels (`screen`), each of which defines its `word_of`.
pub const RANKS: &str = include_str!("ranks.wgsl");

/// The orientation screen kernel (entry point `screen`).
pub fn orientation_source() -> String {
    [COMBIN, HULL, RANKS, include_str!("orientation.wgsl")].concat()
}

/// The best-first search's bound pass (entry point `screen`), beside its f64 twin in `search/bounds.rs`.
pub fn bound_source() -> String {
    [COMBIN, HULL, RANKS, include_str!("../../search/bounds.wgsl")].concat()
}

/// The rank round-trip test kernel (entry point `unrank_check`).
pub fn combin_debug_source() -> String {
    [COMBIN, include_str!("combin_debug.wgsl")].concat()
}

/// Invocations per workgroup and consecutive ranks per invocation of `screen` (as in the WGSL).
pub const WORKGROUP: u32 = 64;
/// Consecutive ranks per invocation (see `WORKGROUP`).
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

    /// The Rust twin of every constant the shaders declare, by its WGSL name.
    fn rust_twin(name: &str) -> Option<naga::Literal> {
        use crate::core::tolerance::{FILTER_MARGIN, PARALLEL_NORMALS, SCREEN_MARGIN, SCREEN_MIN_D2};
        use crate::screen::cpu::hull::{CLASS_FAIL, CLASS_PASS, CLASS_UNCERTAIN, HINT_INSIDE};
        use naga::Literal::{F32, U32};
        Some(match name {
            "CLASS_FAIL" => U32(CLASS_FAIL),
            "CLASS_PASS" => U32(CLASS_PASS),
            "CLASS_UNCERTAIN" => U32(CLASS_UNCERTAIN),
            "HINT_INSIDE" => U32(HINT_INSIDE),
            "SCREEN_MARGIN" => F32(SCREEN_MARGIN),
            "SCREEN_MIN_D2" => F32(SCREEN_MIN_D2),
            "FILTER_MARGIN" => F32(FILTER_MARGIN),
            // 1 − PARALLEL_NORMALS, widened against rounding (see bounds.wgsl)
            "FLAT_DOT" => F32((1.0 - PARALLEL_NORMALS - 1e-5) as f32),
            "WORKGROUP" => U32(WORKGROUP),
            "PER_THREAD" => U32(PER_THREAD),
            _ => return None,
        })
    }

    /// The one check of the constants shared by the shaders and Rust: every WGSL constant must have
    /// a twin above, with the same type and value.
    #[test]
    fn every_shader_constant_equals_its_rust_twin() {
        let mut seen = 0;
        for (name, src) in [
            ("orientation", orientation_source()),
            ("bound", bound_source()),
            ("combin_debug", combin_debug_source()),
        ] {
            let m = validate(name, &src);
            for (_, c) in m.constants.iter() {
                let cname = c.name.as_deref().expect("named constant");
                let want = rust_twin(cname).unwrap_or_else(|| panic!("{name}: constant {cname} has no Rust twin"));
                match m.global_expressions[c.init] {
                    naga::Expression::Literal(got) => assert_eq!(got, want, "{name}: {cname}"),
                    ref e => panic!("{name}: {cname} is {e:?}"),
                }
                seen += 1;
            }
        }
        assert!(seen >= 8, "only {seen} constants parsed");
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
        let b = validate("bound", &bound_source());
        assert!(b.entry_points.iter().any(|e| e.name == "screen"));
        let d = validate("combin_debug", &combin_debug_source());
        assert!(d.entry_points.iter().any(|e| e.name == "unrank_check"));
    }
}
