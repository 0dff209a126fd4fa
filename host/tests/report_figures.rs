//! The charts beside the box plots: `pfsm values --plot` (state occupancy), the design
//! convergence plot, saving by extension, and the SVGs rendered by a real browser (Chromium
//! headless, when installed; the test says so and checks only the XML when it is not).

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

#[path = "estimate_common/mod.rs"]
mod common;

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use pfsm_host::report::{convergence_plot, BoxPlot, FigureError, Group, OccupancyPlot, Panel};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-report-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// (width, height, RGB pixels) of a PNG.
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut pixels = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut pixels).expect("PNG frame");
    pixels.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    let rgb = pixels
        .chunks(channels)
        .flat_map(|p| p[..3].to_vec())
        .collect();
    (info.width, info.height, rgb)
}

fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect()
}

#[test]
fn values_plot_draws_each_states_share() {
    let dir = scratch("values");
    let m = machine(TWO_STATES);
    let [a, b, c, d] = hand_episodes(&m);
    std::fs::write(dir.join("run1.bin"), dump(&m, 1, 4.0, &[a, b])).unwrap();
    std::fs::write(dir.join("run2.bin"), dump(&m, 2, 2.0, &[c, d])).unwrap();
    let dumps = dir.to_str().unwrap();
    let svg_path = dir.join("occupancy.svg");
    let (code, out, err) = pfsm(&["values", dumps, "--plot", svg_path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("0.0→S1: 2"),
        "the table is still printed: {out}"
    );
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let labels = texts(&svg);
    assert!(labels.iter().any(|t| t == "State occupancy"), "{labels:?}");
    assert!(labels.iter().any(|t| t.starts_with("S0 ")), "{labels:?}");
    assert!(labels.iter().any(|t| t.starts_with("S1 ")), "{labels:?}");
    assert!(labels.iter().any(|t| t == "100%"), "{labels:?}");

    let png_path = dir.join("occupancy.png");
    let (code, _, err) = pfsm(&["values", dumps, "--plot", png_path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (w, h, _) = decode(&std::fs::read(&png_path).unwrap());
    assert_eq!((w, h), (1280, 800));

    let bad = dir.join("occupancy.gif");
    let (code, _, err) = pfsm(&["values", dumps, "--plot", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("must end in .svg or .png"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn occupancy_bars_are_proportional_to_the_shares() {
    let plot = OccupancyPlot::new([("S0 a".to_owned(), 0.75), ("S1 b".to_owned(), 0.25)]);
    let svg = plot.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let heights: Vec<f64> = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill") == Some("#56B4E9"))
        .map(|n| n.attribute("height").unwrap().parse().unwrap())
        .collect();
    assert_eq!(heights.len(), 2);
    let ratio = heights[0] / heights[1];
    assert!((ratio - 3.0).abs() < 0.05, "{heights:?}");
}

#[test]
fn convergence_plot_has_one_dot_per_iteration_and_labelled_axes() {
    let points = [(1, 0.8), (2, 1.1), (3, 1.1), (4, 1.9), (5, f64::NAN)];
    let plot = convergence_plot(&points);
    let svg = plot.to_svg().unwrap();
    let labels = texts(&svg);
    for label in [
        "Design convergence",
        "iteration",
        "best mean score",
        "1",
        "4",
    ] {
        assert!(
            labels.iter().any(|t| t == label),
            "missing {label}: {labels:?}"
        );
    }
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(
        doc.descendants()
            .filter(|n| n.has_tag_name("circle"))
            .count(),
        4
    );
    assert_eq!(plot.to_png().unwrap(), plot.to_png().unwrap());
    // No points at all still draws an empty chart.
    assert!(convergence_plot(&[]).to_svg().is_ok());
}

#[test]
fn saving_picks_the_format_from_the_extension() {
    let dir = scratch("save");
    let plot = convergence_plot(&[(1, 1.0), (2, 2.0)]);
    plot.save(&dir.join("c.SVG")).unwrap();
    assert!(std::fs::read_to_string(dir.join("c.SVG"))
        .unwrap()
        .starts_with("<svg"));
    plot.save(&dir.join("c.png")).unwrap();
    assert!(std::fs::read(dir.join("c.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(matches!(
        plot.save(&dir.join("c.pdf")),
        Err(FigureError::Format(_))
    ));
    let error = plot.save(&dir.join("missing").join("c.svg")).unwrap_err();
    assert!(error.to_string().starts_with("cannot write"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A two-panel box plot like the reproduction's.
fn figure() -> BoxPlot {
    let group = |label: &str, shift: f64| Group {
        label: label.into(),
        values: (1..=30)
            .map(|i| 10f64.powf(shift + f64::from(i) / 10.0))
            .collect(),
        note: Some("rank 2.00".into()),
    };
    BoxPlot {
        title: "Normalized squared error".into(),
        y_label: "normalized squared error".into(),
        log_y: true,
        panels: ["State pruning", "Parameter variation"]
            .iter()
            .map(|t| Panel {
                title: t.to_string(),
                groups: vec![group("Naive", -2.0), group("WIS", -3.0), group("OIS", -1.0)],
            })
            .collect(),
    }
}

/// The browser, if one is installed.
fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|name| {
            Command::new(name)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// Screenshots `svg_path` at `width`×`height` with headless Chromium.
fn screenshot(browser: &str, svg_path: &Path, out: &Path, (width, height): (u32, u32)) {
    let status = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            &format!("--screenshot={}", out.display()),
            &format!("--window-size={width},{height}"),
            &format!("file://{}", svg_path.display()),
        ])
        .output()
        .expect("chromium runs");
    assert!(
        status.status.success() && out.exists(),
        "chromium failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
}

#[test]
fn svgs_render_in_a_browser() {
    let dir = scratch("browser");
    let figures = [
        ("boxes.svg", figure().to_svg().unwrap()),
        (
            "convergence.svg",
            convergence_plot(&[(1, 0.5), (2, 1.5)]).to_svg().unwrap(),
        ),
    ];
    for (name, svg) in &figures {
        // Always: well-formed XML with a size.
        let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
        assert!(doc.root_element().attribute("width").is_some());
        std::fs::write(dir.join(name), svg).unwrap();
    }
    let Some(browser) = chromium() else {
        eprintln!("skipped: Chromium is not installed (apt-get install chromium); SVGs checked as XML only");
        return;
    };
    for (name, svg) in &figures {
        let doc = roxmltree::Document::parse(svg).unwrap();
        let size = |a: &str| -> u32 { doc.root_element().attribute(a).unwrap().parse().unwrap() };
        let shot = dir.join(format!("{name}.png"));
        screenshot(
            browser,
            &dir.join(name),
            &shot,
            (size("width"), size("height")),
        );
        let (_, _, pixels) = decode(&std::fs::read(&shot).unwrap());
        let count = |f: &dyn Fn(&[u8]) -> bool| pixels.chunks(3).filter(|p| f(p)).count();
        let total = pixels.len() / 3;
        let white = count(&|p| p == [255, 255, 255]);
        let dark = count(&|p| p.iter().all(|&c| c < 100));
        assert!(
            white > total / 2,
            "{name}: mostly background ({white}/{total})"
        );
        assert!(
            dark > total / 200,
            "{name}: lines and text drawn ({dark}/{total})"
        );
        if *name == "boxes.svg" {
            // The first three palette colours fill the boxes.
            let sky = count(&|p| {
                p[0].abs_diff(86) < 8 && p[1].abs_diff(180) < 8 && p[2].abs_diff(233) < 8
            });
            assert!(sky > total / 200, "boxes filled ({sky}/{total})");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
