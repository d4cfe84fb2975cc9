//! The PNG shows the data and nothing else: no pixel of a series lies outside the plot area.
//!
//! A series that zig-zags between its extremes (what the min/max envelope of a resonant
//! torque trace looks like) used to be drawn as one wide polyline whose mitred joins spiked
//! far outside the axes, through the title (Fig. 15a) and into the margins (Fig. 16b).

use plant_emulator::output::plot::{Chart, PALETTE, Series, rasterise};

#[test]
fn no_series_pixel_lies_outside_the_plot_area() {
    // 20 000 samples alternating between two levels with a slow drift and a few sharp spikes:
    // after the envelope, nearly every join is a reversal.
    let n = 20_000;
    let x: Vec<f64> = (0..n).map(|i| f64::from(i) * 0.01).collect();
    let y: Vec<f64> = (0..n)
        .map(|i| {
            let base = 140.0 + 60.0 * (f64::from(i) * 0.002).sin();
            let swing = if i % 2 == 0 { 60.0 } else { -60.0 };
            let spike = if i % 997 == 0 { 30.0 } else { 0.0 };
            base + swing + spike
        })
        .collect();
    let flat: Vec<f64> = (0..n).map(|i| 120.0 + f64::from(i % 3)).collect();
    let colour = PALETTE[2];
    let chart = Chart {
        title: "raster test".to_string(),
        x_label: "time [s]".to_string(),
        y_label: "torque [kN·m]".to_string(),
        series: vec![
            Series {
                name: "zig-zag".to_string(),
                x: &x,
                y: &y,
                color: colour,
            },
            Series {
                name: "flat".to_string(),
                x: &x,
                y: &flat,
                color: PALETTE[1],
            },
        ],
        ..Chart::default()
    };
    let r = rasterise(&chart).expect("rasterise");
    let (xs, ys) = r.plot_area.clone();
    // A 2-px line may spread one pixel beyond its centre at the edge of the area.
    let inside = |px: i32, py: i32| {
        px >= xs.start - 2 && px < xs.end + 2 && py >= ys.start - 2 && py < ys.end + 2
    };
    let mut outside = Vec::new();
    let mut drawn = 0usize;
    for py in 0..r.height as i32 {
        for px in 0..r.width as i32 {
            let k = 3 * (py as usize * r.width as usize + px as usize);
            if r.rgb[k..k + 3] == [colour.0, colour.1, colour.2] {
                drawn += 1;
                if !inside(px, py) {
                    outside.push((px, py));
                }
            }
        }
    }
    assert!(drawn > 1000, "the series drew only {drawn} pixels");
    assert!(
        outside.is_empty(),
        "{} series pixels outside the plot area {xs:?} x {ys:?}, e.g. {:?}",
        outside.len(),
        &outside[..outside.len().min(10)]
    );
}
