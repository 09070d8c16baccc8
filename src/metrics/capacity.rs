//! The fixed-squeeze capacity of a grasp: how large a pure force (or pure torque) a force-controlled hand
//! resists in every direction while each finger keeps its planned normal force and only its friction
//! force adapts.
//!
//! With m-sided pyramids the friction forces of contact i range over a regular m-gon, for even m the sum
//! of m/2 centred segments (its half edges), so the applied wrenches form the 6-D zonotope
//! W = c0 + Σ_j [−g_j, g_j], c0 the wrench of the normal forces. Its facet normals are the normals of the
//! hyperplanes spanned by 5 independent generators, its support h(u) = u·c0 + Σ_j |u·g_j|; a pure-force
//! slice {f : (f, 0) ∈ W} is cut out by u_f·f ≤ h(u), so its depth about the origin is the least
//! h(u)/|u_f|. Every unit u gives a valid constraint, so a normal computed inaccurately can only lose
//! tightness, never cut into W.

use super::{wrench, GraspMetric, MetricInput};
use crate::core::tolerance::{CAPACITY_FLAT_ZERO as FLAT_ZERO, CAPACITY_ROUNDING_ZERO as ROUNDING_ZERO};
use crate::core::WrenchFrame;
use crate::geom::Vec3;
use nalgebra::{Dyn, OMatrix, U6};

/// One finger of a force-controlled hand: where it pushes, how hard, and its cone's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SqueezedContact {
    /// The contact position, in object coordinates.
    pub point: Vec3,
    /// Inward unit normal of the surface at `point`.
    pub normal: Vec3,
    /// Unit tangent t1 ⟂ `normal`: the pyramid's first edge points along it, t2 = normal × t1.
    pub tangent: Vec3,
    /// The normal force N_i > 0 the hand holds.
    pub normal_force: f64,
}

/// The fixed-squeeze capacity (fractions of the total squeeze Σ N_i).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capacity {
    /// The largest pure force resisted in every direction, / Σ N_i.
    pub force: f64,
    /// The largest pure torque (scaled by the frame's torque scale) resisted in every direction, / Σ N_i.
    pub torque: f64,
}

/// The fixed-squeeze capacity with m-sided pyramids (m even, ≥ 4): 0 for a slice whose depth is not
/// positive (the normal forces cannot be balanced, or the slice is flat). `contacts` must not be empty.
pub fn fixed_squeeze_capacity(contacts: &[SqueezedContact], mu: f64, m: usize, frame: &WrenchFrame) -> Capacity {
    let squeeze: f64 = contacts.iter().map(|c| c.normal_force).sum();
    let [force, torque] = weakest(contacts, mu, m, frame);
    Capacity {
        force: force.depth / squeeze,
        torque: torque.depth / squeeze,
    }
}

/// Depth of one slice of W about the origin and, for the tests' brute force, the unit direction of the
/// external load (force, or scaled torque) resisted least (zero where the depth is).
#[derive(Clone, Copy, Debug)]
struct Weakest {
    depth: f64,
    #[cfg(test)]
    direction: Vec3,
}

impl Weakest {
    /// `depth` with no direction.
    const fn undirected(depth: f64) -> Weakest {
        Weakest {
            depth,
            #[cfg(test)]
            direction: Vec3::new(0.0, 0.0, 0.0),
        }
    }
}

const NONE: Weakest = Weakest::undirected(0.0);

