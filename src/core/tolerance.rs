//! Every numerical tolerance of the library, named and documented in one place.
//!
//! Three generic scales come first; the ones that belong to one stage follow in the paper's order.
//! A tolerance is relative unless its doc says otherwise: it is multiplied by the natural scale of
//! the quantity (the object's bounding-box diagonal, a face's size, a matrix norm; 1 for unit
//! vectors), raised to the quantity's dimension. The f32 constants are shared with the WGSL kernels;
//! a test in `screen::shader` parses every constant of the shaders and compares it with these.

// Generic scales.

/// Below this a length, area or determinant is an exact zero or an underflow: it guards a division,
/// never a decision.
pub const UNDERFLOW: f64 = 1e-300;
/// A few units in the last place of a number near 1: ties between ratios, the end of a bisection,
/// directions of vectors parallel to within rounding.
pub const ROUNDOFF: f64 = 1e-15;
/// Relative zero: a length, signed volume or determinant below this fraction of its scale is zero,
/// as is a unit-scale quantity (unit normals, unit forces and their products) below it.
pub const REL_ZERO: f64 = 1e-12;
/// A component of a unit vector below this, after a rotation into a face's own axes, is rounding of
/// the rotation (~1e-16) and is zeroed, so that exactly parallel normals stay exactly parallel there
/// in every pose (`Planner`'s force directions).
pub const ROUNDOFF_SNAP: f64 = 1e-14;
/// Relative margin of decisions that must not flip on rounding: a candidate must beat another by
/// this fraction, a singular value must exceed this fraction of the largest, a point within this
/// fraction of the object's size of a plane is on it.
pub const REL_MARGIN: f64 = 1e-9;
/// The grid Q is ranked on (`plan::quality_key` rounds Q × [`QUALITY_SCALE`]): sets whose Q round to one
/// key tie, so a search's floor sits one step below the Q it must still reach.
pub const QUALITY_GRID: f64 = 1e-9;
/// 1/[`QUALITY_GRID`], the factor `plan::quality_key` multiplies Q by. A constant of its own because a
/// division by `QUALITY_GRID` would not round as this product does (1/1e-9 is not 1e9 in f64), and
/// the keys must stay what they are.
pub const QUALITY_SCALE: f64 = 1e9;

/// Relative widening of an upper bound computed by a convex hull (the search's cluster volumes), far
/// above the hull's own rounding ([`REL_ZERO`] of the points' extent), so that the bound stays one.
pub const HULL_BOUND_WIDENING: f64 = 1e-6;

// Mesh formats.

/// Vertices closer than this fraction of the bounding-box diagonal are the same vertex.
pub const WELD_TOLERANCE: f64 = 1e-9;
/// A triangle whose area is below this fraction of diagonal² has no usable normal.
pub const DEGENERATE_AREA_TOLERANCE: f64 = 1e-12;
/// A closed surface enclosing less than this fraction of diagonal³ is flat (a double-sided sheet).
pub const ZERO_VOLUME_TOLERANCE: f64 = 1e-10;
/// Largest angle (radians) between a face's normal and the triangles `TriMesh::snap_to_surface` puts
/// points on: twice [`FACE_ANGLE`] (a triangle is within it of its region's seed, the face normal is
/// the region's mean).
pub const SNAP_ANGLE: f64 = 2e-5;
/// Largest distance, as a fraction of the bounding-box diagonal, of a piece's vertex outside the plane
/// of one of the piece's own triangles: within it the piece counts as convex (single-precision files
/// bend flat faces by about 1e-7).
pub const CONVEX_PIECE_TOLERANCE: f64 = 1e-6;
/// Pieces closer than this fraction of the bounding-box diagonal meet: convex decompositions leave gaps
/// of about 0.1 % between neighbouring pieces (pybullet's random objects), two separate bodies in one
/// file are much farther apart.
pub const PIECE_GAP_TOLERANCE: f64 = 1e-2;

// Faces.

/// Default angle (radians) within which neighbouring triangles belong to one planar face: loose
/// enough for single-precision files (binary STL stores f32, about 6e-8 relative), tight enough to
/// keep the 1280 faces of `icosphere_3` (dihedral angles about 0.05 rad) apart.
pub const FACE_ANGLE: f64 = 1e-5;
/// Default distance (fraction of the diagonal) within which a vertex lies on its face's plane.
pub const FACE_DISTANCE: f64 = 1e-6;
/// Default distance (fraction of the diagonal) within which the triangles of an approximate face lie
/// on its plane (`faces::approximate`): half the 1 % a grasp planner may stray from a scan.
pub const APPROXIMATION_DISTANCE: f64 = 5e-3;
/// Absolute (radians): a convex polygon's turning angle equals 2π to within this; winding twice
/// would be a self-overlapping polygon.
pub const TURNING_ANGLE: f64 = 1e-6;

// Orientation.

/// A 1-simplex (a segment of unit normals) is degenerate below this squared length, relative to the
/// squared scale: a tighter zero than [`REL_ZERO`], as the Gram determinant of a segment is linear,
/// not quadratic or cubic, in the scale.
pub const SEGMENT_GRAM_ZERO: f64 = 1e-14;
/// Slack (sine of the clearance) within which a cone constraint counts as met by a certified
/// candidate axis.
pub const CONE_SLACK: f64 = 1e-13;
/// Absolute margin (f32) of every certain decision of the f32 screen; why it is safe is in
/// `screen::cpu::hull`. Shared with `screen/shader/hull.wgsl`.
pub const SCREEN_MARGIN: f32 = 1e-5;
/// Absolute (f32): a nearest point of the normals' hull with squared norm below this is the origin,
/// and gives no failure certificate. Shared with `screen/shader/hull.wgsl`.
pub const SCREEN_MIN_D2: f32 = 1e-12;
/// Relative margin (f32) by which the search's GPU bound pass pushes each quantity outward, also
/// absolute against the object's scale; far above the rounding of its few dozen f32 operations
/// (≈ 100 · 2^-24 ≈ 6e-6). Shared with `search/bounds.wgsl`.
pub const FILTER_MARGIN: f32 = 1e-4;

