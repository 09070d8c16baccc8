//! ε_L∞ from the structure of the Minkowski sum P = Σ_i P_i, P_i = conv(0, w_i1..w_im), instead of a hull
//! of its (m+1)^n candidate vertices (docs/method.md §3).
//!
//! The depth of the origin in P is min over unit u of the support function h(u) = Σ_i max(0, max_j u·w_ij),
//! and the minimum is taken at a facet normal. Every unit u gives an upper bound, so a candidate set that
//! contains every facet normal gives the depth exactly, whatever else it contains. A facet of P is a sum of
//! faces of the P_i with one outer normal u, and its 5-D direction space has a basis of edge directions of
//! those faces; grouped by finger, the basis vectors of one finger span one of that finger's *pieces*: an
//! edge direction, the plane of two of them, or the finger's whole 3-D span (each P_i is a pyramid in the
//! 3-D image of its force space). So the normals orthogonal to one piece per finger, of dimensions adding
//! up to 5, include every facet normal: 10 092 candidates for four fingers and m = 4, against a hull of 625
//! points.

/// A piece of one finger: an orthonormal basis of a subspace spanned by edge directions of its pyramid.
type Piece = Vec<[f64; 6]>;

fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Removes from `g` its components along the orthonormal `basis` (twice, so that the result stays
/// orthogonal to it in floating point) and normalises it; `None` when nothing is left.
fn orthonormal_residual(mut g: [f64; 6], basis: &[[f64; 6]]) -> Option<[f64; 6]> {
    for _ in 0..2 {
        for q in basis {
            let s = dot(&g, q);
            for (x, y) in g.iter_mut().zip(q) {
                *x -= s * y;
            }
        }
    }
    let n = dot(&g, &g).sqrt();
    (n > 0.0).then(|| g.map(|x| x / n))
}

/// Orthonormal basis of the span of `gens` (assumed independent; `None` if rounding says otherwise).
fn orthonormal(gens: &[[f64; 6]]) -> Option<Piece> {
    let mut basis = Vec::with_capacity(gens.len());
    for g in gens {
        basis.push(orthonormal_residual(*g, &basis)?);
    }
    Some(basis)
}

fn minus(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// The pieces of the pyramid conv(0, w_1..w_m) whose base w_1..w_m is a regular m-gon in cyclic order
/// (`primitive_wrenches`), by dimension: lines of the distinct edge directions, planes of pairs of them
/// (each distinct plane once), and the 3-D span.
fn pieces(w: &[[f64; 6]]) -> [Vec<Piece>; 4] {
    let m = w.len();
    // Opposite base edges of an even m-gon are parallel: one direction for both.
    let base_dirs = if m.is_multiple_of(2) { m / 2 } else { m };
    let base: Vec<[f64; 6]> = (0..base_dirs).map(|k| minus(&w[(k + 1) % m], &w[k])).collect();
    // Base edge k (and its parallel twin) joins these base vertices; an apex edge to one of them spans
    // the same plane as the triangle of that edge, already listed as a pair of apex edges.
    let ends = |k: usize| {
        let mut e = vec![k, (k + 1) % m];
        if m.is_multiple_of(2) {
            e.extend([(k + m / 2) % m, (k + m / 2 + 1) % m]);
        }
        e
    };
    let mut lines = Vec::new();
    lines.extend(w.iter().chain(&base).filter_map(|g| orthonormal(&[*g])));
    let mut planes = Vec::new();
    for a in 0..m {
        for b in a + 1..m {
            planes.extend(orthonormal(&[w[a], w[b]]));
        }
    }
    if base.len() >= 2 {
        planes.extend(orthonormal(&[base[0], base[1]]));
    }
    for (k, b) in base.iter().enumerate() {
        let ends = ends(k);
        for (j, a) in w.iter().enumerate() {
            if !ends.contains(&j) {
                planes.extend(orthonormal(&[*a, *b]));
            }
        }
    }
    let mut by_dim = [vec![Vec::new()], lines, planes, Vec::new()];
    // The whole span (3-D for m ≥ 3: the base vertices lie on a circle around the normal force).
    if let Some(space) = orthonormal(&w[..m.min(3)]) {
        by_dim[space.len()].push(space);
    }
    by_dim
}

/// The wrenches and the workspace the candidate search shares.
struct Wrenches<'a> {
    /// Contact-major, `m` per contact.
    w: &'a [[f64; 6]],
    m: usize,
    /// The wrenches' coordinates in the last finger's complement, rewritten by each call.
    coords: Vec<[f64; 4]>,
}

/// Lowers `best` to the smallest h(u) over the candidate normals: one piece per finger from
/// `fingers[i..]`, adding `5 − basis.len()` dimensions to the orthonormal `basis`, u the unit vector
/// orthogonal to all five.
fn search(fingers: &[[Vec<Piece>; 4]], i: usize, basis: &mut Vec<[f64; 6]>, w: &mut Wrenches, best: &mut f64) {
    let need = 5 - basis.len();
    if 3 * (fingers.len() - i) < need {
        return;
    }
    if i + 1 == fingers.len() {
        return last_finger(&fingers[i][need], basis, w, best);
    }
    let depth = basis.len();
    for by_dim in fingers[i].iter().take(need + 1) {
        'pieces: for piece in by_dim {
            basis.truncate(depth);
            for q in piece {
                match orthonormal_residual(*q, basis) {
                    Some(r) => basis.push(r),
                    None => continue 'pieces,
                }
            }
            search(fingers, i + 1, basis, w, best);
        }
    }
    basis.truncate(depth);
}

