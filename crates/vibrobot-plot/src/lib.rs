//! Line plots and heat maps, written as PNG or SVG files.
//!
//! Both figure kinds are plain data descriptions ([`LinePlot`], [`HeatMap`])
//! whose `write` method picks the file format from the path's extension.
//!
//! Text in PNG files is drawn with DejaVu Sans, which is embedded in the
//! binary (`assets/DejaVuSans.ttf`, licence in `assets/LICENSE-DejaVu.txt`),
//! so no system font library is needed; SVG files name the generic
//! `sans-serif` family and leave the font to the viewer. PNG images are
//! rendered at twice their size and scaled down, which smooths lines and
//! edges.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, FontTransform};

/// The embedded font used for all text.
static FONT_DATA: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Family name the font is registered under (also written into SVG files).
const FONT_FAMILY: &str = "sans-serif";

/// Size of a figure in pixels (PNG) or user units (SVG).
const FIGURE_SIZE: (u32, u32) = (1200, 700);
/// PNG figures are drawn this many times larger, then averaged down.
const SUPERSAMPLE: u32 = 2;

/// Font sizes (in plotters' size unit, before supersampling).
const TITLE_FONT: f64 = 27.0;
const DESC_FONT: f64 = 21.0;
const TICK_FONT: f64 = 17.0;
const LEGEND_FONT: f64 = 17.0;
/// Length of tick marks.
const TICK_LEN: u32 = 5;

/// Series colours (matplotlib's "tab10").
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const TEXT_COLOR: RGBColor = RGBColor(25, 25, 25);
const AXIS_COLOR: RGBColor = RGBColor(80, 80, 80);
const GRID_COLOR: RGBColor = RGBColor(225, 225, 225);
const LEGEND_BORDER: RGBColor = RGBColor(170, 170, 170);
/// Key entry of heat-map cells without a value (NaN or infinite: in this program's maps, a
/// point whose run failed).
const NAN_LABEL: &str = "failed";

/// Colour of heat-map cells whose value is NaN (or infinite).
const NAN_COLOR: RGBColor = RGBColor(190, 190, 190);

/// Viridis colour map, sampled at nine evenly spaced points.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (72, 40, 120),
    (62, 73, 137),
    (49, 104, 142),
    (38, 130, 142),
    (31, 158, 137),
    (53, 183, 121),
    (110, 206, 88),
    (253, 231, 37),
];

/// Diverging colour map for values of both signs: ColorBrewer's RdBu, reversed (blue below
/// zero, near-white at zero, red above), sampled at eleven evenly spaced points.
const DIVERGING: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];

/// Series with more points than this get markers at evenly spaced points only.
const MAX_MARKERS: usize = 60;
/// Number of markers drawn on a long series.
const MARKERS_ON_LONG_SERIES: usize = 30;

/// One named curve.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Name shown in the legend (an empty label leaves the series out of it).
    pub label: &'a str,
    /// Abscissae; the same length as `y`.
    pub x: &'a [f64],
    /// Ordinates; the same length as `x`.
    pub y: &'a [f64],
}

/// Drawing style of a figure's curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Lines only.
    Lines,
    /// Lines with a marker shape per series (on every point of short series,
    /// on evenly spaced points of long ones).
    LinesAndMarkers,
    /// Every point a small dot, no lines (clouds of samples: orbit diagrams).
    Dots,
}

/// A 2-D line plot: title, axis labels (with units, e.g. "time t, s"), one or
/// more series, legend.
#[derive(Debug, Clone)]
pub struct LinePlot<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Label of the horizontal axis, with its unit.
    pub x_label: &'a str,
    /// Label of the vertical axis, with its unit.
    pub y_label: &'a str,
    /// The curves, drawn in order, each in its own colour.
    pub series: Vec<Series<'a>>,
    /// Reference points drawn as markers only, without lines, after the curves (for example
    /// published values over computed curves); colours and marker shapes continue the
    /// curves' sequence.
    pub points: Vec<Series<'a>>,
    /// How the curves are drawn.
    pub style: Style,
    /// Per curve (by index in `series`), which of its segments are drawn dashed:
    /// `dashes[i][j]` for the segment from point `j` to `j + 1` (an unstable stretch of a
    /// branch, say); curves without an entry, and segments past its end, are solid.
    pub dashes: Vec<&'a [bool]>,
}

/// A heat map over a regular 2-D grid (for speed maps over two parameters):
/// `z[j*nx + i]` at `(x[i], y[j])`, with a colour bar and its label; NaN cells
/// drawn grey.
#[derive(Debug, Clone, Copy)]
pub struct HeatMap<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Label of the horizontal axis, with its unit.
    pub x_label: &'a str,
    /// Label of the vertical axis, with its unit.
    pub y_label: &'a str,
    /// Label of the colour bar (the quantity `z`), with its unit.
    pub z_label: &'a str,
    /// Grid abscissae (`nx` values, strictly increasing or decreasing).
    pub x: &'a [f64],
    /// Grid ordinates (`ny` values, strictly increasing or decreasing).
    pub y: &'a [f64],
    /// Values, `nx * ny` of them, row by row: `z[j*nx + i]` is at `(x[i], y[j])`.
    /// Non-finite values are drawn grey.
    pub z: &'a [f64],
    /// A level of `z` drawn as its iso-line (interpolated between the grid's points), with
    /// its label in the map's key; `None` for none.
    pub level: Option<Level<'a>>,
    /// Points marked on the map, each with its label in the map's key.
    pub marks: &'a [Mark<'a>],
}

/// An iso-line of a [`HeatMap`]: where `z` equals `value`.
#[derive(Debug, Clone, Copy)]
pub struct Level<'a> {
    /// The level, in the units of `z`.
    pub value: f64,
    /// Its entry in the map's key.
    pub label: &'a str,
}

/// A point marked on a [`HeatMap`].
#[derive(Debug, Clone, Copy)]
pub struct Mark<'a> {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Its entry in the map's key.
    pub label: &'a str,
}