/// The pure-force and pure-torque slices' [`Weakest`].
fn weakest(contacts: &[SqueezedContact], mu: f64, m: usize, frame: &WrenchFrame) -> [Weakest; 2] {
    assert!(
        m >= 4 && m.is_multiple_of(2),
        "a pyramid is a sum of segments only for even m ≥ 4"
    );
    let half = m / 2;
    let mut c0 = [0.0; 6];
    let mut scale = 0.0;
    let mut gens = Vec::with_capacity(contacts.len() * half);
    for c in contacts {
        let w = wrench(&c.point, &(c.normal_force * c.normal), frame);
        add(&mut c0, &w);
        scale += norm(&w);
        let t2 = c.normal.cross(&c.tangent);
        let side = mu * c.normal_force * (std::f64::consts::PI / m as f64).sin();
        for k in 0..half {
            // half the edge from vertex k to k + 1, whose direction is at θ_k + π/m + π/2
            let phi = std::f64::consts::PI * (2 * k + 1) as f64 / m as f64;
            let g = wrench(&c.point, &(side * (phi.cos() * t2 - phi.sin() * c.tangent)), frame);
            scale += norm(&g);
            gens.push(g);
        }
    }
    // W's span V: the generators' left singular vectors above the flatness zero
    let a = OMatrix::<f64, U6, Dyn>::from_fn(gens.len(), |r, j| gens[j][r]);
    let svd = a.svd(true, false);
    let u = svd.u.expect("left singular vectors were asked for");
    let top = svd.singular_values.max();
    let mut span = Complement {
        basis: [[0.0; 6]; 6],
        len: 0,
    };
    for (j, &s) in svd.singular_values.iter().enumerate() {
        if s > FLAT_ZERO * top {
            span.basis[span.len] = std::array::from_fn(|r| u[(r, j)]);
            span.len += 1;
        }
    }
    // 0 ∈ W needs −c0 ∈ span; a slice outside the span is flat
    if norm(&span.outside(&c0)) > FLAT_ZERO * scale {
        return [NONE; 2];
    }
    let in_span: [bool; 2] = std::array::from_fn(|part| {
        (3 * part..3 * part + 3)
            .all(|axis| norm(&span.outside(&std::array::from_fn(|r| f64::from(r == axis)))) <= FLAT_ZERO)
    });
    if !in_span.contains(&true) {
        return [NONE; 2];
    }
    let norms: Vec<f64> = gens.iter().map(norm).collect();
    let mut facets = Facets {
        gens: &gens,
        norms: &norms,
        half,
        c0,
        outside_below: -ROUNDING_ZERO * scale,
        outside: false,
        best: [Weakest::undirected(f64::INFINITY); 2],
    };
    facets.descend(0, &span, span.len - 1);
    if facets.outside {
        return [NONE; 2];
    }
    std::array::from_fn(|part| {
        let b = facets.best[part];
        if in_span[part] && b.depth > 0.0 {
            b
        } else {
            NONE
        }
    })
}

/// An orthonormal basis of the part of W's span orthogonal to the generators chosen so far.
#[derive(Clone, Copy)]
struct Complement {
    basis: [[f64; 6]; 6],
    len: usize,
}

impl Complement {
    /// `x` less its projection on the span of the basis.
    fn outside(&self, x: &[f64; 6]) -> [f64; 6] {
        let mut r = *x;
        for b in &self.basis[..self.len] {
            let c = dot(b, x);
            (0..6).for_each(|i| r[i] -= c * b[i]);
        }
        r
    }

