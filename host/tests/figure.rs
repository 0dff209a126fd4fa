//! Box-plot figures: statistics against hand-computed values, SVG structure (parsed as XML),
//! PNG decoding, determinism, and logarithmic axes with zeros.

use std::io::Cursor;

use pfsm_host::report::figure::{box_stats, BoxPlot, Group, Panel, PALETTE, PNG_SCALE};

/// A deterministic sample spanning several decades: 10^u with u from a fixed LCG.
fn spread(seed: u64, n: usize, centre: f64) -> Vec<f64> {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            10f64.powf(centre + 3.0 * (u - 0.5) + 2.0 * (u - 0.5).powi(3) * 8.0)
        })
        .collect()
}

/// A figure shaped like the paper's Figure 2: two experiments, six estimators each, with mean
/// ranks under the boxes and a few zero errors.
fn paper_like() -> BoxPlot {
    let names = [
        "Naive",
        "WIS",
        "PWIS",
        "WIS-analyzer",
        "PWIS-analyzer",
        "OIS",
    ];
    let centres = [
        [-0.5, -2.0, -2.8, -2.2, -3.0, -1.0],
        [-0.8, -2.5, -2.2, -2.6, -2.4, -1.2],
    ];
    let titles = ["State pruning", "Parameter variation"];
    let panels = titles
        .iter()
        .zip(centres)
        .enumerate()
        .map(|(p, (title, centres))| Panel {
            title: title.to_string(),
            groups: names
                .iter()
                .zip(centres)
                .enumerate()
                .map(|(g, (name, centre))| {
                    let mut values = spread((p * 10 + g) as u64, 40, centre);
                    if g == 2 {
                        values[0] = 0.0;
                    }
                    Group {
                        label: name.to_string(),
                        values,
                        note: Some(format!("rank {:.2}", 1.5 + g as f64 * 0.4)),
                    }
                })
                .collect(),
        })
        .collect();
    BoxPlot {
        title: "Normalized squared error of the estimators".into(),
        y_label: "normalized squared error".into(),
        log_y: true,
        panels,
    }
}

/// (width, height, RGB pixels) of a PNG.
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut pixels = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut pixels).expect("PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    pixels.truncate(info.buffer_size());
    (info.width, info.height, pixels)
}

/// The figure's size in units, from the SVG root element.
fn svg_size(svg: &str) -> (u32, u32) {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let root = doc.root_element();
    let attribute =
        |name: &str| -> u32 { root.attribute(name).expect(name).parse().expect("size") };
    (attribute("width"), attribute("height"))
}

/// Every `<text>` element's content, trimmed, in document order.
fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect()
}

/// Whether some `<text>` element reads exactly `text`.
fn has_text(svg: &str, text: &str) -> bool {
    svg_texts(svg).iter().any(|t| t == text)
}

/// How many `<text>` elements read exactly `text`.
fn text_count(svg: &str, text: &str) -> usize {
    svg_texts(svg).iter().filter(|t| *t == text).count()
}

/// `#rrggbb` of a palette colour, as plotters writes fills.
fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02X}{g:02X}{b:02X}")
}

/// Filled rectangles in palette colours: the boxes and the legend's swatches.
fn coloured_rects(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let palette: Vec<String> = PALETTE.iter().map(|c| hex(*c)).collect();
    doc.descendants()
        .filter(|n| n.has_tag_name("rect"))
        .filter(|n| {
            n.attribute("fill")
                .is_some_and(|f| palette.iter().any(|p| p.eq_ignore_ascii_case(f)))
        })
        .count()
}

fn group(label: &str, values: Vec<f64>) -> Group {
    Group {
        label: label.into(),
        values,
        note: None,
    }
}

fn one_panel(log_y: bool, groups: Vec<Group>) -> BoxPlot {
    BoxPlot {
        title: "t".into(),
        y_label: "error".into(),
        log_y,
        panels: vec![Panel {
            title: "p".into(),
            groups,
        }],
    }
}

