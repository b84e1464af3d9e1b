//! The route's trajectory colored by localization error, as in dissertation Fig. 5.18, as
//! an SVG document: walls in grey, the topological map's edges in light blue, the driven
//! path in segments colored from green (0 m) through yellow to red (2 m or more).
//!
//! ```
//! use beobot_sim::{builtin, plot::trajectory_svg};
//!
//! let world = builtin::short_world();
//! // [x, y, localization error] per step.
//! let svg = trajectory_svg(&world, &[[0.0, 0.0, 0.1], [1.0, 0.0, 0.4], [2.0, 0.0, 2.5]]);
//! assert!(svg.starts_with("<svg") && svg.contains("</svg>"));
//! ```

use std::fmt::Write;

use crate::world::World;

/// The color of an error: green at 0, yellow at 1 m, red at 2 m and beyond.
fn color(err: f32) -> String {
    let x = (err / 2.0).clamp(0.0, 1.0);
    let (r, g) = if x < 0.5 {
        ((510.0 * x) as u8, 200)
    } else {
        (255, (200.0 * (2.0 - 2.0 * x)) as u8)
    };
    format!("rgb({r},{g},0)")
}

/// An SVG picture of `trajectory` (`[x, y, loc error]` per step) in `world`.
#[must_use]
pub fn trajectory_svg(world: &World, trajectory: &[[f32; 3]]) -> String {
    let mut xs: Vec<f32> = world.map.nodes().iter().map(|p| p.x).collect();
    let mut ys: Vec<f32> = world.map.nodes().iter().map(|p| p.y).collect();
    xs.extend(trajectory.iter().map(|p| p[0]));
    ys.extend(trajectory.iter().map(|p| p[1]));
    let fold = |v: &[f32], f: fn(f32, f32) -> f32, init: f32| v.iter().copied().fold(init, f);
    let (x0, x1) = (
        fold(&xs, f32::min, f32::MAX) - 10.0,
        fold(&xs, f32::max, f32::MIN) + 10.0,
    );
    let (y0, y1) = (
        fold(&ys, f32::min, f32::MAX) - 10.0,
        fold(&ys, f32::max, f32::MIN) + 10.0,
    );
    let scale = 800.0 / (x1 - x0).max(y1 - y0).max(1.0);
    let (w, h) = ((x1 - x0) * scale, (y1 - y0) * scale);
    let px = |x: f32| (x - x0) * scale;
    let py = |y: f32| (y1 - y) * scale;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.1} {h:.1}">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for wall in &world.walls {
        let pts: Vec<String> = wall
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.x), py(p.y)))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#888888" stroke-width="1.5"/>"##,
            pts.join(" ")
        );
    }
    let nodes = world.map.nodes();
    for e in world.map.edges() {
        let (a, b) = (nodes[e.from], nodes[e.to]);
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#9cf" stroke-width="1"/>"##,
            px(a.x),
            py(a.y),
            px(b.x),
            py(b.y)
        );
    }
    for pair in trajectory.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="2.5"/>"#,
            px(a[0]),
            py(a[1]),
            px(b[0]),
            py(b[1]),
            color(b[2])
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="8" y="18" font-family="sans-serif" font-size="14">{}: localization error, green 0 m, yellow 1 m, red 2 m+</text>"#,
        world.name
    );
    s.push_str("</svg>\n");
    s
}
