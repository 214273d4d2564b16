//! Progress bars on long work (indicatif), shown only when the work is big enough to wait for.

/// A progress bar over `total` items (vertices, points) of `what`, shown from `from` items on.
pub fn bar(total: usize, from: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total as u64);
    if total >= from {
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{human_pos}}/{{human_len}} {what}, {{elapsed}} (eta {{eta}})"
            ))
            .expect("a valid template"),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

/// A progress bar over `total` vertices, shown for big meshes only (2M vertices and more).
pub fn vertex_bar(total: usize) -> indicatif::ProgressBar {
    bar(total, 2_000_000, "vertices")
}
