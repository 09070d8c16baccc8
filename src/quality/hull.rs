//! The convex hull C_D = conv(A_1..A_4) of a set's four faces, its volume V_c and volume centroid (what
//! q1 and q2 need): an incremental hull in exact orientation predicates, grown from the hull of a
//! set's first three faces.

use crate::core::tolerance::REL_ZERO;
use crate::geom::Vec3;

/// Volume and volume centroid of the convex hull C_D of four faces (what q1 and q2 need; no forces):
/// the hull of the first three faces' vertices grown by the fourth's ([`TripleHulls`] gives the same
/// values and builds each triple's hull once for the sets that share it), or the hull of all the
/// vertices at once where the first three are flat or the growth meets a horizon that is no single
/// loop.
pub fn faces_hull(faces: [&[Vec3]; 4]) -> (f64, Vec3) {
    GROW.with_borrow_mut(|scratch| scratch.grown(faces))
        .unwrap_or_else(|| all_points_hull(faces))
}

thread_local! {
    /// [`faces_hull`]'s buffers for the growth.
    static GROW: std::cell::RefCell<GrowScratch> = std::cell::RefCell::default();
}

/// [`faces_hull`] for sets met in face order: the hull of the current first three faces is kept for
/// the sets that share them, so each set costs only the insertion of its fourth face.
#[derive(Default)]
pub struct TripleHulls {
    /// The current triple, and whether its faces' hull `hull` is solid (else flat).
    triple: Option<([u32; 3], bool)>,
    /// Rebuilt in place for each triple: fresh buffers cost a third of a triple's hull.
    hull: GrowingHull,
    scratch: GrowScratch,
}

impl TripleHulls {
    /// [`faces_hull`] of the faces `faces` of ids `ids` (the first three name the triple).
    pub fn faces_hull(&mut self, ids: [u32; 4], faces: [&[Vec3]; 4]) -> (f64, Vec3) {
        self.grown(ids, faces).unwrap_or_else(|| all_points_hull(faces))
    }

    /// The hull of the triple grown by the fourth face; `None` where [`faces_hull`] falls back to all
    /// the points at once.
    pub(crate) fn grown(&mut self, ids: [u32; 4], faces: [&[Vec3]; 4]) -> Option<(f64, Vec3)> {
        let key = [ids[0], ids[1], ids[2]];
        let solid = match self.triple {
            Some((t, solid)) if t == key => solid,
            _ => {
                let solid = self.hull.rebuild(&faces[..3], &mut self.scratch);
                self.triple = Some((key, solid));
                solid
            }
        };
        if !solid {
            return None;
        }
        self.hull.with(faces[3], &mut self.scratch)
    }
}

/// The hull of all four faces' vertices at once.
pub(super) fn all_points_hull(faces: [&[Vec3]; 4]) -> (f64, Vec3) {
    let total: usize = faces.iter().map(|f| f.len()).sum();
    if total <= MAX_POINTS {
        let mut pts = [Vec3::zeros(); MAX_POINTS];
        for (slot, v) in pts.iter_mut().zip(faces.iter().flat_map(|f| f.iter())) {
            *slot = *v;
        }
        hull_volume_centroid(&pts[..total])
    } else {
        hull_volume_centroid(&faces.iter().flat_map(|f| f.iter().copied()).collect::<Vec<_>>())
    }
}

/// Points kept on the stack by [`all_points_hull`] (four faces of up to ten vertices).
const MAX_POINTS: usize = 40;

/// One hull facet: its vertices counter-clockwise seen from outside, and for the fast test its
/// outward (unnormalised) normal n, the offset n·a of its first vertex a, |a|₁, and the rounding bound
/// of n·q − n·a per unit of |q|₁ + |a|₁.
#[derive(Clone, Copy)]
struct Facet {
    v: [u32; 3],
    normal: Vec3,
    offset: f64,
    a1: f64,
    err: f64,
}

