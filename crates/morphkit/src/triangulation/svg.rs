//! A picture of a triangulation as an SVG document.
//!
//! Coordinates are image pixels (y down), which is SVG's own convention, so the picture shows
//! the points as they would lie on the image. The drawing is scaled to fit
//! [`SvgOptions::width`]; with [`SvgOptions::color_by_angle`] each triangle is filled by its
//! smallest angle, from red (0°) through yellow (30°) to green (60°, equilateral), with a
//! legend.

use super::quality::min_angles;
use super::Triangulation;
use crate::geom::{bounding_box, Point2};
use std::fmt::Write;

/// How to draw a triangulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgOptions {
    /// Width of the picture in SVG pixels. Default value: 800.
    pub width: f64,
    /// Fill each triangle by its minimum angle. Default value: false.
    pub color_by_angle: bool,
    /// Draw the points as dots. Default value: true.
    pub show_points: bool,
    /// A caption drawn at the top; a second and later lines (split at `\n`) are drawn
    /// smaller. Default value: none.
    pub title: Option<String>,
}

impl Default for SvgOptions {
    fn default() -> Self {
        SvgOptions {
            width: 800.0,
            color_by_angle: false,
            show_points: true,
            title: None,
        }
    }
}

/// Colour of a minimum angle (degrees) on the red–yellow–green scale, as `#rrggbb`.
pub fn angle_color(deg: f64) -> String {
    let t = (deg / 60.0).clamp(0.0, 1.0);
    let stops = [
        (0.0, [215.0, 48.0, 39.0]),
        (0.5, [254.0, 224.0, 139.0]),
        (1.0, [26.0, 152.0, 80.0]),
    ];
    let i = if t <= 0.5 { 0 } else { 1 };
    let (t0, c0) = stops[i];
    let (t1, c1) = stops[i + 1];
    let s = (t - t0) / (t1 - t0);
    let c: Vec<u8> = (0..3)
        .map(|k| (c0[k] + s * (c1[k] - c0[k])).round() as u8)
        .collect();
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The SVG document for triangulation `t` of `points`.
pub fn to_svg(points: &[Point2], t: &Triangulation, options: &SvgOptions) -> String {
    let (lo, hi) = bounding_box(points).unwrap_or_default();
    let span = (hi.x - lo.x).max(hi.y - lo.y).max(f64::MIN_POSITIVE);
    let margin = 20.0;
    let title_lines: Vec<&str> = options
        .title
        .as_deref()
        .map(|t| t.lines().collect())
        .unwrap_or_default();
    let top = if title_lines.is_empty() {
        0.0
    } else {
        14.0 + 20.0 * title_lines.len() as f64
    };
    let legend = if options.color_by_angle { 40.0 } else { 0.0 };
    let scale = (options.width - 2.0 * margin) / span;
    let height = (hi.y - lo.y) * scale + 2.0 * margin + top + legend;
    let map = |p: Point2| {
        (
            (p.x - lo.x) * scale + margin,
            (p.y - lo.y) * scale + margin + top,
        )
    };
    let n = points.len().max(1) as f64;
    let stroke = (options.width / n.sqrt() / 40.0).clamp(0.3, 1.5);
    let dot = (stroke * 1.8).clamp(0.8, 3.5);

    let mut s = String::with_capacity(200 + 120 * t.len());
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{height:.0}" viewBox="0 0 {w:.0} {height:.0}" font-family="sans-serif">"#,
        w = options.width
    );
    s.push_str("\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    for (i, line) in title_lines.iter().enumerate() {
        let (size, y) = if i == 0 {
            (17, 26.0)
        } else {
            (13, 26.0 + 20.0 * i as f64)
        };
        let _ = writeln!(
            s,
            r#"<text x="{margin}" y="{y}" font-size="{size}">{}</text>"#,
            xml_escape(line)
        );
    }
    if options.color_by_angle {
        s.push_str("<g stroke=\"none\">\n");
        for (tri, m) in t.iter().zip(min_angles(points, t)) {
            let [a, b, c] = tri.map(|v| map(points[v as usize]));
            let _ = writeln!(
                s,
                r#"<polygon points="{:.2},{:.2} {:.2},{:.2} {:.2},{:.2}" fill="{}"/>"#,
                a.0,
                a.1,
                b.0,
                b.1,
                c.0,
                c.1,
                angle_color(m.to_degrees())
            );
        }
        s.push_str("</g>\n");
    }
    let _ = writeln!(
        s,
        r##"<path fill="none" stroke="#222" stroke-width="{stroke:.2}" stroke-linejoin="round" d=""##
    );
    for (a, b) in t.edges() {
        let (pa, pb) = (map(points[a as usize]), map(points[b as usize]));
        let _ = write!(s, "M{:.2} {:.2}L{:.2} {:.2}", pa.0, pa.1, pb.0, pb.1);
    }
    s.push_str("\"/>\n");
    if options.show_points {
        s.push_str("<g fill=\"#1f4e9c\">\n");
        for &p in points {
            let (x, y) = map(p);
            let _ = writeln!(s, r#"<circle cx="{x:.2}" cy="{y:.2}" r="{dot:.2}"/>"#);
        }
        s.push_str("</g>\n");
    }
    if options.color_by_angle {
        let y = height - legend + 8.0;
        let _ = writeln!(
            s,
            r#"<text x="{margin}" y="{:.0}" font-size="12">minimum angle</text>"#,
            y + 12.0
        );
        for k in 0..=12 {
            let deg = 5.0 * k as f64;
            let x = margin + 110.0 + 26.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<rect x="{x:.0}" y="{y:.0}" width="26" height="14" fill="{}"/><text x="{:.0}" y="{:.0}" font-size="10">{deg:.0}°</text>"#,
                angle_color(deg),
                x + 4.0,
                y + 27.0
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_span_red_to_green() {
        assert_eq!(angle_color(0.0), "#d73027");
        assert_eq!(angle_color(60.0), "#1a9850");
        assert_eq!(angle_color(90.0), "#1a9850");
    }

    #[test]
    fn draws_every_edge_and_point() {
        let pts = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]].map(Point2::from);
        let t = super::super::delaunay(&pts).unwrap();
        let svg = to_svg(
            &pts,
            &t,
            &SvgOptions {
                color_by_angle: true,
                ..Default::default()
            },
        );
        assert_eq!(svg.matches("<circle").count(), 4);
        assert_eq!(svg.matches('M').count(), 5);
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }
}