/// Errors: the file could not be written, or the data is empty / not finite
/// (name which series).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be created or written.
    #[error("cannot write plot file {}: {source}", path.display())]
    Io {
        /// The file that was being written.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The path's extension is neither `.png` nor `.svg`.
    #[error("cannot write plot file {}: unsupported extension, use .png or .svg", path.display())]
    UnsupportedFormat {
        /// The offending path.
        path: PathBuf,
    },
    /// A line plot without any series.
    #[error("line plot \"{title}\" has no series")]
    NoSeries {
        /// Title of the plot.
        title: String,
    },
    /// A series without points (series are named by label, or by `#n`, their
    /// place in the list, when unlabelled).
    #[error("series \"{series}\" has no points")]
    EmptySeries {
        /// Label of the series.
        series: String,
    },
    /// A series whose `x` and `y` differ in length.
    #[error("series \"{series}\" has {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// Label of the series.
        series: String,
        /// Number of x values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// A series holding a NaN or infinite value.
    #[error("series \"{series}\": {axis}[{index}] is {value}, not a finite number")]
    NonFinite {
        /// Label of the series.
        series: String,
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Position of the value in its slice.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// Heat-map grid data that cannot be drawn (empty or non-monotonic axis,
    /// wrong number of values).
    #[error("heat map \"{title}\": {reason}")]
    InvalidGrid {
        /// Title of the heat map.
        title: String,
        /// What is wrong.
        reason: String,
    },
    /// The embedded font could not be loaded.
    #[error("the embedded plot font could not be loaded")]
    Font,
    /// Drawing or encoding failed.
    #[error("cannot render plot file {}: {message}", path.display())]
    Render {
        /// The file that was being written.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl LinePlot<'_> {
    /// Write the plot to `path`; the format follows the extension: `.png`
    /// (1200x700 px) or `.svg`; any other extension is an error naming the
    /// path.
    ///
    /// Axis ranges fit all series with a small margin. Long series are
    /// reduced for drawing to the first, last, lowest and highest point of
    /// each pixel column, which keeps every extreme visible.
    ///
    /// # Errors
    ///
    /// [`PlotError::UnsupportedFormat`] for another extension; `NoSeries`,
    /// `EmptySeries`, `LengthMismatch` or `NonFinite` (naming the series)
    /// for unusable data, checked before anything is written;
    /// [`PlotError::Io`] when the file cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let format = Format::of(path)?;
        self.validate()?;
        write_figure(self, path, format)
    }

    /// Curves then reference points; the flag marks reference points.
    fn all_series(&self) -> impl Iterator<Item = (&Series<'_>, bool)> {
        let curves = self.series.iter().map(|s| (s, false));
        curves.chain(self.points.iter().map(|s| (s, true)))
    }

    fn validate(&self) -> Result<(), PlotError> {
        if self.series.is_empty() && self.points.is_empty() {
            return Err(PlotError::NoSeries {
                title: self.title.to_owned(),
            });
        }
        for (i, (s, _)) in self.all_series().enumerate() {
            // Unlabelled series are named by their place in the list.
            let name = || {
                if s.label.is_empty() {
                    format!("#{}", i + 1)
                } else {
                    s.label.to_owned()
                }
            };
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    series: name(),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
            if s.x.is_empty() {
                return Err(PlotError::EmptySeries { series: name() });
            }
            for (axis, values) in [("x", s.x), ("y", s.y)] {
                if let Some((index, &value)) =
                    values.iter().enumerate().find(|(_, v)| !v.is_finite())
                {
                    return Err(PlotError::NonFinite {
                        series: name(),
                        axis,
                        index,
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// Data range over all series, `(min, max)` of x and of y.
    fn data_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for (s, _) in self.all_series() {
            for (&x, &y) in s.x.iter().zip(s.y) {
                xr = (xr.0.min(x), xr.1.max(x));
                yr = (yr.0.min(y), yr.1.max(y));
            }
        }
        (xr, yr)
    }
}

impl HeatMap<'_> {
    /// Write the heat map to `path`; the format follows the extension: `.png`
    /// (1200x700 px) or `.svg`; any other extension is an error naming the
    /// path.
    ///
    /// Each value fills a cell that reaches halfway to its neighbours; the
    /// colour bar spans the finite values' range (viridis colours) or, for
    /// values of both signs, a range symmetric about zero in a diverging map
    /// (blue below zero, white at it, red above); a grey swatch labelled
    /// "failed" ([`NAN_LABEL`]) is added when some values are not finite.
    ///
    /// # Errors
    ///
    /// [`PlotError::UnsupportedFormat`] for another extension;
    /// [`PlotError::InvalidGrid`] for an empty, non-finite or non-monotonic
    /// axis or a `z` of the wrong length, checked before anything is
    /// written; [`PlotError::Io`] when the file cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let format = Format::of(path)?;
        self.validate()?;
        write_figure(self, path, format)
    }

    fn validate(&self) -> Result<(), PlotError> {
        let fail = |reason: String| {
            Err(PlotError::InvalidGrid {
                title: self.title.to_owned(),
                reason,
            })
        };
        for (name, axis) in [("x", self.x), ("y", self.y)] {
            if axis.is_empty() {
                return fail(format!("the {name} axis has no values"));
            }
            if let Some((i, v)) = axis.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return fail(format!("{name}[{i}] is {v}, not a finite number"));
            }
            let increasing = axis.windows(2).all(|w| w[0] < w[1]);
            let decreasing = axis.windows(2).all(|w| w[0] > w[1]);
            if !increasing && !decreasing {
                return fail(format!(
                    "the {name} values must be strictly increasing or strictly decreasing"
                ));
            }
        }
        let expected = self.x.len() * self.y.len();
        if self.z.len() != expected {
            return fail(format!(
                "expected {expected} z values ({} x values times {} y values), got {}",
                self.x.len(),
                self.y.len(),
                self.z.len()
            ));
        }
        Ok(())
    }
}

/// Line plots stacked top to bottom in one figure, for quantities with different units over
/// the same abscissa (a response above the inputs that drive it). Each panel is drawn as a
/// [`LinePlot`] in a strip of the figure; their y-axis label areas are made equal so that the
/// plotting areas line up. Panels should have the same x range and no legend (or legends of
/// equal width).
#[derive(Debug, Clone)]
pub struct Stack<'a> {
    /// The panels, top to bottom.
    pub panels: Vec<LinePlot<'a>>,
}

/// Height of one panel of a [`Stack`].
const PANEL_HEIGHT: u32 = 380;

impl Stack<'_> {
    /// Write the figure to `path` (`.png`, 1200 px wide and 380 px per panel, or `.svg`).
    ///
    /// # Errors
    ///
    /// As [`LinePlot::write`], for any panel; `NoSeries` for a stack without panels.
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        let format = Format::of(path)?;
        if self.panels.is_empty() {
            return Err(PlotError::NoSeries {
                title: "stack of panels".to_owned(),
            });
        }
        for p in &self.panels {
            p.validate()?;
        }
        // Each panel is a figure of its own, the figures laid one below the other.
        let (w, h) = (FIGURE_SIZE.0, PANEL_HEIGHT);
        let n = self.panels.len() as u32;
        let panel = |index| StackPanel { stack: self, index };
        match format {
            Format::Png => {
                let mut rgb = Vec::new();
                for i in 0..self.panels.len() {
                    rgb.extend(render_png(&panel(i), path, (w, h))?);
                }
                write_png(path, w, h * n, &rgb)
            }
            Format::Svg => {
                let mut svg = format!(
                    "<svg width=\"{w}\" height=\"{0}\" viewBox=\"0 0 {w} {0}\" xmlns=\"http://www.w3.org/2000/svg\">\n",
                    h * n
                );
                for i in 0..self.panels.len() {
                    let part = render_svg(&panel(i), path, (w, h))?;
                    svg.push_str(&part.replacen(
                        "<svg ",
                        &format!("<svg y=\"{}\" ", h * i as u32),
                        1,
                    ));
                }
                svg.push_str("</svg>\n");
                write_svg(path, &svg)
            }
        }
    }

    /// The widest y-axis label area of the panels.
    fn y_area<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sc: Scale) -> u32 {
        self.panels
            .iter()
            .map(|p| {
                let (_, yd) = p.data_ranges();
                let labels = Axis::new(padded_range(yd, 0.05), 9).labels;
                label_areas(root, &labels, sc).0
            })
            .max()
            .unwrap_or(0)
    }
}

/// One panel of a stack, drawn as a figure of its own with the stack's y-axis label area.
struct StackPanel<'s, 'a> {
    stack: &'s Stack<'a>,
    index: usize,
}

impl Figure for StackPanel<'_, '_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sc: Scale) -> DrawResult<DB> {
        let y_area = self.stack.y_area(root, sc);
        self.stack.panels[self.index].draw_aligned(root, sc, y_area)
    }
}

/// Output file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

impl Format {
    fn of(path: &Path) -> Result<Self, PlotError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A figure that can draw itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sc: Scale) -> DrawResult<DB>;
}

/// Pixel scale of one rendering, plus the backend's quirks.
#[derive(Debug, Clone, Copy)]
struct Scale {
    /// Device pixels per figure unit.
    k: u32,
    /// Whether thick lines must be drawn segment by segment (the bitmap
    /// backend fills a whole thick path as one polygon, which breaks on
    /// zig-zags).
    segmented_lines: bool,
    /// Downward shift, as a fraction of the font size, that centres text
    /// anchored at its vertical centre (the bitmap text renderer draws it
    /// too high).
    center_dy: f64,
}

impl Scale {
    fn px(self, v: u32) -> u32 {
        v * self.k
    }

    fn pxi(self, v: i32) -> i32 {
        v * self.k as i32
    }

    /// Downward shift for vertically centred text of font `size`.
    fn dy(self, size: f64) -> i32 {
        (self.center_dy * size * f64::from(self.k)).round() as i32
    }

    fn font(self, size: f64) -> TextStyle<'static> {
        TextStyle::from((FONT_FAMILY, size * f64::from(self.k)).into_font()).color(&TEXT_COLOR)
    }
}

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font(FONT_FAMILY, FontStyle::Normal, FONT_DATA).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

fn write_figure<F: Figure>(fig: &F, path: &Path, format: Format) -> Result<(), PlotError> {
    let (w, h) = FIGURE_SIZE;
    match format {
        Format::Png => write_png(path, w, h, &render_png(fig, path, (w, h))?),
        Format::Svg => write_svg(path, &render_svg(fig, path, (w, h))?),
    }
}

