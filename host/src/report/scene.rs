//! A laid-out figure as a list of marks in abstract units, painted with plotters' elements onto
//! either backend, so the SVG and the PNG agree.

use plotters::coord::Shift;
use plotters::prelude::{
    Circle, DrawingArea, DrawingAreaErrorKind, DrawingBackend, FontDesc, FontFamily, FontStyle,
    FontTransform, PathElement, Rectangle, Text,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::Color as _;

use super::canvas::{color, DrawResult, Drawing, Rgb};
use super::font;

/// Where a text's anchor sits along it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Anchor {
    Start,
    Middle,
    End,
}

/// How a text is drawn: size in units, anchor (the text is centred vertically on its point),
/// rotation (vertical text reads bottom to top) and colour.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TextStyle {
    pub size: f64,
    pub anchor: Anchor,
    pub vertical: bool,
    pub color: Rgb,
}

/// A box of the plot: a filled rectangle with a one-unit outline (class `box` in SVG).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RectMark {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
    pub fill: Rgb,
    pub stroke: Rgb,
}

/// A horizontal or vertical line (box plots need no others), from (x1, y1) to (x2, y2) with
/// x1 ≤ x2 and y1 ≤ y2, so rasterising it is filling a rectangle.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LineMark {
    pub x1: f64,
    pub y1: f64,
    pub x2: f64,
    pub y2: f64,
    pub width: f64,
    pub color: Rgb,
}

/// A filled disc (an outlier).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct DotMark {
    pub x: f64,
    pub y: f64,
    pub r: f64,
    pub color: Rgb,
}

/// Text at (x, y) in the given style.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TextMark {
    pub text: String,
    pub x: f64,
    pub y: f64,
    pub style: TextStyle,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Mark {
    Rect(RectMark),
    Line(LineMark),
    Dot(DotMark),
    Text(TextMark),
}

/// The laid-out figure: size in units and marks in drawing order.
pub(super) struct Scene {
    pub width: f64,
    pub height: f64,
    pub background: Rgb,
    pub marks: Vec<Mark>,
}

/// Size in units of ordinary text (labels, ticks, captions).
pub(super) const TEXT_SIZE: f64 = 13.0;

impl Scene {
    pub fn line(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), width: f64, color: Rgb) {
        let (x1, x2) = (x1.min(x2), x1.max(x2));
        let (y1, y2) = (y1.min(y2), y1.max(y2));
        self.marks.push(Mark::Line(LineMark {
            x1,
            y1,
            x2,
            y2,
            width,
            color,
        }));
    }

    pub fn text(&mut self, text: &str, x: f64, y: f64, anchor: Anchor, color: Rgb) {
        self.marks.push(Mark::Text(TextMark {
            text: text.to_owned(),
            x,
            y,
            style: TextStyle {
                size: TEXT_SIZE,
                anchor,
                vertical: false,
                color,
            },
        }));
    }
}

impl Drawing for Scene {
    fn size(&self) -> (f64, f64) {
        (self.width, self.height)
    }

    /// Paints the marks in order with plotters' elements, every coordinate times `scale`.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, scale: f64) -> DrawResult {
        let px = |v: f64| (v * scale).round() as i32;
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        area.fill(&color(self.background)).map_err(err)?;
        for mark in &self.marks {
            match mark {
                Mark::Rect(r) => {
                    let corners = [(px(r.x), px(r.y)), (px(r.x + r.w), px(r.y + r.h))];
                    area.draw(&Rectangle::new(corners, color(r.fill).filled()))
                        .map_err(err)?;
                    let outline = color(r.stroke).stroke_width(px(1.0).max(1) as u32);
                    area.draw(&Rectangle::new(corners, outline)).map_err(err)?;
                }
                Mark::Line(l) => {
                    let width = px(l.width).max(1) as u32;
                    let points = vec![(px(l.x1), px(l.y1)), (px(l.x2), px(l.y2))];
                    area.draw(&PathElement::new(
                        points,
                        color(l.color).stroke_width(width),
                    ))
                    .map_err(err)?;
                }
                Mark::Dot(d) => {
                    let style = color(d.color).stroke_width(px(1.0).max(1) as u32);
                    area.draw(&Circle::new((px(d.x), px(d.y)), px(d.r).max(1), style))
                        .map_err(err)?;
                }
                Mark::Text(t) => {
                    let s = &t.style;
                    let h = match s.anchor {
                        Anchor::Start => HPos::Left,
                        Anchor::Middle => HPos::Center,
                        Anchor::End => HPos::Right,
                    };
                    let mut font = FontDesc::new(
                        FontFamily::Name(font::SVG_FAMILY),
                        s.size * scale,
                        FontStyle::Normal,
                    );
                    if s.vertical {
                        font = font.transform(FontTransform::Rotate270);
                    }
                    let style = font.color(&color(s.color)).pos(Pos::new(h, VPos::Center));
                    area.draw(&Text::new(t.text.clone(), (px(t.x), px(t.y)), style))
                        .map_err(err)?;
                }
            }
        }
        Ok(())
    }
}