/// How the incremental hull decides that a point sees a facet.
#[derive(Clone, Copy, PartialEq)]
enum Sight {
    /// Only where n·q − n·a exceeds its rounding bound: fast, and never wrong, but a point within
    /// rounding of a plane may then see facets that form no disk (a ring, two patches).
    Sure,
    /// By Shewchuk's exact orientation test (the point strictly beyond the plane): the seen facets
    /// always form a disk.
    Exact,
}

/// Volume and volume centroid of the convex hull of a few points, by an incremental hull: a first
/// tetrahedron of extreme points, then each point outside the hull replaces the facets it sees by a
/// fan from their horizon. Points on or inside the hull (duplicates, the coplanar vertices of a face)
/// are skipped: they change neither volume nor centroid. Seeing is decided without a tolerance, by
/// the sign of n·q − n·a where rounding cannot flip it, and when that once leaves a horizon that is no
/// single loop, the hull is built again with exact orientation tests. (A tolerance test let float32
/// faces, whose vertices lie a few 1e-9 off their planes, make sliver facets whose tilted planes broke
/// the surface: hulls larger than the object.) A set flat within 1e-12 of its extent has volume 0 and
/// the points' mean as centroid.
pub(super) fn hull_volume_centroid(p: &[Vec3]) -> (f64, Vec3) {
    let mean = p.iter().sum::<Vec3>() / p.len().max(1) as f64;
    let Some((first, inside)) = first_tetrahedron(p) else {
        return (0.0, mean);
    };
    SCRATCH.with_borrow_mut(|(facets, edges)| {
        hull_into(p, first, &inside, facets, edges);
        volume_centroid(p, facets, &inside)
    })
}

thread_local! {
    /// The facets and edge lists of [`hull_volume_centroid`], reused: a screen builds millions of
    /// small hulls, and growing fresh buffers for each cost ~5 % of the truncated icosahedron's screen.
    static SCRATCH: std::cell::RefCell<(Vec<Facet>, Edges)> = std::cell::RefCell::default();
}

/// The facets of the hull of `p` grown from the tetrahedron `first`, into `facets`: fast where every
/// point's horizon is a single loop, else again with exact predicates.
fn hull_into(p: &[Vec3], first: [usize; 4], inside: &Vec3, facets: &mut Vec<Facet>, edges: &mut Edges) {
    if !incremental_hull(p, first, inside, Sight::Sure, facets, edges) {
        let exact = incremental_hull(p, first, inside, Sight::Exact, facets, edges);
        assert!(exact, "an exact hull's horizons are single loops");
    }
}

/// Four extreme points of `p` spanning a solid tetrahedron and its centroid, `None` when `p` is flat
/// within 1e-12 of its extent.
fn first_tetrahedron(p: &[Vec3]) -> Option<([usize; 4], Vec3)> {
    let i0 = farthest(p, |v| -v.x)?;
    let i1 = farthest(p, |v| (v - p[i0]).norm_squared()).expect("non-empty");
    let scale = (p[i1] - p[i0]).norm();
    let eps = REL_ZERO * scale;
    let d01 = (p[i1] - p[i0]) / scale.max(f64::MIN_POSITIVE);
    let i2 = farthest(p, |v| (v - p[i0]).cross(&d01).norm()).expect("non-empty");
    let plane = (p[i1] - p[i0]).cross(&(p[i2] - p[i0]));
    if !(scale > 0.0) || plane.norm() <= eps * scale {
        return None;
    }
    let plane = plane.normalize();
    let i3 = farthest(p, |v| plane.dot(&(v - p[i0])).abs()).expect("non-empty");
    if plane.dot(&(p[i3] - p[i0])).abs() <= eps {
        return None;
    }
    Some(([i0, i1, i2, i3], (p[i0] + p[i1] + p[i2] + p[i3]) / 4.0))
}

/// Volume and volume centroid of the hull `facets` of `p`, as cones from `inside`.
fn volume_centroid(p: &[Vec3], facets: &[Facet], inside: &Vec3) -> (f64, Vec3) {
    let (mut vol, mut moment) = (0.0, Vec3::zeros());
    for f in facets {
        let [a, b, c] = f.v.map(|i| p[i as usize] - inside);
        let v = a.dot(&b.cross(&c)) / 6.0;
        vol += v;
        moment += (a + b + c) / 4.0 * v;
    }
    (vol, inside + moment / vol)
}

