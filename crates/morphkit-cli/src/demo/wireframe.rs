//! A mesh drawn as SVG for the demo: orthographic view from a yaw and a pitch, triangles
//! filled by the painter's algorithm (far to near) with per-vertex colours and Lambert
//! shading, plus lines (a lattice's control net). A stand-in until the renderer exists.

use std::fmt::Write;

/// What to draw in one panel.
pub struct Panel<'a> {
    pub positions: &'a [[f64; 3]],
    pub triangles: &'a [[u32; 3]],
    /// One colour per vertex, RGB in [0, 1].
    pub colors: &'a [[f32; 3]],
    /// Line segments drawn over the mesh (e.g. a lattice's control net).
    pub lines: &'a [([f64; 3], [f64; 3])],
    /// Points drawn as small squares.
    pub markers: &'a [[f64; 3]],
    pub title: &'a str,
}

/// The view: rotation about z by `yaw`, then about x by `pitch` (degrees); y of the view is
/// up on the page.
pub struct View {
    /// Degrees about z.
    pub yaw: f64,
    /// Degrees of tilt: 90 looks straight down the z axis, 0 along +y.
    pub pitch: f64,
}

impl View {
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let (sy, cy) = self.yaw.to_radians().sin_cos();
        let (sp, cp) = self.pitch.to_radians().sin_cos();
        let x = cy * p[0] - sy * p[1];
        let y = sy * p[0] + cy * p[1];
        let z = p[2];
        // Tilt (a rotation, so orientations are kept): right, up, towards the viewer.
        [x, sp * y + cp * z, -cp * y + sp * z]
    }
}

/// Panels side by side, all at the same scale, in one SVG `width` pixels wide.
pub fn panels_svg(panels: &[Panel], view: &View, width: f64) -> String {
    let projected: Vec<Vec<[f64; 3]>> = panels
        .iter()
        .map(|p| {
            p.positions
                .iter()
                .chain(p.lines.iter().flat_map(|(a, b)| [a, b]))
                .map(|&q| view.project(q))
                .collect()
        })
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in projected.iter().flatten() {
        for c in 0..2 {
            lo[c] = lo[c].min(q[c]);
            hi[c] = hi[c].max(q[c]);
        }
    }
    let n = panels.len().max(1) as f64;
    let panel_w = width / n;
    let margin = 0.06 * panel_w;
    let scale = ((panel_w - 2.0 * margin) / (hi[0] - lo[0]))
        .min((panel_w - 2.0 * margin) / (hi[1] - lo[1]));
    let panel_h = (hi[1] - lo[1]) * scale + 2.0 * margin + 24.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{panel_h:.0}\" viewBox=\"0 0 {width:.0} {panel_h:.0}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
    );
    let light = normalise([0.3, 0.5, 0.8]);
    for (k, panel) in panels.iter().enumerate() {
        let x0 = k as f64 * panel_w;
        let to_page = |q: [f64; 3]| {
            [
                x0 + margin + (q[0] - lo[0]) * scale,
                24.0 + margin + (hi[1] - q[1]) * scale,
            ]
        };
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"16\" font-family=\"sans-serif\" font-size=\"13\">{}</text>",
            x0 + margin,
            panel.title
        );
        let view_pts = &projected[k][..panel.positions.len()];
        let mut order: Vec<(f64, usize)> = panel
            .triangles
            .iter()
            .enumerate()
            .map(|(i, t)| (t.iter().map(|&v| view_pts[v as usize][2]).sum::<f64>(), i))
            .collect();
        // Far (small distance towards the viewer) first.
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, i) in order {
            let t = panel.triangles[i];
            let [a, b, c] = t.map(|v| view_pts[v as usize]);
            let nrm = normalise(cross(sub(b, a), sub(c, a)));
            // Back faces (counter-clockwise seen from outside, so facing away) are hidden.
            if nrm[2] < 0.0 {
                continue;
            }
            let shade = 0.35 + 0.65 * dot(nrm, light).max(0.0);
            let col: [f64; 3] = std::array::from_fn(|ch| {
                t.iter()
                    .map(|&v| panel.colors[v as usize][ch] as f64)
                    .sum::<f64>()
                    / 3.0
                    * shade
            });
            let [pa, pb, pc] = [a, b, c].map(to_page);
            let rgb = format!(
                "rgb({},{},{})",
                (col[0] * 255.0) as u8,
                (col[1] * 255.0) as u8,
                (col[2] * 255.0) as u8
            );
            let _ = writeln!(
                s,
                "<path d=\"M{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" fill=\"{rgb}\" stroke=\"{rgb}\" stroke-width=\"0.6\"/>",
                pa[0], pa[1], pb[0], pb[1], pc[0], pc[1]
            );
        }
        for (a, b) in panel.lines {
            let (pa, pb) = (to_page(view.project(*a)), to_page(view.project(*b)));
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#c21e9f\" stroke-opacity=\"0.7\" stroke-width=\"1\"/>",
                pa[0], pa[1], pb[0], pb[1]
            );
        }
        for m in panel.markers {
            let p = to_page(view.project(*m));
            let _ = writeln!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"5\" height=\"5\" fill=\"#c21e9f\"/>",
                p[0] - 2.5,
                p[1] - 2.5
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    if l > 0.0 {
        a.map(|v| v / l)
    } else {
        a
    }
}