fn render_error(path: &Path, e: &dyn std::fmt::Display) -> PlotError {
    PlotError::Render {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The figure as `w` x `h` RGB pixels (drawn `SUPERSAMPLE` times larger and averaged down);
/// `path` only names the file in errors.
fn render_png<F: Figure>(fig: &F, path: &Path, (w, h): (u32, u32)) -> Result<Vec<u8>, PlotError> {
    ensure_font()?;
    let k = SUPERSAMPLE;
    let (bw, bh) = (w * k, h * k);
    let mut buf = vec![255u8; (bw as usize) * (bh as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (bw, bh)).into_drawing_area();
        let sc = Scale {
            k,
            segmented_lines: true,
            center_dy: 0.2,
        };
        fig.draw(&root, sc).map_err(|e| render_error(path, &e))?;
        root.present().map_err(|e| render_error(path, &e))?;
    }
    Ok(downsample(&buf, bw as usize, bh as usize, k as usize))
}

/// The figure as an SVG document of `w` x `h` user units.
fn render_svg<F: Figure>(fig: &F, path: &Path, (w, h): (u32, u32)) -> Result<String, PlotError> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let sc = Scale {
            k: 1,
            segmented_lines: false,
            center_dy: 0.0,
        };
        fig.draw(&root, sc).map_err(|e| render_error(path, &e))?;
        root.present().map_err(|e| render_error(path, &e))?;
    }
    Ok(svg)
}

fn write_svg(path: &Path, svg: &str) -> Result<(), PlotError> {
    std::fs::write(path, svg).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Averages `k` x `k` blocks of an RGB image.
fn downsample(src: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let (ow, oh) = (w / k, h / k);
    let mut out = vec![0u8; ow * oh * 3];
    let n = (k * k) as u32;
    for oy in 0..oh {
        for ox in 0..ow {
            let mut acc = [0u32; 3];
            for dy in 0..k {
                let row = (oy * k + dy) * w;
                for dx in 0..k {
                    let p = (row + ox * k + dx) * 3;
                    acc[0] += u32::from(src[p]);
                    acc[1] += u32::from(src[p + 1]);
                    acc[2] += u32::from(src[p + 2]);
                }
            }
            let o = (oy * ow + ox) * 3;
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), PlotError> {
    let io_err = |source: std::io::Error| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let png_err = |e: png::EncodingError| match e {
        png::EncodingError::IoError(source) => io_err(source),
        other => PlotError::Render {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    };
    let file = File::create(path).map_err(io_err)?;
    let mut out = BufWriter::new(file);
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header().map_err(png_err)?;
        writer.write_image_data(rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
    }
    out.flush().map_err(io_err)
}

/// `(lo, hi)` widened by `frac` of its span on each side; a range of zero
/// width becomes a range around its value.
fn padded_range((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    // A zero or negligible width (relative to the values).
    if span.is_nan() || span <= mag * 1e-12 {
        let c = 0.5 * (lo + hi);
        let half = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
        return (c - half, c + half);
    }
    let pad = span * frac;
    if (lo - pad).is_finite() && (hi + pad).is_finite() {
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    }
}

/// Tick positions plotters uses for `range` with at most `n` ticks.
fn ticks(range: (f64, f64), n: usize) -> Vec<f64> {
    RangedCoordf64::from(range.0..range.1).key_points(n)
}

/// Formats tick values with just enough decimals for their spacing,
/// switching to `1.5e6` notation for very large or very small values, and
/// to values relative to an offset (named in the axis label) when the
/// spacing is tiny next to the values.
#[derive(Debug, Clone, Copy)]
struct TickFormat {
    decimals: usize,
    exponent: Option<i32>,
    zero_below: f64,
    /// Subtracted from every value before formatting.
    offset: f64,
}

/// Longest tick label before an offset is used instead.
const MAX_TICK_CHARS: usize = 9;

impl TickFormat {
    fn new(ticks: &[f64], range: (f64, f64)) -> Self {
        let plain = Self::without_offset(ticks, range);
        let longest = ticks
            .iter()
            .map(|&v| plain.format(v).len())
            .max()
            .unwrap_or(0);
        let span = (range.1 - range.0).abs();
        if longest <= MAX_TICK_CHARS || span.is_nan() || span <= 0.0 {
            return plain;
        }
        // The roundest number within ten spans of the middle.
        let mid = 0.5 * (range.0 + range.1);
        let round_to = |e: i32| {
            // Dividing by an exact power of ten keeps the offset's decimal
            // form short.
            if e >= 0 {
                (mid / 10f64.powi(e)).round() * 10f64.powi(e)
            } else {
                (mid * 10f64.powi(-e)).round() / 10f64.powi(-e)
            }
        };
        let mut e = mid.abs().log10().floor() as i32;
        let mut offset = round_to(e);
        while (offset - mid).abs() > 10.0 * span && 10f64.powi(e) > span {
            e -= 1;
            offset = round_to(e);
        }
        if offset == 0.0 || !offset.is_finite() {
            return plain;
        }
        let shifted: Vec<f64> = ticks.iter().map(|v| v - offset).collect();
        TickFormat {
            offset,
            ..Self::without_offset(&shifted, (range.0 - offset, range.1 - offset))
        }
    }

    /// The axis label, naming the offset when there is one.
    fn describe(&self, label: &str) -> String {
        if self.offset == 0.0 {
            return label.to_owned();
        }
        let sign = if self.offset < 0.0 { '-' } else { '+' };
        let off = self.offset.abs();
        let off = if (1e-3..1e6).contains(&off) {
            format!("{off}")
        } else {
            format!("{off:e}")
        };
        format!("{label}  (offset {sign}{off})")
    }

    fn without_offset(ticks: &[f64], range: (f64, f64)) -> Self {
        let step = ticks
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        let step = if step.is_finite() {
            step
        } else {
            (range.1 - range.0).abs().max(f64::MIN_POSITIVE)
        };
        let mag = if ticks.is_empty() {
            range.0.abs().max(range.1.abs())
        } else {
            ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let zero_below = step * 1e-6;
        if mag >= 1e5 || (mag > 0.0 && mag < 1e-3) {
            let exponent = mag.log10().floor() as i32;
            TickFormat {
                decimals: decimals_for(step / 10f64.powi(exponent)),
                exponent: Some(exponent),
                zero_below,
                offset: 0.0,
            }
        } else {
            TickFormat {
                decimals: decimals_for(step),
                exponent: None,
                zero_below,
                offset: 0.0,
            }
        }
    }

    fn format(&self, v: f64) -> String {
        let v = v - self.offset;
        if v.abs() < self.zero_below {
            return "0".to_owned();
        }
        let d = self.decimals;
        match self.exponent {
            Some(e) => format!("{:.d$}e{e}", v / 10f64.powi(e)),
            None => format!("{v:.d$}"),
        }
    }
}

/// Fewest decimals (up to 12) that write multiples of `step` exactly.
fn decimals_for(step: f64) -> usize {
    (0..=12)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() <= 1e-6 * s.max(1.0)
        })
        .unwrap_or(12)
}

/// Ticks and their labels for one axis.
struct Axis {
    n: usize,
    fmt: TickFormat,
    ticks: Vec<f64>,
    labels: Vec<String>,
}

impl Axis {
    fn new(range: (f64, f64), n: usize) -> Self {
        let t = ticks(range, n);
        let fmt = TickFormat::new(&t, range);
        let labels = t.iter().map(|&v| fmt.format(v)).collect();
        Axis {
            n,
            fmt,
            ticks: t,
            labels,
        }
    }

    /// Like [`Axis::new`], with at most `n_max` ticks but few enough that the
    /// labels of a horizontal axis `width` pixels long keep apart.
    fn fitted<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        range: (f64, f64),
        n_max: usize,
        width: u32,
        font: &TextStyle,
        gap: u32,
    ) -> Self {
        let mut axis = Axis::new(range, n_max);
        for n in (2..n_max).rev() {
            let widest = max_text_width(root, &axis.labels, font);
            let slots = axis.labels.len().max(1) as u32;
            if (widest + gap) * slots <= width {
                break;
            }
            axis = Axis::new(range, n);
        }
        axis
    }
}

fn text_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
) -> (u32, u32) {
    if text.is_empty() {
        return (0, 0);
    }
    root.estimate_text_size(text, font).unwrap_or((0, 0))
}

fn max_text_width<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    texts: &[String],
    font: &TextStyle,
) -> u32 {
    texts
        .iter()
        .map(|t| text_size(root, t, font).0)
        .max()
        .unwrap_or(0)
}

/// Shortens `text` with an ellipsis until it is at most `max_w` wide.
fn fit_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
    max_w: u32,
) -> String {
    if text_size(root, text, font).0 <= max_w {
        return text.to_owned();
    }
    let chars: Vec<char> = text.chars().collect();
    for keep in (1..chars.len()).rev() {
        let candidate: String = chars[..keep].iter().collect::<String>() + "…";
        if text_size(root, &candidate, font).0 <= max_w {
            return candidate;
        }
    }
    "…".to_owned()
}