/// The last finger's candidates, in coordinates of the orthogonal complement C of `basis` (dimension
/// d = 6 − basis.len() ≤ 4): the normal orthogonal to a piece of dimension d − 1 is Cᵀv with v the null
/// vector of the piece's coordinates, and h(Cᵀv) comes from the wrenches' coordinates, computed once.
/// Lowers `best` to the smallest of them.
fn last_finger(pieces: &[Piece], basis: &[[f64; 6]], w: &mut Wrenches, best: &mut f64) {
    let k = basis.len();
    let d = 6 - k;
    let mut all = [[0.0; 6]; 6];
    all[..k].copy_from_slice(basis);
    // Each complement vector from the coordinate axis the vectors so far cover least (its residual has
    // squared norm ≥ 1/6, so the complement is well conditioned).
    let mut cover: [f64; 6] = std::array::from_fn(|j| basis.iter().map(|q| q[j] * q[j]).sum());
    for t in k..6 {
        let j = (0..6).min_by(|&a, &b| cover[a].total_cmp(&cover[b])).unwrap_or(0);
        let mut e = [0.0; 6];
        e[j] = 1.0;
        let Some(c) = orthonormal_residual(e, &all[..t]) else {
            return;
        };
        for (x, y) in cover.iter_mut().zip(&c) {
            *x += y * y;
        }
        all[t] = c;
    }
    let comp = &all[k..];
    let coords = |g: &[f64; 6]| -> [f64; 4] {
        let mut a = [0.0; 4];
        for (x, c) in a.iter_mut().zip(comp) {
            *x = dot(c, g);
        }
        a
    };
    let b = &mut w.coords;
    b.clear();
    b.extend(w.w.iter().map(coords));
    for piece in pieces {
        let mut a = [[0.0; 4]; 3];
        for (r, q) in a.iter_mut().zip(piece) {
            *r = coords(q);
        }
        if let Some(v) = null_vector(&a, d) {
            *best = best.min(support_both_ways(b, w.m, &v, *best));
        }
    }
}

/// The unit vector of R^d orthogonal to the d − 1 rows of `a` (d ≤ 4), by cofactors; `None` when the
/// rows are dependent.
fn null_vector(a: &[[f64; 4]], d: usize) -> Option<[f64; 4]> {
    let det3 = |c: [usize; 3]| {
        a[0][c[0]] * (a[1][c[1]] * a[2][c[2]] - a[1][c[2]] * a[2][c[1]])
            - a[0][c[1]] * (a[1][c[0]] * a[2][c[2]] - a[1][c[2]] * a[2][c[0]])
            + a[0][c[2]] * (a[1][c[0]] * a[2][c[1]] - a[1][c[1]] * a[2][c[0]])
    };
    let v = match d {
        1 => [1.0, 0.0, 0.0, 0.0],
        2 => [a[0][1], -a[0][0], 0.0, 0.0],
        3 => [
            a[0][1] * a[1][2] - a[0][2] * a[1][1],
            a[0][2] * a[1][0] - a[0][0] * a[1][2],
            a[0][0] * a[1][1] - a[0][1] * a[1][0],
            0.0,
        ],
        _ => [det3([1, 2, 3]), -det3([0, 2, 3]), det3([0, 1, 3]), -det3([0, 1, 2])],
    };
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    (n > 0.0 && n.is_finite()).then(|| v.map(|x| x / n))
}

/// min(h(u), h(−u)) for the unit u whose coordinates are `v`, from the wrenches' coordinates `b`
/// (contact-major, `m` per contact); or, as soon as both partial sums exceed `above` (every term is ≥ 0,
/// so the sums only grow), some value above it.
fn support_both_ways(b: &[[f64; 4]], m: usize, v: &[f64; 4], above: f64) -> f64 {
    let (mut up, mut down) = (0.0, 0.0);
    for contact in b.chunks(m) {
        let (mut hi, mut lo) = (0.0f64, 0.0f64);
        for bk in contact {
            let d = v[0] * bk[0] + v[1] * bk[1] + v[2] * bk[2] + v[3] * bk[3];
            // comparisons rather than f64::max/min (one instruction each instead of NaN handling):
            // the same values, as hi and lo are never NaN and a NaN d leaves both unchanged either way
            hi = if d > hi { d } else { hi };
            lo = if d < lo { d } else { lo };
        }
        up += hi;
        down -= lo;
        if up > above && down > above {
            return f64::INFINITY;
        }
    }
    f64::min(up, down)
}

/// Depth of the origin in Σ_i conv(0, w_i1..w_im) for `w` contact-major (`m` per contact), clamped at 0;
/// the caller has checked that the sum spans 6-D.
pub(super) fn minkowski_depth(w: &[[f64; 6]], m: usize) -> f64 {
    let fingers: Vec<[Vec<Piece>; 4]> = w.chunks(m).map(pieces).collect();
    let mut wrenches = Wrenches {
        w,
        m,
        coords: Vec::with_capacity(w.len()),
    };
    let mut best = f64::INFINITY;
    search(&fingers, 0, &mut Vec::with_capacity(5), &mut wrenches, &mut best);
    best.max(0.0)
}
