//! Drawing the panels on any plotters backend.

use super::{FAMILY, Figure, LogChart, Panel, PathChart, PlotError, TimeChart, mesh};
use chaplygin_geometry::AnySurface;
use chaplygin_geometry::Surface;
use nalgebra::Vector3;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;

/// Any plotting-library error, as text.
pub(crate) fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// The series colours (a colour-blind-friendly cycle).
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
/// The path of the contact point.
const PATH: RGBColor = RGBColor(230, 85, 13);
/// The body axes `b1, b2, b3`.
const AXES: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
const SWITCH_LINE: RGBColor = RGBColor(190, 190, 190);
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
const MESH_FRONT: RGBColor = RGBColor(150, 150, 150);
const MESH_BACK: RGBColor = RGBColor(222, 222, 222);
const PATH_BACK: RGBColor = RGBColor(245, 190, 160);
/// A reference path under the path.
const REFERENCE: RGBColor = RGBColor(31, 119, 180);
const REFERENCE_BACK: RGBColor = RGBColor(170, 200, 225);
/// Width of the legend column at the right of each panel.
const LEGEND_WIDTH: u32 = 86;

/// How a legend entry is drawn.
enum Key {
    Line(RGBColor),
    Dot(RGBColor),
    Cross,
    Mark(RGBColor),
}

/// A legend in its own column: one entry per line.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Key)],
) -> Result<(), PlotError> {
    let x = 6;
    for (i, (label, key)) in entries.iter().enumerate() {
        let y = 44 + 20 * i as i32;
        match key {
            Key::Line(c) => area
                .draw(&PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    c.stroke_width(2),
                ))
                .map_err(err)?,
            Key::Dot(c) => {
                area.draw(&Circle::new((x + 10, y), 4, c.filled()))
                    .map_err(err)?;
                area.draw(&Circle::new((x + 10, y), 4, BLACK.stroke_width(1)))
                    .map_err(err)?;
            }
            Key::Cross => area
                .draw(&Cross::new((x + 10, y), 5, BLACK.stroke_width(2)))
                .map_err(err)?,
            Key::Mark(c) => area
                .draw(&Cross::new((x + 10, y), 5, c.stroke_width(2)))
                .map_err(err)?,
        }
        area.draw(&Text::new(label.clone(), (x + 26, y - 7), (FAMILY, 13)))
            .map_err(err)?;
    }
    Ok(())
}

/// Splits a panel into the chart and its legend column.
fn split<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let (w, _) = area.dim_in_pixel();
    area.split_horizontally(w.saturating_sub(LEGEND_WIDTH))
}

/// The whole figure.
pub(crate) fn figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().div_ceil(columns).max(1);
    let areas = root.split_evenly((rows, columns));
    for (panel, area) in figure.panels.iter().zip(&areas) {
        match panel {
            Panel::Time(c) => time(area, c)?,
            Panel::Log(c) => log_chart(area, c)?,
            Panel::Path(p) => match &p.surface {
                AnySurface::Plane(plane) => path_2d(area, p, *plane.point(), *plane.unit_normal())?,
                _ => path_3d(area, p)?,
            },
        }
    }
    Ok(())
}

/// `[lo, hi]` widened a little (or around a constant value).
fn pad(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= 1e-9 * (1.0 + lo.abs() + hi.abs()) {
        let d = 0.5 * lo.abs().max(hi.abs()).max(1.0);
        (lo - d, hi + d)
    } else {
        (lo - 0.06 * span, hi + 0.06 * span)
    }
}

/// The finite range of `values`, if any.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

