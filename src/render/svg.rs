//! SVG writer. Every element carries a class (and `data-*` ids) so tools and tests can find what it shows.

use std::fmt::Write;

use super::scene::{
    finger_colour, fixed, Panel, Pt, Scene, BACKGROUND, CONE_ALPHA, EDGE, FACE_ALPHA, REGION_ALPHA, TEXT,
};

fn n(x: f64) -> String {
    fixed(x, 2)
}

fn points(pts: &[Pt]) -> String {
    pts.iter()
        .map(|p| format!("{},{}", n(p.0), n(p.1)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn path(pts: &[Pt]) -> String {
    let mut d = String::new();
    for (i, p) in pts.iter().enumerate() {
        let _ = write!(d, "{}{},{} ", if i == 0 { 'M' } else { 'L' }, n(p.0), n(p.1));
    }
    d.push('Z');
    d
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(crate) fn write(scene: &Scene) -> String {
    let (w, h) = (scene.width, scene.height);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, "<title>{}</title>", escape(&scene.title));
    let _ = writeln!(
        s,
        r#"<rect class="background" width="{w}" height="{h}" fill="{}"/>"#,
        BACKGROUND.hex()
    );
    for panel in &scene.panels {
        let grasp = panel.grasp.map(|k| format!(r#" data-grasp="{k}""#)).unwrap_or_default();
        let _ = writeln!(
            s,
            r#"<g class="panel"{grasp} transform="translate({},{})">"#,
            n(panel.offset.0),
            n(panel.offset.1)
        );
        let sw = n(panel.stroke);
        s.push_str("<g class=\"behind\">\n");
        overlay(&mut s, panel, true);
        s.push_str("</g>\n");
        let _ = writeln!(
            s,
            r#"<g class="object" stroke="{}" stroke-width="{sw}" stroke-linejoin="round" fill-opacity="{}">"#,
            EDGE.hex(),
            fixed(FACE_ALPHA, 2)
        );
        for f in &panel.faces {
            let _ = writeln!(
                s,
                r#"<polygon class="face" data-face="{}" points="{}" fill="{}"/>"#,
                f.id,
                points(&f.points),
                f.fill.hex()
            );
        }
        s.push_str("</g>\n<g class=\"forces\">\n");
        let force_width = n(2.0 * panel.stroke);
        for f in &panel.forces {
            let _ = writeln!(
                s,
                r#"<line class="force" data-finger="{}" x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{force_width}" stroke-dasharray="6 3"/>"#,
                f.finger,
                n(f.from.0),
                n(f.from.1),
                n(f.to.0),
                n(f.to.1),
                finger_colour(f.finger).hex()
            );
        }
        s.push_str("</g>\n<g class=\"front\">\n");
        overlay(&mut s, panel, false);
        s.push_str("</g>\n");
        if !panel.labels.is_empty() {
            let _ = writeln!(
                s,
                r#"<g class="face-ids" font-size="{}" text-anchor="middle" dominant-baseline="central" fill="{}">"#,
                n(panel.legend.font),
                TEXT.hex()
            );
            for l in &panel.labels {
                let _ = writeln!(
                    s,
                    r#"<text class="face-id" data-face="{}" x="{}" y="{}">{}</text>"#,
                    l.id,
                    n(l.at.0),
                    n(l.at.1),
                    l.id
                );
            }
            s.push_str("</g>\n");
        }
        let _ = writeln!(
            s,
            r#"<g class="legend" font-size="{}" fill="{}">"#,
            n(panel.legend.font),
            TEXT.hex()
        );
        for (finger, c, r) in &panel.legend.swatches {
            let _ = writeln!(
                s,
                r#"<circle class="swatch" data-finger="{finger}" cx="{}" cy="{}" r="{}" fill="{}"/>"#,
                n(c.0),
                n(c.1),
                n(*r),
                finger_colour(*finger).hex()
            );
        }
        for (at, text) in &panel.legend.lines {
            let _ = writeln!(s, r#"<text x="{}" y="{}">{}</text>"#, n(at.0), n(at.1), escape(text));
        }
        s.push_str("</g>\n</g>\n");
    }
    s.push_str("</svg>\n");
    s
}

/// Cones, force heads and contact points whose contact is (`hidden`) or is not behind the object.
fn overlay(s: &mut String, panel: &Panel, hidden: bool) {
    let sw = n(panel.stroke);
    let flag = if hidden { r#" data-hidden="true""# } else { "" };
    for r in panel.regions.iter().filter(|r| r.hidden == hidden) {
        let colour = finger_colour(r.finger).hex();
        let _ = writeln!(
            s,
            r#"<polygon class="region" data-finger="{}"{flag} points="{}" fill="{colour}" fill-opacity="{}" stroke="{colour}" stroke-width="{sw}"/>"#,
            r.finger,
            points(&r.points),
            fixed(REGION_ALPHA, 2)
        );
    }
    for c in panel.cones.iter().filter(|c| c.hidden == hidden) {
        let colour = finger_colour(c.finger).hex();
        let _ = writeln!(
            s,
            r#"<path class="cone" data-finger="{}"{flag} d="{}" fill="{colour}" fill-opacity="{}" stroke="{colour}" stroke-width="{sw}"/>"#,
            c.finger,
            path(&c.outline),
            fixed(CONE_ALPHA, 2)
        );
        let _ = writeln!(
            s,
            r#"<path class="cone-rim" data-finger="{}"{flag} d="{}" fill="none" stroke="{colour}" stroke-width="{sw}"/>"#,
            c.finger,
            path(&c.rim)
        );
    }
    for f in panel.forces.iter().filter(|f| f.hidden == hidden) {
        if let Some(head) = &f.head {
            let _ = writeln!(
                s,
                r#"<polygon class="force-head" data-finger="{}"{flag} points="{}" fill="{}"/>"#,
                f.finger,
                points(head),
                finger_colour(f.finger).hex()
            );
        }
    }
    for c in panel.contacts.iter().filter(|c| c.hidden == hidden) {
        let _ = writeln!(
            s,
            r#"<circle class="contact" data-finger="{}"{flag} cx="{}" cy="{}" r="{}" fill="{}" stroke="{}" stroke-width="{sw}"/>"#,
            c.finger,
            n(c.center.0),
            n(c.center.1),
            n(c.radius),
            finger_colour(c.finger).hex(),
            EDGE.hex()
        );
    }
}