/// The index of the point with the largest `key` (the last of equal ones, as `Iterator::max_by`
/// picks), each key computed once.
fn farthest(p: &[Vec3], key: impl Fn(&Vec3) -> f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, v) in p.iter().enumerate() {
        let k = key(v);
        if best.is_none_or(|(_, b)| k.total_cmp(&b).is_ge()) {
            best = Some((i, k));
        }
    }
    best.map(|(i, _)| i)
}

fn l1(v: &Vec3) -> f64 {
    v.x.abs() + v.y.abs() + v.z.abs()
}

fn exact(v: &Vec3) -> robust::Coord3D<f64> {
    robust::Coord3D { x: v.x, y: v.y, z: v.z }
}

impl Facet {
    /// The facet of points `v` of `p` (in that turning order).
    fn of(p: &[Vec3], v: [u32; 3]) -> Facet {
        let [a, b, c] = v.map(|i| p[i as usize]);
        let normal = (b - a).cross(&(c - a));
        Facet {
            v,
            normal,
            offset: normal.dot(&a),
            a1: l1(&a),
            // rounding of the differences, the cross product and both dot products, ×100 to spare
            err: 1e-13 * l1(&(b - a)) * l1(&(c - a)),
        }
    }

    /// Whether `q` lies strictly beyond the facet's plane, exactly (orient3d is negative when the last
    /// point lies on the side its first three turn counter-clockwise to).
    fn beyond_exactly(&self, p: &[Vec3], q: &Vec3) -> bool {
        let [a, b, c] = self.v.map(|i| exact(&p[i as usize]));
        robust::orient3d(a, b, c, exact(q)) < 0.0
    }

    /// Whether `q` (with |q|₁ = `q1`) sees the facet, decided as `sight` says.
    fn seen_from(&self, p: &[Vec3], q: &Vec3, q1: f64, sight: Sight) -> bool {
        match sight {
            Sight::Sure => self.normal.dot(q) - self.offset > self.err * (q1 + self.a1),
            Sight::Exact => self.beyond_exactly(p, q),
        }
    }
}

/// The facets of the hull of `p` grown from the tetrahedron `first` (around `inside`) into `facets`,
/// seeing as `sight` says; `false` when a point's horizon is no single loop (only with [`Sight::Sure`]).
fn incremental_hull(
    p: &[Vec3],
    first: [usize; 4],
    inside: &Vec3,
    sight: Sight,
    facets: &mut Vec<Facet>,
    edges: &mut Edges,
) -> bool {
    let outward = |a: usize, b: usize, c: usize| -> Facet {
        let f = Facet::of(p, [a as u32, b as u32, c as u32]);
        if f.beyond_exactly(p, inside) {
            Facet::of(p, [a as u32, c as u32, b as u32])
        } else {
            f
        }
    };
    let [i0, i1, i2, i3] = first;
    facets.clear();
    facets.extend([
        outward(i0, i1, i2),
        outward(i0, i1, i3),
        outward(i0, i2, i3),
        outward(i1, i2, i3),
    ]);
    // the first tetrahedron's corners are on the hull already
    let rest = (0..p.len()).filter(|q| !first.contains(q));
    insert_points(p, facets, rest, sight, edges)
}

/// Scratch lists of directed edges, packed as (from << 32) | to: those of the facets a point sees,
/// and the horizon among them; and, for hulls of at most [`SMALL`] points, the seen edges as a bit
/// matrix (row `from`, bit `to`), so that finding an edge's reverse is one lookup, not a scan.
#[derive(Default)]
struct Edges {
    seen: Vec<u64>,
    horizon: Vec<u64>,
    bits: Vec<u64>,
}

/// Points a hull may have for [`Edges::bits`] and [`is_one_cycle`]'s table (four faces of up to 16
/// vertices).
pub(super) const SMALL: usize = 64;

