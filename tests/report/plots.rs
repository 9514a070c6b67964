//! SVG plot helpers: deterministic output, units on the axes, the data actually drawn, and
//! bad data refused.

use dvti::report::plot::{
    bar_chart, heat_map, histogram, line_plot, loglog_plot, Axis, BarChart, HeatMap, HistogramPlot,
    LegendPosition, LinePlot, PlotError, Series, SeriesStyle,
};

fn deflection_plot() -> LinePlot {
    // A Zimmermann-like deflection line, measured (markers) vs computed (line).
    let computed: Vec<(f64, f64)> = (0..=40)
        .map(|i| {
            let x = f64::from(i) * 0.1;
            let l = 0.8;
            (x, 1.17 * (-x / l).exp() * ((x / l).cos() + (x / l).sin()))
        })
        .collect();
    let measured: Vec<(f64, f64)> = computed
        .iter()
        .step_by(6)
        .map(|&(x, y)| (x, y + 0.02))
        .collect();
    LinePlot::new(
        "Deflection line seat 12",
        Axis::new("offset", "m"),
        Axis::new("deflection", "mm"),
    )
    .with(Series::line("FEM", computed))
    .with(Series::markers("Benkelman", measured))
}

fn psd_plot() -> LinePlot {
    // ERRI low vertical PSD over 0.5–50 m wavelengths, against wavenumber in 1/m.
    let (a, wc, wr) = (4.032e-7, 0.8246, 0.0206);
    let pts: Vec<(f64, f64)> = (0..=100)
        .map(|k| {
            let f = 0.02 * (100.0f64).powf(f64::from(k) / 100.0); // 0.02 … 2 1/m
            let om = 2.0 * std::f64::consts::PI * f;
            (f, a * wc * wc / ((om * om + wr * wr) * (om * om + wc * wc)))
        })
        .collect();
    let mut p = LinePlot::new(
        "Vertical PSD",
        Axis::new("wavenumber", "1/m"),
        Axis::new("PSD", "m²/(1/m)"),
    )
    .with(Series::line("ERRI low", pts))
    .marker(1.0 / 0.6, "seat spacing 0.6 m");
    p.legend = LegendPosition::LowerLeft;
    p.series.push(Series {
        name: String::new(),
        points: vec![(0.0, 1.0), (0.1, 0.0), (0.5, 1e-8)],
        style: SeriesStyle::LineAndMarkers,
    });
    p
}

fn residual_map() -> HeatMap {
    let seats: Vec<f64> = (0..10).map(|i| f64::from(2 + 2 * i)).collect();
    let offsets: Vec<f64> = (0..5).map(|k| f64::from(k) * 0.6).collect();
    let values: Vec<Vec<Option<f64>>> = (0..5)
        .map(|k| {
            (0..10)
                .map(|i| {
                    if (i + k) % 7 == 3 {
                        None
                    } else {
                        Some(0.1 * f64::from(i - 4) / f64::from(k + 1))
                    }
                })
                .collect()
        })
        .collect();
    HeatMap::new(
        "Residual map",
        Axis::new("loaded seat", "-"),
        Axis::new("offset", "m"),
        Axis::new("residual", "mm"),
        seats,
        offsets,
        values,
    )
}

