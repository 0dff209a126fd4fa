//! Where everything goes: the y axis (logarithmic or linear), the panels, the boxes, their
//! captions and the legend, in units of one SVG pixel, text measured with the embedded font.

use super::canvas::Rgb;
use super::figure::{box_stats, BoxPlot, BoxStats, Group, PALETTE};
use super::font;
use super::scene::{Anchor, DotMark, Mark, RectMark, Scene, TextMark, TextStyle, TEXT_SIZE};

const BACKGROUND: Rgb = [255, 255, 255];
const INK: Rgb = [34, 34, 34];
const GRID: Rgb = [221, 221, 221];
const MUTED: Rgb = [120, 120, 120];

/// Size of the figure's title.
const TITLE_SIZE: f64 = 18.0;
/// Vertical distance between lines of ordinary text.
const LINE: f64 = 16.0;
/// Room left and right of the widest caption line in a box's slot.
const SLOT_PAD: f64 = 12.0;
/// Side of a legend swatch, and the gaps around it.
const SWATCH: f64 = 12.0;
const MARGIN: f64 = 12.0;
const TICK: f64 = 5.0;
const MIN_PLOT_HEIGHT: f64 = 300.0;
const MIN_SLOT: f64 = 56.0;
const PANEL_GAP: f64 = 24.0;
/// Box width as a share of its slot.
const BOX_SHARE: f64 = 0.6;
const OUTLIER_RADIUS: f64 = 2.0;

/// The y axis: maps values to a share of the plot height and lists the labelled ticks.
enum Axis {
    /// Decades 10^low ..= 10^high; `clamped` values (≤ 0) are drawn at 10^low, a decade below
    /// the smallest positive value.
    Log {
        low: i32,
        high: i32,
        clamped: usize,
    },
    Linear {
        low: f64,
        high: f64,
        step: f64,
    },
}

impl Axis {
    /// The axis covering every finite value of the figure.
    fn fit(plot: &BoxPlot) -> Self {
        let values = || {
            plot.panels
                .iter()
                .flat_map(|p| &p.groups)
                .flat_map(|g| g.values.iter().copied())
                .filter(|v| v.is_finite())
        };
        if plot.log_y {
            let positive = || values().filter(|v| *v > 0.0);
            let clamped = values().filter(|v| *v <= 0.0).count();
            // Clamped values get a decade of their own, apart from the smallest real value.
            let low = positive().map(decade).min().unwrap_or(0) - i32::from(clamped > 0);
            let high = positive().map(|v| decade(v) + i32::from(v > 10f64.powi(decade(v))));
            let high = high.max().unwrap_or(1).max(low + 1);
            return Self::Log { low, high, clamped };
        }
        let low = values().fold(f64::INFINITY, f64::min);
        let high = values().fold(f64::NEG_INFINITY, f64::max);
        let (low, high) = match (low.is_finite(), high > low) {
            (false, _) => (0.0, 1.0),
            (true, true) => (low, high),
            (true, false) => (low - low.abs().max(1.0), high + high.abs().max(1.0)),
        };
        let step = nice_step((high - low) / 5.0);
        Self::Linear {
            low: (low / step).floor() * step,
            high: (high / step).ceil() * step,
            step,
        }
    }

    /// Where `v` sits, 0 at the bottom of the plot and 1 at the top (values below a log axis'
    /// floor sit at 0).
    fn share(&self, v: f64) -> f64 {
        match *self {
            Self::Log { low, high, .. } => {
                let at = if v > 0.0 { v.log10() } else { f64::from(low) };
                ((at - f64::from(low)) / f64::from(high - low)).max(0.0)
            }
            Self::Linear { low, high, .. } => (v - low) / (high - low),
        }
    }

    /// (share, label) of each labelled tick: every decade, or every few when there are more than
    /// twelve.
    fn ticks(&self) -> Vec<(f64, String)> {
        match *self {
            Self::Log { low, high, clamped } => {
                let every = ((high - low + 11) / 12) as usize;
                (low..=high)
                    .step_by(every)
                    .map(|k| {
                        let below = if k == low && clamped > 0 { "<=" } else { "" };
                        (self.share(10f64.powi(k)), format!("{below}1e{k}"))
                    })
                    .collect()
            }
            Self::Linear { low, high, step } => {
                let count = ((high - low) / step).round().clamp(0.0, 20.0) as usize;
                let decimals = (-step.log10().floor()).clamp(0.0, 15.0) as usize;
                (0..=count)
                    .map(|i| low + i as f64 * step)
                    .map(|v| (self.share(v), format!("{v:.decimals$}")))
                    .collect()
            }
        }
    }

