//! quadgrasp: four-finger force-closure grasps on polyhedral objects, after Prado & Suárez (2008).

pub mod faces;
pub mod geom;
pub mod mesh;
pub mod report;
