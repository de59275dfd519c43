//! Renders a small chart to `demo.png` and `demo.svg` in the current folder, to look at.
fn main() {
    let pts: Vec<(f64, f64)> = (0..200)
        .map(|i| (i as f64 * 0.05 - 5.0, (i as f64 / 20.0).sin() * 20.0))
        .collect();
    let chart = hydrosteer_plot::Chart::new("Flow areas", "angle (deg)", "area (mm²)")
        .line("P-LG", pts.clone())
        .dashed_line("measured", pts.iter().map(|&(x, y)| (x, 0.7 * y)).collect());
    hydrosteer_plot::write_chart(std::path::Path::new("demo.png"), &chart).expect("png");
    hydrosteer_plot::write_chart(std::path::Path::new("demo.svg"), &chart).expect("svg");
}