/// Draws the title centred at the top; returns the height it takes.
fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    sc: Scale,
) -> Result<u32, DrawingAreaErrorKind<DB::ErrorType>> {
    if title.is_empty() {
        return Ok(sc.px(24));
    }
    let (w, _) = root.dim_in_pixel();
    let font = sc.font(TITLE_FONT);
    let max_w = w.saturating_sub(sc.px(40));
    let text = fit_text(root, title, &font, max_w);
    let (_, th) = text_size(root, &text, &font);
    let top = sc.px(16);
    root.draw_text(
        &text,
        &font.pos(Pos::new(HPos::Center, VPos::Top)),
        ((w / 2) as i32, top as i32),
    )?;
    Ok(top + th + sc.px(20))
}

/// Label-area sizes for the left (y) and bottom (x) axes.
fn label_areas<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    y_labels: &[String],
    sc: Scale,
) -> (u32, u32) {
    let tick = sc.font(TICK_FONT);
    let desc = sc.font(DESC_FONT);
    let (_, desc_h) = text_size(root, "Ag", &desc);
    let (_, tick_h) = text_size(root, "0", &tick);
    let y_area =
        max_text_width(root, y_labels, &tick) + sc.px(2 * TICK_LEN) + sc.px(16) + desc_h + sc.px(4);
    let x_area = tick_h + sc.px(2 * TICK_LEN) + sc.px(14) + desc_h + sc.px(6);
    (y_area, x_area)
}

/// The chart type both figures use.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the axes, their ticks, tick labels and labels, and with `grid` a
/// light grid at the ticks.
fn draw_mesh<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut Chart<'_, DB>,
    (x_axis, y_axis): (&Axis, &Axis),
    (x_label, y_label): (&str, &str),
    grid: bool,
    sc: Scale,
) -> DrawResult<DB> {
    let tick_font = sc.font(TICK_FONT);
    let hidden = corner_clash(root, chart, x_axis, y_axis, &tick_font, sc);
    let x_fmt = |v: &f64| x_axis.fmt.format(*v);
    let y_fmt = |v: &f64| {
        if hidden.is_some_and(|h| h == *v) {
            String::new()
        } else {
            y_axis.fmt.format(*v)
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(x_axis.n)
        .y_labels(y_axis.n)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .y_label_offset(sc.dy(TICK_FONT))
        .x_desc(x_axis.fmt.describe(x_label))
        .y_desc(y_axis.fmt.describe(y_label))
        .label_style(tick_font.clone())
        .axis_desc_style(sc.font(DESC_FONT))
        .axis_style(AXIS_COLOR.stroke_width(sc.px(1)))
        .set_all_tick_mark_size(sc.px(TICK_LEN));
    if grid {
        mesh.bold_line_style(GRID_COLOR.stroke_width(sc.px(1)))
            .light_line_style(TRANSPARENT);
    } else {
        mesh.disable_mesh();
    }
    mesh.draw()
}

/// The lowest y tick, when its label would crowd the leftmost x tick label
/// in the plot's lower-left corner.
fn corner_clash<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<'_, DB>,
    x_axis: &Axis,
    y_axis: &Axis,
    font: &TextStyle,
    sc: Scale,
) -> Option<f64> {
    let (x0, y0) = (*x_axis.ticks.first()?, *y_axis.ticks.first()?);
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (px, py) = chart.plotting_area().get_pixel_range();
    let dx = (x0 - xr.start) / (xr.end - xr.start) * f64::from(px.end - px.start);
    let dy = (y0 - yr.start) / (yr.end - yr.start) * f64::from(py.end - py.start);
    let (w, h) = text_size(root, x_axis.labels.first()?, font);
    // Tick labels keep twice the tick length (`draw_mesh`) from the axis: the
    // x label reaches under the y labels' column when it sticks out left of
    // the y axis by more than that, and the y label then sits right above it.
    let label_dist = f64::from(sc.px(2 * TICK_LEN));
    let crowded = dx - f64::from(w) / 2.0 < -label_dist + f64::from(sc.px(2))
        && dy < f64::from(h) / 2.0 + f64::from(sc.px(2));
    crowded.then_some(y0)
}

/// Marker shapes, one per series in turn.
#[derive(Debug, Clone, Copy)]
enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Cross,
}

const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Square,
    Marker::TriangleUp,
    Marker::Diamond,
    Marker::TriangleDown,
    Marker::Cross,
];

/// Draws one marker centred on pixel `(x, y)` with half-size `r`.
/// A curve segment by segment, the flagged segments dashed (8 px on, 6 off, in the
/// figure's pixels, the pattern running on along the curve).
fn draw_dashed<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    s: &Series<'_>,
    dashed: &[bool],
    style: ShapeStyle,
    sc: Scale,
) -> DrawResult<DB> {
    let (on, off) = (f64::from(sc.px(8)), f64::from(sc.px(6)));
    let mut phase = 0.0;
    for j in 0..s.x.len().saturating_sub(1) {
        let a = chart.backend_coord(&(s.x[j], s.y[j]));
        let b = chart.backend_coord(&(s.x[j + 1], s.y[j + 1]));
        if !dashed.get(j).copied().unwrap_or(false) {
            root.draw(&PathElement::new(vec![a, b], style))?;
            continue;
        }
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let len = dx.hypot(dy);
        let mut t = 0.0;
        while t < len {
            let in_dash = phase < on;
            let left = if in_dash {
                on - phase
            } else {
                on + off - phase
            };
            let step = left.min(len - t);
            if in_dash {
                let p = |u: f64| {
                    (
                        a.0 + (dx * u / len).round() as i32,
                        a.1 + (dy * u / len).round() as i32,
                    )
                };
                root.draw(&PathElement::new(vec![p(t), p(t + step)], style))?;
            }
            t += step;
            phase = (phase + step) % (on + off);
        }
    }
    Ok(())
}

fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    marker: Marker,
    color: RGBColor,
    r: i32,
    sc: Scale,
) -> DrawResult<DB> {
    let fill = color.filled();
    let outline = WHITE.stroke_width(sc.px(1));
    match marker {
        Marker::Circle => {
            root.draw(&Circle::new((x, y), r, fill))?;
            root.draw(&Circle::new((x, y), r, outline))?;
        }
        Marker::Square => {
            let s = r * 85 / 100;
            root.draw(&Rectangle::new([(x - s, y - s), (x + s, y + s)], fill))?;
        }
        Marker::TriangleUp | Marker::TriangleDown => {
            let d = if matches!(marker, Marker::TriangleUp) {
                1
            } else {
                -1
            };
            let r = r * 115 / 100;
            let pts = vec![
                (x, y - d * r),
                (x - r, y + d * r * 7 / 10),
                (x + r, y + d * r * 7 / 10),
            ];
            root.draw(&Polygon::new(pts, fill))?;
        }
        Marker::Diamond => {
            let r = r * 120 / 100;
            let pts = vec![
                (x, y - r),
                (x + r * 8 / 10, y),
                (x, y + r),
                (x - r * 8 / 10, y),
            ];
            root.draw(&Polygon::new(pts, fill))?;
        }
        Marker::Cross => {
            let s = color.stroke_width(sc.px(2));
            let l = r * 9 / 10;
            root.draw(&PathElement::new(vec![(x - l, y - l), (x + l, y + l)], s))?;
            root.draw(&PathElement::new(vec![(x - l, y + l), (x + l, y - l)], s))?;
        }
    }
    Ok(())
}

/// Reduces a curve for drawing: consecutive points that fall into the same
/// of `buckets` columns over `x_range` are replaced by the first, lowest,
/// highest and last of them (in their original order), so that every
/// column's extremes stay visible.
fn decimate(x: &[f64], y: &[f64], x_range: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len();
    if n <= 4 * buckets {
        return x.iter().copied().zip(y.iter().copied()).collect();
    }
    let scale = buckets as f64 / (x_range.1 - x_range.0);
    let column = |v: f64| ((v - x_range.0) * scale).floor() as i64;
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut start = 0;
    while start < n {
        let c = column(x[start]);
        let (mut lo, mut hi) = (start, start);
        let mut end = start + 1;
        while end < n && column(x[end]) == c {
            if y[end] < y[lo] {
                lo = end;
            }
            if y[end] > y[hi] {
                hi = end;
            }
            end += 1;
        }
        let mut keep = [start, lo, hi, end - 1];
        keep.sort_unstable();
        let mut prev = usize::MAX;
        for i in keep {
            if i != prev {
                out.push((x[i], y[i]));
                prev = i;
            }
        }
        start = end;
    }
    out
}

