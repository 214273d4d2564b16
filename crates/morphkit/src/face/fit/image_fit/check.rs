//! Access for the gradient test in `fit::tests`: the analytic Jacobian of stage 2 against
//! central differences.

use super::*;

/// The analytic Jacobian of the image rows (colour and albedo bound) against central
/// differences of the residual for every parameter; returns the worst relative
/// difference and how many albedo-bound rows are active.
pub(crate) fn worst_gradient_error(
    model: &FaceModel,
    views: &[LandmarkedPhoto],
    state: &FitState,
    samples: usize,
) -> (f64, usize) {
    let options = ImageFitOptions {
        samples,
        ..Default::default()
    };
    let mut p = Problem::new(model, views, state, &options);
    p.sigma = vec![0.05; views.len()];
    let mut rng = Rng::new(3);
    let drawn = p.draw_samples(state, 0, &mut rng);
    let active = Active {
        shape: state.shape.len(),
        expression: state.expression.len(),
        color: state.color.len(),
        views: views.len(),
    };
    let (j, r0) = p.linearise(state, &drawn, 0, &active);
    let rows_of = |s: &FitState| -> Vec<f64> {
        let geo = p.geometry(s);
        drawn
            .iter()
            .flat_map(|smp| {
                let r = p.residual(s, &geo, smp.view, smp.vertex, 0);
                r.map(|x| x * smp.weight.sqrt())
            })
            .chain(drawn.iter().flat_map(|smp| {
                albedo(model, smp.vertex as usize, &s.color)
                    .map(|a| out_of_range(a) * smp.weight.sqrt())
            }))
            .collect()
    };
    let base = rows_of(state);
    for (i, b) in base.iter().enumerate() {
        assert!((b - r0[(i, 0)]).abs() < 1e-9, "residual row {i}");
    }
    let mut worst: f64 = 0.0;
    let h = 1e-6;
    for col in 0..active.cols() {
        let mut d = vec![0.0; active.cols()];
        d[col] = -h;
        let plus = rows_of(&stepped(state, &d, &active));
        d[col] = h;
        let minus = rows_of(&stepped(state, &d, &active));
        let scale = (0..base.len())
            .map(|i| j[(i, col)].abs())
            .fold(1e-6, f64::max);
        for i in 0..base.len() {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            worst = worst.max((fd - j[(i, col)]).abs() / scale);
        }
    }
    let bound_rows = base[3 * drawn.len()..]
        .iter()
        .filter(|&&x| x != 0.0)
        .count();
    (worst, bound_rows)
}
