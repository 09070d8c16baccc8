//! Independent contact regions: one convex polygon per finger, inside its face and containing its
//! contact, such that *every* choice of one point per polygon is force closure — certified, not sampled.
//!
//! # The certificate (normal fan of the prototype's wrench hull)
//!
//! Cones are the m-sided pyramids of METHOD.md §3, inscribed in the exact friction cones, so closure of
//! the pyramids implies closure of the exact cones. Finger i's primitive wrenches are
//! w_ik(p) = (f_ik, (p − c_m) × f_ik / r_max), affine in its contact point p. Four contacts are force
//! closure iff for every direction u ≠ 0 of R⁶ some primitive has u·w_ik(p_i) > 0.
//!
//! Let P = conv{w_ik(p⁰_i)} be the wrench hull of the prototype grasp, with facets u_F·w ≤ e_F (|u_F| = 1,
//! e_F ≥ ε > 0, ε the grasp's ε_L1). The normal cones N(v) = cone{u_F : F ∋ v} of P's vertices cover R⁶.
//! If, for every facet F and every primitive w_ik on F,
//!
//! ```text
//!     u_F · w_ik(p) ≥ η   for all p ∈ R_i                                   (*)
//! ```
//!
//! then every unit u lies in some N(v) with v = w_ik, u = Σ α_F u_F (α ≥ 0, Σ α_F ≥ |u| = 1), and
//! u·w_ik(p_i) = Σ α_F u_F·w_ik(p_i) ≥ η for every choice p_i ∈ R_i: the linearised ε_L1 of every
//! combination is at least η > 0, so every combination is force closure. Condition (*) involves one
//! finger only and is affine in p, u_F·w_ik(p⁰ + d) = u_F·w_ik(p⁰) + ((f_ik × b_F)·d)/r_max with b_F the
//! torque part of u_F, so it is one half-plane in the face plane: the largest certified region of each
//! finger is its face clipped by all its half-planes, and the fingers do not compete. Each half-plane
//! lies at least (e_F − η)·r_max/√(1+μ²) from the contact, so the region contains the baseline disk of
//! that radius (clipped by the face).
//!
//! Robustness: the hull is the project's quickhull, whose facets are planes through input points and hold
//! every input point to within 10 of its tolerances (≤ 1e-6 of the spread); (*) is imposed for every
//! primitive within [`FACET_BAND`] of a facet plane (a superset of its vertices, so that a flat facet split
//! into several simplices constrains all of its points). What rests on the hull rather than on this
//! module: that the normal cones of the computed facets cover every direction. That is exact for an exact
//! hull; the computed one is off by at most its tolerance, many orders below the margin η (about 1e-2).
//! Sampled combinations are checked independently, with their own LP, in `tests/regions.rs`.

use crate::core::tolerance::{FACET_BAND, LP_TOL, REL_MARGIN, REL_ZERO};
use crate::core::WrenchFrame;
use crate::geom::{from_array, tangent_basis, to_array, Vec3};
use crate::lp::{LpStatus, Simplex};
use crate::metrics::hull::{convex_hull, HullError};
use crate::metrics::{primitive_wrenches, ContactPoint};
use crate::plan::Planner;
use crate::report::{GraspJson, RegionCertificateJson, RegionJson};

/// How regions are certified.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionOptions {
    /// Sides m of the inscribed pyramids.
    pub sides: usize,
    /// The certified margin η as a fraction of the prototype's ε_L1 (in (0, 1)): every combination in
    /// the regions keeps ε_L1 ≥ η. Smaller means larger regions closer to losing closure.
    pub margin_fraction: f64,
}

impl Default for RegionOptions {
    fn default() -> Self {
        RegionOptions {
            sides: 8,
            margin_fraction: 0.1,
        }
    }
}

/// One finger's region: a convex polygon in its face plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Counter-clockwise seen from outside the object (the face's inward normal points away from the viewer).
    pub polygon: Vec<Vec3>,
    /// Radius of the largest disk inside the polygon.
    pub inradius: f64,
    /// Area of the polygon (object units squared).
    pub area: f64,
}