#[test]
fn type_7_quartiles_whiskers_and_outliers() {
    // R: quantile(c(1:9, 100)) gives 3.25, 5.5, 7.75; fences 3.25 - 6.75, 7.75 + 6.75.
    let mut values: Vec<f64> = (1..=9).map(f64::from).collect();
    values.push(100.0);
    values.reverse();
    let s = box_stats(&values).unwrap();
    assert_eq!((s.count, s.excluded), (10, 0));
    assert_eq!((s.q1, s.median, s.q3), (3.25, 5.5, 7.75));
    assert_eq!((s.lower_whisker, s.upper_whisker), (1.0, 9.0));
    assert_eq!(s.outliers, vec![100.0]);
}

#[test]
fn outliers_on_both_sides() {
    // n = 7: q1 at position 1.5, median at 3, q3 at 4.5; IQR 3, fences -3 and 9.
    let s = box_stats(&[5.0, -50.0, 1.0, 3.0, 60.0, 2.0, 4.0]).unwrap();
    assert_eq!((s.q1, s.median, s.q3), (1.5, 3.0, 4.5));
    assert_eq!((s.lower_whisker, s.upper_whisker), (1.0, 5.0));
    assert_eq!(s.outliers, vec![-50.0, 60.0]);
}

#[test]
fn whisker_never_reaches_into_the_box() {
    // q1 = 0.75, q3 = 1, fences 0.375 and 1.375: the lowest value inside (1) lies above q1, so
    // the lower whisker stops at q1 and 0 is an outlier.
    let s = box_stats(&[0.0, 1.0, 1.0, 1.0]).unwrap();
    assert_eq!((s.q1, s.median, s.q3), (0.75, 1.0, 1.0));
    assert_eq!((s.lower_whisker, s.upper_whisker), (0.75, 1.0));
    assert_eq!(s.outliers, vec![0.0]);
}

#[test]
fn non_finite_values_are_excluded_and_counted() {
    let s = box_stats(&[2.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]).unwrap();
    assert_eq!((s.count, s.excluded), (1, 3));
    assert_eq!(
        (s.q1, s.median, s.q3, s.lower_whisker),
        (2.0, 2.0, 2.0, 2.0)
    );
    assert!(s.outliers.is_empty());
    assert_eq!(box_stats(&[]), None);
    assert_eq!(box_stats(&[f64::NAN]), None);
}

#[test]
fn svg_has_one_box_per_estimator_and_every_label() {
    let svg = paper_like().to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    assert!(doc
        .root_element()
        .has_tag_name(("http://www.w3.org/2000/svg", "svg")));
    assert!(svg.ends_with("</svg>\n"));
    // Twelve boxes and six legend swatches (one per estimator).
    assert_eq!(coloured_rects(&svg), 12 + 6);
    for name in ["Naive", "WIS-analyzer", "PWIS-analyzer"] {
        assert!(has_text(&svg, name), "legend entry {name}");
    }
    let family = doc
        .descendants()
        .find(|n| n.has_tag_name("text"))
        .and_then(|n| n.attribute("font-family"))
        .unwrap();
    assert!(family.starts_with("Liberation Sans"), "{family}");
    let texts = [
        "Normalized squared error of the estimators",
        "normalized squared error",
        "State pruning",
        "Parameter variation",
        "Naive",
        "PWIS",
        "WIS-",
        "analyzer",
        "OIS",
        "rank 1.50",
        "1e-3",
        "<=1e-8",
        "log scale: 2 value(s) <= 0 drawn at the floor 1e-8",
    ];
    for text in texts {
        assert!(has_text(&svg, text), "missing {text}");
    }
}

#[test]
fn labels_wrap_to_the_widest_word() {
    // The widest word ("analyzer", 8 characters) sets the room: "WIS-analyzer" breaks after its
    // hyphen, "left out" just fits on one line, "left out now" does not.
    let groups = vec![
        group("WIS-analyzer", vec![1.0]),
        group("left out now", vec![1.0]),
    ];
    let svg = one_panel(false, groups).to_svg().unwrap();
    assert!(has_text(&svg, "WIS-") && has_text(&svg, "analyzer"));
    assert!(has_text(&svg, "left out") && has_text(&svg, "now"));
}

#[test]
fn svg_escapes_markup_in_labels() {
    let svg = one_panel(false, vec![group("a<b&\"c\"", vec![1.0])])
        .to_svg()
        .unwrap();
    // Parsed back (the parser unescapes), the label is intact: under its box and in the legend.
    assert_eq!(text_count(&svg, "a<b&\"c\""), 2);
    assert!(!svg.contains("a<b"));
}

