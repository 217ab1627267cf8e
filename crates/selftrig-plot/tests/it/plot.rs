//! SVG structure, robustness to bad data, size of large figures, PNG output.

use resvg::tiny_skia::Pixmap;
use resvg::usvg::{self, roxmltree};
use selftrig_plot::{png, svg, Axis, AxisKind, Chart, Figure, PlotError, Series, Style};

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
}

fn damped(t: &[f64], w: f64) -> Vec<f64> {
    t.iter().map(|t| (-0.4 * t).exp() * (w * t).cos()).collect()
}

fn state_chart() -> Chart {
    let t = linspace(0.0, 10.0, 501);
    Chart::new("State response", Axis::linear("time [s]"), Axis::linear("x1 [m]"))
        .with_series(Series::line("periodic", t.clone(), damped(&t, 2.0)))
        .with_series(Series::steps("self-triggered", t.clone(), damped(&t, 2.1)))
        .with_series(Series::points("event-triggered", t.clone(), damped(&t, 1.9)))
}

fn parse(doc: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(doc).expect("SVG is well-formed XML")
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).map(str::to_owned).collect()
}

/// The `d` of the path of series `i` (by its palette colour).
fn series_paths<'a>(doc: &'a roxmltree::Document<'a>, colour: &str) -> Vec<&'a str> {
    doc.descendants()
        .filter(|n| n.has_tag_name("path"))
        .filter(|n| n.attribute("stroke") == Some(colour) || n.attribute("fill") == Some(colour))
        .filter(|n| n.ancestors().any(|a| a.attribute("clip-path").is_some()))
        .filter_map(|n| n.attribute("d"))
        .collect()
}

fn attr(n: roxmltree::Node<'_, '_>, a: &str) -> f64 {
    n.attribute(a).unwrap().parse().unwrap()
}

#[test]
fn svg_is_well_formed_and_labelled() {
    let fig = Figure::new(vec![state_chart(), state_chart()], 2).with_title("Figure 3");
    let doc = svg(&fig);
    let xml = parse(&doc);
    let root = xml.root_element();
    assert!(root.has_tag_name(("http://www.w3.org/2000/svg", "svg")));
    assert_eq!(fig.size(), (1280, 400 + Figure::TITLE_HEIGHT));
    assert_eq!(root.attribute("width"), Some("1280"));
    assert_eq!(root.attribute("height"), Some("434"));
    let t = texts(&xml);
    for want in ["Figure 3", "State response", "time [s]", "x1 [m]", "periodic", "self-triggered", "event-triggered"] {
        assert!(t.iter().any(|s| s == want), "missing text {want:?} in {t:?}");
    }
    // Tick labels: nice values over 0..10 s.
    for want in ["0", "2", "4", "6", "8", "10"] {
        assert!(t.iter().any(|s| s == want), "missing tick label {want}");
    }
    // The rasteriser's parser accepts it too.
    usvg::Tree::from_str(&doc, &usvg::Options::default()).expect("usvg parses the SVG");
    assert!(!doc.contains("NaN") && !doc.contains("inf"));
}

#[test]
fn svg_escapes_text() {
    let chart =
        Chart::new("a < b & c > d", Axis::linear("t <s>"), Axis::linear("\"q\" & 'r'")).with_series(Series::line("x<1> & y", vec![0.0, 1.0], vec![0.0, 1.0]));
    let doc = svg(&chart.into());
    assert!(doc.contains("a &lt; b &amp; c &gt; d"));
    assert!(doc.contains("x&lt;1&gt; &amp; y"));
    assert!(!doc.contains("a < b"));
    let xml = parse(&doc);
    let t = texts(&xml);
    for want in ["a < b & c > d", "t <s>", "\"q\" & 'r'", "x<1> & y"] {
        assert!(t.iter().any(|s| s == want), "{want:?} not in {t:?}");
    }
}

