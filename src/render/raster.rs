//! PNG writer: rasterises the scene with tiny-skia (pure Rust, anti-aliased).

use tiny_skia::{Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};

use super::scene::{finger_colour, Pt, Rgb, Scene, BACKGROUND, CONE_ALPHA, EDGE, TEXT};
use super::RenderError;

fn paint(c: Rgb, alpha: f64) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c.0, c.1, c.2, (alpha * 255.0).round() as u8);
    p.anti_alias = true;
    p
}

fn polyline(pts: &[Pt], close: bool) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = pts.split_first()?;
    pb.move_to(first.0 as f32, first.1 as f32);
    for p in rest {
        pb.line_to(p.0 as f32, p.1 as f32);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

fn stroke(width: f64) -> Stroke {
    Stroke { width: width as f32, line_join: LineJoin::Round, line_cap: LineCap::Round, ..Stroke::default() }
}

pub(crate) fn write(scene: &Scene) -> Result<Vec<u8>, RenderError> {
    let mut pixmap = Pixmap::new(scene.width, scene.height)
        .ok_or(RenderError::TooSmall { width: scene.width as f64, height: scene.height as f64 })?;
    let bg = BACKGROUND;
    pixmap.fill(Color::from_rgba8(bg.0, bg.1, bg.2, 255));
    for panel in &scene.panels {
        let t = Transform::from_translate(panel.offset.0 as f32, panel.offset.1 as f32);
        let edge = stroke(panel.stroke);
        let fill = |pixmap: &mut Pixmap, path: &tiny_skia::Path, c: Rgb, a: f64| {
            pixmap.fill_path(path, &paint(c, a), FillRule::Winding, t, None)
        };
        for f in &panel.faces {
            if let Some(path) = polyline(&f.points, true) {
                fill(&mut pixmap, &path, f.fill, 1.0);
                pixmap.stroke_path(&path, &paint(EDGE, 1.0), &edge, t, None);
            }
        }
        for c in &panel.cones {
            let colour = finger_colour(c.finger);
            if let Some(path) = polyline(&c.outline, true) {
                fill(&mut pixmap, &path, colour, CONE_ALPHA);
                pixmap.stroke_path(&path, &paint(colour, 1.0), &edge, t, None);
            }
            if let Some(path) = polyline(&c.rim, true) {
                pixmap.stroke_path(&path, &paint(colour, 1.0), &edge, t, None);
            }
        }
        let mut dashed = stroke(2.0 * panel.stroke);
        dashed.line_cap = LineCap::Butt;
        dashed.dash = StrokeDash::new(vec![6.0, 3.0], 0.0);
        for f in &panel.forces {
            let colour = finger_colour(f.finger);
            if let Some(path) = polyline(&[f.from, f.to], false) {
                pixmap.stroke_path(&path, &paint(colour, 1.0), &dashed, t, None);
            }
            if let Some(path) = f.head.as_ref().and_then(|h| polyline(h, true)) {
                fill(&mut pixmap, &path, colour, 1.0);
            }
        }
        for c in &panel.contacts {
            if let Some(path) = PathBuilder::from_circle(c.center.0 as f32, c.center.1 as f32, c.radius as f32) {
                fill(&mut pixmap, &path, finger_colour(c.finger), 1.0);
                pixmap.stroke_path(&path, &paint(EDGE, 1.0), &edge, t, None);
            }
        }
        for (finger, c, r) in &panel.legend.swatches {
            if let Some(path) = PathBuilder::from_circle(c.0 as f32, c.1 as f32, *r as f32) {
                fill(&mut pixmap, &path, finger_colour(*finger), 1.0);
            }
        }
        let _ = TEXT;
    }
    pixmap.encode_png().map_err(|e| RenderError::Png(e.to_string()))
}