    /// The complement once `g` (of length `g_norm`) is chosen too, by a Householder reflection of the
    /// basis; `None` when `g` adds no dimension.
    fn without(&self, g: &[f64; 6], g_norm: f64) -> Option<Complement> {
        let n = self.len;
        let mut v = [0.0; 6];
        for (vj, b) in v.iter_mut().zip(&self.basis[..n]) {
            *vj = dot(b, g);
        }
        let alpha = v[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
        if alpha <= ROUNDING_ZERO * g_norm {
            return None;
        }
        // H = I − β v vᵀ maps the coordinates of g to a multiple of e_0, so its columns 1.. span g's
        // orthogonal complement; β = 2/(v·v) = 1/(α |v_0|), and |v_0| ≥ α > 0
        v[0] += alpha.copysign(v[0]);
        let beta = 1.0 / (alpha * v[0].abs());
        let mut w = [0.0; 6];
        for (vj, b) in v.iter().zip(&self.basis[..n]) {
            (0..6).for_each(|i| w[i] += vj * b[i]);
        }
        let mut out = Complement {
            basis: [[0.0; 6]; 6],
            len: n - 1,
        };
        for j in 1..n {
            let f = beta * v[j];
            out.basis[j - 1] = std::array::from_fn(|i| self.basis[j][i] - f * w[i]);
        }
        Some(out)
    }
}

/// The facet enumeration: generators contact-major, `half` per contact, all in that contact's plane of
/// friction wrenches. A hyperplane takes at most two from a contact, and any two span that plane, so per
/// contact only none, one, or the best-conditioned pair (0 and half/2) is tried: every hyperplane spanned
/// by independent generators, with 304 leaves for four contacts and m = 8 instead of 4 368 subsets.
struct Facets<'a> {
    gens: &'a [[f64; 6]],
    norms: &'a [f64],
    half: usize,
    c0: [f64; 6],
    outside_below: f64,
    outside: bool,
    best: [Weakest; 2],
}

impl Facets<'_> {
    /// Chooses `picks` more generators from contacts `contact..`, orthogonal complement `free` so far.
    fn descend(&mut self, contact: usize, free: &Complement, picks: usize) {
        if self.outside {
            return;
        }
        if picks == 0 {
            self.facet(&free.basis[0]);
            return;
        }
        if 2 * (self.gens.len() / self.half - contact) < picks {
            return;
        }
        self.descend(contact + 1, free, picks);
        let first = contact * self.half;
        let pair = first + self.half / 2;
        for k in first..first + self.half {
            let Some(one) = free.without(&self.gens[k], self.norms[k]) else {
                continue;
            };
            self.descend(contact + 1, &one, picks - 1);
            if k == first && picks >= 2 {
                if let Some(two) = one.without(&self.gens[pair], self.norms[pair]) {
                    self.descend(contact + 1, &two, picks - 2);
                }
            }
        }
    }

    /// Both facets with unit normal ±u: the origin's side of them, and their bounds on the two slices.
    fn facet(&mut self, u: &[f64; 6]) {
        let spread: f64 = self.gens.iter().map(|g| dot(u, g).abs()).sum();
        let q = dot(u, &self.c0);
        // the smaller of h(u) = q + spread and h(−u) = spread − q, attained on the side −sign(q)
        let h = spread - q.abs();
        if h < self.outside_below {
            self.outside = true;
            return;
        }
        for (part, best) in self.best.iter_mut().enumerate() {
            let a = Vec3::new(u[3 * part], u[3 * part + 1], u[3 * part + 2]);
            let len = a.norm();
            if len > FLAT_ZERO && h / len < best.depth {
                *best = Weakest {
                    depth: h / len,
                    // the load presses W's point −load onto the facet on side −sign(q): along sign(q) a
                    #[cfg(test)]
                    direction: a * (q.signum() / len),
                };
            }
        }
    }
}

fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64; 6]) -> f64 {
    dot(a, a).sqrt()
}

fn add(a: &mut [f64; 6], b: &[f64; 6]) {
    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
}

/// Sides of the pyramids the reported capacity uses: inscribed in the Coulomb cone, so a load they
/// resist the cone resists too, and within cos(π/8) ≈ 0.92 of its radius.
pub const CAPACITY_SIDES: usize = 8;

/// The capacity of a grasp with planned forces, each finger holding its planned normal force; `None`
/// without planned forces, or where one pulls (no normal force to hold) or none pushes.
pub fn planned_capacity(g: &MetricInput) -> Option<Capacity> {
    let forces = g.forces?;
    let contacts: Vec<SqueezedContact> = g
        .contacts
        .iter()
        .zip(forces)
        .map(|(c, f)| SqueezedContact {
            point: c.point,
            normal: c.normal,
            tangent: c.tangent,
            normal_force: f.dot(&c.normal),
        })
        .collect();
    if contacts.is_empty()
        || contacts.iter().any(|c| !(c.normal_force >= 0.0))
        || contacts.iter().all(|c| c.normal_force == 0.0)
    {
        return None;
    }
    Some(fixed_squeeze_capacity(&contacts, g.mu, CAPACITY_SIDES, g.frame))
}