fn time<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &TimeChart) -> Result<(), PlotError> {
    let points = || c.series.iter().flat_map(|s| s.points.iter());
    let empty = || PlotError::Empty(format!("no finite point in `{}`", c.title));
    let (t0, t1) = range(points().map(|p| p.0)).ok_or_else(empty)?;
    let (y0, y1) = range(points().map(|p| p.1)).ok_or_else(empty)?;
    let (t0, t1) = if t1 > t0 {
        (t0, t1)
    } else {
        (t0 - 1.0, t0 + 1.0)
    };
    let (y0, y1) = pad(y0, y1);
    let (plot, key) = split(area);
    let mut chart = ChartBuilder::on(&plot)
        .caption(&c.title, (FAMILY, 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc(c.y_label.as_str())
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .max_light_lines(2)
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(err)?;
    for &t in &c.switch_times {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, y0), (t, y1)],
                SWITCH_LINE.stroke_width(1),
            )))
            .map_err(err)?;
    }
    let mut entries = Vec::new();
    for (s, &color) in c.series.iter().zip(COLORS.iter().cycle()) {
        chart
            .draw_series(LineSeries::new(
                s.points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite()),
                color.stroke_width(2),
            ))
            .map_err(err)?;
        entries.push((s.label.clone(), Key::Line(color)));
    }
    legend(&key, &entries)
}

/// Marked parameter values.
const MARK: RGBColor = RGBColor(214, 39, 40);

fn log_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &LogChart,
) -> Result<(), PlotError> {
    let floor = if c.floor.is_finite() && c.floor > 0.0 {
        c.floor
    } else {
        f64::MIN_POSITIVE
    };
    // Drawn as log10 on a linear axis, labelled at whole decades.
    let log = |y: f64| y.max(floor).log10();
    let points = || {
        c.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && !p.1.is_nan())
    };
    let empty = || PlotError::Empty(format!("no finite point in `{}`", c.title));
    let (x0, x1) =
        range(points().map(|p| p.0).chain(c.marked.iter().copied())).ok_or_else(empty)?;
    let (y0, y1) = range(points().map(|p| log(p.1))).ok_or_else(empty)?;
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = (y0.floor() - 0.2, y1.ceil().max(y0.floor() + 1.0) + 0.2);
    // Labels at whole decades only: as many as the range holds (at most 12), so that
    // plotters' step is a whole number of decades (with more, a short range got ticks
    // between decades, and `1e-1` read at -1.5 and at -1).
    let decades = (y1.floor() - y0.ceil() + 1.0).max(1.0) as usize;
    let (plot, key) = split(area);
    let mut chart = ChartBuilder::on(&plot)
        .caption(&c.title, (FAMILY, 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .max_light_lines(1)
        .y_label_formatter(&|v| decade_label(*v))
        .x_label_formatter(&tick)
        .x_labels(8)
        .y_labels(decades.clamp(1, 12))
        .draw()
        .map_err(err)?;
    for &x in &c.marked {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x, y0), (x, y1)],
                MARK.mix(0.5).stroke_width(1),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Cross::new(
                (x, y0 + 0.1),
                6,
                MARK.stroke_width(2),
            )))
            .map_err(err)?;
    }
    let mut entries = Vec::new();
    for (s, &color) in c.series.iter().zip(COLORS.iter().cycle()) {
        let finite = || {
            s.points
                .iter()
                .filter(|p| p.0.is_finite() && !p.1.is_nan())
                .map(|p| (p.0, log(p.1)))
        };
        chart
            .draw_series(LineSeries::new(finite(), color.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_series(finite().map(|p| Circle::new(p, 2, color.filled())))
            .map_err(err)?;
        entries.push((s.label.clone(), Key::Line(color)));
    }
    if !c.marked.is_empty() {
        entries.push((c.marked_label.clone(), Key::Mark(MARK)));
    }
    legend(&key, &entries)
}

/// The label of a log axis's tick at `log10` value `v`: `1e<v>` at a whole decade,
/// nothing between decades.
fn decade_label(v: f64) -> String {
    let r = v.round();
    if (v - r).abs() <= 1e-9 {
        format!("1e{}", r + 0.0)
    } else {
        String::new()
    }
}

/// The legend of a path panel.
fn path_legend(p: &PathChart) -> Vec<(String, Key)> {
    let mut entries = vec![
        ("path".to_owned(), Key::Line(PATH)),
        ("start".to_owned(), Key::Dot(BLACK)),
        (p.goal_label.clone(), Key::Cross),
    ];
    if !p.reference.is_empty() {
        entries.insert(1, ("reference".to_owned(), Key::Line(REFERENCE)));
    }
    if !p.switches.is_empty() {
        entries.push(("switch".to_owned(), Key::Dot(WHITE)));
    }
    if !p.body_axes.is_empty() {
        for (name, &color) in ["b₁", "b₂", "b₃"].iter().zip(&AXES) {
            entries.push(((*name).to_owned(), Key::Line(color)));
        }
    }
    entries
}

/// A linear axis's label as plotters writes it, but a tick that rounds to zero
/// (`-1e-17` on an axis through the origin) written `0.0`, not `-0.0`.
fn tick(v: &f64) -> String {
    let label = RangedCoordf64::format(v);
    match label.strip_prefix('-') {
        Some(digits) if digits.chars().all(|c| c == '0' || c == '.') => digits.to_owned(),
        _ => label,
    }
}

fn sub(a: &[f64; 3], b: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2]) - b
}