#[test]
fn nan_and_inf_break_the_line() {
    let x = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let y = vec![0.0, 1.0, f64::NAN, 3.0, 4.0, f64::INFINITY, 6.0];
    let chart = Chart::new("", Axis::linear("t"), Axis::linear("y")).with_series(Series::line("s", x, y));
    let doc = svg(&chart.clone().into());
    let xml = parse(&doc);
    let paths = series_paths(&xml, "#0072B2");
    assert_eq!(paths.len(), 1);
    // 0-1 and 3-4 are drawn; 6 alone is not a line.
    assert_eq!(paths[0].matches('M').count(), 2, "{}", paths[0]);
    assert!(chart.x.range.is_none());
    Figure::from(chart).validate().unwrap();
}

#[test]
fn all_nan_series_draws_empty_chart_and_fails_validation() {
    let chart = Chart::new("nothing", Axis::linear("t"), Axis::linear("y")).with_series(Series::line("bad", vec![f64::NAN; 5], vec![1.0; 5]));
    let fig = Figure::from(chart);
    let doc = svg(&fig);
    let t = texts(&parse(&doc));
    assert!(t.iter().any(|s| s == "no data"));
    assert!(t.iter().any(|s| s == "bad"), "legend entry kept");
    assert_eq!(fig.validate(), Err(PlotError::NoFiniteData { panel: 0 }));
    assert!(png(&fig, 1.0).is_ok());
}

#[test]
fn log_axis_without_positive_data() {
    let chart = Chart::new("", Axis::linear("t"), Axis::log10("h [ms]")).with_series(Series::points("h", vec![0.0, 1.0, 2.0], vec![0.0, -1.0, -2.0]));
    let fig = Figure::new(vec![state_chart(), chart], 1);
    let doc = svg(&fig);
    let t = texts(&parse(&doc));
    assert!(t.iter().any(|s| s == "no data"));
    // Default log range 1..10 is labelled.
    assert!(t.iter().any(|s| s == "1") && t.iter().any(|s| s == "10"));
    assert_eq!(fig.validate(), Err(PlotError::NoPositiveData { panel: 1, axis: AxisKind::Y }));
    let e = fig.validate().unwrap_err();
    assert!(e.to_string().contains("panel 1"), "{e}");
    let _: &dyn std::error::Error = &e;

    let chart = Chart::new("", Axis::log10("t"), Axis::linear("y")).with_series(Series::line("h", vec![-1.0, 0.0], vec![1.0, 2.0]));
    assert_eq!(Figure::from(chart).validate(), Err(PlotError::NoPositiveData { panel: 0, axis: AxisKind::X }));
}

#[test]
fn log_axis_skips_non_positive_values() {
    let t = linspace(0.0, 10.0, 200);
    let h: Vec<f64> = t.iter().enumerate().map(|(i, t)| if i % 10 == 0 { 0.0 } else { 1e-3 * (1.0 + t) }).collect();
    let chart = Chart::new("", Axis::linear("time [s]"), Axis::log10("interval [s]")).with_series(Series::line("h", t.clone(), h));
    let doc = svg(&chart.into());
    let xml = parse(&doc);
    let paths = series_paths(&xml, "#0072B2");
    // Each zero breaks the line: 20 pieces.
    assert_eq!(paths[0].matches('M').count(), 20);
    let labels = texts(&xml);
    assert!(labels.iter().any(|s| s == "0.001") && labels.iter().any(|s| s == "0.01"), "{labels:?}");
}

#[test]
fn empty_series_keeps_legend_entry() {
    let chart = state_chart().with_series(Series::line("never sampled", vec![], vec![]));
    let fig = Figure::from(chart);
    let t = texts(&parse(&svg(&fig)));
    assert!(t.iter().any(|s| s == "never sampled"));
    fig.validate().unwrap();
}