// Position.

/// Smallest separation (scaled units) for a construction of the position phase to count as
/// non-degenerate.
pub const MIN_SEPARATION: f64 = 1e-6;
/// Sum of infeasibilities per row of the equilibrium LP accepted as feasible.
pub const EQUILIBRIUM_FEASIBILITY: f64 = 1e-10;

// Contacts.

/// Distance (scaled units) below which two lines of action are taken to meet.
pub const LINES_MEET: f64 = 1e-7;
/// Contacts farther than this fraction of the bounding-box diagonal from the real triangles of their
/// face are moved onto them (half the 1e-7 the independent verification allows); closer ones stay as
/// built.
pub const CONTACT_SURFACE_TOLERANCE: f64 = 5e-8;
/// A certified grasp's force directions keep their tangential part below μ(1 − this) times their
/// normal part, so a reader's rounding of the JSON cannot put them on their cone.
pub const CERTIFIED_CONE_SLACK: f64 = 1e-6;
/// A clipped contact polygon whose area is below this (relative to the squared scale) is empty.
pub const POLYGON_AREA_ZERO: f64 = 1e-18;

// Verification, evaluation and regions.

/// Absolute: the pyramid closure LP claims force closure only when its margin t (the least weight
/// of a primitive wrench, the weights summing to 1) exceeds this.
pub const CLOSURE_MARGIN: f64 = 1e-10;
/// Margins below this are within the exact-cone solver's accuracy (about 3e-9 seen at μ ≈ 1e-5): they
/// decide nothing.
pub const CLOSURE_TOLERANCE: f64 = 1e-8;
/// Distance, relative to the bounding-box diagonal, within which a given contact counts as on a face:
/// a face's plane and its real triangles differ by up to twice [`FACE_DISTANCE`].
pub const ON_FACE: f64 = 3e-6;
/// Largest angle (radians) between a given contact normal and its face's.
pub const NORMAL_ANGLE: f64 = 1e-4;
/// Primitive wrenches this close to a facet plane of the wrench hull, relative to the largest
/// primitive wrench, count as on it.
pub const FACET_BAND: f64 = 1e-5;
/// Fraction of the wrench hull's tolerance below which an elimination pivot means a facet's vertices
/// span no hyperplane (`metrics::hull`).
pub const HULL_PIVOT: f64 = 1e-3;
/// Fraction of the wrench hull's tolerance within which every vertex must lie on the plane the hinge
/// fast path proposes, else the full elimination decides (`metrics::hull`).
pub const HULL_HINGE_FIT: f64 = 1e-3;
/// Relative tolerances the wrench hull tries in turn (points within `tol · spread` of a facet plane are
/// not outside it): quickhull without facet merging can go wrong on
/// near-degenerate input (the facets a new point sees stop being connected), so every result is checked
/// against all points and a failed check is retried with the next, coarser one (`metrics::hull`).
pub const HULL_REL_TOLS: [f64; 3] = [1e-10, 1e-8, 1e-6];
/// The capacity's rounding-level zero, relative (`metrics::capacity`): a generator whose part outside
/// the span of those already chosen is below this fraction of its length adds no dimension, and a facet
/// offset below −this × the wrenches' scale puts the origin outside W. Tight, as a normal kept in error
/// still bounds, a skipped facet does not.
pub const CAPACITY_ROUNDING_ZERO: f64 = 1e-12;
/// The capacity's flatness zero, relative: a singular value of the generators below this fraction of
/// the largest spans no direction of W, a part of c0 (× the wrenches' scale) or of a unit axis outside
/// W's span below it is zero, and a unit facet normal whose force (torque) part is shorter bounds no
/// pure force (torque).
pub const CAPACITY_FLAT_ZERO: f64 = 1e-9;

/// min μ's bisection stops when the bracket is this narrow relative to its top (`metrics::socp`).
pub const MIN_MU_REL_TOL: f64 = 1e-9;
/// Absolute floor of min μ's bisection: a min μ below it is reported as the bracket's top.
pub const MIN_MU_FLOOR: f64 = 1e-9;
/// Net-wrench residual (Σ |components|, Σ λ_i = 1) within which normal forces alone count as
/// balancing, and the share below which a contact counts as unloaded (min μ = 0 test).
pub const NORMAL_BALANCE_TOL: f64 = 1e-10;

// Search bounds.

/// Relative widening of every bound of the best-first search (and narrowing of every lower bound), so
/// that rounding cannot make a bound smaller than the exact value it bounds (`search::bounds`).
pub const BOUND_WIDENING: f64 = 1e-9;
/// Normals closer than this (1 − cos) count as parallel in the search's bounds: a set of four such
/// faces may be flat, and the Minkowski–Radon frames do not apply to it.
pub const PARALLEL_NORMALS: f64 = 1e-3;

// Linear and conic programs.

/// Feasibility and optimality tolerance of the simplex (reduced costs, residuals) and of the conic
/// solver (gaps and feasibility).
pub const LP_TOL: f64 = 1e-12;
/// Absolute: the least pivot the simplex accepts.
pub const LP_PIVOT: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_scale_is_the_inverse_of_the_grid() {
        assert_eq!(QUALITY_SCALE * QUALITY_GRID, 1.0);
        assert_eq!((1.0 / QUALITY_GRID).round(), QUALITY_SCALE);
    }
}
