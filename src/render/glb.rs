//! Binary glTF 2.0 writer: the object, and a grasp's contact markers, force arrows and friction cones.
//! Meshes are triangle soups with flat normals; every mesh has one primitive. A root node turns the
//! report's Z-up frame into glTF's Y-up one, so the data keeps the report's coordinates.

use crate::core::tolerance::{REL_ZERO, UNDERFLOW};
use serde::Serialize;

use super::scene::{finger_colour, CONE_ALPHA};
use super::{Aabb, RenderError, CONE_LENGTH, REGION_LIFT};
use crate::geom::{from_array, tangent_basis, Vec3};
use crate::report::PlanReport;

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Root {
    asset: Asset,
    scene: usize,
    scenes: Vec<SceneJson>,
    nodes: Vec<Node>,
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    accessors: Vec<Accessor>,
    buffer_views: Vec<BufferView>,
    buffers: Vec<Buffer>,
}

#[derive(Serialize)]
struct Asset {
    version: &'static str,
    generator: &'static str,
}

#[derive(Serialize)]
struct SceneJson {
    nodes: Vec<usize>,
}

#[derive(Serialize)]
struct Node {
    name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    mesh: Option<usize>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    children: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotation: Option<[f64; 4]>,
}

#[derive(Serialize)]
struct Mesh {
    name: String,
    primitives: Vec<Primitive>,
}

#[derive(Serialize)]
struct Primitive {
    attributes: Attributes,
    indices: usize,
    material: usize,
    mode: u32,
}

