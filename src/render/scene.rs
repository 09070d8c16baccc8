//! The 2-D scene shared by the SVG and PNG writers: projected, shaded and ordered once, so both show the same.

use super::{clip_line_to_box, sheet_grid, Aabb, Camera, PanelLayout, RenderError, RenderOptions, CONE_LENGTH};
use crate::core::tolerance::{REL_MARGIN, REL_ZERO};
use crate::geom::{from_array, tangent_basis, Vec3};
use crate::report::{GraspJson, PlanReport};

pub(crate) type Pt = (f64, f64);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// One colour per finger, in contact order (colour-blind-safe Okabe–Ito hues).
pub(crate) const FINGER_COLOURS: [Rgb; 4] = [Rgb(213, 94, 0), Rgb(0, 158, 115), Rgb(0, 114, 178), Rgb(204, 121, 167)];
pub(crate) const BACKGROUND: Rgb = Rgb(255, 255, 255);
pub(crate) const EDGE: Rgb = Rgb(40, 44, 52);
pub(crate) const TEXT: Rgb = Rgb(20, 20, 20);
const OBJECT: [f64; 3] = [176.0, 194.0, 216.0];
/// Opacity of the object's faces, so contacts behind it still show through.
pub(crate) const FACE_ALPHA: f64 = 0.85;
/// Opacity of the friction cones' fill.
pub(crate) const CONE_ALPHA: f64 = 0.28;
const CONE_SEGMENTS: usize = 48;

pub(crate) fn finger_colour(finger: usize) -> Rgb {
    FINGER_COLOURS[finger % FINGER_COLOURS.len()]
}

#[derive(Clone)]
pub(crate) struct Face {
    pub id: usize,
    pub points: Vec<Pt>,
    /// Where its id is written.
    pub centroid: Pt,
    pub fill: Rgb,
}

pub(crate) struct Cone {
    pub finger: usize,
    /// On a face turned away from the viewer: drawn before the (slightly translucent) object.
    pub hidden: bool,
    /// Silhouette: convex hull of the apex and the projected base circle.
    pub outline: Vec<Pt>,
    /// The projected base circle (an ellipse), drawn as a stroke for depth.
    pub rim: Vec<Pt>,
}

pub(crate) struct Force {
    pub finger: usize,
    /// Its contact is hidden: the head is drawn behind the object, the line still on top.
    pub hidden: bool,
    pub from: Pt,
    pub to: Pt,
    /// Arrow head with its tip at the contact, pointing along the force; absent when the force is
    /// nearly along the line of sight.
    pub head: Option<[Pt; 3]>,
}

pub(crate) struct Contact {
    pub finger: usize,
    pub hidden: bool,
    pub center: Pt,
    pub radius: f64,
}

/// A certified contact region (`plan --regions`), drawn on its face under the contact.
pub(crate) struct RegionShape {
    pub finger: usize,
    pub hidden: bool,
    pub points: Vec<Pt>,
}

/// Opacity of the contact regions' fill.
pub(crate) const REGION_ALPHA: f64 = 0.45;

pub(crate) struct Label {
    pub id: usize,
    pub at: Pt,
}

pub(crate) struct Legend {
    pub font: f64,
    pub lines: Vec<(Pt, String)>,
    pub swatches: Vec<(usize, Pt, f64)>,
}

pub(crate) struct Panel {
    pub offset: Pt,
    pub grasp: Option<usize>,
    pub stroke: f64,
    pub faces: Vec<Face>,
    pub cones: Vec<Cone>,
    pub forces: Vec<Force>,
    pub contacts: Vec<Contact>,
    pub regions: Vec<RegionShape>,
    pub labels: Vec<Label>,
    pub legend: Legend,
}

pub(crate) struct Scene {
    pub width: u32,
    pub height: u32,
    pub title: String,
    pub panels: Vec<Panel>,
}

