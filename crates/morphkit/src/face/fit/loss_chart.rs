//! The chart (SVG) of a fit's losses: one line per stage, loss against iteration, the loss
//! axis logarithmic (a fit's loss falls by orders of magnitude).

use super::face_fit::Stage;
use std::fmt::Write;

/// An SVG chart of the stages' losses (stages without losses are left out).
pub fn loss_chart(stages: &[Stage]) -> String {
    let (w, h, left, bottom) = (640.0, 360.0, 70.0, 40.0);
    let series: Vec<(&str, Vec<f64>)> = stages
        .iter()
        .filter(|s| !s.losses.is_empty())
        .map(|s| {
            (
                s.name,
                s.losses.iter().map(|l| l.max(1e-12).log10()).collect(),
            )
        })
        .collect();
    let all = series.iter().flat_map(|(_, v)| v.iter().copied());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() {
        (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
    } else {
        (0.0, 1.0)
    };
    let most = series
        .iter()
        .map(|(_, v)| v.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let x = |i: usize| left + (w - left - 20.0) * i as f64 / (most - 1) as f64;
    let y = |v: f64| 20.0 + (h - bottom - 20.0) * (hi - v) / (hi - lo);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let mut e = lo as i32;
    while e as f64 <= hi {
        let yy = y(e as f64);
        let _ = writeln!(
            s,
            "<line x1=\"{left}\" y1=\"{yy:.1}\" x2=\"{}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">1e{e}</text>",
            w - 20.0,
            left - 6.0,
            yy + 4.0
        );
        e += 1;
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">iteration</text><text x=\"16\" y=\"{}\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">loss</text>",
        0.5 * (left + w),
        h - 8.0,
        0.5 * h,
        0.5 * h
    );
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
    for (k, (name, v)) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        let pts: Vec<String> = v
            .iter()
            .enumerate()
            .map(|(i, &l)| format!("{:.1},{:.1}", x(i), y(l)))
            .collect();
        let _ = writeln!(
            s,
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"2\" points=\"{}\"/><text x=\"{}\" y=\"{}\" fill=\"{c}\">{name}</text>",
            pts.join(" "),
            left + 10.0,
            36.0 + 16.0 * k as f64
        );
    }
    s.push_str("</svg>\n");
    s
}
