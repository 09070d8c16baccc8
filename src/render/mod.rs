//! Pictures of a plan: SVG and PNG drawings of a grasp on the object, and a binary glTF scene.
//!
//! Everything is drawn from a [`PlanReport`] alone: its faces are convex polygons that cover the
//! object's surface exactly once, which is all an orthographic painter's-algorithm drawing needs.
//! Output is deterministic (fixed number formats, total orders), so pictures can be compared byte for byte.

mod font;
mod glb;
mod raster;
mod scene;
mod svg;

use crate::core::tolerance::UNDERFLOW;
use std::fmt;
use std::str::FromStr;

use crate::geom::{from_array, Vec3};
use crate::report::PlanReport;

/// Direction the object is seen from. Z is up; azimuth 0 looks along +Y (the viewer stands at −Y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// Azimuth 45°, elevation atan(1/√2): the viewer at (+1, −1, +1) sees the three faces of a box equally.
    Iso,
    /// Azimuth 0°, elevation 0°: the viewer at −Y.
    Front,
    /// Azimuth 0°, elevation 90°: looking down −Z.
    Top,
    /// Azimuth and elevation in degrees.
    AzEl(f64, f64),
}

impl View {
    /// (azimuth, elevation) in degrees.
    pub fn angles(self) -> (f64, f64) {
        match self {
            View::Iso => (45.0, (1.0 / 2f64.sqrt()).atan().to_degrees()),
            View::Front => (0.0, 0.0),
            View::Top => (0.0, 90.0),
            View::AzEl(az, el) => (az, el),
        }
    }
}

/// A `--view` that is not `iso`, `front`, `top` or `AZ,EL` with −90 ≤ EL ≤ 90 (holds the text given).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("bad view '{0}': expected iso, front, top or AZ,EL in degrees with -90 <= EL <= 90 (e.g. 30,20)")]
pub struct ParseViewError(String);

impl FromStr for View {
    type Err = ParseViewError;

    fn from_str(s: &str) -> Result<View, ParseViewError> {
        let bad = || ParseViewError(s.to_string());
        match s.trim().to_ascii_lowercase().as_str() {
            "iso" => Ok(View::Iso),
            "front" => Ok(View::Front),
            "top" => Ok(View::Top),
            other => {
                let (az, el) = other.split_once(',').ok_or_else(bad)?;
                let az: f64 = az.trim().parse().map_err(|_| bad())?;
                let el: f64 = el.trim().parse().map_err(|_| bad())?;
                if !az.is_finite() || !el.is_finite() || el.abs() > 90.0 {
                    return Err(bad());
                }
                Ok(View::AzEl(az, el))
            }
        }
    }
}

/// What `quadgrasp render` draws and how.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Direction the object is seen from.
    pub view: View,
    /// Picture size in pixels (SVG user units).
    pub width: u32,
    /// Picture height in pixels (SVG user units).
    pub height: u32,
    /// Write each visible face's id at its centroid.
    pub face_ids: bool,
    /// Index into `report.grasps`.
    pub grasp: usize,
    /// A contact sheet instead: one panel per grasp of the best face set (the paper's Fig. 21).
    pub all: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Iso,
            width: 800,
            height: 600,
            face_ids: false,
            grasp: 0,
            all: false,
        }
    }
}

/// Why a report could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The report lists no faces.
    #[error("the report has no faces to draw")]
    NoFaces,
    /// The faces' bounding box has a zero or non-finite diagonal.
    #[error("the report's faces do not span a finite, non-degenerate box")]
    DegenerateObject,
    /// `grasp` is not an index into the report's grasps.
    #[error("grasp {index} does not exist: the report has {count} grasps")]
    NoSuchGrasp {
        /// The index asked for.
        index: usize,
        /// Grasps in the report.
        count: usize,
    },
    /// A picture panel has no room to draw in.
    #[error("a {width}x{height} picture panel is too small to draw in")]
    TooSmall {
        /// Panel width in pixels.
        width: f64,
        /// Panel height in pixels.
        height: f64,
    },
    /// The raster image of that size cannot be allocated.
    #[error("cannot allocate a {width}x{height} image")]
    ImageSize {
        /// Image width in pixels.
        width: u32,
        /// Image height in pixels.
        height: u32,
    },
    /// The PNG encoder failed (its message).
    #[error("PNG encoding failed: {0}")]
    Png(String),
}