    /// The footnote explaining clamped values, if any were clamped.
    fn footnote(&self) -> Option<String> {
        match *self {
            Self::Log { low, clamped, .. } if clamped > 0 => Some(format!(
                "log scale: {clamped} value(s) <= 0 drawn at the floor 1e{low}"
            )),
            _ => None,
        }
    }
}

/// k with 10^k ≤ v < 10^(k+1), for positive finite v, kept within f64's normal range.
fn decade(v: f64) -> i32 {
    let mut k = (v.log10().floor() as i32).clamp(-307, 307);
    if 10f64.powi(k) > v && k > -307 {
        k -= 1;
    } else if k < 307 && 10f64.powi(k + 1) <= v {
        k += 1;
    }
    k
}

/// The 1-2-5 step nearest above `raw`, so tick labels are round numbers.
fn nice_step(raw: f64) -> f64 {
    let magnitude = 10f64.powi(decade(raw.max(f64::MIN_POSITIVE)));
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude)
}

/// The pieces a label may be broken into: words, split at spaces and after hyphens, so long
/// estimator names ("PWIS-analyzer") fit narrow slots.
fn label_words(label: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut current = String::new();
    for c in label.chars() {
        if c != ' ' {
            current.push(c);
        }
        if c == ' ' || c == '-' {
            words.push(std::mem::take(&mut current));
        }
    }
    words.push(current);
    words.retain(|w| !w.is_empty());
    words
}

/// Words joined greedily into lines at most `room` units wide (a longer word gets its own line);
/// a hyphen joins without a space.
fn wrap(words: Vec<String>, room: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in words {
        match lines.last_mut() {
            Some(line) => {
                let glue = if line.ends_with('-') { "" } else { " " };
                if text_width(&format!("{line}{glue}{word}")) <= room {
                    line.push_str(glue);
                    line.push_str(&word);
                } else {
                    lines.push(word);
                }
            }
            None => lines.push(word),
        }
    }
    lines
}

/// The lines under a box other than its label: the note and the count of values left out.
fn remarks(group: &Group) -> Vec<String> {
    let excluded = group.values.iter().filter(|v| !v.is_finite()).count();
    let count = (excluded > 0).then(|| format!("{excluded} non-finite"));
    group.note.iter().cloned().chain(count).collect()
}

/// Width in units of ordinary text.
fn text_width(text: &str) -> f64 {
    font::text_width(text, TEXT_SIZE)
}

/// One box ready to draw: its statistics (none for an empty group), its colour and its caption.
struct Laid {
    stats: Option<BoxStats>,
    fill: Rgb,
    caption: Vec<(String, Rgb)>,
}

