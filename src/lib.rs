//! quadgrasp: four-finger force-closure grasps on polyhedral objects, after Prado & Suárez (2008).
#![doc = include_str!("../README.md")]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN, which `x <= 0.0` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over the four fingers read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod batch;
pub mod combin;
pub mod contacts;
pub mod evaluate;
pub mod faces;
pub mod geom;
pub mod lp;
pub mod mesh;
pub mod metrics;
pub mod optimize;
pub mod orientation;
pub mod plan;
pub mod position;
pub mod quality;
pub mod render;
pub mod report;
pub mod screen;
pub mod verify;