#[derive(Serialize)]
struct Attributes {
    #[serde(rename = "POSITION")]
    position: usize,
    #[serde(rename = "NORMAL")]
    normal: usize,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Material {
    name: String,
    pbr_metallic_roughness: Pbr,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_mode: Option<&'static str>,
    double_sided: bool,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Pbr {
    base_color_factor: [f32; 4],
    metallic_factor: f32,
    roughness_factor: f32,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Accessor {
    buffer_view: usize,
    component_type: u32,
    count: usize,
    #[serde(rename = "type")]
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    min: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max: Option<[f32; 3]>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct BufferView {
    buffer: usize,
    byte_offset: usize,
    byte_length: usize,
    target: u32,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Buffer {
    byte_length: usize,
}

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const TRIANGLES: u32 = 4;

/// A triangle soup with one normal per vertex.
#[derive(Default)]
struct TriMesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
}

fn f32s(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl TriMesh {
    /// A convex polygon, fan-triangulated, all of it with `normal`.
    fn polygon(&mut self, vs: &[Vec3], normal: &Vec3) {
        let base = self.positions.len() as u32;
        for v in vs {
            self.positions.push(f32s(v));
            self.normals.push(f32s(normal));
        }
        for k in 1..vs.len().saturating_sub(1) as u32 {
            self.indices.extend([base, base + k, base + k + 1]);
        }
    }

    /// A counter-clockwise (seen from outside) triangle with its own flat normal; zero-area ones are dropped.
    fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3) {
        let n = (b - a).cross(&(c - a));
        if n.norm() > UNDERFLOW {
            self.polygon(&[a, b, c], &n.normalize());
        }
    }

    fn octahedron(&mut self, center: &Vec3, r: f64) {
        for sx in [1.0, -1.0] {
            for sy in [1.0, -1.0] {
                for sz in [1.0, -1.0] {
                    let (a, b, c) = (
                        center + sx * r * Vec3::x(),
                        center + sy * r * Vec3::y(),
                        center + sz * r * Vec3::z(),
                    );
                    if sx * sy * sz > 0.0 {
                        self.tri(a, b, c)
                    } else {
                        self.tri(a, c, b)
                    }
                }
            }
        }
    }

    /// Points of the circle of radius `r` about `center` in the plane normal to unit `axis`,
    /// counter-clockwise about `axis`.
    fn ring(center: &Vec3, axis: &Vec3, r: f64, sides: usize) -> Vec<Vec3> {
        let (t1, t2) = tangent_basis(axis);
        (0..sides)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / sides as f64;
                center + r * (th.cos() * t1 + th.sin() * t2)
            })
            .collect()
    }

    /// A closed prism of radius `r` from `a` to `b`.
    fn prism(&mut self, a: &Vec3, b: &Vec3, r: f64, sides: usize) {
        let axis = (b - a).normalize();
        let (ra, rb) = (Self::ring(a, &axis, r, sides), Self::ring(b, &axis, r, sides));
        for k in 0..sides {
            let j = (k + 1) % sides;
            self.tri(ra[k], ra[j], rb[j]);
            self.tri(ra[k], rb[j], rb[k]);
            self.tri(*a, ra[j], ra[k]);
            self.tri(*b, rb[k], rb[j]);
        }
    }

    /// A closed cone with apex `apex` and a base circle of radius `r` about `base`.
    fn cone(&mut self, apex: &Vec3, base: &Vec3, r: f64, sides: usize) {
        let axis = (apex - base).normalize();
        let ring = Self::ring(base, &axis, r, sides);
        for k in 0..sides {
            let j = (k + 1) % sides;
            self.tri(ring[k], ring[j], *apex);
            self.tri(*base, ring[j], ring[k]);
        }
    }
}

fn material(name: String, rgb: [u8; 3], alpha: f64) -> Material {
    // glTF colour factors are linear; the finger colours are sRGB.
    let lin = |c: u8| {
        let c = c as f64 / 255.0;
        (if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }) as f32
    };
    let blend = alpha < 1.0;
    Material {
        name,
        pbr_metallic_roughness: Pbr {
            base_color_factor: [lin(rgb[0]), lin(rgb[1]), lin(rgb[2]), alpha as f32],
            metallic_factor: 0.0,
            roughness_factor: 0.8,
        },
        alpha_mode: blend.then_some("BLEND"),
        double_sided: blend,
    }
}

pub(crate) fn write(report: &PlanReport, grasp: Option<usize>) -> Result<Vec<u8>, RenderError> {
    let bbox = Aabb::of_report(report)?;
    let diag = bbox.diagonal();
    let mut materials = vec![material("object".into(), [176, 194, 216], 1.0)];
    let mut meshes: Vec<(String, usize, TriMesh)> = Vec::new();

    let mut object = TriMesh::default();
    for f in &report.faces {
        let vs: Vec<Vec3> = f.vertices.iter().map(|&v| from_array(v)).collect();
        object.polygon(&vs, &(-from_array(f.normal)).normalize());
    }
    meshes.push(("object".into(), 0, object));

    if let Some(k) = grasp {
        let mu = if report.mu.is_finite() { report.mu.max(0.0) } else { 0.0 };
        for (finger, c) in report.grasps[k].contacts.iter().enumerate() {
            let colour = finger_colour(finger);
            let rgb = [colour.0, colour.1, colour.2];
            let solid = materials.len();
            materials.push(material(format!("finger {finger}"), rgb, 1.0));
            let translucent = materials.len();
            materials.push(material(format!("friction cone {finger}"), rgb, CONE_ALPHA));
            let p = from_array(c.point);

            let mut marker = TriMesh::default();
            marker.octahedron(&p, 0.015 * diag);
            meshes.push((format!("contact {finger}"), solid, marker));

            let force = from_array(c.force);
            if force.norm() > REL_ZERO {
                let f = force.normalize();
                let (length, head) = (CONE_LENGTH * diag, 0.05 * diag);
                let mut arrow = TriMesh::default();
                arrow.prism(&(p - length * f), &(p - head * f), 0.006 * diag, 12);
                arrow.cone(&p, &(p - head * f), 0.018 * diag, 16);
                meshes.push((format!("force {finger}"), solid, arrow));
            }

            let normal = from_array(c.normal);
            if let Some(region) = report.grasps[k].regions.as_ref().and_then(|r| r.get(finger)) {
                // lifted off the face by a hair so it does not z-fight with the object
                let lift = -REGION_LIFT * diag * normal.normalize();
                let vs: Vec<Vec3> = region.polygon.iter().map(|&v| from_array(v) + lift).collect();
                let region_material = materials.len();
                materials.push(material(format!("region {finger}"), rgb, 0.6));
                let mut patch = TriMesh::default();
                patch.polygon(&vs, &(-normal).normalize());
                meshes.push((format!("region {finger}"), region_material, patch));
            }
            if normal.norm() > REL_ZERO && mu > 0.0 {
                let length = CONE_LENGTH * diag;
                let mut cone = TriMesh::default();
                cone.cone(&p, &(p - length * normal.normalize()), length * mu, 32);
                meshes.push((format!("friction cone {finger}"), translucent, cone));
            }
        }
    }

    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut view = |bin: &mut Vec<u8>, bytes: &[u8], target: u32| {
        views.push(BufferView {
            buffer: 0,
            byte_offset: bin.len(),
            byte_length: bytes.len(),
            target,
        });
        bin.extend_from_slice(bytes);
        views.len() - 1
    };
    let mut gltf_meshes = Vec::new();
    for (name, mat, m) in &meshes {
        let floats = |v: &[[f32; 3]]| v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in &m.positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        let pv = view(&mut bin, &floats(&m.positions), ARRAY_BUFFER);
        let nv = view(&mut bin, &floats(&m.normals), ARRAY_BUFFER);
        let idx: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let iv = view(&mut bin, &idx, ELEMENT_ARRAY_BUFFER);
        let count = m.positions.len();
        let base = accessors.len();
        accessors.push(Accessor {
            buffer_view: pv,
            component_type: FLOAT,
            count,
            kind: "VEC3",
            min: Some(lo),
            max: Some(hi),
        });
        accessors.push(Accessor {
            buffer_view: nv,
            component_type: FLOAT,
            count,
            kind: "VEC3",
            min: None,
            max: None,
        });
        accessors.push(Accessor {
            buffer_view: iv,
            component_type: UNSIGNED_INT,
            count: m.indices.len(),
            kind: "SCALAR",
            min: None,
            max: None,
        });
        gltf_meshes.push(Mesh {
            name: name.clone(),
            primitives: vec![Primitive {
                attributes: Attributes {
                    position: base,
                    normal: base + 1,
                },
                indices: base + 2,
                material: *mat,
                mode: TRIANGLES,
            }],
        });
    }

    let half = std::f64::consts::FRAC_1_SQRT_2;
    let mut nodes = vec![Node {
        name: "quadgrasp (Z up)".into(),
        mesh: None,
        children: (1..=meshes.len()).collect(),
        rotation: Some([-half, 0.0, 0.0, half]),
    }];
    nodes.extend(meshes.iter().enumerate().map(|(i, (name, _, _))| Node {
        name: name.clone(),
        mesh: Some(i),
        children: Vec::new(),
        rotation: None,
    }));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let root = Root {
        asset: Asset {
            version: "2.0",
            generator: "quadgrasp",
        },
        scene: 0,
        scenes: vec![SceneJson { nodes: vec![0] }],
        nodes,
        meshes: gltf_meshes,
        materials,
        accessors,
        buffer_views: views,
        buffers: vec![Buffer { byte_length: bin.len() }],
    };
    let mut json = serde_json::to_vec(&root).expect("glTF JSON of plain structs always serialises");
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}