#[test]
fn constant_series_gets_a_padded_range() {
    let chart = Chart::new("", Axis::linear("t"), Axis::linear("y")).with_series(Series::line("c", vec![0.0, 1.0, 2.0], vec![5.0, 5.0, 5.0]));
    let doc = svg(&chart.into());
    let xml = parse(&doc);
    let t = texts(&xml);
    assert!(t.iter().any(|s| s == "5.0"), "{t:?}");
    assert!(t.iter().any(|s| s.parse::<f64>().is_ok_and(|v| v < 5.0)));
    assert!(t.iter().any(|s| s.parse::<f64>().is_ok_and(|v| v > 5.0)));
    // The line is drawn, horizontally, inside the plot.
    let d = series_paths(&xml, "#0072B2")[0];
    assert!(d.starts_with('M'), "{d}");
    assert!(!doc.contains("NaN"));

    // A single point on log axes.
    let chart = Chart::new("", Axis::log10("t"), Axis::log10("y")).with_series(Series::points("one", vec![3.0], vec![0.02]));
    let doc = svg(&chart.into());
    assert!(!doc.contains("NaN"));
    let xml = parse(&doc);
    let markers: Vec<&str> = xml.descendants().filter(|n| n.attribute("class") == Some("markers")).filter_map(|n| n.attribute("d")).collect();
    assert_eq!(markers.len(), 1);
    assert!(markers[0].starts_with('M') && !markers[0].contains('L'), "one marker: {}", markers[0]);
}

#[test]
fn mismatched_lengths_and_bad_ranges() {
    let chart = Chart::new("", Axis::linear("t").with_range(1.0, 1.0), Axis::log10("y").with_range(-1.0, 10.0)).with_series(Series::line(
        "s",
        vec![0.0, 1.0, 2.0],
        vec![1.0, 2.0],
    ));
    let fig = Figure::from(chart.clone());
    // Drawn anyway: ranges fitted to the data, the series cut to 2 points.
    let doc = svg(&fig);
    assert!(!series_paths(&parse(&doc), "#0072B2").is_empty());
    assert!(matches!(fig.validate(), Err(PlotError::InvalidRange { panel: 0, axis: AxisKind::X, .. })));
    let mut c = chart;
    c.x.range = Some((0.0, 2.0));
    c.y.range = None;
    assert_eq!(Figure::from(c).validate(), Err(PlotError::LengthMismatch { panel: 0, series: 0, x_len: 3, y_len: 2 }));
    assert_eq!(Figure::new(vec![], 1).validate(), Err(PlotError::EmptyFigure));
    let tiny = state_chart().with_size(10, 10);
    assert!(matches!(Figure::from(tiny.clone()).validate(), Err(PlotError::InvalidSize { .. })));
    assert_eq!(Figure::from(tiny).size(), (Chart::MIN_WIDTH, Chart::MIN_HEIGHT));
    // An empty figure still gives a document.
    parse(&svg(&Figure::new(vec![], 3)));
}

#[test]
fn fixed_x_range_restricts_y_range() {
    let x = linspace(0.0, 10.0, 101);
    let y: Vec<f64> = x.iter().map(|&x| if x > 5.0 { 1000.0 } else { x }).collect();
    let chart = Chart::new("", Axis::linear("t").with_range(0.0, 4.0), Axis::linear("y")).with_series(Series::line("s", x, y));
    let t = texts(&parse(&svg(&chart.into())));
    assert!(!t.iter().any(|s| s == "1000" || s == "800"), "{t:?}");
}