/// Indices of the points that get a marker.
fn marker_indices(n: usize, series_index: usize, n_series: usize) -> Vec<usize> {
    if n <= MAX_MARKERS {
        return (0..n).collect();
    }
    let every = n.div_ceil(MARKERS_ON_LONG_SERIES);
    // Shift each series' markers so that equal x grids do not stack them.
    let phase = every * series_index / n_series.max(1);
    (phase..n).step_by(every).collect()
}

/// Draws a thin frame around the plotting area.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (xs, ys): (std::ops::Range<i32>, std::ops::Range<i32>),
    sc: Scale,
) -> DrawResult<DB> {
    root.draw(&Rectangle::new(
        [(xs.start, ys.start), (xs.end, ys.end)],
        AXIS_COLOR.stroke_width(sc.px(1)),
    ))
}

impl Figure for LinePlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sc: Scale) -> DrawResult<DB> {
        self.draw_aligned(root, sc, 0)
    }
}

impl LinePlot<'_> {
    /// Draw with a y-axis label area at least `min_y_area` wide (stacked panels share one, so
    /// that their plotting areas line up).
    fn draw_aligned<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        sc: Scale,
        min_y_area: u32,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (w, _h) = root.dim_in_pixel();
        let tick_font = sc.font(TICK_FONT);
        let legend_font = sc.font(LEGEND_FONT);

        let top = draw_title(root, self.title, sc)?;
        let (xd, yd) = self.data_ranges();
        let xr = padded_range(xd, 0.02);
        let yr = padded_range(yd, 0.05);

        // Legend, right of the plotting area.
        let entries: Vec<(usize, String)> = self
            .all_series()
            .map(|(s, _)| s)
            .enumerate()
            .filter(|(_, s)| !s.label.is_empty())
            .map(|(i, s)| (i, fit_text(root, s.label, &legend_font, sc.px(300))))
            .collect();
        let key = KeyLayout::new(sc);
        let (legend_w, _) = key.size(
            root,
            entries.iter().map(|(_, t)| t.as_str()),
            &legend_font,
            sc,
        );
        let gap = sc.px(18);
        let margin_right = if legend_w > 0 {
            legend_w + 2 * gap
        } else {
            sc.px(30)
        };
        let margin_left = sc.px(14);

        let y_axis = Axis::new(yr, 9);
        let (y_area, x_area) = label_areas(root, &y_axis.labels, sc);
        let y_area = y_area.max(min_y_area);
        let plot_w = w.saturating_sub(margin_left + y_area + margin_right);
        let x_axis = Axis::fitted(root, xr, 12, plot_w, &tick_font, sc.px(28));

        let mut chart = ChartBuilder::on(root)
            .margin_top(top)
            .margin_bottom(sc.px(12))
            .margin_left(margin_left)
            .margin_right(margin_right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;

        draw_mesh(
            root,
            &mut chart,
            (&x_axis, &y_axis),
            (self.x_label, self.y_label),
            true,
            sc,
        )?;

        let (px, py) = chart.plotting_area().get_pixel_range();
        let buckets = 2 * (px.end - px.start).max(1) as usize;
        let line_w = sc.px(2);
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let style = color.stroke_width(line_w);
            if self.style == Style::Dots {
                let dot = sc.pxi(2);
                for (&x, &y) in s.x.iter().zip(s.y) {
                    let p = chart.backend_coord(&(x, y));
                    root.draw(&Circle::new(p, dot, color.filled()))?;
                }
                continue;
            }
            if let Some(dashed) = self.dashes.get(i) {
                draw_dashed(root, &chart, s, dashed, style, sc)?;
                continue;
            }
            let pts = decimate(s.x, s.y, xr, buckets);
            if sc.segmented_lines {
                chart.draw_series(
                    pts.windows(2)
                        .map(|p| PathElement::new(vec![p[0], p[1]], style)),
                )?;
            } else {
                chart.draw_series(std::iter::once(PathElement::new(pts, style)))?;
            }
        }
        let r = sc.pxi(5);
        for (i, s) in self.series.iter().enumerate() {
            if self.style == Style::LinesAndMarkers || s.x.len() == 1 {
                let color = PALETTE[i % PALETTE.len()];
                let marker = MARKERS[i % MARKERS.len()];
                for j in marker_indices(s.x.len(), i, self.series.len()) {
                    let p = chart.backend_coord(&(s.x[j], s.y[j]));
                    draw_marker(root, p, marker, color, r, sc)?;
                }
            }
        }
        // Reference points: every point, larger markers, no line.
        let r_point = sc.pxi(7);
        for (k, s) in self.points.iter().enumerate() {
            let i = self.series.len() + k;
            for (&x, &y) in s.x.iter().zip(s.y) {
                let p = chart.backend_coord(&(x, y));
                let (color, marker) = (PALETTE[i % PALETTE.len()], MARKERS[i % MARKERS.len()]);
                draw_marker(root, p, marker, color, r_point, sc)?;
            }
        }
        draw_frame(root, (px.clone(), py.clone()), sc)?;

        let rows: Vec<KeyRow> = entries
            .iter()
            .map(|(i, text)| {
                let color = PALETTE[i % PALETTE.len()];
                let is_point = *i >= self.series.len();
                let dots = self.style == Style::Dots;
                let with_marker = is_point
                    || dots
                    || self.style == Style::LinesAndMarkers
                    || self.series[*i].x.len() == 1;
                KeyRow {
                    line: (!is_point && !dots).then(|| color.stroke_width(line_w)),
                    marker: with_marker.then(|| {
                        (
                            MARKERS[i % MARKERS.len()],
                            color,
                            if is_point { r_point } else { r },
                        )
                    }),
                    text,
                }
            })
            .collect();
        key.draw(
            root,
            (px.end + gap as i32, py.start),
            &rows,
            &legend_font,
            sc,
        )?;
        Ok(())
    }
}

/// One row of a plot's key: a line sample, a marker (shape, colour, radius) or both, and the
/// text.
struct KeyRow<'t> {
    line: Option<ShapeStyle>,
    marker: Option<(Marker, RGBColor, i32)>,
    text: &'t str,
}

/// The geometry of a plot's key: a white box with a border, one row per entry.
struct KeyLayout {
    pad: u32,
    sample_w: u32,
    row_h: u32,
}

impl KeyLayout {
    fn new(sc: Scale) -> Self {
        KeyLayout {
            pad: sc.px(10),
            sample_w: sc.px(36),
            row_h: sc.px(26),
        }
    }

    /// Width and height of the key of `texts` (zero wide for none).
    fn size<'t, DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        texts: impl Iterator<Item = &'t str>,
        font: &TextStyle<'_>,
        sc: Scale,
    ) -> (u32, u32) {
        let (mut n, mut text_w) = (0, 0);
        for t in texts {
            n += 1;
            text_w = text_w.max(text_size(root, t, font).0);
        }
        if n == 0 {
            return (0, 0);
        }
        (
            self.pad + self.sample_w + sc.px(8) + text_w + self.pad,
            self.pad * 3 / 2 + self.row_h * n,
        )
    }

    /// Draw the key of `rows` with its top left corner at `(x0, y0)` (nothing for no rows).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        (x0, y0): (i32, i32),
        rows: &[KeyRow<'_>],
        font: &TextStyle<'_>,
        sc: Scale,
    ) -> DrawResult<DB> {
        let (w, h) = self.size(root, rows.iter().map(|r| r.text), font, sc);
        if rows.is_empty() {
            return Ok(());
        }
        let corners = [(x0, y0), (x0 + w as i32, y0 + h as i32)];
        root.draw(&Rectangle::new(corners, WHITE.filled()))?;
        root.draw(&Rectangle::new(
            corners,
            LEGEND_BORDER.stroke_width(sc.px(1)),
        ))?;
        for (i, row) in rows.iter().enumerate() {
            let cy = y0 + (self.pad + self.row_h * i as u32 + self.row_h / 2) as i32;
            let sx = x0 + self.pad as i32;
            if let Some(style) = row.line {
                root.draw(&PathElement::new(
                    vec![(sx, cy), (sx + self.sample_w as i32, cy)],
                    style,
                ))?;
            }
            if let Some((marker, color, r)) = row.marker {
                draw_marker(
                    root,
                    (sx + self.sample_w as i32 / 2, cy),
                    marker,
                    color,
                    r,
                    sc,
                )?;
            }
            root.draw_text(
                row.text,
                &font.pos(Pos::new(HPos::Left, VPos::Center)),
                (
                    sx + (self.sample_w + sc.px(8)) as i32,
                    cy + sc.dy(LEGEND_FONT),
                ),
            )?;
        }
        Ok(())
    }
}

