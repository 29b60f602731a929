//! # chaplygin-plot
//!
//! Plots of a run: time series (position, direction vectors, controls) and the path of
//! the contact point, in the plane or on a wire-frame of the surface, drawn with
//! [`plotters`] into SVG or PNG.
//!
//! Two layers:
//! - the data of a figure ([`Figure`] of [`Panel`]s: a [`TimeChart`] of [`Series`], or a
//!   [`PathChart`] with markers and body axes), rendered by [`render_svg`] and
//!   [`render_png`];
//! - [`RunPlot`], which builds those panels from a trajectory (the samples of a
//!   `simulate` run or of an integrated plan) and its piecewise-constant controls, so
//!   that `chaplygin simulate --plot`, `chaplygin plan --plot` and `cargo xtask
//!   reproduce` draw the same figures.
//!
//! [`write_run`] writes a run in the [`Format`] its file name asks for: the overview
//! figure as SVG or PNG, or the interactive view, one self-contained HTML page (three.js
//! and the data embedded: nothing is fetched when it is opened) with the surface mesh,
//! the path and its markers, the frame carried along the path, rotatable, with a time
//! slider.
//!
//! Every surface is drawn from a triangle mesh of `{phi = 0}` extracted from `phi` alone
//! (marching tetrahedra over a box around the surface and the path), so a surface given
//! by a formula is drawn like a built-in one: the figures draw its sections by planes as
//! a wire-frame, the view draws the mesh itself.
//!
//! Text is measured and rasterised with the DejaVu Sans font compiled into the crate
//! (no system font is looked up), so the output depends only on the data: the same run
//! gives byte-identical files.

mod draw;
mod html;
mod mesh;
mod run;
mod sweep;
mod track;

pub use run::{RunPlot, Samples};
pub use sweep::{check_sweep_path, sweep_figure, write_sweep};
pub use track::TrackPlot;

use chaplygin_geometry::AnySurface;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// DejaVu Sans (Bitstream Vera license, `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font family every text uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The compiled-in font could not be read (never seen: it is a fixed file).
    #[error("the plot font could not be loaded")]
    Font,
    /// There is nothing to draw (no panel, or a panel without data).
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// The plotting library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// The file name does not say which format to write.
    #[error("cannot tell the format of {path:?}: the name must end in .svg, .png or .html{hint}")]
    Format {
        /// The path.
        path: String,
        /// More for a path of `-`.
        hint: &'static str,
    },
    /// A size that is not `WIDTHxHEIGHT` in range.
    #[error("bad size {text:?}: {reason}")]
    Size {
        /// The text given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// The file could not be written.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

/// One named curve of a time chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend text (e.g. `x₁`).
    pub label: String,
    /// The points `(t, value)`, in order.
    pub points: Vec<(f64, f64)>,
}

/// Quantities against time.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeChart {
    /// The caption.
    pub title: String,
    /// The vertical axis's description.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Switching times, drawn as thin vertical lines.
    pub switch_times: Vec<f64>,
}

/// The body axes `b1, b2, b3` (the columns of the attitude `R`) at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyAxes {
    /// Where (the contact point).
    pub at: [f64; 3],
    /// `b1, b2, b3`.
    pub axes: [[f64; 3]; 3],
}

/// The path of the contact point: on a plane in the plane's coordinates, on any other
/// surface in 3D over a wire-frame of the surface.
#[derive(Debug, Clone, PartialEq)]
pub struct PathChart {
    /// The caption.
    pub title: String,
    /// The surface the path lies on.
    pub surface: AnySurface,
    /// The contact point, in order.
    pub path: Vec<[f64; 3]>,
    /// A second path drawn under it, thinner (a tracked reference); empty for none.
    pub reference: Vec<[f64; 3]>,
    /// The start.
    pub start: [f64; 3],
    /// The goal (a plan), or the end point (a simulation).
    pub goal: [f64; 3],
    /// The label of `goal` (`goal` or `end`).
    pub goal_label: String,
    /// The contact point at each switching time.
    pub switches: Vec<[f64; 3]>,
    /// Body axes to draw (the rolling sphere at the switching points).
    pub body_axes: Vec<BodyAxes>,
}