#[test]
fn large_series_are_decimated() {
    let n = 1_000_000;
    let t = linspace(0.0, 100.0, n);
    let fast: Vec<f64> = t.iter().map(|t| (t * 37.0).sin() * (-0.02 * t).exp()).collect();
    let mut spiky = damped(&t, 0.5);
    spiky[654_321] = 7.5; // one sample far above everything else
    let steps: Vec<f64> = t.iter().enumerate().map(|(i, _)| 1e-3 * (1.0 + (i % 97) as f64)).collect();
    let scatter: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + ((i * 7919) % 1000) as f64 / 10.0)).collect();
    let states = Chart::new("states", Axis::linear("time [s]"), Axis::linear("x"))
        .with_series(Series::line("fast", t.clone(), fast))
        .with_series(Series::line("spiky", t.clone(), spiky));
    let intervals = Chart::new("intervals", Axis::linear("time [s]"), Axis::log10("h [s]"))
        .with_series(Series::steps("steps", t.clone(), steps))
        .with_series(Series::new("scatter", t.clone(), scatter, Style::Points));
    let fig = Figure::new(vec![states, intervals], 1);
    let doc = svg(&fig);
    assert!(doc.len() < 1_500_000, "SVG of {} bytes", doc.len());
    let xml = parse(&doc);
    // The spike survives: the y range reaches it and the path goes up to the top.
    let labels = texts(&xml);
    assert!(labels.iter().any(|s| s == "6"), "{labels:?}");
    let d = series_paths(&xml, "#D55E00")[0];
    let ys: Vec<f64> = d
        .split(['M', 'L'])
        .flat_map(|seg| {
            let v: Vec<f64> = seg.split_whitespace().filter_map(|s| s.parse().ok()).collect();
            v.chunks(2).filter(|c| c.len() == 2).map(|c| c[1]).collect::<Vec<_>>()
        })
        .collect();
    let top = ys.iter().copied().fold(f64::INFINITY, f64::min);
    let frame = xml.descendants().find(|n| n.has_tag_name("rect") && n.attribute("stroke-width") == Some("0.9")).unwrap();
    let plot_top = attr(frame, "y");
    let plot_h = attr(frame, "height");
    // 7.5 is at 5% below the top of the padded range.
    assert!(top < plot_top + 0.1 * plot_h, "top {top} vs plot top {plot_top}");
    assert!(png(&fig, 1.0).is_ok());
}

#[test]
fn legend_avoids_data() {
    // Data only in the lower left quarter: the legend goes to the top right corner, inside.
    let chart = Chart::new("", Axis::linear("t").with_range(0.0, 10.0), Axis::linear("y").with_range(0.0, 10.0)).with_series(Series::line(
        "low",
        vec![0.0, 4.0],
        vec![0.0, 3.0],
    ));
    let doc = svg(&chart.into());
    let xml = parse(&doc);
    let frame = xml.descendants().find(|n| n.has_tag_name("rect") && n.attribute("stroke-width") == Some("0.9")).unwrap();
    let legend = xml.descendants().find(|n| n.attribute("class") == Some("legend")).unwrap();
    let box_ = legend.first_element_child().unwrap();
    let (fx, fw, fy) = (attr(frame, "x"), attr(frame, "width"), attr(frame, "y"));
    let (lx, lw, ly) = (attr(box_, "x"), attr(box_, "width"), attr(box_, "y"));
    assert!(lx > fx + fw / 2.0 && lx + lw < fx + fw, "legend inside, right");
    assert!(ly < fy + 10.0, "legend at the top");

    // Noise over the whole plot: no free corner, the legend goes beside the plot.
    let x = linspace(0.0, 1.0, 2000);
    let y: Vec<f64> = (0..2000).map(|i| ((i * 7919) % 1000) as f64).collect();
    let chart = Chart::new("", Axis::linear("t"), Axis::linear("y")).with_series(Series::line("noise", x, y));
    let doc = svg(&chart.into());
    let xml = parse(&doc);
    let frame = xml.descendants().find(|n| n.has_tag_name("rect") && n.attribute("stroke-width") == Some("0.9")).unwrap();
    let legend = xml.descendants().find(|n| n.attribute("class") == Some("legend")).unwrap();
    let box_ = legend.first_element_child().unwrap();
    assert!(attr(box_, "x") > attr(frame, "x") + attr(frame, "width"), "legend beside the plot");
}

/// Width and height from the IHDR chunk.
fn png_size(data: &[u8]) -> (u32, u32) {
    assert_eq!(&data[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&data[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&data[16..20]), be(&data[20..24]))
}

#[test]
fn png_has_expected_size_and_content() {
    let fig = Figure::new(vec![state_chart(), state_chart().with_size(500, 300)], 2).with_title("PNG");
    let (w, h) = fig.size();
    assert_eq!((w, h), (1140, 434));
    for scale in [1.0f32, 2.0, 0.5] {
        let data = png(&fig, scale).unwrap();
        let expect = ((w as f32 * scale).round() as u32, (h as f32 * scale).round() as u32);
        assert_eq!(png_size(&data), expect, "scale {scale}");
        let pixmap = Pixmap::decode_png(&data).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), expect);
        let px = pixmap.pixels();
        assert!(px.iter().all(|p| p.alpha() == 255), "opaque");
        let dark = px.iter().filter(|p| p.red() < 100 && p.green() < 100 && p.blue() < 100).count();
        let blue = px.iter().filter(|p| p.blue() > 150 && p.red() < 60).count();
        let non_white = px.iter().filter(|p| p.red() < 250 || p.green() < 250 || p.blue() < 250).count();
        assert!(non_white > px.len() / 100, "scale {scale}: {non_white} non-white pixels");
        if scale >= 1.0 {
            // Thin strokes are too faint at scale 0.5 for these thresholds.
            assert!(dark as f32 > 1000.0 * scale * scale, "text and frame drawn: {dark}");
            assert!(blue as f32 > 200.0 * scale * scale, "first series drawn in blue: {blue}");
        }
    }
}