/// Lays the figure out. Sizes follow the content (label widths, number of boxes, length of the
/// y label), so nothing overlaps whatever the labels.
pub(super) fn layout(plot: &BoxPlot) -> Scene {
    let axis = Axis::fit(plot);
    let ticks = axis.ticks();
    let groups = || plot.panels.iter().flat_map(|p| &p.groups);
    let widest = groups()
        .flat_map(|g| label_words(&g.label).into_iter().chain(remarks(g)))
        .map(|line| text_width(&line))
        .fold(0.0, f64::max);
    let slot = MIN_SLOT.max((widest + SLOT_PAD).ceil());
    let room = slot - SLOT_PAD;
    let legend = legend_entries(plot);
    let panels: Vec<Vec<Laid>> = plot
        .panels
        .iter()
        .map(|p| {
            p.groups
                .iter()
                .map(|g| {
                    let label = wrap(label_words(&g.label), room).into_iter();
                    let caption = label.map(|l| (l, INK));
                    Laid {
                        stats: box_stats(&g.values),
                        fill: legend.colour(&g.label),
                        caption: caption
                            .chain(remarks(g).into_iter().map(|r| (r, MUTED)))
                            .collect(),
                    }
                })
                .collect()
        })
        .collect();
    let laid = || panels.iter().flatten();
    let caption_lines = laid().map(|b| b.caption.len()).max().unwrap_or(0);
    let tick_width = ticks
        .iter()
        .map(|(_, label)| text_width(label))
        .fold(0.0, f64::max)
        + TICK
        + 6.0;
    let plot_top = MARGIN + TITLE_SIZE + 12.0 + LINE;
    let plot_bottom = plot_top + MIN_PLOT_HEIGHT.max(text_width(&plot.y_label) + 2.0 * LINE);
    let middle = (plot_top + plot_bottom) / 2.0;

    let mut scene = Scene {
        width: 0.0,
        height: 0.0,
        background: BACKGROUND,
        marks: Vec::new(),
    };
    let mut x = MARGIN + LINE;
    for (panel, boxes) in plot.panels.iter().zip(&panels) {
        let left = x + tick_width;
        let slots = boxes.len().max(1) as f64;
        let width = (slot * slots).max(text_width(&panel.title) + 2.0 * SLOT_PAD);
        let frame = Frame {
            left,
            top: plot_top,
            right: left + width,
            bottom: plot_bottom,
        };
        draw_axis(&mut scene, &ticks, &frame);
        let title_y = plot_top - 4.0 - LINE / 2.0;
        scene.text(
            &panel.title,
            left + width / 2.0,
            title_y,
            Anchor::Middle,
            INK,
        );
        let slot = width / slots;
        for (i, b) in boxes.iter().enumerate() {
            let centre = left + slot * (i as f64 + 0.5);
            match &b.stats {
                Some(s) => {
                    let place = (centre, slot * BOX_SHARE);
                    draw_box(&mut scene, &axis, &frame, s, place, b.fill)
                }
                None => scene.text("no data", centre, middle, Anchor::Middle, MUTED),
            }
            for (j, (line, color)) in b.caption.iter().enumerate() {
                let y = plot_bottom + TICK + 4.0 + LINE * (j as f64 + 0.5);
                scene.text(line, centre, y, Anchor::Middle, *color);
            }
        }
        if boxes.is_empty() {
            scene.text("no data", left + width / 2.0, middle, Anchor::Middle, MUTED);
        }
        x = frame.right + PANEL_GAP;
    }
    let mut bottom = plot_bottom + TICK + 4.0 + LINE * caption_lines as f64 + 4.0;
    let title_width = font::text_width(&plot.title, TITLE_SIZE);
    let mut width = (x - PANEL_GAP + MARGIN).max(title_width + 2.0 * MARGIN);
    let widest_entry = legend
        .entries
        .iter()
        .map(|(label, _)| legend_entry_width(label))
        .fold(0.0, f64::max);
    width = width.max(MARGIN + LINE + widest_entry + MARGIN).ceil();
    bottom = draw_legend(&mut scene, &legend, MARGIN + LINE, width - MARGIN, bottom);
    if let Some(note) = axis.footnote() {
        width = width.max(text_width(&note) + 2.0 * MARGIN);
        scene.text(&note, MARGIN, bottom + LINE / 2.0, Anchor::Start, MUTED);
        bottom += LINE;
    }
    let title = (
        &plot.title,
        width / 2.0,
        MARGIN + TITLE_SIZE / 2.0,
        TITLE_SIZE,
        false,
    );
    let y_label = (&plot.y_label, MARGIN + LINE / 2.0, middle, TEXT_SIZE, true);
    for (text, x, y, size, vertical) in [title, y_label] {
        scene.marks.push(Mark::Text(TextMark {
            text: text.clone(),
            x,
            y,
            style: TextStyle {
                size,
                anchor: Anchor::Middle,
                vertical,
                color: INK,
            },
        }));
    }
    scene.width = width.ceil();
    scene.height = (bottom + MARGIN).ceil();
    scene
}

/// A panel's plotting area, in units.
struct Frame {
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
}

impl Frame {
    /// The y coordinate of axis share `share` (0 bottom, 1 top).
    fn y(&self, share: f64) -> f64 {
        self.bottom - share.clamp(0.0, 1.0) * (self.bottom - self.top)
    }
}