/// Positive quantities against a parameter, on a logarithmic vertical axis, with some
/// parameter values marked (an audit's margins against a swept parameter, the
/// rank-deficient values marked).
#[derive(Debug, Clone, PartialEq)]
pub struct LogChart {
    /// The caption.
    pub title: String,
    /// The horizontal axis's description (the parameter).
    pub x_label: String,
    /// The vertical axis's description.
    pub y_label: String,
    /// The curves; a value at or below `floor` is drawn at `floor`.
    pub series: Vec<Series>,
    /// The smallest value drawn (the bottom of the axis when a value reaches it).
    pub floor: f64,
    /// Parameter values drawn as red vertical lines with a cross at the bottom.
    pub marked: Vec<f64>,
    /// The legend text of the marks.
    pub marked_label: String,
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Panel {
    /// Quantities against time.
    Time(TimeChart),
    /// The path of the contact point.
    Path(PathChart),
    /// Positive quantities against a parameter, log scale.
    Log(LogChart),
}

impl Panel {
    /// The number of curves drawn with a legend entry (a time chart's series; for a
    /// path: the path, start, goal, switching points and the three body axes if any).
    pub fn series_count(&self) -> usize {
        match self {
            Self::Time(c) => c.series.len(),
            Self::Log(c) => c.series.len() + usize::from(!c.marked.is_empty()),
            Self::Path(p) => {
                3 + usize::from(!p.reference.is_empty())
                    + usize::from(!p.switches.is_empty())
                    + 3 * usize::from(!p.body_axes.is_empty())
            }
        }
    }
}

/// Panels laid out on a grid, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The panels.
    pub panels: Vec<Panel>,
    /// Panels per row (at least 1).
    pub columns: usize,
    /// The size of one panel in pixels.
    pub panel_size: (u32, u32),
}

impl Figure {
    /// A figure of one column.
    pub fn column(panels: Vec<Panel>, panel_size: (u32, u32)) -> Self {
        Self {
            panels,
            columns: 1,
            panel_size,
        }
    }

    /// Sets the panel size so that the whole figure is about `size` (the panels split it
    /// evenly).
    pub fn fit(&mut self, size: Size) {
        let columns = self.columns.max(1) as u32;
        let rows = self.panels.len().div_ceil(self.columns.max(1)).max(1) as u32;
        self.panel_size = (size.width / columns, size.height / rows);
    }

    /// The size of the whole figure in pixels.
    pub fn size(&self) -> (u32, u32) {
        let columns = self.columns.max(1);
        let rows = self.panels.len().div_ceil(columns).max(1);
        (
            self.panel_size.0.saturating_mul(columns as u32),
            self.panel_size.1.saturating_mul(rows as u32),
        )
    }
}

/// Registers the compiled-in font once.
fn font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

fn check(figure: &Figure) -> Result<(), PlotError> {
    if figure.panels.is_empty() {
        return Err(PlotError::Empty("the figure has no panel".into()));
    }
    let (w, h) = figure.size();
    if w == 0 || h == 0 {
        return Err(PlotError::Empty("the figure has zero size".into()));
    }
    Ok(())
}

/// The figure as SVG text.
pub fn render_svg(figure: &Figure) -> Result<String, PlotError> {
    font()?;
    check(figure)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        draw::figure(&root, figure)?;
        root.present().map_err(draw::err)?;
    }
    Ok(text)
}

/// The figure as a PNG file (8-bit RGB).
pub fn render_png(figure: &Figure) -> Result<Vec<u8>, PlotError> {
    font()?;
    check(figure)?;
    let (w, h) = figure.size();
    let mut pixels = vec![0u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
        draw::figure(&root, figure)?;
        root.present().map_err(draw::err)?;
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::High);
        let mut writer = encoder
            .write_header()
            .map_err(|e| PlotError::Png(e.to_string()))?;
        writer
            .write_image_data(&pixels)
            .map_err(|e| PlotError::Png(e.to_string()))?;
        writer.finish().map_err(|e| PlotError::Png(e.to_string()))?;
    }
    Ok(out)
}

/// The format of an output file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// A figure as SVG (`.svg`).
    Svg,
    /// A figure as PNG (`.png`).
    Png,
    /// The interactive view (`.html`, `.htm`).
    Html,
}

impl Format {
    /// The format a file name asks for by its extension (any case).
    ///
    /// # Errors
    /// [`PlotError::Format`] for any other name, `-` included: a figure is always
    /// written to a file (standard output carries the command's response).
    pub fn of(path: &Path) -> Result<Self, PlotError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("svg") => Ok(Self::Svg),
            Some("png") => Ok(Self::Png),
            Some("html" | "htm") => Ok(Self::Html),
            _ => Err(PlotError::Format {
                path: path.display().to_string(),
                hint: if path == Path::new("-") {
                    " (a plot is written to a file, never to standard output)"
                } else {
                    ""
                },
            }),
        }
    }
}

/// A size in pixels, `WIDTHxHEIGHT` (each in `MIN..=MAX`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl Size {
    /// The smallest side accepted.
    pub const MIN: u32 = 200;
    /// The largest side accepted.
    pub const MAX: u32 = 8192;
}

impl std::str::FromStr for Size {
    type Err = PlotError;

    fn from_str(text: &str) -> Result<Self, PlotError> {
        let bad = |reason: String| PlotError::Size {
            text: text.to_owned(),
            reason,
        };
        let (w, h) = text
            .split_once(['x', 'X'])
            .ok_or_else(|| bad("expected WIDTHxHEIGHT in pixels, e.g. 1280x960".into()))?;
        let side = |s: &str, name: &str| -> Result<u32, PlotError> {
            let v: u32 = s
                .trim()
                .parse()
                .map_err(|_| bad(format!("the {name} {s:?} is not a whole number")))?;
            if (Self::MIN..=Self::MAX).contains(&v) {
                Ok(v)
            } else {
                Err(bad(format!(
                    "the {name} {v} is outside {}..={}",
                    Self::MIN,
                    Self::MAX
                )))
            }
        };
        Ok(Self {
            width: side(w, "width")?,
            height: side(h, "height")?,
        })
    }
}