/// The object's axis-aligned bounding box, over all face vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box of the report's face vertices; an error when there are none or the box is degenerate.
    pub fn of_report(report: &PlanReport) -> Result<Aabb, RenderError> {
        let mut points = report
            .faces
            .iter()
            .flat_map(|f| f.vertices.iter().map(|&v| from_array(v)));
        let first = points.next().ok_or(RenderError::NoFaces)?;
        let (min, max) = points.fold((first, first), |(lo, hi), p| (lo.inf(&p), hi.sup(&p)));
        let diag = (max - min).norm();
        if !diag.is_finite() || diag <= 0.0 {
            return Err(RenderError::DegenerateObject);
        }
        Ok(Aabb { min, max })
    }

    /// Midpoint of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) / 2.0
    }

    /// Length of the box's diagonal.
    pub fn diagonal(&self) -> f64 {
        (self.max - self.min).norm()
    }
}

/// Length of the drawn friction cones, as a fraction of the bounding-box diagonal.
pub const CONE_LENGTH: f64 = 0.15;
/// How far a drawn contact region is lifted off its face, as a fraction of the diagonal: enough that
/// it does not z-fight with the object.
pub const REGION_LIFT: f64 = 1e-3;

/// Orthographic camera of one picture panel, in panel-local pixels (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Screen right, screen up and towards the viewer, as world unit vectors.
    pub right: Vec3,
    /// Screen up, as a world unit vector.
    pub up: Vec3,
    /// Towards the viewer, as a world unit vector.
    pub toward_viewer: Vec3,
    center: Vec3,
    scale: f64,
    origin: (f64, f64),
}

impl Camera {
    /// The camera of a `width`×`height` panel: the legend band at the bottom is kept free, and the scale is
    /// fixed by a sphere that holds the object and its friction cones, so it does not change with the view.
    pub fn fit(report: &PlanReport, view: View, width: f64, height: f64) -> Result<Camera, RenderError> {
        let bbox = Aabb::of_report(report)?;
        let layout = PanelLayout::new(width, height);
        let (aw, ah) = (width, height - layout.legend_height);
        if aw < 16.0 || ah < 16.0 {
            return Err(RenderError::TooSmall { width, height });
        }
        let (az, el) = view.angles();
        let (az, el) = (az.to_radians(), el.to_radians());
        let toward_viewer = Vec3::new(az.sin() * el.cos(), -az.cos() * el.cos(), el.sin());
        let right = Vec3::new(az.cos(), az.sin(), 0.0);
        let up = toward_viewer.cross(&right);
        let diag = bbox.diagonal();
        let mu = if report.mu.is_finite() { report.mu.max(0.0) } else { 0.0 };
        let radius = diag / 2.0 + CONE_LENGTH * diag * (1.0 + mu * mu).sqrt();
        Ok(Camera {
            right,
            up,
            toward_viewer,
            center: bbox.center(),
            scale: 0.96 * aw.min(ah) / (2.0 * radius),
            origin: (aw / 2.0, ah / 2.0),
        })
    }

    /// Panel-local pixel coordinates of a world point.
    pub fn project(&self, p: &Vec3) -> (f64, f64) {
        let d = p - self.center;
        (
            self.origin.0 + self.scale * d.dot(&self.right),
            self.origin.1 - self.scale * d.dot(&self.up),
        )
    }

    /// Larger is nearer to the viewer.
    pub fn depth(&self, p: &Vec3) -> f64 {
        (p - self.center).dot(&self.toward_viewer)
    }
}

/// Lines of legend text under each panel.
pub(crate) const LEGEND_LINES: usize = 3;

/// Sizes inside one panel that scale with it, so small contact-sheet panels stay legible.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PanelLayout {
    pub font: f64,
    pub line: f64,
    pub legend_height: f64,
}

impl PanelLayout {
    pub fn new(width: f64, height: f64) -> PanelLayout {
        let font = (width.min(height) / 45.0).clamp(8.0, 14.0);
        let line = 1.3 * font;
        PanelLayout {
            font,
            line,
            legend_height: LEGEND_LINES as f64 * line + 0.6 * font,
        }
    }
}