impl Edges {
    /// The horizon of the facets seen, into `horizon`: the seen edges whose reverse was not seen.
    fn find_horizon(&mut self, points: usize) {
        let Edges { seen, horizon, bits } = self;
        horizon.clear();
        if points > SMALL {
            horizon.extend(seen.iter().filter(|e| !seen.contains(&e.rotate_left(32))));
            return;
        }
        bits.resize(SMALL, 0);
        for e in seen.iter() {
            bits[(e >> 32) as usize] |= 1 << (e & 63);
        }
        horizon.extend(
            seen.iter()
                .filter(|&&e| bits[(e & 63) as usize] & (1 << (e >> 32)) == 0),
        );
        for e in seen.iter() {
            bits[(e >> 32) as usize] = 0;
        }
    }
}

/// Adds `points` of `p` to the hull `facets`; `false` when a point's horizon is no single loop
/// (only with [`Sight::Sure`]).
fn insert_points(
    p: &[Vec3],
    facets: &mut Vec<Facet>,
    points: impl Iterator<Item = usize>,
    sight: Sight,
    edges: &mut Edges,
) -> bool {
    insert_points_adding(p, facets, points, sight, edges, &mut 0.0)
}

/// [`insert_points`], adding to `volume` the pyramid each point adds over each facet it sees (the
/// hull grows by exactly these).
fn insert_points_adding(
    p: &[Vec3],
    facets: &mut Vec<Facet>,
    points: impl Iterator<Item = usize>,
    sight: Sight,
    edges: &mut Edges,
    volume: &mut f64,
) -> bool {
    for q in points {
        let pq = &p[q];
        let q1 = l1(pq);
        let Some(start) = facets.iter().position(|f| f.seen_from(p, pq, q1, sight)) else {
            continue;
        };
        // the seen facets move to the end (those before `start` are unseen), keeping their edges
        let seen = &mut edges.seen;
        seen.clear();
        let mut kept = start;
        for r in start..facets.len() {
            let f = facets[r];
            if r == start || f.seen_from(p, pq, q1, sight) {
                *volume += (f.normal.dot(pq) - f.offset) / 6.0;
                let [a, b, c] = f.v.map(u64::from);
                seen.extend([a << 32 | b, b << 32 | c, c << 32 | a]);
            } else {
                facets[r] = facets[kept];
                facets[kept] = f;
                kept += 1;
            }
        }
        // the horizon: edges of seen facets whose reverse belongs to no seen facet, fanned to q
        edges.find_horizon(p.len());
        if !is_one_cycle(&edges.horizon, p.len()) {
            debug_assert!(sight == Sight::Sure, "the seen facets of an exact hull form a disk");
            return false;
        }
        facets.truncate(kept);
        facets.extend(
            edges
                .horizon
                .iter()
                .map(|&e| Facet::of(p, [(e >> 32) as u32, e as u32, q as u32])),
        );
    }
    true
}

/// The hull of some faces' vertices, kept so that its hulls with one more face each cost only that
/// face's insertion: how [`faces_hull`] builds every set's hull, and [`TripleHulls`] the many sets
/// that share three faces.
#[derive(Default)]
pub(crate) struct GrowingHull {
    points: Vec<Vec3>,
    facets: Vec<Facet>,
    inside: Vec3,
}

/// Reused buffers of [`GrowingHull::with`] and [`faces_hull`].
#[derive(Default)]
pub(crate) struct GrowScratch {
    points: Vec<Vec3>,
    facets: Vec<Facet>,
    edges: Edges,
}

impl GrowScratch {
    /// [`GrowingHull::rebuild`] of the first three faces, then [`GrowingHull::with`] the fourth, in these
    /// buffers: the same arithmetic (so the same values), without the two copies.
    fn grown(&mut self, faces: [&[Vec3]; 4]) -> Option<(f64, Vec3)> {
        let GrowScratch { points, facets, edges } = self;
        points.clear();
        points.extend(faces[..3].iter().flat_map(|f| f.iter().copied()));
        let (first, inside) = first_tetrahedron(points)?;
        hull_into(points, first, &inside, facets, edges);
        let added = points.len()..points.len() + faces[3].len();
        points.extend_from_slice(faces[3]);
        insert_points(points, facets, added, Sight::Sure, edges).then(|| volume_centroid(points, facets, &inside))
    }
}