/// A path on a plane, in the plane's coordinates (`x1, x2` for a horizontal plane).
fn path_2d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PathChart,
    origin: Vector3<f64>,
    normal: Vector3<f64>,
) -> Result<(), PlotError> {
    let horizontal = normal.z.abs() > 1.0 - 1e-12;
    let (ea, eb, names, origin) = if horizontal {
        (Vector3::x(), Vector3::y(), ("x₁", "x₂"), Vector3::zeros())
    } else {
        // Any orthonormal basis of the plane, from its point.
        let ea = normal.cross(&Vector3::z()).normalize();
        (ea, normal.cross(&ea), ("s₁", "s₂"), origin)
    };
    let flat = |q: &[f64; 3]| {
        let d = sub(q, &origin);
        (d.dot(&ea), d.dot(&eb))
    };
    let path: Vec<(f64, f64)> = p.path.iter().map(flat).collect();
    let reference: Vec<(f64, f64)> = p.reference.iter().map(flat).collect();
    let all = || {
        path.iter()
            .chain(&reference)
            .copied()
            .chain([flat(&p.start), flat(&p.goal)])
    };
    let empty = || PlotError::Empty(format!("no finite point in `{}`", p.title));
    let (a0, a1) = range(all().map(|q| q.0)).ok_or_else(empty)?;
    let (b0, b1) = range(all().map(|q| q.1)).ok_or_else(empty)?;
    let (a0, a1) = pad(a0, a1);
    let (b0, b1) = pad(b0, b1);
    let (plot, key) = split(area);
    // Equal scales: widen the range that is short for its side of the plot area.
    let (w, h) = plot.dim_in_pixel();
    let (pw, ph) = (
        f64::from(w.saturating_sub(64 + 20).max(1)),
        f64::from(h.saturating_sub(40 + 20 + 30).max(1)),
    );
    let scale = ((a1 - a0) / pw).max((b1 - b0) / ph);
    let (ac, bc) = (0.5 * (a0 + a1), 0.5 * (b0 + b1));
    let (a0, a1) = (ac - 0.5 * scale * pw, ac + 0.5 * scale * pw);
    let (b0, b1) = (bc - 0.5 * scale * ph, bc + 0.5 * scale * ph);
    let mut chart = ChartBuilder::on(&plot)
        .caption(&p.title, (FAMILY, 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(a0..a1, b0..b1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(names.0)
        .y_desc(names.1)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .max_light_lines(2)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(
            reference.iter().copied(),
            REFERENCE.stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(path.iter().copied(), PATH.stroke_width(2)))
        .map_err(err)?;
    let length = 0.07 * (a1 - a0).max(b1 - b0);
    for frame in &p.body_axes {
        let at = flat(&frame.at);
        for (b, color) in frame.axes.iter().zip(&AXES) {
            let b = Vector3::new(b[0], b[1], b[2]);
            let tip = (at.0 + length * b.dot(&ea), at.1 + length * b.dot(&eb));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![at, tip],
                    color.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    markers_2d(&mut chart, p, &flat)?;
    legend(&key, &path_legend(p))
}

fn markers_2d<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    p: &PathChart,
    flat: &dyn Fn(&[f64; 3]) -> (f64, f64),
) -> Result<(), PlotError> {
    for s in &p.switches {
        let q = flat(s);
        chart
            .draw_series([
                Circle::new(q, 4, WHITE.filled()),
                Circle::new(q, 4, BLACK.stroke_width(1)),
            ])
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            flat(&p.start),
            6,
            BLACK.filled(),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Cross::new(
            flat(&p.goal),
            7,
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    Ok(())
}

/// The unit normal of `surface` at `q`.
fn normal(surface: &AnySurface, q: &[f64; 3]) -> Vector3<f64> {
    let x = Vector3::new(q[0], q[1], q[2]);
    surface.normal(&x)
}

/// Splits a polyline into runs drawn alike: `front(a, b)` tells for the segment `a..b`.
fn runs(
    points: &[[f64; 3]],
    front: &dyn Fn(&[f64; 3], &[f64; 3]) -> bool,
) -> Vec<(bool, Vec<[f64; 3]>)> {
    let mut out: Vec<(bool, Vec<[f64; 3]>)> = Vec::new();
    for segment in points.windows(2) {
        let &[a, b] = segment else { continue };
        let f = front(&a, &b);
        match out.last_mut() {
            Some((g, run)) if *g == f => run.push(b),
            _ => out.push((f, vec![a, b])),
        }
    }
    out
}

/// Where the axis names go: for each axis a point of the box and a pixel offset from
/// it; and the box's front corner (the vertex lowest on the screen).
struct AxisNames {
    anchors: [([f64; 3], (i32, i32)); 3],
    corner: [f64; 3],
}

/// A point in plotters' coordinates `(x1, x3, x2)`.
type Point3 = (f64, f64, f64);

/// Offset of an axis name from its edge, in pixels (past the tick labels).
const NAME_OFFSET: f64 = 44.0;

/// The axis names' places: `x1`, `x2` beside the middle of the box's lowest edge along
/// them on the screen (where plotters puts their tick labels), `x3` beside the leftmost
/// vertical edge, each pushed away from the box's centre.
fn axis_names<C: CoordTranslate<From = (f64, f64, f64)>>(
    spec: &C,
    to: &dyn Fn(&[f64; 3]) -> Point3,
    lo: [f64; 3],
    hi: [f64; 3],
) -> AxisNames {
    let screen = |q: &[f64; 3]| {
        let (x, y) = spec.translate(&to(q));
        (f64::from(x), f64::from(y))
    };
    let mid = |a: usize| 0.5 * (lo.get(a).unwrap_or(&0.0) + hi.get(a).unwrap_or(&0.0));
    let centre = screen(&[mid(0), mid(1), mid(2)]);
    let pick = |q: [bool; 3]| {
        let mut out = [0.0; 3];
        for (((o, up), l), h) in out.iter_mut().zip(q).zip(lo).zip(hi) {
            *o = if up { h } else { l };
        }
        out
    };
    let vertices: Vec<[f64; 3]> = (0..8u8)
        .map(|k| pick([k & 1 != 0, k & 2 != 0, k & 4 != 0]))
        .collect();
    let corner = vertices
        .iter()
        .copied()
        .max_by(|a, b| screen(a).1.total_cmp(&screen(b).1))
        .unwrap_or(lo);
    let anchor = |axis: usize| {
        // The four edges along `axis`, by their midpoints.
        let edges = (0..4u8).map(|k| {
            let (u, v) = (k & 1 != 0, k & 2 != 0);
            let mut m = pick(match axis {
                0 => [false, u, v],
                1 => [u, false, v],
                _ => [u, v, false],
            });
            if let Some(c) = m.get_mut(axis) {
                *c = mid(axis);
            }
            m
        });
        let at = if axis == 2 {
            edges.min_by(|a, b| screen(a).0.total_cmp(&screen(b).0))
        } else {
            edges.max_by(|a, b| screen(a).1.total_cmp(&screen(b).1))
        }
        .unwrap_or(lo);
        let (x, y) = screen(&at);
        let (dx, dy) = (x - centre.0, y - centre.1);
        let norm = dx.hypot(dy).max(1.0);
        let offset = (
            (NAME_OFFSET * dx / norm).round() as i32,
            (NAME_OFFSET * dy / norm).round() as i32,
        );
        (at, offset)
    };
    AxisNames {
        anchors: [anchor(0), anchor(1), anchor(2)],
        corner,
    }
}

/// A path on a curved surface, in 3D over the surface's wire-frame (`x3` up). Parts of
/// the wire-frame and of the path on the far side are drawn faint.
fn path_3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &PathChart,
) -> Result<(), PlotError> {
    if p.path.is_empty() {
        return Err(PlotError::Empty(format!("no point in `{}`", p.title)));
    }
    let bounds = mesh::bounds(&p.surface, &p.path);
    let surface = mesh::isosurface(&p.surface, &bounds, mesh::CELLS);
    let wire = mesh::wireframe(&p.surface, &surface, &bounds);
    let (c, half) = mesh::cube(&wire, &p.path);
    let (plot, key) = split(area);
    // plotters' (x, y, z) is (x1, x3, x2): its y axis is the vertical one.
    let mut chart = ChartBuilder::on(&plot)
        .caption(&p.title, (FAMILY, 17))
        .margin(10)
        .build_cartesian_3d(
            (c[0] - half)..(c[0] + half),
            (c[2] - half)..(c[2] + half),
            (c[1] - half)..(c[1] + half),
        )
        .map_err(err)?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.65;
        pb.pitch = 0.4;
        pb.scale = 0.84;
        pb.into_matrix()
    });
    let to = |q: &[f64; 3]| (q[0], q[2], q[1]);
    let (lo, hi) = (
        [c[0] - half, c[1] - half, c[2] - half],
        [c[0] + half, c[1] + half, c[2] + half],
    );
    let names = axis_names(chart.as_coord_spec(), &to, lo, hi);
    // The tick labels of x1 and x2 meet at the box's front corner: x2's is left out there.
    let corner_x2 = names.corner[1];
    let number = |v: &f64| {
        let r = (v * 1000.0).round() / 1000.0;
        if r == 0.0 {
            "0".to_owned()
        } else {
            r.to_string()
        }
    };
    let x2_number = |v: &f64| {
        if (v - corner_x2).abs() < 0.1 * half {
            String::new()
        } else {
            number(v)
        }
    };
    chart
        .configure_axes()
        .light_grid_style(GRID_LIGHT)
        .bold_grid_style(GRID_BOLD)
        .axis_panel_style(RGBColor(252, 252, 252))
        .max_light_lines(1)
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .x_formatter(&number)
        .y_formatter(&number)
        .z_formatter(&x2_number)
        .label_style((FAMILY, 11))
        .tick_size(4)
        .draw()
        .map_err(err)?;
    // Facing the viewer: a step along the outward normal comes nearer the screen.
    let step = 0.1 * half;
    let facing = {
        let spec = chart.as_coord_spec();
        move |q: &[f64; 3], n: &Vector3<f64>| {
            let (x, y, z) = to(q);
            let near =
                spec.projected_depth(&(x + step * n.x), &(y + step * n.z), &(z + step * n.y));
            near < spec.projected_depth(&x, &y, &z)
        }
    };
    let classify = |line: &[[f64; 3]]| {
        runs(line, &|a, b| {
            let m = [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2]),
            ];
            facing(&m, &normal(&p.surface, &m))
        })
    };
    let mesh_runs: Vec<(bool, Vec<[f64; 3]>)> = wire.iter().flat_map(|l| classify(l)).collect();
    let path_runs = classify(&p.path);
    let reference_runs = classify(&p.reference);
    // Far side first, then the near side over it.
    for front in [false, true] {
        let (mesh_color, path_color) = if front {
            (MESH_FRONT, PATH)
        } else {
            (MESH_BACK, PATH_BACK)
        };
        for (_, run) in mesh_runs.iter().filter(|r| r.0 == front) {
            chart
                .draw_series(LineSeries::new(
                    run.iter().map(to),
                    mesh_color.stroke_width(1),
                ))
                .map_err(err)?;
        }
        let reference_color = if front { REFERENCE } else { REFERENCE_BACK };
        for (_, run) in reference_runs.iter().filter(|r| r.0 == front) {
            chart
                .draw_series(LineSeries::new(
                    run.iter().map(to),
                    reference_color.stroke_width(1),
                ))
                .map_err(err)?;
        }
        for (_, run) in path_runs.iter().filter(|r| r.0 == front) {
            chart
                .draw_series(LineSeries::new(
                    run.iter().map(to),
                    path_color.stroke_width(2),
                ))
                .map_err(err)?;
        }
    }
    let length = 0.18 * half;
    for frame in &p.body_axes {
        for (b, color) in frame.axes.iter().zip(&AXES) {
            let tip = [
                frame.at[0] + length * b[0],
                frame.at[1] + length * b[1],
                frame.at[2] + length * b[2],
            ];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![to(&frame.at), to(&tip)],
                    color.stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    for s in &p.switches {
        chart
            .draw_series([
                Circle::new(to(s), 4, WHITE.filled()),
                Circle::new(to(s), 4, BLACK.stroke_width(1)),
            ])
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            to(&p.start),
            6,
            BLACK.filled(),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Cross::new(
            to(&p.goal),
            7,
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    // Axis names beside the middle of the edges that carry the tick labels, pushed out
    // past the labels.
    for (name, (at, (dx, dy))) in ["x₁", "x₂", "x₃"].into_iter().zip(names.anchors) {
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(to(&at)) + Text::new(name, (dx - 6, dy - 8), (FAMILY, 14)),
            ))
            .map_err(err)?;
    }
    legend(&key, &path_legend(p))
}

#[cfg(test)]
mod tests {
    use super::{decade_label, tick};
    use crate::{Figure, LogChart, Panel, Series, render_svg};

    #[test]
    fn a_log_axis_labels_each_decade_once() {
        assert_eq!(decade_label(-1.0), "1e-1");
        assert_eq!(decade_label(-0.0), "1e0");
        assert_eq!(decade_label(-1.5), "");
        // Narrow ranges (a sweep whose margins stay within a decade or two) and wide ones.
        for (lo, hi) in [
            (0.09, 0.15),
            (0.5, 0.9),
            (0.02, 0.5),
            (1e-17, 0.3),
            (1e-300, 1.0),
        ] {
            let chart = LogChart {
                title: "t".to_owned(),
                x_label: "x".to_owned(),
                y_label: "y".to_owned(),
                series: vec![Series {
                    label: "min".to_owned(),
                    points: vec![(0.0, lo), (1.0, hi)],
                }],
                floor: 1e-300,
                marked: Vec::new(),
                marked_label: String::new(),
            };
            let figure = Figure {
                panels: vec![Panel::Log(chart)],
                columns: 1,
                panel_size: (600, 400),
            };
            let svg = render_svg(&figure).unwrap_or_default();
            let labels: Vec<&str> = svg
                .split('>')
                .filter_map(|t| t.split('<').next().map(str::trim))
                .filter(|t| t.starts_with("1e"))
                .collect();
            assert!(!labels.is_empty(), "{lo}..{hi}: no decade labelled");
            assert!(labels.len() <= 12, "{lo}..{hi}: {labels:?}");
            let mut unique = labels.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(unique.len(), labels.len(), "{lo}..{hi}: {labels:?}");
            // Every decade the data spans is on the axis when there are few.
            if hi / lo < 1e3 {
                assert!(
                    labels.contains(&"1e-1") || labels.contains(&"1e0"),
                    "{labels:?}"
                );
            }
        }
    }

    #[test]
    fn a_tick_that_rounds_to_zero_has_no_sign() {
        assert_eq!(tick(&-1e-17), "0.0");
        assert_eq!(tick(&0.0), "0.0");
        assert_eq!(tick(&-0.5), "-0.5");
        assert_eq!(tick(&-2.0), "-2.0");
        assert_eq!(tick(&1.25), "1.25");
    }
}