/// The regions of one grasp with what certifies them.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactRegions {
    /// One per contact, in contact order.
    pub regions: Vec<Region>,
    /// η: every combination of one point per region has ε_L1 (m-sided pyramids) ≥ η.
    pub margin: f64,
    /// The prototype grasp's ε_L1 with the same pyramids.
    pub epsilon: f64,
    /// Sides m of the pyramids inscribed in the friction cones.
    pub sides: usize,
    /// (ε − η)·r_max/√(1+μ²): the radius of the disks the simple perturbation bound certifies.
    pub baseline_radius: f64,
    /// Half-planes that constrained the regions (before clipping).
    pub constraints: usize,
}

/// Why no regions could be certified for a grasp.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RegionError {
    /// The prototype grasp is not force closure with the inscribed pyramids.
    #[error("the grasp is not force closure with {sides}-sided pyramids (eps_L1 = {epsilon:.3e}); no region can be certified")]
    NotForceClosure {
        /// Sides m of the pyramids.
        sides: usize,
        /// The grasp's ε_L1 with them.
        epsilon: f64,
    },
    /// The convex hull of the grasp's wrenches failed.
    #[error("the wrench hull could not be built: {0}")]
    Hull(HullError),
    /// One contact or its face is unusable.
    #[error("contact {contact}: {detail}")]
    BadContact {
        /// 0-based index of the contact.
        contact: usize,
        /// What is wrong with it.
        detail: ContactFault,
    },
    /// `sides` is outside 3..=64.
    #[error("invalid region options: pyramid sides must be in 3..=64, got {0}")]
    BadSides(usize),
    /// `margin_fraction` is outside (0, 1).
    #[error("invalid region options: the margin fraction must be in (0, 1), got {0}")]
    BadMargin(f64),
    /// μ is not > 0.
    #[error("invalid region options: friction coefficient must be > 0, got {0}")]
    BadFriction(f64),
    /// The number of contacts is not 4.
    #[error("invalid region options: a grasp needs 4 contacts, got {0}")]
    ContactCount(usize),
}

/// What is wrong with one contact of [`RegionError::BadContact`].
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ContactFault {
    /// The face id is out of range.
    #[error("face {0} does not exist")]
    NoSuchFace(usize),
    /// The face polygon has fewer than 3 vertices.
    #[error("its face has {0} vertices")]
    FewVertices(usize),
    /// The contact normal is not of unit length.
    #[error("the normal is not a unit vector")]
    NotUnit,
    /// The point is off its face plane by the given distance (object units).
    #[error("the point is {0:.3e} off its face plane")]
    OffPlane(f64),
    /// The face polygon is clockwise seen from outside, or has no area.
    #[error("its face is not counter-clockwise seen from outside (or has no area)")]
    Clockwise,
}

