//! The scaling figures: log-log SVGs of time against order, one curve per
//! implementation, each labelled with its fitted exponent.

use plotters::prelude::*;

use super::page::{FIT_FROM, SIZES, fmt_time};
use super::results::Results;
use super::stats::power_fit;

/// One curve: label, points (n, seconds), colour.
pub struct Curve {
    /// Legend text (without the exponent).
    pub label: String,
    /// (n, seconds).
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
}

/// The curves of a series: ours (criterion) and the peers given, for ids `prefix{n}`.
pub fn curves(r: &Results, prefix: &str, peers: &[(&str, &str)]) -> Vec<Curve> {
    let colors = [
        RGBColor(200, 30, 30),
        RGBColor(30, 90, 200),
        RGBColor(20, 150, 60),
        RGBColor(160, 80, 200),
    ];
    let mut out = vec![Curve {
        label: "ours".into(),
        points: SIZES
            .iter()
            .filter_map(|&n| r.median(&format!("{prefix}{n}")).map(|t| (n as f64, t)))
            .collect(),
        color: colors[0],
    }];
    for (i, (key, label)) in peers.iter().enumerate() {
        out.push(Curve {
            label: (*label).into(),
            points: SIZES
                .iter()
                .filter_map(|&n| {
                    r.peer(&format!("{prefix}{n}"), key)
                        .and_then(|p| p.median_s)
                        .map(|t| (n as f64, t))
                })
                .collect(),
            color: colors[(i + 1) % colors.len()],
        });
    }
    out.retain(|c| !c.points.is_empty());
    out
}

/// The legend text of a curve: its label and fitted exponent.
pub fn legend(c: &Curve) -> String {
    match power_fit(&c.points, FIT_FROM as f64) {
        Some(f) => format!("{}: t ~ n^{:.2} (fit n >= {FIT_FROM})", c.label, f.exponent),
        None => c.label.clone(),
    }
}

/// Renders a log-log SVG.
pub fn render(title: &str, curves: &[Curve]) -> Result<Vec<u8>, String> {
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
    if !(lo > 0.0 && hi >= lo) {
        return Err("no points to plot".into());
    }
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (3.0f64..500.0).log_scale(),
                (lo / 2.0..hi * 2.0).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("order n")
            .y_desc("time per call")
            .y_label_formatter(&|y| fmt_time(*y))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(|e| e.to_string())?;
        for c in curves {
            let color = c.color;
            chart
                .draw_series(LineSeries::new(c.points.clone(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(legend(c))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(c.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(text.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench_compare::results::tests::sample;

    #[test]
    fn dare_figure_has_fitted_exponents() {
        let r = sample();
        let c = curves(
            &r,
            "dare/random_n",
            &[("scipy", "SciPy"), ("slicot", "SLICOT")],
        );
        // SLICOT has only a skip: no curve.
        assert_eq!(c.len(), 2);
        assert_eq!(legend(&c[0]), "ours: t ~ n^3.00 (fit n >= 64)");
        let svg = String::from_utf8(render("DARE", &c).unwrap()).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("SciPy: t ~ n^3.00"));
    }

    #[test]
    fn empty_figure_is_an_error() {
        assert!(render("x", &[]).is_err());
    }
}