/// The scene of `grasps` (indices into `report.grasps`): one panel each, or one panel of the object alone.
pub(crate) fn build(report: &PlanReport, opts: &RenderOptions, grasps: &[usize]) -> Result<Scene, RenderError> {
    let slots: Vec<Option<usize>> = if grasps.is_empty() {
        vec![None]
    } else {
        grasps.iter().map(|&k| Some(k)).collect()
    };
    let (cols, rows) = if opts.all { sheet_grid(slots.len()) } else { (1, 1) };
    let (pw, ph) = (opts.width as f64 / cols as f64, opts.height as f64 / rows as f64);
    let cam = Camera::fit(report, opts.view, pw, ph)?;
    let bbox = Aabb::of_report(report)?;
    let layout = PanelLayout::new(pw, ph);
    let faces = visible_faces(report, &cam);
    let panels = slots
        .iter()
        .enumerate()
        .map(|(slot, &grasp)| {
            let mut panel = Panel {
                offset: ((slot % cols) as f64 * pw, (slot / cols) as f64 * ph),
                grasp,
                stroke: (pw.min(ph) / 700.0).max(0.6),
                faces: faces.clone(),
                cones: Vec::new(),
                forces: Vec::new(),
                contacts: Vec::new(),
                regions: Vec::new(),
                labels: Vec::new(),
                legend: legend(report, grasp, &layout, ph),
            };
            if opts.face_ids {
                panel.labels = panel
                    .faces
                    .iter()
                    .map(|f| Label {
                        id: f.id,
                        at: f.centroid,
                    })
                    .collect();
            }
            if let Some(k) = grasp {
                add_grasp(&mut panel, &report.grasps[k], report.mu, &cam, &bbox, pw.min(ph));
            }
            panel
        })
        .collect();
    Ok(Scene {
        width: opts.width,
        height: opts.height,
        title: format!("quadgrasp: {}", report.mesh),
        panels,
    })
}

/// Front faces, shaded, back to front (painter's algorithm; exact for convex objects since faces are convex).
fn visible_faces(report: &PlanReport, cam: &Camera) -> Vec<Face> {
    // A light above-left of the viewer, fixed to the camera so every view is lit.
    let light = (-0.3 * cam.right + 0.45 * cam.up + 0.85 * cam.toward_viewer).normalize();
    let mut faces: Vec<(f64, Face)> = report
        .faces
        .iter()
        .filter_map(|f| {
            let outward = -from_array(f.normal);
            if f.vertices.len() < 3 || outward.dot(&cam.toward_viewer) <= REL_MARGIN {
                return None;
            }
            let vs: Vec<Vec3> = f.vertices.iter().map(|&v| from_array(v)).collect();
            let centroid = vs.iter().sum::<Vec3>() / vs.len() as f64;
            let shade = 0.45 + 0.55 * outward.normalize().dot(&light).max(0.0);
            let c = |i: usize| (OBJECT[i] * shade).round().clamp(0.0, 255.0) as u8;
            let face = Face {
                id: f.id,
                points: vs.iter().map(|v| cam.project(v)).collect(),
                centroid: cam.project(&centroid),
                fill: Rgb(c(0), c(1), c(2)),
            };
            Some((cam.depth(&centroid), face))
        })
        .collect();
    faces.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.id.cmp(&b.1.id)));
    faces.into_iter().map(|(_, f)| f).collect()
}

fn add_grasp(panel: &mut Panel, grasp: &GraspJson, mu: f64, cam: &Camera, bbox: &Aabb, size: f64) {
    let diag = bbox.diagonal();
    let tol = Vec3::repeat(REL_MARGIN * diag);
    let (lo, hi) = (bbox.min - tol, bbox.max + tol);
    let length = CONE_LENGTH * diag;
    let mu = if mu.is_finite() { mu.max(0.0) } else { 0.0 };
    for (finger, r) in grasp.regions.iter().flatten().enumerate() {
        let normal = grasp
            .contacts
            .get(finger)
            .map_or(Vec3::zeros(), |c| from_array(c.normal));
        panel.regions.push(RegionShape {
            finger,
            hidden: normal.dot(&cam.toward_viewer) >= 0.0,
            points: r.polygon.iter().map(|&v| cam.project(&from_array(v))).collect(),
        });
    }
    for (finger, c) in grasp.contacts.iter().enumerate() {
        let p = from_array(c.point);
        let normal = from_array(c.normal);
        // The contact's face looks away from the viewer when its inward normal does not point into the view.
        let hidden = normal.dot(&cam.toward_viewer) >= 0.0;
        if normal.norm() > REL_ZERO {
            let axis = -normal.normalize();
            let (t1, t2) = tangent_basis(&axis);
            let base = p + length * axis;
            let rim: Vec<Pt> = (0..CONE_SEGMENTS)
                .map(|k| {
                    let th = std::f64::consts::TAU * k as f64 / CONE_SEGMENTS as f64;
                    cam.project(&(base + length * mu * (th.cos() * t1 + th.sin() * t2)))
                })
                .collect();
            let mut all = rim.clone();
            all.push(cam.project(&p));
            panel.cones.push(Cone {
                finger,
                hidden,
                outline: convex_hull(all),
                rim,
            });
        }
        let force = from_array(c.force);
        if force.norm() > REL_ZERO {
            let f = force.normalize();
            if let Some((t0, t1)) = clip_line_to_box(&p, &f, &lo, &hi) {
                let tip = cam.project(&p);
                let tail = cam.project(&(p - 0.06 * diag * f));
                let (dx, dy) = (tip.0 - tail.0, tip.1 - tail.1);
                let len = dx.hypot(dy);
                let head = (len > 1.0).then(|| {
                    let (nx, ny) = (-dy / len * 0.35 * len, dx / len * 0.35 * len);
                    [tip, (tail.0 + nx, tail.1 + ny), (tail.0 - nx, tail.1 - ny)]
                });
                panel.forces.push(Force {
                    finger,
                    hidden,
                    from: cam.project(&(p + t0 * f)),
                    to: cam.project(&(p + t1 * f)),
                    head,
                });
            }
        }
        panel.contacts.push(Contact {
            finger,
            hidden,
            center: cam.project(&p),
            radius: (0.012 * size).max(2.5),
        });
    }
}

