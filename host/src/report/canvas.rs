//! Rendering a drawing with plotters: as an SVG document (plotters' SVG backend) or as a PNG
//! (plotters' bitmap backend into an RGB buffer, encoded with the `png` crate). A drawing is laid
//! out once in units; the SVG draws one pixel per unit, the PNG `scale` pixels per unit.

use std::fmt;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};

use super::font;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Pixels per layout unit in PNG renderings: text draws at twice its SVG size, readable on screens.
pub const PNG_SCALE: u32 = 2;

/// Largest side of a rendering, far above any real figure, so a runaway layout is an error rather
/// than gigabytes of memory.
pub const MAX_SIDE: u64 = 16_384;

/// Something plotters can draw at any scale.
pub trait Drawing {
    /// Width and height in units.
    fn size(&self) -> (f64, f64);

    /// Draws onto `area`, whose size is [`Drawing::size`] × `scale` pixels.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, scale: f64) -> DrawResult;
}

/// The outcome of drawing; plotters' error, as text (its type depends on the backend).
pub type DrawResult = Result<(), String>;

/// Why a drawing cannot be rendered.
#[derive(Debug)]
pub enum FigureError {
    /// The drawing needs more pixels than a rendering allows.
    TooLarge { width: u64, height: u64 },
    /// plotters failed to draw.
    Draw(String),
    /// The PNG encoder failed.
    Png(png::EncodingError),
    /// A file name ends in neither `.svg` nor `.png`.
    Format(PathBuf),
    /// The file cannot be written.
    Io(PathBuf, std::io::Error),
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooLarge { width, height } => write!(
                f,
                "figure of {width}x{height} pixels exceeds the {MAX_SIDE}-pixel limit per side"
            ),
            Self::Draw(e) => write!(f, "cannot draw the figure: {e}"),
            Self::Png(e) => write!(f, "cannot encode the figure as PNG: {e}"),
            Self::Format(path) => write!(
                f,
                "{}: a figure file must end in .svg or .png",
                path.display()
            ),
            Self::Io(path, e) => write!(f, "cannot write {}: {e}", path.display()),
        }
    }
}

impl std::error::Error for FigureError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Png(e) => Some(e),
            Self::Io(_, e) => Some(e),
            Self::TooLarge { .. } | Self::Draw(_) | Self::Format(_) => None,
        }
    }
}

/// Pixel size of a drawing at `scale`, checked against [`MAX_SIDE`].
fn pixels(drawing: &impl Drawing, scale: u32) -> Result<(u32, u32), FigureError> {
    let (w, h) = drawing.size();
    let side = |units: f64| (units * f64::from(scale)).ceil().max(1.0) as u64;
    let (width, height) = (side(w), side(h));
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(FigureError::TooLarge { width, height });
    }
    Ok((width as u32, height as u32))
}

/// The drawing as a standalone SVG document.
pub fn to_svg(drawing: &impl Drawing) -> Result<String, FigureError> {
    font::register();
    let size = pixels(drawing, 1)?;
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        drawing.draw(&area, 1.0).map_err(FigureError::Draw)?;
        area.present()
            .map_err(|e| FigureError::Draw(e.to_string()))?;
    }
    if !svg.ends_with('\n') {
        svg.push('\n');
    }
    Ok(svg)
}

/// The drawing as an 8-bit RGB PNG at `scale` pixels per unit.
pub fn to_png(drawing: &impl Drawing, scale: u32) -> Result<Vec<u8>, FigureError> {
    font::register();
    let (width, height) = pixels(drawing, scale)?;
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        drawing
            .draw(&area, f64::from(scale))
            .map_err(FigureError::Draw)?;
        area.present()
            .map_err(|e| FigureError::Draw(e.to_string()))?;
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(FigureError::Png)?;
        writer.write_image_data(&rgb).map_err(FigureError::Png)?;
        writer.finish().map_err(FigureError::Png)?;
    }
    Ok(out)
}

/// Writes the drawing to `path`, as SVG or PNG after the file name's extension.
pub fn save(drawing: &impl Drawing, path: &Path) -> Result<(), FigureError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match extension.as_deref() {
        Some("svg") => to_svg(drawing)?.into_bytes(),
        Some("png") => to_png(drawing, PNG_SCALE)?,
        _ => return Err(FigureError::Format(path.to_owned())),
    };
    std::fs::write(path, bytes).map_err(|e| FigureError::Io(path.to_owned(), e))
}

/// plotters' colour of an RGB triple.
pub(super) fn color([r, g, b]: Rgb) -> plotters::style::RGBColor {
    plotters::style::RGBColor(r, g, b)
}