/// [`Capacity::force`] of the planned forces ([`planned_capacity`]).
pub struct CapacityForce;

impl GraspMetric for CapacityForce {
    type Value = Option<f64>;
    fn compute(&self, g: &MetricInput) -> Option<f64> {
        planned_capacity(g).map(|c| c.force)
    }
}

/// [`Capacity::torque`] of the planned forces ([`planned_capacity`]).
pub struct CapacityTorque;

impl GraspMetric for CapacityTorque {
    type Value = Option<f64>;
    fn compute(&self, g: &MetricInput) -> Option<f64> {
        planned_capacity(g).map(|c| c.torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::tangent_basis;
    use crate::lp::{LpStatus, Simplex};
    use std::f64::consts::PI;

    /// splitmix64: reproducible grasps without a dependency.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    fn frame(center_of_mass: Vec3, torque_scale: f64) -> WrenchFrame {
        WrenchFrame {
            center_of_mass,
            torque_scale,
        }
    }

    /// A contact whose cone frame is `tangent_basis(normal)` turned by `turn` about the normal.
    fn contact(point: Vec3, normal: Vec3, turn: f64, normal_force: f64) -> SqueezedContact {
        let (t1, t2) = tangent_basis(&normal);
        SqueezedContact {
            point,
            normal,
            tangent: turn.cos() * t1 + turn.sin() * t2,
            normal_force,
        }
    }

    const ZERO: Capacity = Capacity {
        force: 0.0,
        torque: 0.0,
    };

    const HALF: [f64; 3] = [1.0, 0.8, 0.6];

    fn box_point(rng: &mut Rng) -> Vec3 {
        Vec3::from_fn(|i, _| rng.range(-0.9, 0.9) * HALF[i])
    }

    /// `p` moved onto the box's face `sign` · `axis` (within 0.9 of its edges), a random cone frame.
    fn on_face(rng: &mut Rng, p: Vec3, axis: usize, sign: f64, normal_force: f64) -> SqueezedContact {
        let mut q = Vec3::from_fn(|i, _| p[i].clamp(-0.9 * HALF[i], 0.9 * HALF[i]));
        q[axis] = sign * HALF[axis];
        let n = Vec3::from_fn(|i, _| if i == axis { -sign } else { 0.0 });
        contact(q, n, rng.range(0.0, 2.0 * PI), normal_force)
    }

    /// Four contacts on the box [±1] × [±0.8] × [±0.6]: on random faces with random squeezes, or
    /// (`opposed`) in two pairs on opposite faces, each with nearly facing points and nearly equal
    /// squeezes, which friction can often balance.
    fn random_grasp(rng: &mut Rng, opposed: bool) -> Vec<SqueezedContact> {
        if !opposed {
            return (0..4)
                .map(|_| {
                    let face = (rng.next() * 6.0) as usize;
                    let p = box_point(rng);
                    let force = rng.range(0.5, 1.5);
                    on_face(rng, p, face % 3, if face < 3 { 1.0 } else { -1.0 }, force)
                })
                .collect();
        }
        let skip = (rng.next() * 3.0) as usize;
        let mut out = Vec::new();
        for pair in 0..2 {
            let (p, squeeze) = (box_point(rng), rng.range(0.5, 1.5));
            for sign in [1.0, -1.0] {
                let q = p + Vec3::from_fn(|i, _| rng.range(-0.2, 0.2) * HALF[i]);
                let force = squeeze * rng.range(0.9, 1.1);
                out.push(on_face(rng, q, (skip + 1 + pair) % 3, sign, force));
            }
        }
        out
    }

    /// The LP over the pyramid's vertex weights, independent of the zonotope: the rows say
    /// Σ_ik β_ik w(p_i, μN_i v_ik) + s·load = −c0 and Σ_k β_ik = 1, the last column is s.
    fn vertex_lp(
        contacts: &[SqueezedContact],
        mu: f64,
        m: usize,
        frame: &WrenchFrame,
        load: [f64; 6],
    ) -> (Vec<f64>, Vec<f64>) {
        let (rows, cols) = (6 + contacts.len(), contacts.len() * m + 1);
        let (mut a, mut b) = (vec![0.0; rows * cols], vec![0.0; rows]);
        for (i, c) in contacts.iter().enumerate() {
            let w0 = wrench(&c.point, &(c.normal_force * c.normal), frame);
            (0..6).for_each(|r| b[r] -= w0[r]);
            let t2 = c.normal.cross(&c.tangent);
            for k in 0..m {
                let th = 2.0 * PI * k as f64 / m as f64;
                let w = wrench(
                    &c.point,
                    &(mu * c.normal_force * (th.cos() * c.tangent + th.sin() * t2)),
                    frame,
                );
                (0..6).for_each(|r| a[r * cols + i * m + k] = w[r]);
                a[(6 + i) * cols + i * m + k] = 1.0;
            }
            b[6 + i] = 1.0;
        }
        (0..6).for_each(|r| a[r * cols + cols - 1] = load[r]);
        (a, b)
    }

    /// ρ = max{s : −s·load ∈ W} by the LP; `None` when no s ≥ 0 is feasible.
    fn reach(contacts: &[SqueezedContact], mu: f64, m: usize, frame: &WrenchFrame, load: [f64; 6]) -> Option<f64> {
        let (a, b) = vertex_lp(contacts, mu, m, frame, load);
        let (rows, cols) = (b.len(), a.len() / b.len());
        let mut cost = vec![0.0; cols];
        cost[cols - 1] = -1.0;
        let mut lp = Simplex::new();
        match lp.solve(&a, &b, Some(&cost), rows, cols, 1e-10) {
            LpStatus::Optimal => {
                let mut x = vec![0.0; cols];
                assert!(lp.refined_solution_with(|i, j| a[i * cols + j], &b, &mut x));
                Some(x[cols - 1])
            }
            LpStatus::Infeasible => None,
            other => panic!("the vertex LP: {other:?}"),
        }
    }

    /// Whether the normal forces can be balanced (0 ∈ W), by the LP.
    fn balances(contacts: &[SqueezedContact], mu: f64, m: usize, frame: &WrenchFrame) -> bool {
        let (a, b) = vertex_lp(contacts, mu, m, frame, [0.0; 6]);
        let (rows, cols) = (b.len(), a.len() / b.len());
        Simplex::new().solve(&a, &b, None, rows, cols, 1e-10) == LpStatus::Optimal
    }

    fn load(part: usize, d: &Vec3) -> [f64; 6] {
        std::array::from_fn(|r| if r / 3 == part { d[r % 3] } else { 0.0 })
    }

    fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
        let golden = PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - (2 * i + 1) as f64 / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f64;
                Vec3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect()
    }