/// Each helper renders the same SVG twice, a complete SVG document with the axis titles
/// (with units) and the legend names in it.
#[test]
fn plots_are_deterministic_and_labelled() {
    let hist = HistogramPlot::new(
        "Wheel load distribution",
        Axis::new("wheel load", "kN"),
        Axis::new("share of samples", "%"),
        vec![80.0, 90.0, 100.0, 110.0, 120.0, 130.0],
        vec![2.0, 18.0, 55.0, 21.0, 4.0],
    );
    let bars = BarChart::new(
        "DLF by run",
        Axis::plain("run"),
        Axis::new("DLF", "%"),
        vec![
            ("611".into(), 11.1),
            ("522".into(), 25.2),
            ("333".into(), 19.5),
        ],
    );
    type Render = Box<dyn Fn() -> Result<String, PlotError>>;
    let renders: Vec<(&str, Render, Vec<&str>)> = vec![
        (
            "line",
            Box::new(|| line_plot(&deflection_plot())),
            vec!["offset [m]", "deflection [mm]", "FEM", "Benkelman"],
        ),
        (
            "loglog",
            Box::new(|| loglog_plot(&psd_plot())),
            vec!["wavenumber [1/m]", "ERRI low", "seat spacing 0.6 m"],
        ),
        (
            "histogram",
            Box::new(move || histogram(&hist)),
            vec!["wheel load [kN]", "share of samples [%]"],
        ),
        (
            "bars",
            Box::new(move || bar_chart(&bars)),
            vec!["DLF [%]", "611", "522", "333"],
        ),
        (
            "heatmap",
            Box::new(|| heat_map(&residual_map())),
            vec!["loaded seat [-]", "offset [m]", "residual [mm]"],
        ),
    ];
    for (name, render, texts) in renders {
        let a = render().unwrap_or_else(|e| panic!("{name}: {e}"));
        let b = render().unwrap();
        assert_eq!(a, b, "{name}: two renders differ");
        assert!(a.trim_start().starts_with("<svg"), "{name}");
        assert!(a.trim_end().ends_with("</svg>"), "{name}");
        for t in texts {
            assert!(a.contains(t), "{name}: `{t}` missing");
        }
    }
}

/// The heat map's colours follow the data: the largest |residual| gets the full colour of its
/// sign, missing cells grey, and the diverging scale is white at zero.
#[test]
fn heat_map_colours_follow_the_data() {
    use dvti::report::plot::PALETTE;
    let svg = heat_map(&residual_map()).unwrap();
    // Values run from −0.4 (seat 2, offset 0) to +0.5 (seat 20, offset 0): limit 0.5, so +0.5
    // is full red #B2182B and −0.4 is 80 % blue: (255 + (33−255)·0.8, …) = (77, 133, 189).
    assert!(svg.contains("#B2182B"), "full red for the maximum");
    assert!(svg.contains("#4D85BD"), "80 % blue for −0.4");
    assert!(svg.contains("#C8C8C8"), "grey for missing cells");
    assert!(!PALETTE.is_empty());
    let mut h = residual_map();
    h.limit = Some(1.0);
    let svg = heat_map(&h).unwrap();
    // With limit 1, +0.5 is half red: (255 + (178−255)·0.5, …) = (217, 140, 149) rounded.
    assert!(svg.contains("#D98C95"), "half red with limit 1");
}

/// The log–log plot drops points it cannot show (x or y ≤ 0) but refuses a series left empty.
#[test]
fn loglog_rejects_what_it_cannot_show() {
    let mut p = psd_plot();
    p.series
        .push(Series::line("zeros", vec![(0.0, 1.0), (1.0, 0.0)]));
    assert!(matches!(loglog_plot(&p), Err(PlotError::Shape { .. })));
    let p = psd_plot().marker(-1.0, "bad");
    assert!(matches!(loglog_plot(&p), Err(PlotError::Shape { .. })));
}

/// Bad data are errors that name the plot.
#[test]
fn bad_data_are_errors() {
    let mut p = deflection_plot();
    p.series[0].points[3].1 = f64::NAN;
    let e = line_plot(&p).unwrap_err();
    assert!(matches!(e, PlotError::NotFinite { .. }));
    assert!(e.to_string().contains("Deflection line seat 12"), "{e}");
    let empty = LinePlot::new("empty", Axis::plain("x"), Axis::plain("y"));
    assert!(matches!(line_plot(&empty), Err(PlotError::Empty { .. })));
    let mut h = residual_map();
    h.values.pop();
    assert!(matches!(heat_map(&h), Err(PlotError::Shape { .. })));
    let mut h = residual_map();
    h.x_centres.swap(0, 1);
    assert!(matches!(heat_map(&h), Err(PlotError::Shape { .. })));
    let hist = HistogramPlot::new(
        "h",
        Axis::plain("x"),
        Axis::plain("y"),
        vec![0.0, 1.0],
        vec![1.0, 2.0],
    );
    assert!(matches!(histogram(&hist), Err(PlotError::Shape { .. })));
    let bars = BarChart::new(
        "b",
        Axis::plain("x"),
        Axis::plain("y"),
        vec![("a".into(), f64::INFINITY)],
    );
    assert!(matches!(bar_chart(&bars), Err(PlotError::NotFinite { .. })));
}
