//! The linearised step of the contact search. ε_L1 is the smallest distance from the origin to a facet
//! plane of conv(W); each tracked facet's plane, through the same six wrenches, moves smoothly with the
//! contacts, so near the current point ε ≈ min_k (d_k + g_k·δ) over the eight chart coordinates δ.
//! Maximising that model over a box (the trust region) and the faces is a small LP whose answer
//! follows a ridge of ε (several facets active at once) where axis and random moves zig-zag across it
//! with many small gains, one hull each.

use super::{Chart, Coords};
use crate::core::WrenchFrame;
use crate::lp::Dictionary;
use crate::metrics::FacetVertices;

/// Primitive wrenches per contact (the search optimises the 4-sided pyramid's ε).
const M: usize = 4;

/// A tracked facet's plane distance d and its gradient in the chart coordinates (contact i's two
/// coordinates at 2i, 2i + 1).
type Piece = (f64, [f64; 8]);

/// The distance from the origin to the plane through the wrenches `v` of `w` and its gradient. The
/// plane is y·w = 1 with P y = 1 (P's rows the six wrenches; the origin is inside, so the plane never
/// passes through it), d = 1/|y|; moving the vertices by dP moves y by −P⁻¹(dP y), so
/// ∂d = d³ λ·(dP y) with λ = P⁻ᵀ y. `dw[c][k]` is the derivative of wrench k along coordinate c.
/// `None` for a plane too thin to solve.
fn piece(w: &[[f64; 6]], dw: &[[[f64; 6]; 16]; 8], v: &FacetVertices) -> Option<Piece> {
    let inv = inverse(std::array::from_fn(|r| w[v[r]]))?;
    let y: [f64; 6] = std::array::from_fn(|r| inv[r].iter().sum());
    let norm = y.iter().map(|a| a * a).sum::<f64>().sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    let lambda: [f64; 6] = std::array::from_fn(|r| (0..6).map(|q| inv[q][r] * y[q]).sum());
    let d = 1.0 / norm;
    let mut g = [0.0; 8];
    for (c, gc) in g.iter_mut().enumerate() {
        // only the wrenches of contact c / 2 move along coordinate c
        *gc = d
            * d
            * d
            * v.iter()
                .zip(&lambda)
                .filter(|(&k, _)| k / M == c / 2)
                .map(|(&k, l)| l * (0..6).map(|q| dw[c][k][q] * y[q]).sum::<f64>())
                .sum::<f64>();
    }
    Some((d, g))
}

