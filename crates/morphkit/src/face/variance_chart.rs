//! The variance-explained chart of a model: the cumulative fraction of the training set's
//! variance explained by the first k components, shape and colour, as an SVG line chart —
//! the curve one reads to choose how many components to keep ([`ComponentCount`]).
//!
//! The chart is 640 × 400 px: a grid every 10 %, the k axis from 0 to the larger component
//! count (about five ticks), one polyline per part starting at (0, 0 %), and a legend with
//! each part's component count. Coordinates are written to 0.1 px, so the file depends only
//! on the model. Cost: O(k).
//!
//! [`ComponentCount`]: super::ComponentCount
//!
//! ```
//! use morphkit::face::synth::Generator;
//! use morphkit::face::variance_chart::variance_svg;
//! use morphkit::face::{build_model, BuildOptions};
//! let g = Generator::new(0);
//! let meshes: Vec<_> = g.population(1, 5).into_iter().map(|f| f.mesh).collect();
//! let model = build_model(&meshes, &BuildOptions::default()).unwrap();
//! let svg = variance_svg(&model);
//! assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
//! assert_eq!(svg.matches("<polyline").count(), 2);
//! ```

use super::FaceModel;

/// The chart (an SVG document) of the cumulative variance explained by the first k shape and
/// colour components of `model` (see the module docs).
pub fn variance_svg(model: &FaceModel) -> String {
    let m = model;
    let (w, h, left, right, top, bottom) = (640.0, 400.0, 60.0, 20.0, 30.0, 50.0);
    let k = m
        .shape
        .num_components()
        .max(m.color.num_components())
        .max(1) as f64;
    let x = |i: f64| left + (w - left - right) * (i / k);
    let y = |v: f64| top + (h - top - bottom) * (1.0 - v);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for t in 0..=10 {
        let v = t as f64 / 10.0;
        let (x2, yv, tx, ty, pct) = (w - right, y(v), left - 6.0, y(v) + 4.0, t * 10);
        s += &format!(
            "<line x1=\"{left}\" x2=\"{x2}\" y1=\"{yv:.1}\" y2=\"{yv:.1}\" stroke=\"#ddd\"/><text x=\"{tx}\" y=\"{ty:.1}\" text-anchor=\"end\">{pct}%</text>\n"
        );
    }
    s += &format!(
        "<line x1=\"{left}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/><text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">components k (of {})</text>\n",
        w - right,
        y(0.0),
        y(0.0),
        (left + w - right) / 2.0,
        h - 12.0,
        k
    );
    s += &format!(
        "<text x=\"{left}\" y=\"18\">variance explained by the first k components</text>\n"
    );
    let step = ((k / 5.0).ceil() as usize).max(1);
    for i in (0..=k as usize).step_by(step) {
        let (tx, ty) = (x(i as f64), y(0.0) + 16.0);
        s += &format!("<text x=\"{tx:.1}\" y=\"{ty:.1}\" text-anchor=\"middle\">{i}</text>\n");
    }
    for (p, colour, label, row) in [
        (&m.shape, "#1f77b4", "shape", 0.0),
        (&m.color, "#d62728", "colour", 1.0),
    ] {
        let mut pts = format!("{:.1},{:.1}", x(0.0), y(0.0));
        for (i, v) in p.variance_explained().iter().enumerate() {
            pts += &format!(" {:.1},{:.1}", x(i as f64 + 1.0), y(*v));
        }
        s += &format!(
            "<polyline points=\"{pts}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>\n"
        );
        s += &format!(
            "<text x=\"{}\" y=\"{:.1}\" fill=\"{colour}\" text-anchor=\"end\">{label} ({} components)</text>\n",
            w - right - 6.0,
            y(0.0) - 10.0 - 16.0 * row,
            p.num_components()
        );
    }
    s + "</svg>\n"
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::face::pca::Pca;
    use crate::face::synth::Generator;
    use crate::face::{build_model, BuildOptions};

    /// The points of the polyline drawn in `colour`.
    fn polyline(svg: &str, colour: &str) -> Vec<(f64, f64)> {
        let line = svg
            .lines()
            .find(|l| l.starts_with("<polyline") && l.contains(colour))
            .unwrap();
        let pts = line.split('"').nth(1).unwrap();
        pts.split(' ')
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    }

    #[test]
    fn the_curves_are_the_cumulative_variance_explained() {
        let g = Generator::new(0);
        let meshes: Vec<_> = g.population(2, 7).into_iter().map(|f| f.mesh).collect();
        let model = build_model(&meshes, &BuildOptions::default()).unwrap();
        let svg = variance_svg(&model);
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\""));
        assert!(svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches('<').count(), svg.matches('>').count());
        assert_eq!(variance_svg(&model), svg, "deterministic");
        // Every component kept: at most m − 1 = 6.
        let k = model.shape.num_components();
        assert_eq!(k, 6);
        assert!(svg.contains("components k (of 6)"));
        assert!(svg.contains("shape (6 components)"));
        for (part, colour) in [(&model.shape, "#1f77b4"), (&model.color, "#d62728")] {
            let pts = polyline(&svg, colour);
            assert_eq!(pts.len(), part.num_components() + 1);
            // From (0, 0 %) at the axes' corner, rising, to 100 % (lossless on the training
            // set) at the right edge: x from 60 to 620 px, y from 350 (0 %) to 30 (100 %).
            assert_eq!(pts[0], (60.0, 350.0));
            assert!(pts.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 <= w[0].1));
            let ve = part.variance_explained();
            for (p, v) in pts[1..].iter().zip(&ve) {
                assert!((p.1 - (30.0 + 320.0 * (1.0 - v))).abs() <= 0.05 + 1e-9);
            }
            assert_eq!(*pts.last().unwrap(), (620.0, 30.0));
        }
        // Axis ticks 0 … 6 in steps of 2 (about five ticks).
        for i in [0, 2, 4, 6] {
            assert!(svg.contains(&format!("text-anchor=\"middle\">{i}</text>")));
        }
        assert!(!svg.contains("text-anchor=\"middle\">1</text>"));
    }

    #[test]
    fn a_model_without_components_is_a_flat_chart() {
        let g = Generator::new(0);
        let meshes: Vec<_> = g.population(3, 2).into_iter().map(|f| f.mesh).collect();
        let mut model = build_model(&meshes, &BuildOptions::default()).unwrap();
        model.shape = Pca::empty();
        model.color = Pca::empty();
        let svg = variance_svg(&model);
        assert!(svg.contains("components k (of 1)"));
        assert_eq!(polyline(&svg, "#1f77b4"), [(60.0, 350.0)]);
        assert!(svg.contains("colour (0 components)"));
    }
}