#[test]
fn png_decodes_to_the_layout_size_with_boxes_on_a_background() {
    let plot = paper_like();
    let (width, height) = svg_size(&plot.to_svg().unwrap());
    let (w, h, pixels) = decode(&plot.to_png().unwrap());
    assert_eq!((w, h), (width * PNG_SCALE, height * PNG_SCALE));
    let count = |colour: [u8; 3]| pixels.chunks(3).filter(|p| *p == colour).count();
    let total = (w * h) as usize;
    assert!(count([255, 255, 255]) > total / 2, "mostly background");
    let filled: usize = PALETTE.iter().map(|c| count(*c)).sum();
    assert!(filled > total / 50, "boxes are filled");
    assert!(
        PALETTE[..6].iter().all(|c| count(*c) > 0),
        "six estimators, six colours"
    );
    assert!(count([34, 34, 34]) > 0, "ink for lines and text");
}

#[test]
fn renders_are_byte_identical() {
    assert_eq!(
        paper_like().to_svg().unwrap(),
        paper_like().to_svg().unwrap()
    );
    assert_eq!(
        paper_like().to_png().unwrap(),
        paper_like().to_png().unwrap()
    );
}

#[test]
fn log_axis_places_zeros_and_negatives_at_the_floor() {
    let plot = one_panel(
        true,
        vec![group("a", vec![0.0, 0.0, -1.0, 1e-4, 1e-2, 3.0])],
    );
    let svg = plot.to_svg().unwrap();
    for tick in ["<=1e-5", "1e-4", "1e0", "1e1"] {
        assert!(has_text(&svg, tick), "missing tick {tick}");
    }
    assert!(!has_text(&svg, "1e2"));
    assert!(has_text(
        &svg,
        "log scale: 3 value(s) <= 0 drawn at the floor 1e-5"
    ));
    decode(&plot.to_png().unwrap());
}

#[test]
fn log_axis_of_only_zeros_still_renders() {
    let plot = one_panel(true, vec![group("zero", vec![0.0; 5])]);
    assert!(plot.to_svg().unwrap().contains("drawn at the floor 1e-1"));
    decode(&plot.to_png().unwrap());
}

#[test]
fn positive_values_need_no_footnote() {
    let svg = one_panel(true, vec![group("a", vec![0.02, 0.5, 7.0])])
        .to_svg()
        .unwrap();
    assert!(has_text(&svg, "1e-2") && has_text(&svg, "1e1"));
    assert!(!svg.contains("&lt;=") && !svg.contains("log scale"));
}

#[test]
fn linear_axis_has_round_ticks() {
    let svg = one_panel(false, vec![group("a", vec![0.0, 3.0, 9.5])])
        .to_svg()
        .unwrap();
    for tick in ["0", "2", "4", "6", "8", "10"] {
        assert!(has_text(&svg, tick), "missing tick {tick}");
    }
}

#[test]
fn empty_and_non_finite_groups_are_drawn_and_counted() {
    let plot = BoxPlot {
        title: "t".into(),
        y_label: "y".into(),
        log_y: true,
        panels: vec![
            Panel {
                title: "some".into(),
                groups: vec![
                    group("empty", vec![]),
                    group("nan", vec![f64::NAN, 1.0, f64::INFINITY]),
                    group("all nan", vec![f64::NAN]),
                ],
            },
            Panel {
                title: "none".into(),
                groups: vec![],
            },
        ],
    };
    let svg = plot.to_svg().unwrap();
    assert_eq!(text_count(&svg, "no data"), 3);
    // One box, and three legend swatches (empty, nan, all nan).
    assert_eq!(coloured_rects(&svg), 1 + 3);
    assert!(has_text(&svg, "2 non-finite") && has_text(&svg, "1 non-finite"));
    decode(&plot.to_png().unwrap());
}

#[test]
fn oversized_figure_is_an_error() {
    let groups = (0..5000)
        .map(|i| group(&i.to_string(), vec![1.0]))
        .collect();
    let error = one_panel(false, groups).to_png().unwrap_err();
    assert!(error.to_string().contains("exceeds"), "{error}");
}