impl GrowingHull {
    /// The hull of `faces`' vertices, in this hull's buffers (fresh ones cost a third of a small
    /// hull); `false` when they are flat (the hull is then not to be used).
    pub fn rebuild(&mut self, faces: &[&[Vec3]], scratch: &mut GrowScratch) -> bool {
        self.points.clear();
        self.points.extend(faces.iter().flat_map(|f| f.iter().copied()));
        let Some((first, inside)) = first_tetrahedron(&self.points) else {
            return false;
        };
        self.inside = inside;
        hull_into(&self.points, first, &inside, &mut self.facets, &mut scratch.edges);
        true
    }

    /// Volume and volume centroid of the hull of its points and `more`; `None` in the rare case that
    /// the fast insertion meets a horizon that is no single loop.
    pub fn with(&self, more: &[Vec3], scratch: &mut GrowScratch) -> Option<(f64, Vec3)> {
        self.grow_into(more, scratch, &mut 0.0)
            .then(|| volume_centroid(&scratch.points, &scratch.facets, &self.inside))
    }

    /// Its volume.
    pub fn volume(&self) -> f64 {
        volume_centroid(&self.points, &self.facets, &self.inside).0
    }

    /// The volume of the hull of its points and `more`, as its own volume `own` ([`Self::volume`])
    /// plus the pyramids the new points add (no pass over the final facets, no centroid): within
    /// rounding of [`Self::with`]'s, for bounds widened far beyond it. `None` as for [`Self::with`].
    pub fn volume_with(&self, own: f64, more: &[Vec3], scratch: &mut GrowScratch) -> Option<f64> {
        let mut volume = own;
        self.grow_into(more, scratch, &mut volume).then_some(volume)
    }

    /// Its hull grown by `more` into `scratch`'s points and facets, the pyramids added to `volume`;
    /// `false` as [`Self::with`] gives `None`.
    fn grow_into(&self, more: &[Vec3], scratch: &mut GrowScratch, volume: &mut f64) -> bool {
        let GrowScratch { points, facets, edges } = scratch;
        points.clear();
        points.extend_from_slice(&self.points);
        points.extend_from_slice(more);
        facets.clear();
        facets.extend_from_slice(&self.facets);
        let added = self.points.len()..points.len();
        insert_points_adding(points, facets, added, Sight::Sure, edges, volume)
    }
}

/// Whether directed edges (packed as `from << 32 | to`) between `points` points form one simple
/// closed cycle: each vertex starts one edge, and following them from the first edge visits all
/// before it closes.
pub(super) fn is_one_cycle(edges: &[u64], points: usize) -> bool {
    let Some(&start) = edges.first() else {
        return false;
    };
    let from = |e: u64| e >> 32;
    let to = |e: u64| e & 0xFFFF_FFFF;
    // each vertex's one outgoing edge, by table for small hulls, else by scanning
    let mut table = [u8::MAX; SMALL];
    if points <= SMALL {
        for &e in edges {
            let slot = &mut table[from(e) as usize];
            if *slot != u8::MAX {
                return false;
            }
            *slot = to(e) as u8;
        }
    }
    let next = |at: u64| -> Option<u64> {
        if points <= SMALL {
            let t = table[at as usize];
            (t != u8::MAX).then_some(u64::from(t))
        } else {
            let mut out = edges.iter().filter(|&&e| from(e) == at);
            match (out.next(), out.next()) {
                (Some(&e), None) => Some(to(e)),
                _ => None,
            }
        }
    };
    let mut at = to(start);
    for steps in 1..=edges.len() {
        if at == from(start) {
            return steps == edges.len();
        }
        match next(at) {
            Some(n) => at = n,
            None => return false,
        }
    }
    false
}