    /// Checks both slices against the LP; returns how many had a positive depth.
    fn check_by_brute_force(contacts: &[SqueezedContact], mu: f64, m: usize, frame: &WrenchFrame) -> usize {
        let dirs = fibonacci_sphere(2000);
        let squeeze: f64 = contacts.iter().map(|c| c.normal_force).sum();
        let cap = fixed_squeeze_capacity(contacts, mu, m, frame);
        let mut positive = 0;
        for (part, w) in weakest(contacts, mu, m, frame).iter().enumerate() {
            assert_eq!(w.depth / squeeze, [cap.force, cap.torque][part]);
            let least = dirs
                .iter()
                .map(|d| reach(contacts, mu, m, frame, load(part, d)).unwrap_or(f64::NEG_INFINITY))
                .fold(f64::INFINITY, f64::min);
            if w.depth > 0.0 {
                positive += 1;
                assert!(
                    least >= w.depth - 1e-9,
                    "part {part}: LP {least} below the depth {}",
                    w.depth
                );
                assert!(
                    least <= 1.03 * w.depth,
                    "part {part}: LP {least} far above the depth {}",
                    w.depth
                );
                let at = reach(contacts, mu, m, frame, load(part, &w.direction)).expect("the origin is in W");
                assert!(
                    (at - w.depth).abs() <= 1e-7 * w.depth,
                    "part {part}: LP {at} at the weakest, depth {}",
                    w.depth
                );
            } else {
                // either the normal forces cannot be balanced or some direction is not resisted at all
                assert!(
                    !balances(contacts, mu, m, frame) || least <= 1e-9,
                    "part {part}: LP {least}"
                );
            }
        }
        positive
    }