/// The shape of a heat map's mark `i`: a cross for the first (a map's one chosen point),
/// then the series' shapes, so that several marks tell apart in the key.
fn mark_shape(i: usize) -> Marker {
    if i == 0 {
        Marker::Cross
    } else {
        MARKERS[(i - 1) % MARKERS.len()]
    }
}

/// Colour of a heat map's iso-line and marks (drawn over a white halo).
const OVERLAY_COLOR: RGBColor = RGBColor(0, 0, 0);

impl HeatMap<'_> {
    /// The iso-line, the marks and their key (top left inside the plotting area, at `corner`).
    fn draw_overlays<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        corner: (i32, i32),
        sc: Scale,
    ) -> DrawResult<DB> {
        let halo = WHITE.stroke_width(sc.px(5));
        let line = OVERLAY_COLOR.stroke_width(sc.px(2));
        if let Some(level) = &self.level {
            let segments = iso_segments(self.x, self.y, self.z, level.value);
            let pixels: Vec<_> = segments
                .iter()
                .map(|[a, b]| vec![chart.backend_coord(a), chart.backend_coord(b)])
                .collect();
            for style in [halo, line] {
                for p in &pixels {
                    root.draw(&PathElement::new(p.clone(), style))?;
                }
            }
        }
        let r = sc.pxi(8);
        for (i, m) in self.marks.iter().enumerate() {
            let p = chart.backend_coord(&(m.x, m.y));
            draw_marker(root, p, Marker::Circle, WHITE, r + sc.pxi(2), sc)?;
            draw_marker(root, p, mark_shape(i), OVERLAY_COLOR, r, sc)?;
        }
        // The key: a line sample for the level, the marker for each mark.
        let rows: Vec<KeyRow> = self
            .level
            .iter()
            .map(|l| KeyRow {
                line: Some(line),
                marker: None,
                text: l.label,
            })
            .chain(self.marks.iter().enumerate().map(|(i, m)| KeyRow {
                line: None,
                marker: Some((mark_shape(i), OVERLAY_COLOR, r)),
                text: m.label,
            }))
            .filter(|row| !row.text.is_empty())
            .collect();
        let corner = (corner.0 + sc.pxi(10), corner.1 + sc.pxi(10));
        KeyLayout::new(sc).draw(root, corner, &rows, &sc.font(LEGEND_FONT), sc)?;
        Ok(())
    }
}