fn legend(report: &PlanReport, grasp: Option<usize>, layout: &PanelLayout, height: f64) -> Legend {
    let x = 0.6 * layout.font;
    let top = height - layout.legend_height;
    let baseline = |i: usize| top + (i as f64 + 1.0) * layout.line;
    let mut text = Vec::new();
    match grasp {
        Some(k) => {
            let g = &report.grasps[k];
            let [a, b, c, d] = g.faces;
            text.push(format!(
                "grasp {} of {}: {} ({} contacts), faces {a} {b} {c} {d}",
                k + 1,
                report.grasps.len(),
                g.grasp_type.name(),
                g.rule.name()
            ));
            let q = report
                .face_sets
                .iter()
                .find(|s| s.rank == g.face_set_rank)
                .map(|s| s.quality);
            let mut line = match q {
                Some(q) => format!("Q = {} (set rank {})", fixed(q, 4), g.face_set_rank),
                None => format!("Q = n/a (set rank {})", g.face_set_rank),
            };
            let eps = g.metrics.as_ref().and_then(|m| m.epsilon_l1_m4);
            if let Some(e) = eps {
                line.push_str(&format!(", ε L1 = {}", fixed(e, 4)));
            }
            text.push(line);
        }
        None => {
            text.push("no force-closure grasp".to_string());
            text.push(format!("{} faces", report.faces.len()));
        }
    }
    let r = 0.32 * layout.font;
    let swatch_y = baseline(2) - 0.35 * layout.font;
    let swatches = match grasp {
        Some(_) => (0..4).map(|i| (i, (x + r + i as f64 * 2.6 * r, swatch_y), r)).collect(),
        None => Vec::new(),
    };
    let mu_x = if swatches.is_empty() {
        x
    } else {
        x + 11.0 * r + 0.5 * layout.font
    };
    let lines = text
        .into_iter()
        .enumerate()
        .map(|(i, s)| ((x, baseline(i)), s))
        .chain(std::iter::once((
            (mu_x, baseline(2)),
            if report.finger_radius > 0.0 {
                format!(
                    "μ = {}, finger radius {}",
                    fixed(report.mu, 3),
                    fixed(report.finger_radius, 4)
                )
            } else {
                format!("μ = {}", fixed(report.mu, 3))
            },
        )))
        .collect();
    Legend {
        font: layout.font,
        lines,
        swatches,
    }
}

/// Fixed-precision decimal without a "-0" (deterministic text for numbers).
pub(crate) fn fixed(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Counter-clockwise (in y-down pixels: clockwise on screen) convex hull, Andrew's monotone chain.
fn convex_hull(mut pts: Vec<Pt>) -> Vec<Pt> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Pt, a: Pt, b: Pt| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut hull: Vec<Pt> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Pt>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_drops_interior_points() {
        let hull = convex_hull(vec![
            (0.0, 0.0),
            (2.0, 0.0),
            (1.0, 0.5),
            (2.0, 2.0),
            (0.0, 2.0),
            (1.0, 1.0),
        ]);
        assert_eq!(hull.len(), 4);
        assert!(!hull.contains(&(1.0, 1.0)) && !hull.contains(&(1.0, 0.5)));
    }

    #[test]
    fn fixed_never_writes_negative_zero() {
        assert_eq!(fixed(-0.0001, 2), "0.00");
        assert_eq!(fixed(-0.5, 2), "-0.50");
        assert_eq!(fixed(1.23456, 3), "1.235");
    }
}