/// Certified regions for four contacts (inward unit normals) on the convex polygons `faces`
/// (counter-clockwise seen from outside; already inset or shrunk by the finger radius as wanted).
pub fn contact_regions(
    contacts: &[ContactPoint; 4],
    faces: [&[Vec3]; 4],
    mu: f64,
    frame: &WrenchFrame,
    options: &RegionOptions,
) -> Result<ContactRegions, RegionError> {
    let m = options.sides;
    if !(3..=64).contains(&m) {
        return Err(RegionError::BadSides(m));
    }
    if !(options.margin_fraction > 0.0 && options.margin_fraction < 1.0) {
        return Err(RegionError::BadMargin(options.margin_fraction));
    }
    if !(mu > 0.0 && mu.is_finite()) {
        return Err(RegionError::BadFriction(mu));
    }
    let planes: Vec<FacePlane> = (0..4)
        .map(|i| {
            FacePlane::new(&contacts[i], faces[i], frame.torque_scale * REL_MARGIN)
                .map_err(|detail| RegionError::BadContact { contact: i, detail })
        })
        .collect::<Result<_, _>>()?;
    let w = primitive_wrenches(contacts, mu, m, frame);
    let facets = match convex_hull(&w) {
        Ok(f) => f,
        Err(HullError::Degenerate { .. }) => return Err(RegionError::NotForceClosure { sides: m, epsilon: 0.0 }),
        Err(e) => return Err(RegionError::Hull(e)),
    };
    let epsilon = facets.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
    if !(epsilon > 0.0) {
        return Err(RegionError::NotForceClosure {
            sides: m,
            epsilon: epsilon.max(0.0),
        });
    }
    let eta = options.margin_fraction * epsilon;
    let scale = w.iter().map(norm6).fold(0.0, f64::max);
    let band = FACET_BAND * scale;
    // Per finger, the half-planes g·d ≥ −s (d = p − p⁰ in face coordinates) of condition (*).
    let mut half_planes: [Vec<([f64; 2], f64)>; 4] = Default::default();
    for f in &facets {
        let b = Vec3::new(f.normal[3], f.normal[4], f.normal[5]);
        for (idx, x) in w.iter().enumerate() {
            let value = dot6(&f.normal, x);
            if value < f.offset - band {
                continue;
            }
            let i = idx / m;
            let g = Vec3::new(x[0], x[1], x[2]).cross(&b) / frame.torque_scale;
            half_planes[i].push((planes[i].to_2d(&g), value - eta));
        }
    }
    let constraints = half_planes.iter().map(Vec::len).sum();
    let mut lp = Simplex::new();
    let regions = (0..4)
        .map(|i| {
            let clipped = half_planes[i]
                .iter()
                .fold(planes[i].face.clone(), |p, (g, s)| clip(&p, g, *s));
            let poly = drop_close_vertices(clipped, REL_MARGIN * face_size(&planes[i].face));
            Region {
                inradius: inradius(&poly, &mut lp),
                area: area(&poly),
                polygon: poly.iter().map(|q| planes[i].to_3d(q)).collect(),
            }
        })
        .collect();
    Ok(ContactRegions {
        regions,
        margin: eta,
        epsilon,
        sides: m,
        baseline_radius: (epsilon - eta) * frame.torque_scale / (1.0 + mu * mu).sqrt(),
        constraints,
    })
}

/// The inset face polygon (METHOD.md §4 `--inset`) contacts of `planner` are placed on.
pub fn inset_face(planner: &Planner, face: usize) -> Vec<Vec3> {
    let f = &planner.object.faces[face];
    let keep = 1.0 - planner.options.inset;
    f.vertices
        .iter()
        .map(|v| f.centroid + (v - f.centroid) * keep)
        .collect()
}

/// Regions of a reported grasp on the planner's inset faces.
pub fn grasp_regions(
    planner: &Planner,
    grasp: &GraspJson,
    options: &RegionOptions,
) -> Result<ContactRegions, RegionError> {
    if grasp.contacts.len() != 4 {
        return Err(RegionError::ContactCount(grasp.contacts.len()));
    }
    let mut polygons = Vec::with_capacity(4);
    for (k, c) in grasp.contacts.iter().enumerate() {
        if c.face >= planner.object.faces.len() {
            return Err(RegionError::BadContact {
                contact: k,
                detail: ContactFault::NoSuchFace(c.face),
            });
        }
        polygons.push(inset_face(planner, c.face));
    }
    let contacts: [ContactPoint; 4] =
        std::array::from_fn(|k| planner.contact(grasp.contacts[k].face, from_array(grasp.contacts[k].point)));
    contact_regions(
        &contacts,
        std::array::from_fn(|k| &polygons[k][..]),
        planner.options.friction.mu,
        &planner.frame,
        options,
    )
}

impl ContactRegions {
    /// The report's form: regions in contact order with their faces, and the certificate.
    pub fn to_json(&self, faces: &[usize; 4]) -> (Vec<RegionJson>, RegionCertificateJson) {
        let regions = self
            .regions
            .iter()
            .zip(faces)
            .map(|(r, &face)| RegionJson {
                face,
                polygon: r.polygon.iter().map(to_array).collect(),
                inradius: r.inradius,
                area: r.area,
            })
            .collect();
        let cert = RegionCertificateJson {
            method: format!("normal-fan-pyramid-{}", self.sides),
            margin: self.margin,
            pyramid_sides: self.sides,
            epsilon: self.epsilon,
            baseline_radius: self.baseline_radius,
        };
        (regions, cert)
    }
}