/// The 3D view's size when none is asked for.
pub const VIEW_SIZE: Size = Size {
    width: 960,
    height: 720,
};

/// What the interactive view shows: the path of the contact point with its times, the
/// frame carried along it, and the markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The caption.
    pub title: String,
    /// The surface the path lies on.
    pub surface: AnySurface,
    /// The time of each point of `path`.
    pub times: Vec<f64>,
    /// The contact point, in order.
    pub path: Vec<[f64; 3]>,
    /// At each point of `path`, three unit vectors drawn from it.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// The names of the three vectors (`b₁, b₂, b₃`: the ball's body axes; `γ, σ, n`).
    pub frame_labels: [String; 3],
    /// The start.
    pub start: [f64; 3],
    /// The goal (a plan), or the end point (a simulation).
    pub goal: [f64; 3],
    /// The label of `goal` (`goal` or `end`).
    pub goal_label: String,
    /// The contact point at each switching time.
    pub switches: Vec<[f64; 3]>,
}

/// The interactive view of `scene` as an HTML page, the 3D view `size` pixels.
pub fn render_html(scene: &Scene, size: Size) -> Result<String, PlotError> {
    html::page(scene, (size.width, size.height))
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    std::fs::write(path, bytes).map_err(|e| PlotError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Writes the figure to `path`, as [`Format::of`] the name asks (the figure is not an
/// interactive view: `.html` is refused too).
pub fn write(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let bytes = match Format::of(path)? {
        Format::Png => render_png(figure)?,
        Format::Svg => render_svg(figure)?.into_bytes(),
        Format::Html => {
            return Err(PlotError::Format {
                path: path.display().to_string(),
                hint: " (a figure of panels has no interactive view)",
            });
        }
    };
    write_bytes(path, &bytes)
}

/// Writes a run to `path` in the format its name asks for: the overview figure
/// ([`RunPlot::overview`]) as SVG or PNG, its size `size` (the whole figure), or the
/// interactive view ([`RunPlot::scene`]) as HTML, `size` the 3D view (default
/// [`VIEW_SIZE`]).
pub fn write_run(run: &RunPlot<'_>, path: &Path, size: Option<Size>) -> Result<(), PlotError> {
    let bytes = match Format::of(path)? {
        Format::Html => render_html(&run.scene(), size.unwrap_or(VIEW_SIZE))?.into_bytes(),
        format => {
            let mut figure = run.overview();
            if let Some(size) = size {
                figure.fit(size);
            }
            if format == Format::Png {
                render_png(&figure)?
            } else {
                render_svg(&figure)?.into_bytes()
            }
        }
    };
    write_bytes(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(series: usize) -> Figure {
        let series = (0..series)
            .map(|k| Series {
                label: format!("s{k}"),
                points: (0..50)
                    .map(|i| (f64::from(i) * 0.1, (f64::from(i) * 0.1 + k as f64).sin()))
                    .collect(),
            })
            .collect();
        Figure::column(
            vec![Panel::Time(TimeChart {
                title: "test".into(),
                y_label: "y".into(),
                series,
                switch_times: vec![1.0, 2.0],
            })],
            (400, 300),
        )
    }

    /// Every series is drawn twice 2 px wide: its curve and its legend key.
    #[test]
    fn each_series_is_one_curve_and_one_legend_key() -> Result<(), PlotError> {
        for n in [1, 3, 6] {
            let svg = render_svg(&chart(n))?;
            assert!(svg.starts_with("<svg width=\"400\" height=\"300\""));
            let wide = svg
                .split("<polyline")
                .skip(1)
                .filter(|p| {
                    p.split('>')
                        .next()
                        .is_some_and(|a| a.contains("stroke-width=\"2\""))
                })
                .count();
            assert_eq!(wide, 2 * n);
            for k in 0..n {
                assert!(svg.contains(&format!("s{k}\n")));
            }
        }
        Ok(())
    }

    #[test]
    fn png_has_the_signature_and_is_deterministic() -> Result<(), PlotError> {
        let a = render_png(&chart(2))?;
        assert_eq!(&a[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(a, render_png(&chart(2))?);
        Ok(())
    }

    #[test]
    fn nothing_to_draw_is_an_error() {
        let empty = Figure::column(Vec::new(), (400, 300));
        assert!(matches!(render_svg(&empty), Err(PlotError::Empty(_))));
        let no_points = Figure::column(
            vec![Panel::Time(TimeChart {
                title: "t".into(),
                y_label: "y".into(),
                series: vec![Series {
                    label: "a".into(),
                    points: vec![(0.0, f64::NAN)],
                }],
                switch_times: Vec::new(),
            })],
            (400, 300),
        );
        assert!(matches!(render_svg(&no_points), Err(PlotError::Empty(_))));
        assert!(matches!(render_png(&no_points), Err(PlotError::Empty(_))));
    }
}