/// Grasps shown by `opts`: one, or every grasp of the best-ranked face set for a contact sheet.
/// An empty list (a report without grasps) draws the object alone.
fn selected_grasps(report: &PlanReport, opts_grasp: usize, all: bool) -> Result<Vec<usize>, RenderError> {
    let count = report.grasps.len();
    if all {
        let best = report.grasps.iter().map(|g| g.face_set_rank).min();
        return Ok((0..count)
            .filter(|&k| Some(report.grasps[k].face_set_rank) == best)
            .collect());
    }
    if count == 0 && opts_grasp == 0 {
        return Ok(Vec::new());
    }
    if opts_grasp >= count {
        return Err(RenderError::NoSuchGrasp {
            index: opts_grasp,
            count,
        });
    }
    Ok(vec![opts_grasp])
}

/// (columns, rows) of a contact sheet with `n` panels: as square as possible, wider than tall.
pub fn sheet_grid(n: usize) -> (usize, usize) {
    let n = n.max(1);
    let cols = (1..=n).find(|c| c * c >= n).unwrap_or(n);
    (cols, n.div_ceil(cols))
}

/// SVG text of the picture.
pub fn render_svg(report: &PlanReport, opts: &RenderOptions) -> Result<String, RenderError> {
    let scene = scene::build(report, opts, &selected_grasps(report, opts.grasp, opts.all)?)?;
    Ok(svg::write(&scene))
}

/// PNG bytes of the same scene as [`render_svg`], `width`×`height` pixels.
pub fn render_png(report: &PlanReport, opts: &RenderOptions) -> Result<Vec<u8>, RenderError> {
    let scene = scene::build(report, opts, &selected_grasps(report, opts.grasp, opts.all)?)?;
    raster::write(&scene)
}

/// Binary glTF 2.0 of the object with grasp `grasp`'s contacts, force arrows and friction cones
/// (the object alone when the report has no grasps and `grasp` is 0).
pub fn render_glb(report: &PlanReport, grasp: usize) -> Result<Vec<u8>, RenderError> {
    let grasps = selected_grasps(report, grasp, false)?;
    glb::write(report, grasps.first().copied())
}

impl fmt::Display for View {
    /// The form `FromStr` reads back, so a CLI can show its default.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            View::Iso => f.write_str("iso"),
            View::Front => f.write_str("front"),
            View::Top => f.write_str("top"),
            View::AzEl(az, el) => write!(f, "{az},{el}"),
        }
    }
}

/// The segment of the line `p + t d` inside the box, as (t_enter, t_exit) (Liang–Barsky in 3-D).
pub(crate) fn clip_line_to_box(p: &Vec3, d: &Vec3, lo: &Vec3, hi: &Vec3) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if d[i].abs() < UNDERFLOW {
            if p[i] < lo[i] || p[i] > hi[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[i] - p[i]) / d[i], (hi[i] - p[i]) / d[i]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1 && t0.is_finite() && t1.is_finite()).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liang_barsky_clips_to_the_box() {
        let (lo, hi) = (Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
        let (t0, t1) = clip_line_to_box(&Vec3::zeros(), &Vec3::new(1.0, 0.5, 0.0), &lo, &hi).unwrap();
        assert_eq!((t0, t1), (-1.0, 1.0));
        let diagonal = clip_line_to_box(&Vec3::new(-1.0, 0.0, 0.0), &Vec3::new(1.0, 1.0, 0.0), &lo, &hi).unwrap();
        assert_eq!(diagonal, (0.0, 1.0));
        assert!(clip_line_to_box(&Vec3::new(0.0, 2.0, 0.0), &Vec3::x(), &lo, &hi).is_none());
        assert!(clip_line_to_box(&Vec3::new(3.0, 0.0, 0.0), &Vec3::new(1.0, 1.0, 0.0), &lo, &hi).is_none());
    }

    #[test]
    fn sheet_grid_holds_every_panel() {
        for n in 1..30 {
            let (c, r) = sheet_grid(n);
            assert!(c * r >= n && c >= r && (c - 1) * r < n, "{n}: {c}x{r}");
        }
    }
}