#[test]
fn png_text_is_rendered_with_embedded_font() {
    // The same chart with and without text differs in the PNG: text is drawn.
    let with =
        Chart::new("A title with text", Axis::linear("time [s]"), Axis::linear("value")).with_series(Series::line("label", vec![0.0, 1.0], vec![0.0, 1.0]));
    let mut without = with.clone();
    without.title.clear();
    let a = Pixmap::decode_png(&png(&with.into(), 1.0).unwrap()).unwrap();
    let b = Pixmap::decode_png(&png(&without.into(), 1.0).unwrap()).unwrap();
    let dark = |p: &Pixmap| p.pixels().iter().filter(|p| p.red() < 128).count();
    assert!(dark(&a) > dark(&b) + 100, "with title {} vs without {}", dark(&a), dark(&b));
}

#[test]
fn png_errors() {
    let fig = Figure::from(state_chart());
    assert_eq!(png(&fig, 0.0), Err(PlotError::InvalidScale(0.0)));
    assert!(matches!(png(&fig, f32::NAN), Err(PlotError::InvalidScale(_))));
    assert!(matches!(png(&fig, -1.0), Err(PlotError::InvalidScale(_))));
    assert!(matches!(png(&fig, 100.0), Err(PlotError::ImageTooLarge { width: 64000, height: 40000 })));
    assert!(png(&Figure::new(vec![], 1), 1.0).is_ok());
}

#[test]
fn stacked_panels_are_aligned() {
    // Different y tick label widths, and only the second panel's legend must go beside.
    let t = linspace(0.0, 10.0, 2000);
    let small = Chart::new("", Axis::linear("time [s]"), Axis::linear("x")).with_series(Series::line("a rather long legend label", t.clone(), damped(&t, 1.0)));
    let noise: Vec<f64> = (0..2000).map(|i| 1e4 * ((i * 7919) % 1000) as f64).collect();
    let wide = Chart::new("", Axis::linear("time [s]"), Axis::linear("y")).with_series(Series::line("noise", t.clone(), noise));
    let doc = svg(&Figure::new(vec![small, wide], 1));
    let xml = parse(&doc);
    let frames: Vec<(f64, f64)> =
        xml.descendants().filter(|n| n.has_tag_name("rect") && n.attribute("stroke-width") == Some("0.9")).map(|n| (attr(n, "x"), attr(n, "width"))).collect();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[0], frames[1], "plot areas line up");
    // Both legends beside the plots.
    for legend in xml.descendants().filter(|n| n.attribute("class") == Some("legend")) {
        let box_ = legend.first_element_child().unwrap();
        assert!(attr(box_, "x") > frames[0].0 + frames[0].1);
    }
}

#[test]
fn a_series_of_one_marker_is_drawn_in_the_png() {
    // One point (blue, the first colour), no legend (empty label): the only blue pixels are
    // the marker's. A path of a lone moveto carries no marker in resvg.
    let chart = Chart::new("", Axis::linear("x"), Axis::linear("y")).with_series(Series::points("", vec![1.0], vec![2.0]));
    let pixmap = Pixmap::decode_png(&png(&chart.into(), 2.0).unwrap()).unwrap();
    let blue = pixmap.pixels().iter().filter(|p| p.blue() > 150 && p.red() < 60).count();
    assert!(blue > 20, "marker drawn: {blue} blue pixels");
}
