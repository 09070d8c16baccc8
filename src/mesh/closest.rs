//! The point of a triangle soup nearest to a query point, through a bounding-box tree: how far an
//! approximation strays from the file's surface, and where a planned contact lands on it.

use super::closest_on_triangle;
use crate::geom::Vec3;

/// Triangles per leaf of the tree.
const LEAF: usize = 8;

/// A bounding-box tree over triangles, for nearest-point queries.
#[derive(Clone, Debug)]
pub struct SurfaceIndex {
    vertices: Vec<Vec3>,
    triangles: Vec<[usize; 3]>,
    /// Triangle ids in leaf order.
    order: Vec<usize>,
    nodes: Vec<Node>,
}

#[derive(Clone, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// A leaf holds `order[start..end]`; an inner node's children are `start` and `end`.
    start: usize,
    end: usize,
    leaf: bool,
}

/// The nearest point of the surface to a query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The point on the surface.
    pub point: Vec3,
    /// The triangle it lies on (the lowest index among equally near ones).
    pub triangle: usize,
    /// Its distance from the query.
    pub distance: f64,
}

impl SurfaceIndex {
    /// The tree of `triangles` over `vertices`; `None` when there are no triangles.
    pub fn new(vertices: &[Vec3], triangles: &[[usize; 3]]) -> Option<SurfaceIndex> {
        if triangles.is_empty() {
            return None;
        }
        let centre = |t: &[usize; 3]| (vertices[t[0]] + vertices[t[1]] + vertices[t[2]]) / 3.0;
        let mut index = SurfaceIndex {
            vertices: vertices.to_vec(),
            triangles: triangles.to_vec(),
            order: (0..triangles.len()).collect(),
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF + 1),
        };
        let centres: Vec<Vec3> = triangles.iter().map(centre).collect();
        index.build(0, triangles.len(), &centres);
        Some(index)
    }

    /// Builds the node over `order[start..end]`, returning its index.
    fn build(&mut self, start: usize, end: usize, centres: &[Vec3]) -> usize {
        let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
        for &t in &self.order[start..end] {
            for &v in &self.triangles[t] {
                lo = lo.inf(&self.vertices[v]);
                hi = hi.sup(&self.vertices[v]);
            }
        }
        let id = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            start,
            end,
            leaf: true,
        });
        if end - start <= LEAF {
            return id;
        }
        // split at the median centre along the longest axis
        let axis = (hi - lo).imax();
        let mid = (start + end) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centres[a][axis].total_cmp(&centres[b][axis]).then(a.cmp(&b))
        });
        let left = self.build(start, mid, centres);
        let right = self.build(mid, end, centres);
        self.nodes[id] = Node {
            lo,
            hi,
            start: left,
            end: right,
            leaf: false,
        };
        id
    }

    /// The vertices the index was built on.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The triangles the index was built on.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// The surface point nearest to `p`.
    pub fn nearest(&self, p: &Vec3) -> Nearest {
        let mut best = Nearest {
            point: *p,
            triangle: usize::MAX,
            distance: f64::INFINITY,
        };
        self.visit(0, p, &mut best);
        best
    }

    fn visit(&self, id: usize, p: &Vec3, best: &mut Nearest) {
        let node = &self.nodes[id];
        if node.leaf {
            for &t in &self.order[node.start..node.end] {
                let [a, b, c] = self.triangles[t].map(|i| self.vertices[i]);
                let q = closest_on_triangle(p, &a, &b, &c);
                let d = (q - p).norm();
                if d < best.distance || (d == best.distance && t < best.triangle) {
                    *best = Nearest {
                        point: q,
                        triangle: t,
                        distance: d,
                    };
                }
            }
            return;
        }
        let (l, r) = (node.start, node.end);
        let (dl, dr) = (self.box_distance(l, p), self.box_distance(r, p));
        let (first, second, d2) = if dl <= dr { (l, r, dr) } else { (r, l, dl) };
        if dl.min(dr) <= best.distance {
            self.visit(first, p, best);
        }
        if d2 <= best.distance {
            self.visit(second, p, best);
        }
    }

    fn box_distance(&self, id: usize, p: &Vec3) -> f64 {
        let n = &self.nodes[id];
        let d = (n.lo - p).sup(&(p - n.hi)).sup(&Vec3::zeros());
        d.norm()
    }
}

#[cfg(test)]
mod tests {
    use super::SurfaceIndex;
    use crate::geom::Vec3;

    #[test]
    fn the_tree_finds_what_brute_force_finds() {
        let mesh = crate::mesh::load_mesh(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/meshes/icosphere_2.obj"
        )))
        .expect("mesh");
        let index = SurfaceIndex::new(&mesh.vertices, &mesh.triangles).expect("triangles");
        let mut x = 0.37_f64;
        for _ in 0..300 {
            let mut coord = || {
                x = (x * 9301.0 + 49297.0) % 233280.0 / 233280.0;
                3.0 * x - 1.5
            };
            let p = Vec3::new(coord(), coord(), coord());
            let got = index.nearest(&p);
            let brute = mesh
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| mesh.vertices[i]);
                    (super::closest_on_triangle(&p, &a, &b, &c) - p).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert_eq!(got.distance, brute, "at {p:?}");
            let [a, b, c] = mesh.triangles[got.triangle].map(|i| mesh.vertices[i]);
            assert!((super::closest_on_triangle(&p, &a, &b, &c) - got.point).norm() == 0.0);
        }
    }
}