/// Whether each of `points` lies in its region (within `tol` of it, absolute length).
pub fn inside_regions(regions: &[RegionJson], points: &[Vec3], tol: f64) -> Vec<bool> {
    regions
        .iter()
        .zip(points)
        .map(|(r, p)| {
            let poly: Vec<Vec3> = r.polygon.iter().map(|v| from_array(*v)).collect();
            let n = poly.len();
            if n < 3 {
                return false;
            }
            // outward normal from the polygon's own orientation (counter-clockwise seen from outside)
            let outward = (0..n)
                .map(|k| poly[k].cross(&poly[(k + 1) % n]))
                .sum::<Vec3>()
                .normalize();
            (outward.dot(&(p - poly[0]))).abs() <= tol
                && (0..n).all(|k| {
                    let e = poly[(k + 1) % n] - poly[k];
                    e.cross(&(p - poly[k])).dot(&outward) >= -tol * e.norm()
                })
        })
        .collect()
}

/// Inradius of a convex 3-D polygon, counter-clockwise seen from outside (for example a face).
pub fn polygon_inradius(poly: &[Vec3]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let outward = (0..n).map(|k| poly[k].cross(&poly[(k + 1) % n])).sum::<Vec3>();
    if !(outward.norm() > 0.0) {
        return 0.0;
    }
    let (e1, e2) = tangent_basis(&outward.normalize());
    let flat: Vec<[f64; 2]> = poly
        .iter()
        .map(|v| [(v - poly[0]).dot(&e1), (v - poly[0]).dot(&e2)])
        .collect();
    inradius(&flat, &mut Simplex::new())
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..6).map(|k| a[k] * b[k]).sum()
}

fn norm6(a: &[f64; 6]) -> f64 {
    dot6(a, a).sqrt()
}

/// A face plane with 2-D coordinates about the contact: e1 × e2 = −n (outward), so counter-clockwise
/// in (e1, e2) is counter-clockwise seen from outside.
struct FacePlane {
    origin: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// The face polygon in these coordinates, counter-clockwise.
    face: Vec<[f64; 2]>,
}

impl FacePlane {
    fn new(c: &ContactPoint, face: &[Vec3], tol: f64) -> Result<FacePlane, ContactFault> {
        if face.len() < 3 {
            return Err(ContactFault::FewVertices(face.len()));
        }
        let n = c.normal;
        if !((n.norm() - 1.0).abs() < REL_MARGIN) {
            return Err(ContactFault::NotUnit);
        }
        let (t1, t2) = tangent_basis(&-n);
        let plane = FacePlane {
            origin: c.point,
            e1: t1,
            e2: t2,
            face: Vec::new(),
        };
        let face2: Vec<[f64; 2]> = face.iter().map(|v| plane.to_2d(&(v - c.point))).collect();
        let off_plane = face.iter().map(|v| (v - c.point).dot(&n).abs()).fold(0.0, f64::max);
        if !(off_plane <= tol.max(REL_MARGIN * face_size(&face2))) {
            return Err(ContactFault::OffPlane(off_plane));
        }
        if !(area(&face2) > 0.0) {
            return Err(ContactFault::Clockwise);
        }
        Ok(FacePlane { face: face2, ..plane })
    }

    fn to_2d(&self, v: &Vec3) -> [f64; 2] {
        [v.dot(&self.e1), v.dot(&self.e2)]
    }

    fn to_3d(&self, q: &[f64; 2]) -> Vec3 {
        self.origin + self.e1 * q[0] + self.e2 * q[1]
    }
}

fn face_size(poly: &[[f64; 2]]) -> f64 {
    poly.iter().map(|q| q[0].abs().max(q[1].abs())).fold(0.0, f64::max)
}