/// The inverse of a 6 × 6 matrix by Gauss–Jordan elimination with partial pivoting; `None` when a
/// pivot falls below 1e-12 of the largest entry.
fn inverse(mut a: [[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut inv = [[0.0; 6]; 6];
    for (k, row) in inv.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    for k in 0..6 {
        let p = (k..6).max_by(|&r, &s| a[r][k].abs().total_cmp(&a[s][k].abs()))?;
        if !(a[p][k].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(k, p);
        inv.swap(k, p);
        let f = 1.0 / a[k][k];
        for q in 0..6 {
            a[k][q] *= f;
            inv[k][q] *= f;
        }
        for r in 0..6 {
            if r != k && a[r][k] != 0.0 {
                let m = a[r][k];
                for q in 0..6 {
                    a[r][q] -= m * a[k][q];
                    inv[r][q] -= m * inv[k][q];
                }
            }
        }
    }
    Some(inv)
}

/// Reused buffers of [`Ascent::step`].
#[derive(Default)]
pub(super) struct Ascent {
    lp: Dictionary,
    a: Vec<f64>,
    b: Vec<f64>,
    pieces: Vec<Piece>,
}

/// Columns of the step LP: δ = p − q (8 + 8, both ≥ 0) and the model's value t.
const COLS: usize = 17;

impl Ascent {
    /// The point that maximises the linear model of ε from `facets` over the box |δ_c| ≤ `step` ×
    /// (its face's radius) and the faces; `None` when the model cannot be built or promises nothing
    /// above `threshold`. `w` are the wrenches at `x` (contact-major, four
    /// each), `frame` the one they were made in.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        charts: &[Chart; 4],
        x: &Coords,
        w: &[[f64; 6]],
        frame: &WrenchFrame,
        facets: &[FacetVertices],
        step: f64,
        threshold: f64,
    ) -> Option<Coords> {
        if w.len() != 4 * M {
            return None;
        }
        // d(torque)/dx = axis × f / r_max: the wrenches are linear in the contact points
        let mut dw = [[[0.0; 6]; 16]; 8];
        for (c, dwc) in dw.iter_mut().enumerate() {
            let chart = &charts[c / 2];
            let axis = if c % 2 == 0 { chart.u } else { chart.v };
            for k in (c / 2) * M..(c / 2 + 1) * M {
                let f = crate::geom::Vec3::new(w[k][0], w[k][1], w[k][2]);
                let t = axis.cross(&f) / frame.torque_scale;
                dwc[k] = [0.0, 0.0, 0.0, t.x, t.y, t.z];
            }
        }
        self.pieces.clear();
        self.pieces.extend(facets.iter().filter_map(|v| piece(w, &dw, v)));
        if self.pieces.is_empty() {
            return None;
        }
        let reach: [f64; 8] = std::array::from_fn(|c| step * charts[c / 2].radius);
        let swing = |g: &[f64; 8]| g.iter().zip(&reach).map(|(g, r)| g.abs() * r).sum::<f64>();
        // a piece that stays above the best the others can reach inside the box never binds
        let ceiling = self
            .pieces
            .iter()
            .map(|(d, g)| d + swing(g))
            .fold(f64::INFINITY, f64::min);
        if !(ceiling > threshold) {
            return None;
        }
        self.a.clear();
        self.b.clear();
        let row = |a: &mut Vec<f64>, b: &mut Vec<f64>, coef: [f64; COLS], rhs: f64| {
            a.extend_from_slice(&coef);
            b.push(rhs.max(0.0));
        };
        for (d, g) in self.pieces.iter().filter(|(d, g)| d - swing(g) <= ceiling) {
            // t − g·(p − q) ≤ d
            let mut coef = [0.0; COLS];
            for c in 0..8 {
                coef[c] = -g[c];
                coef[8 + c] = g[c];
            }
            coef[16] = 1.0;
            row(&mut self.a, &mut self.b, coef, *d);
        }
        for (c, r) in reach.iter().enumerate() {
            for side in [c, 8 + c] {
                let mut coef = [0.0; COLS];
                coef[side] = 1.0;
                row(&mut self.a, &mut self.b, coef, *r);
            }
        }
        for (i, chart) in charts.iter().enumerate() {
            let n = chart.poly.len();
            for k in 0..n {
                let (a, b) = (chart.poly[k], chart.poly[(k + 1) % n]);
                let e = [b[0] - a[0], b[1] - a[1]];
                let len = e[0].hypot(e[1]);
                // inside is cross(e, x + δ − a) ≥ 0, i.e. e1 δ0 − e0 δ1 ≤ cross(e, x − a)
                let room = e[0] * (x[i][1] - a[1]) - e[1] * (x[i][0] - a[0]);
                if !(len > 0.0) || room > std::f64::consts::SQRT_2 * reach[2 * i] * len {
                    continue;
                }
                let mut coef = [0.0; COLS];
                (coef[2 * i], coef[2 * i + 1]) = (e[1], -e[0]);
                (coef[8 + 2 * i], coef[8 + 2 * i + 1]) = (-e[1], e[0]);
                row(&mut self.a, &mut self.b, coef, room);
            }
        }
        let mut cost = [0.0; COLS];
        cost[16] = 1.0;
        let mut z = [0.0; COLS];
        let t = self.lp.maximise(&self.a, &self.b, &cost, &mut z).ok()?;

        (t > threshold).then(|| {
            std::array::from_fn(|i| {
                let d = [z[2 * i] - z[8 + 2 * i], z[2 * i + 1] - z[8 + 2 * i + 1]];
                charts[i].project([x[i][0] + d[0], x[i][1] + d[1]])
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gradient of the plane distance against central differences of the same plane moved.
    #[test]
    fn plane_distance_gradients_match_finite_differences() {
        let w: Vec<[f64; 6]> = (0..16)
            .map(|k| {
                let s = k as f64;
                [
                    (0.7 * s).sin(),
                    (1.3 * s).cos(),
                    (0.4 * s + 1.0).sin(),
                    (2.1 * s).cos() * 0.5,
                    (0.9 * s + 0.3).sin() * 0.5,
                    (1.7 * s).sin() * 0.5,
                ]
            })
            .collect();
        let mut dw = [[[0.0; 6]; 16]; 8];
        for (c, dwc) in dw.iter_mut().enumerate() {
            for k in (c / 2) * M..(c / 2 + 1) * M {
                dwc[k] = std::array::from_fn(|q| ((c * 7 + k * 3 + q) as f64).sin() * 0.3);
            }
        }
        let v: FacetVertices = [0, 3, 5, 9, 12, 14];
        let (d, g) = piece(&w, &dw, &v).unwrap();
        for c in 0..8 {
            let h = 1e-6;
            let moved = |s: f64| -> f64 {
                let w2: Vec<[f64; 6]> = (0..16)
                    .map(|k| std::array::from_fn(|q| w[k][q] + s * dw[c][k][q]))
                    .collect();
                piece(&w2, &dw, &v).unwrap().0
            };
            let fd = (moved(h) - moved(-h)) / (2.0 * h);
            assert!(
                (fd - g[c]).abs() <= 1e-6 * (1.0 + fd.abs()),
                "coordinate {c}: {fd} against {}",
                g[c]
            );
        }
        assert!(d > 0.0);
    }
}
