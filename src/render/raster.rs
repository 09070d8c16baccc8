//! PNG writer: rasterises the scene with tiny-skia (pure Rust, anti-aliased), text with a built-in bitmap font.

use tiny_skia::{Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

use super::font;
use super::scene::{
    finger_colour, Panel, Pt, Rgb, Scene, BACKGROUND, CONE_ALPHA, EDGE, FACE_ALPHA, REGION_ALPHA, TEXT,
};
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
    Stroke {
        width: width as f32,
        line_join: LineJoin::Round,
        line_cap: LineCap::Round,
        ..Stroke::default()
    }
}

/// Draws `text` in the bitmap font with cells snapped to whole pixels so it stays crisp; `(x, baseline)`
/// are absolute pixels. With `centred`, (x, baseline) is the middle of the text instead (face ids).
fn text(pixmap: &mut Pixmap, text: &str, x: f64, baseline: f64, font: f64, centred: bool) {
    let cell = (font / 9.0).round().max(1.0);
    let advance = (font::COLUMNS + 1) as f64 * cell;
    let count = text.chars().count() as f64;
    let (x, top) = if centred {
        (
            x - (count * advance - cell) / 2.0,
            baseline - font::CAP as f64 * cell / 2.0,
        )
    } else {
        (x, baseline - font::CAP as f64 * cell)
    };
    let (x, top) = (x.round(), top.round());
    let mut ink = paint(TEXT, 1.0);
    ink.anti_alias = false;
    for (i, c) in text.chars().enumerate() {
        for (col, row) in font::glyph(c) {
            let px = x + i as f64 * advance + col as f64 * cell;
            if let Some(r) = Rect::from_xywh(px as f32, (top + row as f64 * cell) as f32, cell as f32, cell as f32) {
                pixmap.fill_rect(r, &ink, Transform::identity(), None);
            }
        }
    }
}

/// Cones, force heads and contact points whose contact is (`hidden`) or is not behind the object.
fn overlay(pixmap: &mut Pixmap, panel: &Panel, hidden: bool, t: Transform) {
    let edge = stroke(panel.stroke);
    for r in panel.regions.iter().filter(|r| r.hidden == hidden) {
        if let Some(path) = polyline(&r.points, true) {
            let colour = finger_colour(r.finger);
            pixmap.fill_path(&path, &paint(colour, REGION_ALPHA), FillRule::Winding, t, None);
            pixmap.stroke_path(&path, &paint(colour, 1.0), &edge, t, None);
        }
    }
    for c in panel.cones.iter().filter(|c| c.hidden == hidden) {
        let colour = finger_colour(c.finger);
        if let Some(path) = polyline(&c.outline, true) {
            pixmap.fill_path(&path, &paint(colour, CONE_ALPHA), FillRule::Winding, t, None);
            pixmap.stroke_path(&path, &paint(colour, 1.0), &edge, t, None);
        }
        if let Some(path) = polyline(&c.rim, true) {
            pixmap.stroke_path(&path, &paint(colour, 1.0), &edge, t, None);
        }
    }
    for f in panel.forces.iter().filter(|f| f.hidden == hidden) {
        if let Some(path) = f.head.as_ref().and_then(|h| polyline(h, true)) {
            pixmap.fill_path(&path, &paint(finger_colour(f.finger), 1.0), FillRule::Winding, t, None);
        }
    }
    for c in panel.contacts.iter().filter(|c| c.hidden == hidden) {
        if let Some(path) = PathBuilder::from_circle(c.center.0 as f32, c.center.1 as f32, c.radius as f32) {
            pixmap.fill_path(&path, &paint(finger_colour(c.finger), 1.0), FillRule::Winding, t, None);
            pixmap.stroke_path(&path, &paint(EDGE, 1.0), &edge, t, None);
        }
    }
}

pub(crate) fn write(scene: &Scene) -> Result<Vec<u8>, RenderError> {
    let mut pixmap = Pixmap::new(scene.width, scene.height).ok_or(RenderError::ImageSize {
        width: scene.width,
        height: scene.height,
    })?;
    let bg = BACKGROUND;
    pixmap.fill(Color::from_rgba8(bg.0, bg.1, bg.2, 255));
    for panel in &scene.panels {
        let (ox, oy) = panel.offset;
        let t = Transform::from_translate(ox as f32, oy as f32);
        let edge = stroke(panel.stroke);
        overlay(&mut pixmap, panel, true, t);
        for f in &panel.faces {
            if let Some(path) = polyline(&f.points, true) {
                pixmap.fill_path(&path, &paint(f.fill, FACE_ALPHA), FillRule::Winding, t, None);
                pixmap.stroke_path(&path, &paint(EDGE, 1.0), &edge, t, None);
            }
        }
        let mut dashed = stroke(2.0 * panel.stroke);
        dashed.line_cap = LineCap::Butt;
        dashed.dash = StrokeDash::new(vec![6.0, 3.0], 0.0);
        for f in &panel.forces {
            if let Some(path) = polyline(&[f.from, f.to], false) {
                pixmap.stroke_path(&path, &paint(finger_colour(f.finger), 1.0), &dashed, t, None);
            }
        }
        overlay(&mut pixmap, panel, false, t);
        let font = panel.legend.font;
        for l in &panel.labels {
            text(&mut pixmap, &l.id.to_string(), ox + l.at.0, oy + l.at.1, font, true);
        }
        for (finger, c, r) in &panel.legend.swatches {
            if let Some(path) = PathBuilder::from_circle(c.0 as f32, c.1 as f32, *r as f32) {
                pixmap.fill_path(&path, &paint(finger_colour(*finger), 1.0), FillRule::Winding, t, None);
            }
        }
        for ((x, y), line) in &panel.legend.lines {
            text(&mut pixmap, line, ox + x, oy + y, font, false);
        }
    }
    pixmap.encode_png().map_err(|e| RenderError::Png(e.to_string()))
}
