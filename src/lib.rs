//! quadgrasp: four-finger force-closure grasps on polyhedral objects, after Prado & Suárez (2008).

pub mod geom;
pub mod metrics;
pub mod report;
