//! The CPU twins of the WGSL kernels in `screen/shader/`, under the same names (as vello keeps
//! `shader/x.wgsl` beside `cpu/x.rs`): [`hull`] is `hull.wgsl`'s f32 classification, [`orientation`]'s
//! [`CpuScreen`] does what `orientation.wgsl` does (the screen of every set), and `combin.wgsl` mirrors
//! [`crate::combin`], which the search shares and so stays at the crate root.

pub mod hull;
pub mod orientation;

pub use orientation::{screen_range, CpuScreen, TripleMemo};