    #[test]
    fn random_grasps_match_the_vertex_lp() {
        let mut rng = Rng(7);
        let (mut positive, mut zero) = (0, 0);
        for trial in 0..24 {
            let g = random_grasp(&mut rng, trial % 3 != 0);
            let f = frame(
                Vec3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)),
                1.3,
            );
            let m = if trial % 2 == 0 { 4 } else { 8 };
            let p = check_by_brute_force(&g, 0.7, m, &f);
            positive += p;
            zero += 2 - p;
        }
        assert!(
            positive >= 16 && zero >= 4,
            "too few cases: {positive} positive, {zero} zero slices"
        );
    }

    /// The cube [±1]³ held at the centres of its ±x and ±y faces with equal squeezes, the ±y contacts'
    /// pyramids turned by π/m. By the contacts' mirror symmetry the friction forces of each opposite pair
    /// can be taken equal (pure force) or opposite (pure torque), so the force slice is
    /// {|f_x| ≤ 2a', |f_y| ≤ 2μ, |f_z| ≤ 2b(|f_y|/2) + 2b'(|f_x|/2)}, a' = μ cos(π/m) the ±y polygons'
    /// half width along x, b, b' the polygons' upper boundaries; its top lies at least 2√2 a' away, so the
    /// depth is 2a' (the torque slice likewise, with the ±y polygons' half height a' along z), over Σ N = 4.
    #[test]
    fn cube_held_at_four_side_centres() {
        for m in [4, 8] {
            for mu in [0.3, 0.9] {
                let turn = PI / m as f64;
                let g = [
                    SqueezedContact {
                        point: Vec3::x(),
                        normal: -Vec3::x(),
                        tangent: Vec3::y(),
                        normal_force: 2.5,
                    },
                    SqueezedContact {
                        point: -Vec3::x(),
                        normal: Vec3::x(),
                        tangent: Vec3::y(),
                        normal_force: 2.5,
                    },
                    SqueezedContact {
                        point: Vec3::y(),
                        normal: -Vec3::y(),
                        tangent: Vec3::new(turn.cos(), 0.0, turn.sin()),
                        normal_force: 2.5,
                    },
                    SqueezedContact {
                        point: -Vec3::y(),
                        normal: Vec3::y(),
                        tangent: Vec3::new(turn.cos(), 0.0, turn.sin()),
                        normal_force: 2.5,
                    },
                ];
                let cap = fixed_squeeze_capacity(&g, mu, m, &frame(Vec3::zeros(), 2.0));
                let want = mu * turn.cos() / 2.0;
                assert!(
                    (cap.force - want).abs() <= 1e-12 * want,
                    "m = {m}, μ = {mu}: {cap:?} vs {want}"
                );
                assert!(
                    (cap.torque - want / 2.0).abs() <= 1e-12 * want,
                    "m = {m}, μ = {mu}: {cap:?} vs {want}/2"
                );
            }
        }
    }

    #[test]
    fn unbalanced_squeezes_give_zero() {
        let g: Vec<_> = [(0.2, 0.3), (-0.4, 0.1), (0.5, -0.5), (-0.1, -0.6)]
            .iter()
            .map(|&(y, z)| contact(Vec3::new(-1.0, y, z), Vec3::x(), 0.3, 1.0))
            .collect();
        let f = frame(Vec3::zeros(), 1.0);
        for m in [4, 8] {
            assert!(!balances(&g, 0.1, m, &f));
            assert_eq!(fixed_squeeze_capacity(&g, 0.1, m, &f), ZERO);
        }
        // forces that balance, torques that friction cannot: heavy squeezes at the centre of mass make
        // every facet of W with a force part far from the origin, only pure-torque facets separate it
        let c = Vec3::zeros();
        let g = [
            contact(Vec3::new(1.0, 0.5, 0.0), -Vec3::x(), 0.0, 1.0),
            contact(c, Vec3::x(), 0.3, 11.0),
            contact(c, -Vec3::x(), 0.5, 10.0),
            contact(c, Vec3::y(), 0.7, 10.0),
            contact(c, -Vec3::y(), 0.9, 10.0),
        ];
        assert!(!balances(&g, 0.2, 4, &f));
        assert_eq!(fixed_squeeze_capacity(&g, 0.2, 4, &f), ZERO);
        // a torque no finger can change: the first finger's lever lies in its own tangent plane, so its
        // friction turns about its normal only, and the others push at the centre of mass; W is flat
        // and c0 is off its span
        let g = [
            contact(Vec3::y(), Vec3::x(), 0.0, 1.0),
            contact(c, -Vec3::x(), 0.3, 1.0),
            contact(c, Vec3::y(), 0.5, 1.0),
            contact(c, -Vec3::y(), 0.7, 1.0),
        ];
        assert!(!balances(&g, 0.5, 4, &f));
        assert_eq!(fixed_squeeze_capacity(&g, 0.5, 4, &f), ZERO);
    }

    #[test]
    fn rigid_motions_and_scaling_change_nothing() {
        let mut rng = Rng(11);
        let mut checked = 0;
        while checked < 5 {
            let g = random_grasp(&mut rng, true);
            let f = frame(Vec3::new(0.1, -0.05, 0.15), 1.3);
            for m in [4, 8] {
                let cap = fixed_squeeze_capacity(&g, 0.8, m, &f);
                if cap.force == 0.0 || cap.torque == 0.0 {
                    continue;
                }
                checked += 1;
                let axis = nalgebra::Unit::new_normalize(Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.5));
                let rot = nalgebra::Rotation3::from_axis_angle(&axis, rng.range(0.0, 2.0 * PI));
                let (shift, scale) = (Vec3::new(3.0, -7.0, 2.0), 2.7);
                let moved: Vec<_> = g
                    .iter()
                    .map(|c| SqueezedContact {
                        point: scale * (rot * c.point) + shift,
                        normal: rot * c.normal,
                        tangent: rot * c.tangent,
                        normal_force: c.normal_force,
                    })
                    .collect();
                let f2 = frame(scale * (rot * f.center_of_mass) + shift, scale * f.torque_scale);
                let cap2 = fixed_squeeze_capacity(&moved, 0.8, m, &f2);
                assert!(
                    (cap2.force - cap.force).abs() <= 1e-12 * cap.force,
                    "{cap:?} vs {cap2:?}"
                );
                assert!(
                    (cap2.torque - cap.torque).abs() <= 1e-12 * cap.torque,
                    "{cap:?} vs {cap2:?}"
                );
            }
        }
    }

    /// Exactly parallel force parts (opposite faces, parallel pyramids) and exactly parallel wrenches (two
    /// contacts on one face, apart along a pyramid edge: the turn π/4 of m = 4 puts an edge along z).
    #[test]
    fn parallel_generators_match_the_vertex_lp() {
        let f = frame(Vec3::new(0.05, 0.1, 0.0), 1.0);
        let g = [
            SqueezedContact {
                point: Vec3::new(1.0, 0.2, 0.3),
                normal: -Vec3::x(),
                tangent: Vec3::new(0.0, 1.0, 1.0).normalize(),
                normal_force: 0.6,
            },
            SqueezedContact {
                point: Vec3::new(1.0, 0.2, -0.4),
                normal: -Vec3::x(),
                tangent: Vec3::new(0.0, 1.0, 1.0).normalize(),
                normal_force: 0.6,
            },
            SqueezedContact {
                point: Vec3::new(-1.0, -0.1, 0.05),
                normal: Vec3::x(),
                tangent: Vec3::new(0.0, 1.0, 1.0).normalize(),
                normal_force: 1.2,
            },
            contact(Vec3::new(0.1, 1.0, 0.0), -Vec3::y(), 0.4, 0.7),
            contact(Vec3::new(-0.2, -1.0, 0.1), Vec3::y(), 1.1, 0.7),
        ];
        for m in [4, 8] {
            assert_eq!(check_by_brute_force(&g, 0.8, m, &f), 2, "m = {m}");
            assert_eq!(check_by_brute_force(&g[1..], 0.8, m, &f), 2, "m = {m}");
        }
    }

    /// Contacts all at the centre of mass: W is 3-D, inside the force space, and the torque slice is flat.
    #[test]
    fn flat_wrench_sets() {
        let f = frame(Vec3::new(0.3, 0.2, 0.1), 1.0);
        let at = f.center_of_mass;
        let n3 = -(Vec3::x() + Vec3::y()).normalize();
        let g = [
            contact(at, Vec3::x(), 0.2, 1.0),
            contact(at, Vec3::y(), 0.9, 1.0),
            contact(at, n3, 2.0, 2f64.sqrt()),
        ];
        for m in [4, 8] {
            assert_eq!(check_by_brute_force(&g, 0.5, m, &f), 1, "m = {m}");
            let cap = fixed_squeeze_capacity(&g, 0.5, m, &f);
            assert!(cap.force > 0.0 && cap.torque == 0.0, "{cap:?}");
        }
        // a pinch resists no force along its axis, nor a torque about it
        let pinch = [
            contact(Vec3::x(), -Vec3::x(), 0.0, 1.0),
            contact(-Vec3::x(), Vec3::x(), 0.7, 1.0),
        ];
        let cap = fixed_squeeze_capacity(&pinch, 0.5, 8, &frame(Vec3::zeros(), 1.0));
        assert_eq!(cap, ZERO);
        assert_eq!(check_by_brute_force(&pinch, 0.5, 8, &frame(Vec3::zeros(), 1.0)), 0);
    }

    #[test]
    fn more_friction_never_lowers_the_capacity() {
        let mut rng = Rng(3);
        let mut rose_from_zero = 0;
        for trial in 0..30 {
            let g = random_grasp(&mut rng, true);
            let f = frame(Vec3::new(0.0, 0.1, -0.1), 1.2);
            let m = if trial % 2 == 0 { 4 } else { 8 };
            let mut last = ZERO;
            for step in 1..=30 {
                let cap = fixed_squeeze_capacity(&g, 0.05 * step as f64, m, &f);
                assert!(
                    cap.force >= last.force * (1.0 - 1e-12),
                    "trial {trial}, step {step}: {last:?} → {cap:?}"
                );
                assert!(
                    cap.torque >= last.torque * (1.0 - 1e-12),
                    "trial {trial}, step {step}: {last:?} → {cap:?}"
                );
                if last.force == 0.0 && cap.force > 0.0 {
                    rose_from_zero += 1;
                }
                last = cap;
            }
        }
        assert!(rose_from_zero >= 3, "{rose_from_zero}");
    }
}