/// Grid lines, the frame, and labelled ticks on the left side of a panel.
fn draw_axis(scene: &mut Scene, ticks: &[(f64, String)], frame: &Frame) {
    for (share, label) in ticks {
        let y = frame.y(*share);
        scene.line((frame.left, y), (frame.right, y), 1.0, GRID);
        scene.line((frame.left - TICK, y), (frame.left, y), 1.0, INK);
        scene.text(label, frame.left - TICK - 3.0, y, Anchor::End, INK);
    }
    let (l, t, r, b) = (frame.left, frame.top, frame.right, frame.bottom);
    for (from, to) in [
        ((l, t), (r, t)),
        ((l, b), (r, b)),
        ((l, t), (l, b)),
        ((r, t), (r, b)),
    ] {
        scene.line(from, to, 1.0, INK);
    }
}

/// One box: filled rectangle from q1 to q3, median, whiskers with caps, outliers as dots.
fn draw_box(
    scene: &mut Scene,
    axis: &Axis,
    frame: &Frame,
    s: &BoxStats,
    (centre, width): (f64, f64),
    fill: Rgb,
) {
    let y = |v: f64| frame.y(axis.share(v));
    let (left, right) = (centre - width / 2.0, centre + width / 2.0);
    let (cap_left, cap_right) = (centre - width / 4.0, centre + width / 4.0);
    for (end, whisker) in [(s.q1, s.lower_whisker), (s.q3, s.upper_whisker)] {
        scene.line((centre, y(end)), (centre, y(whisker)), 1.0, INK);
        scene.line((cap_left, y(whisker)), (cap_right, y(whisker)), 1.0, INK);
    }
    scene.marks.push(Mark::Rect(RectMark {
        x: left,
        y: y(s.q3),
        w: width,
        h: y(s.q1) - y(s.q3),
        fill,
        stroke: INK,
    }));
    scene.line((left, y(s.median)), (right, y(s.median)), 2.0, INK);
    for v in &s.outliers {
        scene.marks.push(Mark::Dot(DotMark {
            x: centre,
            y: y(*v),
            r: OUTLIER_RADIUS,
            color: INK,
        }));
    }
}

/// The legend: each distinct group label once, in order of first appearance, with its colour.
struct Legend {
    entries: Vec<(String, Rgb)>,
}

impl Legend {
    /// The colour of the group labelled `label` (the first colour for an unknown label).
    fn colour(&self, label: &str) -> Rgb {
        self.entries
            .iter()
            .find(|(l, _)| l == label)
            .map_or(PALETTE[0], |(_, c)| *c)
    }
}

/// The figure's legend: labels in order of first appearance, colours cycling through [`PALETTE`].
fn legend_entries(plot: &BoxPlot) -> Legend {
    let mut entries: Vec<(String, Rgb)> = Vec::new();
    for group in plot.panels.iter().flat_map(|p| &p.groups) {
        if !entries.iter().any(|(l, _)| *l == group.label) {
            let colour = PALETTE[entries.len() % PALETTE.len()];
            entries.push((group.label.clone(), colour));
        }
    }
    Legend { entries }
}

/// Draws the legend in rows from `left` to `right` starting at `top`; returns the new bottom.
fn draw_legend(scene: &mut Scene, legend: &Legend, left: f64, right: f64, top: f64) -> f64 {
    if legend.entries.is_empty() {
        return top;
    }
    let row_height = LINE + 6.0;
    let (mut x, mut y) = (left, top + 6.0);
    for (label, colour) in &legend.entries {
        let width = legend_entry_width(label);
        if x > left && x + width > right {
            x = left;
            y += row_height;
        }
        let middle = y + row_height / 2.0;
        scene.marks.push(Mark::Rect(RectMark {
            x,
            y: middle - SWATCH / 2.0,
            w: SWATCH,
            h: SWATCH,
            fill: *colour,
            stroke: INK,
        }));
        scene.text(label, x + SWATCH + 6.0, middle, Anchor::Start, INK);
        x += width;
    }
    y + row_height + 4.0
}

/// Width of a legend entry: swatch, gap, label and the space before the next entry.
fn legend_entry_width(label: &str) -> f64 {
    SWATCH + 6.0 + text_width(label) + 2.0 * SWATCH
}