/// The iso-line `z = level` of values `z[j*nx + i]` at `(x[i], y[j])`, as line segments:
/// marching squares over the cells between four neighbouring points, the crossings on each
/// cell's edges placed by linear interpolation, a saddle's two pairs chosen by the cell's
/// mean. Cells with a value that is not finite have no line.
fn iso_segments(x: &[f64], y: &[f64], z: &[f64], level: f64) -> Vec<[(f64, f64); 2]> {
    let nx = x.len();
    let mut out = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            // Corners counter-clockwise from (i, j).
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v = c.map(|(a, b)| z[b * nx + a] - level);
            if !v.iter().all(|d| d.is_finite()) {
                continue;
            }
            // The crossing on the edge from corner k to k + 1, where the sign changes.
            let crossing = |k: usize| {
                let (a, b) = (k, (k + 1) % 4);
                if (v[a] >= 0.0) == (v[b] >= 0.0) {
                    return None;
                }
                let f = v[a] / (v[a] - v[b]);
                let (pa, pb) = ((x[c[a].0], y[c[a].1]), (x[c[b].0], y[c[b].1]));
                Some((pa.0 + f * (pb.0 - pa.0), pa.1 + f * (pb.1 - pa.1)))
            };
            let hits: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| crossing(k).map(|p| (k, p))).collect();
            match hits.len() {
                2 => out.push([hits[0].1, hits[1].1]),
                4 => {
                    // A saddle: the centre's side decides which edges pair up.
                    let centre_above = v.iter().sum::<f64>() >= 0.0;
                    let p = |k: usize| hits[k].1;
                    // Corner 1 lies between edges 0 and 1, corner 3 between 2 and 3: where
                    // the centre sides with corners 0 and 2, corners 1 and 3 are cut off
                    // alone; otherwise corners 0 and 2 are.
                    if centre_above == (v[0] >= 0.0) {
                        out.push([p(0), p(1)]);
                        out.push([p(2), p(3)]);
                    } else {
                        out.push([p(3), p(0)]);
                        out.push([p(1), p(2)]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// How a heat map's values become colours: the range the colour bar spans and the colour map
/// over it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ColourScale {
    range: (f64, f64),
    map: &'static [(u8, u8, u8)],
}

impl ColourScale {
    /// The scale of values whose finite ones span `(lo, hi)` (`lo > hi`: none). Values of both
    /// signs (a speed that reverses) get the diverging map over a range symmetric about zero,
    /// so that zero is its middle colour and equal speeds either way are equally strong;
    /// otherwise viridis spans the values' range (padded where they are all equal).
    fn of((lo, hi): (f64, f64)) -> Self {
        if lo < 0.0 && hi > 0.0 {
            let a = lo.abs().max(hi);
            return ColourScale {
                range: (-a, a),
                map: &DIVERGING,
            };
        }
        let range = if lo > hi {
            (0.0, 1.0)
        } else if hi - lo > lo.abs().max(hi.abs()) * 1e-12 {
            (lo, hi)
        } else {
            padded_range((lo, hi), 0.0)
        };
        ColourScale {
            range,
            map: &VIRIDIS,
        }
    }

    /// The colour of `z` (clamped to the range).
    fn colour(&self, z: f64) -> RGBColor {
        let (lo, hi) = self.range;
        sample(self.map, (z - lo) / (hi - lo))
    }
}

/// The colour map `map` (evenly spaced samples) at `t` in `[0, 1]`, linearly interpolated.
fn sample(map: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * (map.len() - 1) as f64;
    let i = (pos.floor() as usize).min(map.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (map[i], map[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + (f64::from(q) - f64::from(p)) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges of grid points `v`: halfway between neighbours, and half a
/// spacing beyond the ends.
fn cell_edges(v: &[f64]) -> Vec<f64> {
    if v.len() == 1 {
        let half = if v[0] == 0.0 { 0.5 } else { 0.05 * v[0].abs() };
        return vec![v[0] - half, v[0] + half];
    }
    let n = v.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

impl Figure for HeatMap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, sc: Scale) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (w, h) = root.dim_in_pixel();
        let tick_font = sc.font(TICK_FONT);
        let desc_font = sc.font(DESC_FONT);

        let top = draw_title(root, self.title, sc)?;
        let xe = cell_edges(self.x);
        let ye = cell_edges(self.y);
        let xr = min_max(&xe);
        let yr = min_max(&ye);
        let scale = ColourScale::of(min_max(self.z));
        let has_nan = self.z.iter().any(|z| !z.is_finite());
        let zr = scale.range;

        // Colour bar geometry, right of the plotting area.
        let z_axis = Axis::new(zr, 9);
        let (_, desc_h) = text_size(root, "Ag", &desc_font);
        let bar_gap = sc.px(24);
        let bar_w = sc.px(26);
        let tick_len = sc.px(TICK_LEN);
        let z_labels_w = max_text_width(root, &z_axis.labels, &tick_font)
            .max(text_size(root, NAN_LABEL, &tick_font).0);
        let bar_total =
            bar_gap + bar_w + tick_len + sc.px(6) + z_labels_w + sc.px(16) + desc_h + sc.px(16);

        let margin_left = sc.px(14);
        let y_axis = Axis::new(yr, 9);
        let (y_area, x_area) = label_areas(root, &y_axis.labels, sc);
        let plot_w = w.saturating_sub(margin_left + y_area + bar_total);
        let x_axis = Axis::fitted(root, xr, 12, plot_w, &tick_font, sc.px(28));

        let mut chart = ChartBuilder::on(root)
            .margin_top(top)
            .margin_bottom(sc.px(12))
            .margin_left(margin_left)
            .margin_right(bar_total)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;

        draw_mesh(
            root,
            &mut chart,
            (&x_axis, &y_axis),
            (self.x_label, self.y_label),
            false,
            sc,
        )?;

        let nx = self.x.len();
        let zspan = zr.1 - zr.0;
        let mut cells = Vec::with_capacity(self.z.len());
        for j in 0..self.y.len() {
            let (ya, yb) = (ye[j], ye[j + 1]);
            for i in 0..nx {
                let (xa, xb) = (xe[i], xe[i + 1]);
                let z = self.z[j * nx + i];
                let color = if z.is_finite() {
                    scale.colour(z)
                } else {
                    NAN_COLOR
                };
                let p = chart.backend_coord(&(xa, ya));
                let q = chart.backend_coord(&(xb, yb));
                cells.push(Rectangle::new(
                    [(p.0.min(q.0), p.1.min(q.1)), (p.0.max(q.0), p.1.max(q.1))],
                    color.filled(),
                ));
            }
        }
        for cell in &cells {
            root.draw(cell)?;
        }
        let (px, py) = chart.plotting_area().get_pixel_range();
        self.draw_overlays(root, &chart, (px.start, py.start), sc)?;
        draw_frame(root, (px.clone(), py.clone()), sc)?;

        // Colour bar: one stripe per pixel row.
        let bx0 = px.end + bar_gap as i32;
        let bx1 = bx0 + bar_w as i32;
        let (by0, by1) = (py.start, py.end);
        let bh = (by1 - by0).max(1);
        for row in by0..by1 {
            let t = f64::from(by1 - 1 - row) / f64::from((bh - 1).max(1));
            root.draw(&Rectangle::new(
                [(bx0, row), (bx1, row + 1)],
                sample(scale.map, t).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx0, by0), (bx1, by1)],
            AXIS_COLOR.stroke_width(sc.px(1)),
        ))?;
        let z_to_px = |z: f64| by1 - ((z - zr.0) / zspan * f64::from(bh)).round() as i32;
        let label_x = bx1 + (tick_len + sc.px(6)) as i32;
        for (v, label) in ticks(zr, z_axis.n).into_iter().zip(&z_axis.labels) {
            let y = z_to_px(v);
            if y < by0 || y > by1 {
                continue;
            }
            root.draw(&PathElement::new(
                vec![(bx1, y), (bx1 + tick_len as i32, y)],
                AXIS_COLOR.stroke_width(sc.px(1)),
            ))?;
            root.draw_text(
                label,
                &tick_font.pos(Pos::new(HPos::Left, VPos::Center)),
                (label_x, y + sc.dy(TICK_FONT)),
            )?;
        }
        let desc_x = label_x + (z_labels_w + sc.px(14)) as i32;
        let z_desc = fit_text(root, self.z_label, &desc_font, (by1 - by0).max(0) as u32);
        root.draw_text(
            &z_desc,
            &desc_font
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Top)),
            (desc_x, (by0 + by1) / 2),
        )?;
        if has_nan {
            let sy0 = by1 + sc.pxi(14);
            let sy1 = sy0 + sc.pxi(16);
            if sy1 < h as i32 {
                root.draw(&Rectangle::new(
                    [(bx0, sy0), (bx1, sy1)],
                    NAN_COLOR.filled(),
                ))?;
                root.draw(&Rectangle::new(
                    [(bx0, sy0), (bx1, sy1)],
                    AXIS_COLOR.stroke_width(sc.px(1)),
                ))?;
                root.draw_text(
                    NAN_LABEL,
                    &tick_font.pos(Pos::new(HPos::Left, VPos::Center)),
                    (label_x, (sy0 + sy1) / 2 + sc.dy(TICK_FONT)),
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder under the system temp dir.
    fn temp_dir(name: &str) -> PathBuf {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("vibrobot-plot-{}-{name}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

    fn damped_sine(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 10.0 / (n - 1) as f64).collect();
        let y = t
            .iter()
            .map(|&t| 0.8 * (-0.3 * t).exp() * (2.0 * std::f64::consts::PI * 1.2 * t).sin())
            .collect();
        (t, y)
    }

    fn staircase(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 10.0 / (n - 1) as f64).collect();
        let y = t.iter().map(|&t| 0.1 * (t / 1.5).floor() - 0.2).collect();
        (t, y)
    }

    fn check_png(path: &Path) {
        let bytes = std::fs::read(path).unwrap();
        assert!(bytes.len() > 1000, "{} is too small", path.display());
        assert_eq!(
            &bytes[..8],
            &PNG_SIGNATURE,
            "{} lacks the PNG signature",
            path.display()
        );
        // IHDR: width and height, big-endian, right after the signature and chunk header.
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), FIGURE_SIZE);
    }

    fn check_svg(path: &Path, texts: &[&str]) {
        let svg = std::fs::read_to_string(path).unwrap();
        assert!(svg.contains("<svg"), "{} is not SVG", path.display());
        for t in texts {
            assert!(svg.contains(t), "{} lacks {t:?}", path.display());
        }
    }

    #[test]
    fn line_plot_png_and_svg() {
        let dir = temp_dir("line");
        let (t1, y1) = damped_sine(5000);
        let (t2, y2) = staircase(400);
        // The second half of the damped sine dashed (where Lines draws it so).
        let dashed: Vec<bool> = (0..t1.len()).map(|i| i >= t1.len() / 2).collect();
        for style in [Style::Lines, Style::LinesAndMarkers, Style::Dots] {
            let plot = LinePlot {
                title: "Body velocity",
                x_label: "time t, s",
                y_label: "velocity v, m/s",
                series: vec![
                    Series {
                        label: "damped sine",
                        x: &t1,
                        y: &y1,
                    },
                    Series {
                        label: "staircase",
                        x: &t2,
                        y: &y2,
                    },
                ],
                points: vec![],
                style,
                dashes: vec![&dashed],
            };
            let stem = format!("{style:?}");
            let png = dir.join(format!("{stem}.png"));
            let svg = dir.join(format!("{stem}.svg"));
            plot.write(&png).unwrap();
            plot.write(&svg).unwrap();
            check_png(&png);
            check_svg(
                &svg,
                &[
                    "time t, s",
                    "velocity v, m/s",
                    "Body velocity",
                    "damped sine",
                    "staircase",
                ],
            );
        }
    }

    #[test]
    fn heat_map_png_and_svg() {
        let dir = temp_dir("heat");
        let x: Vec<f64> = (0..50).map(|i| 10.0 + i as f64 * 2.0).collect();
        let y: Vec<f64> = (0..40).map(|j| 0.1 + j as f64 * 0.05).collect();
        let mut z = Vec::new();
        for (j, &b) in y.iter().enumerate() {
            for (i, &f) in x.iter().enumerate() {
                let v = b * (-(f - 60.0).powi(2) / 400.0).exp() * 0.05;
                z.push(if i == 3 && j == 5 { f64::NAN } else { v });
            }
        }
        let map = HeatMap {
            title: "Mean speed",
            x_label: "frequency f, Hz",
            y_label: "amplitude A, mm",
            z_label: "speed v, m/s",
            x: &x,
            y: &y,
            z: &z,
            level: Some(Level {
                value: 0.002,
                label: "v = 0.002 m/s",
            }),
            marks: &[Mark {
                x: 60.0,
                y: 1.0,
                label: "chosen",
            }],
        };
        let png = dir.join("heat.png");
        let svg = dir.join("heat.SVG");
        map.write(&png).unwrap();
        map.write(&svg).unwrap();
        check_png(&png);
        check_svg(
            &svg,
            &[
                "frequency f, Hz",
                "amplitude A, mm",
                "speed v, m/s",
                "failed",
                "v = 0.002 m/s",
                "chosen",
            ],
        );
    }

    #[test]
    fn signed_values_get_a_diverging_scale_centred_on_zero() {
        // Speeds from −1 to 3 m/s: the bar spans ±3, zero is its middle (near-white) colour,
        // and −3 and +3 are the two ends (blue, red).
        let signed = ColourScale::of((-1.0, 3.0));
        assert_eq!(signed.range, (-3.0, 3.0));
        assert_eq!(signed.colour(0.0), RGBColor(247, 247, 247));
        assert_eq!(signed.colour(-3.0), RGBColor(5, 48, 97));
        assert_eq!(signed.colour(3.0), RGBColor(103, 0, 31));
        // One sign only (and zero at an end): viridis over the values' own range.
        for range in [(0.5, 2.0), (0.0, 2.0), (-2.0, 0.0)] {
            let s = ColourScale::of(range);
            assert_eq!(s.range, range);
            assert_eq!(s.colour(range.0), RGBColor(68, 1, 84));
            assert_eq!(s.colour(range.1), RGBColor(253, 231, 37));
        }
        // No finite value, and all equal: a range that still draws.
        assert_eq!(
            ColourScale::of((f64::INFINITY, f64::NEG_INFINITY)).range,
            (0.0, 1.0)
        );
        let flat = ColourScale::of((2.0, 2.0)).range;
        assert!(flat.0 < 2.0 && flat.1 > 2.0, "{flat:?}");
    }

    #[test]
    fn iso_lines_follow_the_level() {
        // z = x + y on a 4 x 3 grid: every segment of the level 2.5 lies on x + y = 2.5, and
        // they join into one line across the grid (one segment per cell it crosses).
        let (x, y) = ([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0]);
        let z: Vec<f64> = (0..3)
            .flat_map(|j| (0..4).map(move |i| x[i] + y[j]))
            .collect();
        let segments = iso_segments(&x, &y, &z, 2.5);
        assert_eq!(segments.len(), 4, "{segments:?}");
        for [a, b] in &segments {
            for p in [a, b] {
                assert!((p.0 + p.1 - 2.5).abs() < 1e-12, "{p:?}");
            }
        }
        // A saddle, z = x·y on [−1, 1]²: the level 0.5 leaves the two corners above it
        // (−1, −1) and (1, 1) cut off on their own, each by one segment.
        let (x, y) = ([-1.0, 1.0], [-1.0, 1.0]);
        let z = [1.0, -1.0, -1.0, 1.0];
        let segments = iso_segments(&x, &y, &z, 0.5);
        assert_eq!(segments.len(), 2);
        for [a, b] in &segments {
            let corner = ((a.0 + b.0).signum(), (a.1 + b.1).signum());
            assert!(
                corner == (1.0, 1.0) || corner == (-1.0, -1.0),
                "{a:?} {b:?}"
            );
        }
        // No line through cells with a missing value, and none where the level is not reached.
        assert!(iso_segments(&x, &y, &[1.0, f64::NAN, -1.0, 1.0], 0.5).is_empty());
        assert!(iso_segments(&x, &y, &z, 5.0).is_empty());
    }

    #[test]
    fn degenerate_data_still_plots() {
        let dir = temp_dir("degenerate");
        let x = [0.0, 1.0, 2.0];
        let c = [3.0, 3.0, 3.0];
        let one = [5.0];
        let plot = LinePlot {
            title: "",
            x_label: "x, m",
            y_label: "y, m",
            series: vec![
                Series {
                    label: "constant",
                    x: &x,
                    y: &c,
                },
                Series {
                    label: "",
                    x: &one,
                    y: &one,
                },
            ],
            points: vec![],
            style: Style::Lines,
            dashes: vec![],
        };
        plot.write(&dir.join("constant.png")).unwrap();
        plot.write(&dir.join("constant.svg")).unwrap();
        let map = HeatMap {
            title: "flat",
            x_label: "a",
            y_label: "b",
            z_label: "c",
            x: &[1.0],
            y: &[2.0, 1.0],
            z: &[f64::NAN, f64::NAN],
            level: Some(Level {
                value: 0.0,
                label: "zero",
            }),
            marks: &[],
        };
        map.write(&dir.join("flat.png")).unwrap();
    }

    #[test]
    fn tick_labels_are_short() {
        for (range, expect) in [
            ((0.0, 10.0), "2"),
            ((-0.35, 0.72), "0.2"),
            ((1.0e6, 3.0e6), "2.0e6"),
            ((0.0, 2.0e-4), "1.0e-4"),
        ] {
            let axis = Axis::new(range, 9);
            assert!(
                axis.labels.iter().any(|l| l == expect),
                "{range:?}: {:?}",
                axis.labels
            );
            assert!(
                axis.labels.iter().all(|l| l.len() <= 8),
                "{range:?}: {:?}",
                axis.labels
            );
        }
        let axis = Axis::new((-1.0, 1.0), 9);
        assert!(axis.labels.contains(&"0".to_owned()), "{:?}", axis.labels);
        // Tiny spacing next to large values: labels relative to an offset.
        let axis = Axis::new((1_000.000_01, 1_000.000_09), 9);
        assert!(
            axis.labels.iter().all(|l| l.len() <= MAX_TICK_CHARS),
            "{:?}",
            axis.labels
        );
        assert_eq!(axis.fmt.describe("x, m"), "x, m  (offset +1000)");
    }

    #[test]
    fn decimation_keeps_extremes() {
        let n = 200_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|&v| (v * 0.01).sin()).collect();
        y[123_456] = 50.0;
        y[7] = -50.0;
        let pts = decimate(&x, &y, (0.0, n as f64), 2000);
        assert!(pts.len() <= 4 * 2000 + 4);
        assert!(pts.iter().any(|p| p.1 == 50.0));
        assert!(pts.iter().any(|p| p.1 == -50.0));
        assert_eq!(pts.first(), Some(&(0.0, 0.0)));
        assert_eq!(pts.last().unwrap().0, (n - 1) as f64);
    }

    #[test]
    fn large_series_are_fast_enough() {
        let dir = temp_dir("large");
        let (t, y) = damped_sine(200_000);
        let (t2, y2) = staircase(200_000);
        let plot = LinePlot {
            title: "200 000 points per series",
            x_label: "time t, s",
            y_label: "position x, m",
            series: vec![
                Series {
                    label: "sine",
                    x: &t,
                    y: &y,
                },
                Series {
                    label: "steps",
                    x: &t2,
                    y: &y2,
                },
            ],
            points: vec![],
            style: Style::LinesAndMarkers,
            dashes: vec![],
        };
        let start = std::time::Instant::now();
        plot.write(&dir.join("large.png")).unwrap();
        plot.write(&dir.join("large.svg")).unwrap();
        assert!(start.elapsed().as_secs_f64() < 20.0);
    }

    #[test]
    fn errors_name_the_problem() {
        let dir = temp_dir("errors");
        let good = [0.0, 1.0];
        let plot = |series| LinePlot {
            title: "t",
            x_label: "x",
            y_label: "y",
            series,
            points: vec![],
            style: Style::Lines,
            dashes: vec![],
        };

        let err = plot(vec![]).write(&dir.join("a.png")).unwrap_err();
        assert!(matches!(err, PlotError::NoSeries { .. }), "{err}");

        let err = plot(vec![Series {
            label: "empty one",
            x: &[],
            y: &[],
        }])
        .write(&dir.join("a.png"))
        .unwrap_err();
        assert!(matches!(err, PlotError::EmptySeries { .. }), "{err}");
        assert!(err.to_string().contains("empty one"), "{err}");

        let bad = [0.0, f64::NAN];
        let err = plot(vec![
            Series {
                label: "fine",
                x: &good,
                y: &good,
            },
            Series {
                label: "has nan",
                x: &good,
                y: &bad,
            },
        ])
        .write(&dir.join("a.svg"))
        .unwrap_err();
        assert!(
            matches!(
                err,
                PlotError::NonFinite {
                    axis: "y",
                    index: 1,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("has nan"), "{err}");

        let err = plot(vec![Series {
            label: "short",
            x: &good,
            y: &[1.0],
        }])
        .write(&dir.join("a.svg"))
        .unwrap_err();
        assert!(
            matches!(
                err,
                PlotError::LengthMismatch {
                    x_len: 2,
                    y_len: 1,
                    ..
                }
            ),
            "{err}"
        );

        let bad_path = dir.join("plot.jpg");
        let err = plot(vec![Series {
            label: "fine",
            x: &good,
            y: &good,
        }])
        .write(&bad_path)
        .unwrap_err();
        assert!(matches!(err, PlotError::UnsupportedFormat { .. }), "{err}");
        assert!(err.to_string().contains("plot.jpg"), "{err}");
        assert!(!bad_path.exists());

        let missing = dir.join("no-such-dir").join("a.png");
        let err = plot(vec![Series {
            label: "fine",
            x: &good,
            y: &good,
        }])
        .write(&missing)
        .unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");

        let map = |z: &'static [f64], y: &'static [f64]| HeatMap {
            title: "m",
            x_label: "x",
            y_label: "y",
            z_label: "z",
            x: &[1.0, 2.0],
            y,
            z,
            level: None,
            marks: &[],
        };
        let err = map(&[1.0, 2.0, 3.0], &[1.0, 2.0])
            .write(&dir.join("m.png"))
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidGrid { .. }), "{err}");
        let err = map(&[], &[]).write(&dir.join("m.png")).unwrap_err();
        assert!(matches!(err, PlotError::InvalidGrid { .. }), "{err}");
        let err = map(&[1.0; 4], &[1.0, f64::NAN])
            .write(&dir.join("m.png"))
            .unwrap_err();
        assert!(matches!(err, PlotError::InvalidGrid { .. }), "{err}");
        let err = map(&[1.0; 6], &[1.0, 3.0, 2.0])
            .write(&dir.join("m.svg"))
            .unwrap_err();
        assert!(err.to_string().contains("strictly"), "{err}");
    }
}