/// The part of convex `poly` where g·d ≥ −s (Sutherland–Hodgman with one edge).
fn clip(poly: &[[f64; 2]], g: &[f64; 2], s: f64) -> Vec<[f64; 2]> {
    let val = |q: &[f64; 2]| g[0] * q[0] + g[1] * q[1] + s;
    if poly.iter().all(|q| val(q) >= 0.0) {
        return poly.to_vec();
    }
    let mut out = Vec::with_capacity(poly.len() + 1);
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let (va, vb) = (val(&a), val(&b));
        if va >= 0.0 {
            out.push(a);
        }
        if (va >= 0.0) != (vb >= 0.0) {
            let t = va / (va - vb);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// Removes vertices within `tol` of their predecessor (clipping leaves such pairs where a half-plane
/// passes through a vertex); a sliver edge would have an ill-defined direction.
fn drop_close_vertices(mut poly: Vec<[f64; 2]>, tol: f64) -> Vec<[f64; 2]> {
    let close = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) <= tol;
    poly.dedup_by(|b, a| close(a, b));
    while poly.len() > 1 && close(&poly[0], &poly[poly.len() - 1]) {
        poly.pop();
    }
    poly
}

/// Shoelace area (positive for counter-clockwise).
fn area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        / 2.0
}

/// Radius of the largest disk inside a counter-clockwise convex polygon (Chebyshev centre LP):
/// max t with n_e·x + t ≤ h_e for every edge (unit outward n_e); x = x⁺ − x⁻.
fn inradius(poly: &[[f64; 2]], lp: &mut Simplex) -> f64 {
    let n = poly.len();
    if n < 3 || !(area(poly) > 0.0) {
        return 0.0;
    }
    // shift to the vertex mean so every h_e > 0 and the slack basis is feasible
    let c = poly
        .iter()
        .fold([0.0, 0.0], |a, q| [a[0] + q[0] / n as f64, a[1] + q[1] / n as f64]);
    let cols = 5 + n;
    let mut a = vec![0.0; n * cols];
    let mut b = vec![0.0; n];
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
        let len = (ex * ex + ey * ey).sqrt();
        if !(len > REL_ZERO * face_size(poly)) {
            continue; // a sliver edge: its direction is noise
        }
        let (nx, ny) = (ey / len, -ex / len);
        let row = &mut a[k * cols..(k + 1) * cols];
        row[..5].copy_from_slice(&[nx, -nx, ny, -ny, 1.0]);
        row[5 + k] = 1.0;
        b[k] = (nx * (p[0] - c[0]) + ny * (p[1] - c[1])).max(0.0);
    }
    let mut cost = vec![0.0; cols];
    cost[4] = -1.0;
    if lp.solve(&a, &b, Some(&cost), n, cols, LP_TOL) != LpStatus::Optimal {
        return 0.0;
    }
    let mut x = vec![0.0; cols];
    lp.solution(&mut x);
    x[4]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inradius_of_a_square_and_a_triangle() {
        let mut lp = Simplex::new();
        let sq = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        assert!((inradius(&sq, &mut lp) - 1.0).abs() < 1e-12);
        let tri = [[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]];
        assert!((inradius(&tri, &mut lp) - 1.0).abs() < 1e-12); // (a + b − c)/2 for a right triangle
        assert!((area(&tri) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn inradius_of_an_off_centre_hexagon_matches_a_grid_search() {
        let poly: Vec<[f64; 2]> = (0..6)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / 6.0;
                [5.0 + 2.0 * th.cos() * (1.0 + 0.3 * (k % 2) as f64), -3.0 + th.sin()]
            })
            .collect();
        let dist = |x: f64, y: f64| {
            (0..6)
                .map(|k| {
                    let (p, q) = (poly[k], poly[(k + 1) % 6]);
                    let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
                    (ex * (y - p[1]) - ey * (x - p[0])) / (ex * ex + ey * ey).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut best: f64 = 0.0;
        for i in 0..=400 {
            for j in 0..=400 {
                best = best.max(dist(2.0 + 6.0 * i as f64 / 400.0, -4.5 + 3.0 * j as f64 / 400.0));
            }
        }
        let r = inradius(&poly, &mut Simplex::new());
        assert!(r >= best - 1e-12 && r < best + 0.01, "LP {r}, grid {best}");
    }

    #[test]
    fn clipping_keeps_the_side_asked_for() {
        let sq = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        let half = clip(&sq, &[-1.0, 0.0], 1.0); // −x ≥ −1
        assert!((area(&half) - 2.0).abs() < 1e-12);
        assert!(half.iter().all(|q| q[0] <= 1.0 + 1e-15));
    }
}
