//! Figures 4–11 of the paper (and a Monte Carlo summary) with plotters, as PNG and SVG.
//!
//! Text is rendered with DejaVu Sans embedded in the binary (`assets/fonts/DejaVuSans.ttf`, from Debian's
//! `fonts-dejavu-core`, Bitstream Vera licence in `assets/fonts/DejaVu-LICENSE.txt`) through plotters'
//! `ab_glyph` backend, so no system font is needed. The PNG is drawn at twice the SVG's size with every
//! font size and line width scaled alike. Each controller keeps its colour in every figure.
//!
//! Every drawing function returns the series it drew and their point counts; `figures.json` lists them
//! so a test can check each figure's data without reading pixels.

use anyhow::{anyhow, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Serialize;
use std::path::Path;
use std::sync::Once;
use vrp_guidance::math::ssa;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::Sample;
use vrp_study::runner::RunResult;
use vrp_study::study::{ControllerSpec, CurrentKind, Group, Role, Study};

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The bytes are a valid TrueType font shipped with the crate; a failure would be a build defect.
            plotters::style::register_font("sans-serif", style, FONT)
                .map_err(|_| ())
                .expect("embedded DejaVuSans.ttf is a valid font");
        }
    });
}

/// One drawn series.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SeriesRecord {
    /// Legend label.
    pub label: String,
    /// Number of points.
    pub points: usize,
    /// Colour, `#rrggbb`.
    pub colour: String,
    /// How it is drawn: `line`, `dashed`, `scatter` or `marker`.
    pub style: String,
    /// Marker radius (SVG px), 0 for a plain line.
    pub marker_radius: f64,
    /// Where its points were drawn, in SVG pixels (the PNG is [`PNG_SCALE`] times larger): every point
    /// of a series of at most [`PIXELS_KEPT`] points, else every k-th point (k the smallest that keeps
    /// at most that many) and the last. Points outside the axes' ranges are kept as drawn (clipped).
    pub pixels: Vec<[f64; 2]>,
    /// Bounding box of all its drawn points `[x0, y0, x1, y1]` (SVG px), marker radius included.
    pub pixel_bbox: Option<[f64; 4]>,
}

/// One panel of a figure.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PanelRecord {
    /// Panel title / y quantity.
    pub title: String,
    /// Its series.
    pub series: Vec<SeriesRecord>,
    /// The plotting area (inside the axes) `[x0, y0, x1, y1]` in SVG px.
    pub plot_area: [f64; 4],
    /// The x axis' range in data units.
    pub x_range: [f64; 2],
    /// The y axis' range in data units.
    pub y_range: [f64; 2],
}

/// One figure, written as `<name>.png` and `<name>.svg`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FigureRecord {
    /// File stem.
    pub name: String,
    /// Title drawn at the top of the figure.
    pub title: String,
    /// Caption.
    pub caption: String,
    /// SVG size (px); the PNG is [`PNG_SCALE`] times larger.
    pub size: [u32; 2],
    /// The legend's box `[x0, y0, x1, y1]` (SVG px): a strip below the title, outside every panel.
    pub legend: Option<[f64; 4]>,
    /// The panels.
    pub panels: Vec<PanelRecord>,
}

/// The PNG is the SVG rasterised at this scale.
pub const PNG_SCALE: f32 = 2.0;
/// At most this many drawn points of a series are listed in [`SeriesRecord::pixels`].
pub const PIXELS_KEPT: usize = 400;

/// A plotting error as one readable line (plotters' Debug form is a nested dump).
fn perr<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting: {}", crate::config::one_line(&e.to_string()))
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// A line to draw.
struct Line {
    label: String,
    colour: RGBColor,
    pts: Vec<(f64, f64)>,
    dashed: bool,
    /// Short dashes (a dotted look), for a derived signal beside a dashed one.
    dotted: bool,
    markers: bool,
    /// Draw the markers only (a scatter), no connecting line.
    scatter: bool,
    /// Line width (SVG px).
    width: f64,
    /// Break the line where consecutive values jump by more than this (wrapped angles), so a wrap at
    /// ±180° is not drawn as a vertical stroke.
    wrap_jump: Option<f64>,
}

/// Split `pts` into runs without jumps larger than `jump` in y.
fn segments(pts: &[(f64, f64)], jump: Option<f64>) -> Vec<&[(f64, f64)]> {
    let Some(j) = jump else {
        return vec![pts];
    };
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..pts.len() {
        if (pts[k].1 - pts[k - 1].1).abs() > j {
            out.push(&pts[start..k]);
            start = k;
        }
    }
    out.push(&pts[start..]);
    out
}

/// Split `pts` further at sharp turns (more than 90° in screen space, `(kx, ky)` pixels per unit), sharing
/// the turning vertex. SVG joins thick polylines with miters, so a near-reversal (a spike in r_e, say)
/// would otherwise be drawn as a long needle far outside the data.
fn split_sharp(pts: &[(f64, f64)], kx: f64, ky: f64) -> Vec<&[(f64, f64)]> {
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..pts.len().saturating_sub(1) {
        let a = (
            (pts[k].0 - pts[k - 1].0) * kx,
            (pts[k].1 - pts[k - 1].1) * ky,
        );
        let b = (
            (pts[k + 1].0 - pts[k].0) * kx,
            (pts[k + 1].1 - pts[k].1) * ky,
        );
        if a.0 * b.0 + a.1 * b.1 < 0.0 {
            out.push(&pts[start..=k]);
            start = k;
        }
    }
    out.push(&pts[start..]);
    out
}

/// Tick labels without trailing zeros ("20" not "20.0", "0.05" not "0.05000000000000001").
fn tick(v: &f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// One panel's contents.
struct Panel {
    title: String,
    x_desc: String,
    y_desc: String,
    lines: Vec<Line>,
    /// Keep one metre the same length on both axes (trajectories).
    equal_aspect: bool,
    /// Extra point markers (start positions): (label, x, y, colour).
    marks: Vec<(String, f64, f64, RGBColor)>,
    /// Lines drawn after the marks and the other lines, on top (the reference path).
    on_top: Vec<Line>,
}

/// A figure: a title, one legend for all panels (outside every panel), panels on a grid.
struct Plot {
    name: String,
    title: String,
    caption: String,
    rows: usize,
    cols: usize,
    /// SVG size (px); the PNG is `PNG_SCALE` times larger.
    size: (u32, u32),
    panels: Vec<Panel>,
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * hi.abs().max(1.0) {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - frac * span, hi + frac * span)
}

fn extent<'a>(
    lines: impl Iterator<Item = &'a Line>,
    marks: &[(String, f64, f64, RGBColor)],
) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let pts: Vec<(f64, f64)> = lines
        .flat_map(|l| l.pts.iter().copied())
        .chain(marks.iter().map(|m| (m.1, m.2)))
        .collect();
    for (a, b) in pts {
        x = (x.0.min(a), x.1.max(a));
        y = (y.0.min(b), y.1.max(b));
    }
    (x, y)
}

/// The SVG is drawn in a coordinate system `S` times finer than its nominal size (its `viewBox`), so
/// points are placed to 1/S px: plotters rounds backend coordinates to whole units, which drawn at the
/// nominal size makes a circle visibly stepped.
const S: f64 = 4.0;

/// A nominal length (px) in drawing units.
fn k(v: f64) -> i32 {
    (v * S).round() as i32
}

fn font(pt: f64) -> FontDesc<'static> {
    ("sans-serif", pt * S).into_font()
}

/// How a legend entry's sample is drawn.
#[derive(Clone, Copy, PartialEq)]
enum Sample_ {
    Line {
        dashed: bool,
        dotted: bool,
        markers: bool,
    },
    Scatter,
    Triangle,
}

/// Keep at most `PIXELS_KEPT` of `px` (every k-th and the last).
fn thin(px: &[[f64; 2]]) -> Vec<[f64; 2]> {
    if px.len() <= PIXELS_KEPT {
        return px.to_vec();
    }
    let k = px.len().div_ceil(PIXELS_KEPT - 1);
    let mut v: Vec<[f64; 2]> = px.iter().step_by(k).copied().collect();
    if let Some(last) = px.last() {
        if v.last() != Some(last) {
            v.push(*last);
        }
    }
    v
}

fn bbox(px: &[[f64; 2]], r: f64) -> Option<[f64; 4]> {
    let mut b: Option<[f64; 4]> = None;
    for p in px {
        let e = b.get_or_insert([p[0], p[1], p[0], p[1]]);
        e[0] = e[0].min(p[0]);
        e[1] = e[1].min(p[1]);
        e[2] = e[2].max(p[0]);
        e[3] = e[3].max(p[1]);
    }
    b.map(|e| [e[0] - r, e[1] - r, e[2] + r, e[3] + r])
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<PanelRecord> {
    let ((x0, x1), (y0, y1)) = extent(p.lines.iter().chain(p.on_top.iter()), &p.marks);
    let (mut xr, mut yr) = if p.equal_aspect {
        (padded(x0, x1, 0.05), padded(y0, y1, 0.05))
    } else if p.lines.iter().any(|l| l.markers || l.scatter) {
        // Markers at the ends of the x range would be cut in half: pad x too.
        (padded(x0, x1, 0.04), padded(y0, y1, 0.08))
    } else {
        ((x0, x1), padded(y0, y1, 0.06))
    };
    if p.equal_aspect {
        // Make both spans match the plotting area's aspect ratio (label areas are equal on both axes).
        let (w, h) = area.dim_in_pixel();
        let (lab_w, lab_h) = (70.0 * S, 55.0 * S);
        let (pw, ph) = (
            (w as f64 - lab_w).max(1.0),
            (h as f64 - lab_h - 30.0 * S).max(1.0),
        );
        let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
        let scale = (sx / pw).max(sy / ph);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
        yr = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
    }
    if xr.1 <= xr.0 {
        xr = padded(xr.0, xr.1, 0.05);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, font(15.0))
        .margin(k(8.0))
        .x_label_area_size(k(40.0))
        .y_label_area_size(k(62.0))
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(perr)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style(font(12.0))
        .axis_desc_style(font(13.0))
        .light_line_style(RGBColor(244, 244, 244))
        .bold_line_style(RGBColor(205, 205, 205))
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(perr)?;
    let (px_range, py_range) = chart.plotting_area().get_pixel_range();
    let mut rec = PanelRecord {
        title: p.title.clone(),
        series: Vec::new(),
        plot_area: [
            px_range.start as f64 / S,
            py_range.start as f64 / S,
            px_range.end as f64 / S,
            py_range.end as f64 / S,
        ],
        x_range: [xr.0, xr.1],
        y_range: [yr.0, yr.1],
    };
    let to_px = |chart: &ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
                 pts: &[(f64, f64)]| {
        pts.iter()
            .map(|pt| {
                let (a, b) = chart.backend_coord(pt);
                [a as f64 / S, b as f64 / S]
            })
            .collect::<Vec<_>>()
    };
    let (w, h) = area.dim_in_pixel();
    let (kx, ky) = (w as f64 / (xr.1 - xr.0), h as f64 / (yr.1 - yr.0));
    let mut series = Vec::new();
    let draw_line = |chart: &mut ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
                     l: &Line,
                     series: &mut Vec<SeriesRecord>|
     -> Result<()> {
        let style = l.colour.stroke_width(k(l.width).max(1) as u32);
        let r = if l.scatter {
            4.0
        } else if l.markers {
            3.5
        } else {
            0.0
        };
        if !l.scatter {
            let pieces: Vec<&[(f64, f64)]> = segments(&l.pts, l.wrap_jump)
                .into_iter()
                .flat_map(|seg| split_sharp(seg, kx, ky))
                .collect();
            for seg in pieces {
                if l.dashed || l.dotted {
                    let (on, off) = if l.dotted { (2.5, 3.0) } else { (7.0, 5.0) };
                    chart
                        .draw_series(DashedLineSeries::new(
                            seg.iter().copied(),
                            k(on),
                            k(off),
                            style,
                        ))
                        .map_err(perr)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(seg.iter().copied(), style))
                        .map_err(perr)?;
                }
            }
        }
        if l.scatter || l.markers {
            let c = l.colour;
            chart
                .draw_series(
                    l.pts
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), k(r), c.filled())),
                )
                .map_err(perr)?;
        }
        let px = to_px(chart, &l.pts);
        series.push(SeriesRecord {
            label: l.label.clone(),
            points: l.pts.len(),
            colour: hex(l.colour),
            style: if l.scatter {
                "scatter"
            } else if l.markers {
                "marker"
            } else if l.dashed {
                "dashed"
            } else if l.dotted {
                "dotted"
            } else {
                "line"
            }
            .into(),
            marker_radius: r,
            pixel_bbox: bbox(&px, r),
            pixels: thin(&px),
        });
        Ok(())
    };
    for l in &p.lines {
        draw_line(&mut chart, l, &mut series)?;
    }
    for (label, x, y, c) in &p.marks {
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (*x, *y),
                k(6.0),
                c.filled(),
            )))
            .map_err(perr)?;
        let px = to_px(&chart, &[(*x, *y)]);
        series.push(SeriesRecord {
            label: label.clone(),
            points: 1,
            colour: hex(*c),
            style: "marker".into(),
            marker_radius: 6.0,
            pixel_bbox: bbox(&px, 6.0),
            pixels: px,
        });
    }
    for l in &p.on_top {
        draw_line(&mut chart, l, &mut series)?;
    }
    // figures.json lists series in the order the legend does: the panel's lines, marks, then on-top lines.
    rec.series = series;
    Ok(rec)
}

/// The figure's legend: every distinct label of every panel, in order of appearance.
fn legend_entries(plot: &Plot) -> Vec<(String, RGBColor, Sample_)> {
    let mut out: Vec<(String, RGBColor, Sample_)> = Vec::new();
    let mut push = |label: &str, c: RGBColor, s: Sample_| {
        if !out.iter().any(|e| e.0 == label) {
            out.push((label.to_string(), c, s));
        }
    };
    for p in &plot.panels {
        for l in p.lines.iter().chain(p.on_top.iter()) {
            let s = if l.scatter {
                Sample_::Scatter
            } else {
                Sample_::Line {
                    dashed: l.dashed,
                    dotted: l.dotted,
                    markers: l.markers,
                }
            };
            push(&l.label, l.colour, s);
        }
        for (label, _, _, c) in &p.marks {
            push(label, *c, Sample_::Triangle);
        }
    }
    out
}

const TITLE_H: f64 = 30.0;
const LEGEND_ROW_H: f64 = 20.0;
const LEGEND_SAMPLE_W: f64 = 30.0;

/// Lay the legend out in rows across `width`: (entry index, x, row) and the row count.
fn legend_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, Sample_)],
    width: i32,
) -> Result<(Vec<(i32, i32)>, i32)> {
    let mut pos = Vec::new();
    let (mut x, mut row) = (k(10.0), 0);
    for (label, _, _) in entries {
        let (tw, _) = root
            .estimate_text_size(label, &font(12.5).into_text_style(root))
            .map_err(perr)?;
        let w = k(LEGEND_SAMPLE_W + 6.0 + 20.0) + tw as i32;
        if x + w > width - k(10.0) && x > k(10.0) {
            row += 1;
            x = k(10.0);
        }
        pos.push((x, row));
        x += w;
    }
    Ok((pos, row + 1))
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &Plot) -> Result<FigureRecord> {
    root.fill(&WHITE).map_err(perr)?;
    let (w, _) = root.dim_in_pixel();
    root.draw(&Text::new(
        plot.title.as_str(),
        (w as i32 / 2, k(TITLE_H / 2.0 + 2.0)),
        font(17.0)
            .style(FontStyle::Bold)
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(perr)?;
    let entries = legend_entries(plot);
    let (pos, rows) = legend_layout(&root, &entries, w as i32)?;
    let legend_h = if entries.is_empty() {
        0
    } else {
        rows * k(LEGEND_ROW_H) + k(8.0)
    };
    let top = k(TITLE_H);
    let mut legend = None;
    if !entries.is_empty() {
        let right = pos
            .iter()
            .zip(entries.iter())
            .map(|((x, _), (label, _, _))| {
                let tw = root
                    .estimate_text_size(label, &font(12.5).into_text_style(&root))
                    .map(|s| s.0 as i32)
                    .unwrap_or(0);
                x + k(LEGEND_SAMPLE_W + 6.0) + tw
            })
            .max()
            .unwrap_or(0);
        let bx = [
            k(4.0),
            top,
            (right + k(8.0)).min(w as i32 - k(4.0)),
            top + legend_h,
        ];
        root.draw(&Rectangle::new(
            [(bx[0], bx[1]), (bx[2], bx[3])],
            RGBColor(150, 150, 150).stroke_width(k(1.0) as u32),
        ))
        .map_err(perr)?;
        legend = Some([
            bx[0] as f64 / S,
            bx[1] as f64 / S,
            bx[2] as f64 / S,
            bx[3] as f64 / S,
        ]);
        for ((x, row), (label, c, kind)) in pos.iter().zip(entries.iter()) {
            let y = top + k(4.0) + row * k(LEGEND_ROW_H) + k(LEGEND_ROW_H / 2.0);
            let (x0, x1, xm) = (*x, x + k(LEGEND_SAMPLE_W), x + k(LEGEND_SAMPLE_W / 2.0));
            let style = c.stroke_width(k(2.0) as u32);
            match kind {
                Sample_::Line {
                    dashed,
                    dotted,
                    markers,
                } => {
                    if *dotted {
                        let mut a = x0;
                        while a < x1 {
                            let b = (a + k(2.5)).min(x1);
                            root.draw(&PathElement::new(vec![(a, y), (b, y)], style))
                                .map_err(perr)?;
                            a += k(5.5);
                        }
                    } else if *dashed {
                        for (a, b) in [
                            (x0, x0 + k(8.0)),
                            (x0 + k(11.0), x0 + k(19.0)),
                            (x0 + k(22.0), x1),
                        ] {
                            root.draw(&PathElement::new(vec![(a, y), (b, y)], style))
                                .map_err(perr)?;
                        }
                    } else {
                        root.draw(&PathElement::new(vec![(x0, y), (x1, y)], style))
                            .map_err(perr)?;
                    }
                    if *markers {
                        root.draw(&Circle::new((xm, y), k(3.0), c.filled()))
                            .map_err(perr)?;
                    }
                }
                Sample_::Scatter => {
                    root.draw(&Circle::new((xm, y), k(4.0), c.filled()))
                        .map_err(perr)?;
                }
                Sample_::Triangle => {
                    root.draw(&TriangleMarker::new((xm, y), k(6.0), c.filled()))
                        .map_err(perr)?;
                }
            }
            root.draw(&Text::new(
                label.as_str(),
                (x1 + k(6.0), y),
                font(12.5)
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(perr)?;
        }
    }
    let (_, body) = root.split_vertically(top + legend_h + k(4.0));
    let areas = body.split_evenly((plot.rows, plot.cols));
    let mut panels = Vec::new();
    for (p, a) in plot.panels.iter().zip(areas.iter()) {
        panels.push(draw_panel(a, p)?);
    }
    root.present().map_err(perr)?;
    Ok(FigureRecord {
        name: plot.name.clone(),
        title: plot.title.clone(),
        caption: plot.caption.clone(),
        size: [plot.size.0, plot.size.1],
        legend,
        panels,
    })
}

/// The font database for rasterising: the embedded DejaVu Sans, standing in for every generic family.
fn fontdb() -> &'static std::sync::Arc<resvg::usvg::fontdb::Database> {
    static DB: std::sync::OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> =
        std::sync::OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        let family = db
            .faces()
            .next()
            .and_then(|f| f.families.first().map(|x| x.0.clone()))
            .unwrap_or_else(|| "DejaVu Sans".into());
        db.set_sans_serif_family(family.clone());
        db.set_serif_family(family.clone());
        db.set_monospace_family(family);
        std::sync::Arc::new(db)
    })
}

/// Rasterise an SVG document (anti-aliased) at `scale` into PNG bytes.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>> {
    let opt = resvg::usvg::Options {
        fontdb: fontdb().clone(),
        font_family: "DejaVu Sans".into(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| anyhow!("SVG: {e}"))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or_else(|| anyhow!("SVG: empty size"))?;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| anyhow!("PNG: cannot allocate {}x{}", size.width(), size.height()))?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| anyhow!("PNG: {e}"))
}

fn write_plot(plot: &Plot, dir: &Path) -> Result<FigureRecord> {
    register_font();
    let (w, h) = plot.size;
    let mut svg = String::new();
    let big = ((w as f64 * S) as u32, (h as f64 * S) as u32);
    let rec = render(
        SVGBackend::with_string(&mut svg, big).into_drawing_area(),
        plot,
    )?;
    // Nominal size outside, the fine drawing units inside (the viewBox).
    let head = format!("<svg width=\"{}\" height=\"{}\" ", big.0, big.1);
    let svg = svg.replacen(&head, &format!("<svg width=\"{w}\" height=\"{h}\" "), 1);
    let png = svg_to_png(&svg, PNG_SCALE)?;
    let (ps, pp) = (
        dir.join(format!("{}.svg", plot.name)),
        dir.join(format!("{}.png", plot.name)),
    );
    // Through outdir's writer: a failed write names the file (and the test hook can fill the disk).
    crate::outdir::write_new_file(&ps, svg.as_bytes())?;
    crate::outdir::write_new_file(&pp, &png)?;
    Ok(rec)
}

/// One scenario run: its controller, its scenario (with the controller's settings), its samples.
struct ScenarioRun<'a> {
    c: &'a ControllerSpec,
    scn: &'a Scenario,
    s: &'a [Sample],
}

/// Drawing order: the paper's exact LNMPC first (beneath everything; it is drawn wider, see
/// [`line`]), then the controllers in their order.
fn drawn_first(c: &ControllerSpec) -> bool {
    c.role != Role::LnmpcPaper
}

/// The scenario runs of one current type, in drawing order ([`drawn_first`]), else controller order.
fn scenario_runs<'a>(
    study: &'a Study,
    results: &'a [RunResult],
    kind: CurrentKind,
) -> Vec<ScenarioRun<'a>> {
    let mut runs: Vec<ScenarioRun<'a>> = results
        .iter()
        .filter_map(|r| {
            let j = &study.jobs[r.job];
            (j.group == Group::Scenario && j.current == kind)
                .then(|| {
                    r.samples.as_deref().map(|s| ScenarioRun {
                        c: &study.controllers[j.controller],
                        scn: &j.scenario,
                        s,
                    })
                })
                .flatten()
        })
        .collect();
    runs.sort_by_key(|r| drawn_first(r.c));
    runs
}

fn line(c: &ControllerSpec, pts: Vec<(f64, f64)>) -> Line {
    Line {
        label: c.label.clone(),
        colour: rgb(c.colour),
        pts,
        dashed: false,
        dotted: false,
        markers: false,
        scatter: false,
        // The paper's exact LNMPC is drawn before ours and wider, so where the two coincide (most
        // of every trajectory) it shows as a light halo around ours instead of vanishing under it.
        width: if c.role == Role::LnmpcPaper { 3.0 } else { 2.0 },
        wrap_jump: None,
    }
}

fn panel(title: &str, x: &str, y: &str, lines: Vec<Line>) -> Panel {
    Panel {
        title: title.into(),
        x_desc: x.into(),
        y_desc: y.into(),
        lines,
        equal_aspect: false,
        marks: Vec::new(),
        on_top: Vec::new(),
    }
}

/// Number of points used to draw the reference path.
pub const PATH_POINTS: usize = 721;

fn trajectory_plot(
    study: &Study,
    runs: &[ScenarioRun<'_>],
    kind: CurrentKind,
    fig: u32,
) -> Result<Plot> {
    let scn = Scenario::preset(kind.preset()).map_err(|e| anyhow!("{e}"))?;
    let (path, zeta0) = scn.path.build().map_err(|e| anyhow!("{e}"))?;
    // One lap of a closed path, else the span of ζ the runs covered.
    let (lo, hi) = match path.period() {
        Some(p) => (zeta0, zeta0 + p),
        None => {
            let z = runs.iter().flat_map(|r| r.s.iter().map(|x| x.zeta));
            z.fold((zeta0, zeta0), |(a, b), v| (a.min(v), b.max(v)))
        }
    };
    let path_pts: Vec<(f64, f64)> = (0..PATH_POINTS)
        .map(|i| {
            let z = lo + (hi - lo) * i as f64 / (PATH_POINTS - 1) as f64;
            let p = path.eval(z).p;
            (p[1], p[0]) // East on the horizontal axis, North up.
        })
        .collect();
    let lines = runs
        .iter()
        .map(|r| line(r.c, r.s.iter().map(|x| (x.eta[1], x.eta[0])).collect()))
        .collect();
    let mut p = panel(
        &format!("pivot-point trajectories ({} s)", study.settings.duration),
        "East y (m)",
        "North x (m)",
        lines,
    );
    p.equal_aspect = true;
    p.marks.push((
        "start".into(),
        scn.initial.y,
        scn.initial.x,
        RGBColor(90, 90, 90),
    ));
    // The reference path goes on top, thin and black, so it still reads as a circle where the
    // trajectories run over it.
    p.on_top.push(Line {
        label: "reference path".into(),
        colour: RGBColor(0, 0, 0),
        pts: path_pts,
        dashed: true,
        dotted: false,
        markers: false,
        scatter: false,
        width: 1.0,
        wrap_jump: None,
    });
    Ok(Plot {
        name: format!("fig{fig:02}_trajectories_{}", kind.key()),
        title: format!("Fig. {fig}: trajectories under {}", kind.words()),
        caption: format!(
            "Fig. {fig}: vehicle trajectories under {} (V_c = 0.3 m/s) with the reference circle",
            kind.words()
        ),
        rows: 1,
        cols: 1,
        size: (760, 760),
        panels: vec![p],
    })
}

/// What a controller's sideslip estimate can follow: its estimator's forgetting rate ρ_β (1/s).
fn estimator_bandwidth(scn: &Scenario) -> Option<f64> {
    if scn.guidance.law == "ao-los" {
        Some(scn.guidance.ao_los.observer.rho_theta)
    } else if scn.observer.kind == "aekf" {
        Some(scn.observer.aekf.rho_beta)
    } else {
        None
    }
}

/// β passed through the first-order low-pass `β̇_f = ρ (β − β_f)` (exact for a signal held between
/// samples), started at `start` (the estimate's first value): the signal the observer's β̂ tracks in
/// steady state, since its gain S_β forgets at the rate ρ_β (paper Eq. 25e). The observer estimates
/// θ = tan β; filtering β itself differs from filtering tan β by little for |β| < 30° and stays
/// defined where a transient passes |β| = 90° (u ≈ 0).
pub fn low_pass_beta(samples: &[(f64, f64)], rho: f64, start: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(samples.len());
    let mut f = start;
    let mut prev_t = samples.first().map(|s| s.0).unwrap_or(0.0);
    for &(t, b) in samples {
        let a = 1.0 - (-rho * (t - prev_t)).exp();
        f += a * ssa(b - f);
        prev_t = t;
        out.push((t, f));
    }
    out
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

fn sideslip_plot(runs: &[ScenarioRun<'_>], kind: CurrentKind, fig: u32) -> Plot {
    let est = |x: &Sample| x.beta_hat.or(x.guidance.beta_estimate);
    let title = format!("Fig. {fig}: sideslip under {}", kind.words());
    // The paper's exact LNMPC runs the same AEKF as ours (its β̂ differs only by the slightly different
    // path): its lines would double every LNMPC line here, so this figure shows ours only.
    let with_estimate: Vec<&ScenarioRun<'_>> = runs
        .iter()
        .filter(|r| r.c.role != Role::LnmpcPaper)
        .filter(|r| r.s.iter().any(|x| est(x).is_some()))
        .collect();
    if with_estimate.is_empty() {
        let lines = runs
            .iter()
            .map(|r| {
                let mut l = line(
                    r.c,
                    r.s.iter()
                        .map(|x| (x.t, x.beta_true.to_degrees()))
                        .collect(),
                );
                l.label = format!("{} β", r.c.label);
                l.wrap_jump = Some(180.0);
                l
            })
            .collect();
        return Plot {
            name: format!("fig{fig:02}_sideslip_{}", kind.key()),
            title: format!("{title} (no controller estimates β)"),
            caption: format!(
                "Fig. {fig}: the true crab angle β = atan2(v, u), {} (no controller of this study estimates β)",
                kind.words()
            ),
            rows: 1,
            cols: 1,
            size: (900, 460),
            panels: vec![panel("true crab angle β", "t (s)", "β (deg)", lines)],
        };
    }
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    let mut notes = Vec::new();
    for r in &with_estimate {
        let hat: Vec<(f64, f64)> =
            r.s.iter()
                .filter_map(|x| est(x).map(|b| (x.t, b)))
                .collect();
        let truth: Vec<(f64, f64)> =
            r.s.iter()
                .filter(|x| est(x).is_some())
                .map(|x| (x.t, x.beta_true))
                .collect();
        let deg = |v: &[(f64, f64)]| v.iter().map(|p| (p.0, p.1.to_degrees())).collect();
        let mut l = line(r.c, deg(&hat));
        l.label = format!("{} β̂", r.c.label);
        l.wrap_jump = Some(180.0);
        a.push(l);
        let mut t = line(r.c, deg(&truth));
        t.label = format!("{} true β", r.c.label);
        t.dashed = true;
        t.width = 1.5;
        t.wrap_jump = Some(180.0);
        a.push(t);
        if let Some(rho) = estimator_bandwidth(r.scn) {
            let lp = low_pass_beta(&truth, rho, hat[0].1);
            let mut h = line(r.c, deg(&hat));
            h.label = format!("{} β̂", r.c.label);
            h.wrap_jump = Some(180.0);
            b.push(h);
            let mut f = line(r.c, deg(&lp));
            f.label = format!("{} β low-passed at ρ_β", r.c.label);
            f.dotted = true;
            f.width = 1.5;
            f.wrap_jump = Some(180.0);
            b.push(f);
            let diff: Vec<(f64, f64)> = hat
                .iter()
                .zip(lp.iter())
                .map(|(h, f)| (h.0, ssa(h.1 - f.1).to_degrees()))
                .collect();
            let raw: Vec<(f64, f64)> = hat
                .iter()
                .zip(truth.iter())
                .map(|(h, f)| (h.0, ssa(h.1 - f.1)))
                .collect();
            let after = |v: &[(f64, f64)]| rms(v.iter().filter(|p| p.0 >= 100.0).map(|p| p.1));
            notes.push(format!(
                "{}: ρ_β = {} 1/s (time constant {:.0} s), RMS after t = 100 s of β̂ − β {:.2}° and of β̂ − low-passed β {:.2}°",
                r.c.label,
                rho,
                1.0 / rho,
                after(&raw).to_degrees(),
                after(&diff.iter().map(|p| (p.0, p.1.to_radians())).collect::<Vec<_>>()).to_degrees()
            ));
            let mut d = line(r.c, diff);
            d.label = format!("{} β̂ − β low-passed", r.c.label);
            c.push(d);
        }
    }
    let mut panels = vec![panel(
        "(a) estimate β̂ and true crab angle β = atan2(v, u)",
        "t (s)",
        "β (deg)",
        a,
    )];
    let n = if b.is_empty() {
        1
    } else {
        panels.push(panel(
            "(b) β̂ and β low-passed at the estimator's rate ρ_β (what β̂ can follow)",
            "t (s)",
            "β (deg)",
            b,
        ));
        panels.push(panel("(c) β̂ − β low-passed at ρ_β", "t (s)", "Δβ (deg)", c));
        3
    };
    Plot {
        name: format!("fig{fig:02}_sideslip_{}", kind.key()),
        title,
        caption: format!(
            "Fig. {fig}: sideslip under {}: (a) estimated β̂ (solid) and the true crab angle β = atan2(v, u) (dashed); \
             (b) β̂ against (dotted) β passed through a first-order low-pass at the estimator's forgetting rate ρ_β \
             (in steady state β̂ tracks that signal, not β: faster changes of β are beyond the observer's bandwidth); \
             (c) their difference (the paper's exact LNMPC, with the same AEKF, is left out). {}",
            kind.words(),
            notes.join("; ")
        ),
        rows: n,
        cols: 1,
        size: (900, if n == 1 { 460 } else { 1000 }),
        panels,
    }
}

fn errors_plot(runs: &[ScenarioRun<'_>], kind: CurrentKind, fig: u32) -> Plot {
    type F = fn(&Sample) -> f64;
    let quantities: [(&str, &str, F); 5] = [
        ("(a) longitudinal error x_e", "x_e (m)", |x| x.errors.x_e),
        ("(b) lateral error y_e", "y_e (m)", |x| x.errors.y_e),
        ("(c) heading error ψ_e", "ψ_e (deg)", |x| {
            x.errors.psi_e.to_degrees()
        }),
        ("(d) surge-speed error u_e = u − u_r", "u_e (m/s)", |x| {
            x.nu[0] - x.command.u_ref
        }),
        ("(e) yaw-rate error r_e = r − r_r", "r_e (deg/s)", |x| {
            (x.nu[2] - x.command.r_ref).to_degrees()
        }),
    ];
    let panels = quantities
        .iter()
        .enumerate()
        .map(|(i, (title, y, f))| {
            let lines = runs
                .iter()
                .map(|r| {
                    let mut l = line(r.c, r.s.iter().map(|x| (x.t, f(x))).collect());
                    if i == 2 {
                        l.wrap_jump = Some(180.0); // ψ_e is wrapped to [−180°, 180°)
                    }
                    l
                })
                .collect();
            panel(title, "t (s)", y, lines)
        })
        .collect();
    Plot {
        name: format!("fig{fig:02}_errors_{}", kind.key()),
        title: format!("Fig. {fig}: tracking errors under {}", kind.words()),
        caption: format!(
            "Fig. {fig}: tracking errors under {}: (a) x_e, (b) y_e, (c) ψ_e, (d) u_e, (e) r_e",
            kind.words()
        ),
        rows: 5,
        cols: 1,
        size: (900, 1280),
        panels,
    }
}

fn robustness_plot(study: &Study, results: &[RunResult], kind: CurrentKind, fig: u32) -> Plot {
    let mut compared: Vec<usize> = (0..study.controllers.len())
        .filter(|&i| study.controllers[i].role.in_sweeps())
        .collect();
    compared.sort_by_key(|&i| drawn_first(&study.controllers[i]));
    type F = fn(&vrp_guidance::metrics::RunMetrics) -> f64;
    let idx: [(&str, &str, F, F); 3] = [
        ("IAE", "s", |m| m.iae_x, |m| m.iae_y),
        ("ISE", "s", |m| m.ise_x, |m| m.ise_y),
        ("ITAE", "s²", |m| m.itae_x, |m| m.itae_y),
    ];
    let by_job = |j: usize| results.iter().find(|r| r.job == j).map(|r| &r.metrics);
    let mut panels = Vec::new();
    for (name, unit, fx, fy) in idx {
        for (axis, f) in [("x_e", fx), ("y_e", fy)] {
            let lines = compared
                .iter()
                .map(|&ci| {
                    let c = &study.controllers[ci];
                    let pts = study
                        .sweep_jobs(kind, ci)
                        .iter()
                        .filter_map(|j| by_job(j.index).map(|m| (j.vc, f(m))))
                        .collect();
                    let mut l = line(c, pts);
                    l.markers = true;
                    l
                })
                .collect();
            panels.push(panel(
                &format!(
                    "{name} of {axis}/{}",
                    if axis == "x_e" { "x_e,max" } else { "y_e,max" }
                ),
                "current speed V_c (m/s)",
                &format!("{name} ({unit})"),
                lines,
            ));
        }
    }
    Plot {
        name: format!("fig{fig:02}_robustness_{}", kind.key()),
        title: format!("Fig. {fig}: robustness to the current speed, {}", kind.words()),
        caption: format!(
            "Fig. {fig}: robustness under {}: IAE, ISE, ITAE of x_e and y_e (normalised by 5 m) vs current speed",
            kind.words()
        ),
        rows: 3,
        cols: 2,
        size: (1000, 1010),
        panels,
    }
}

fn monte_carlo_plot(study: &Study, results: &[RunResult]) -> Plot {
    let compared: Vec<usize> = (0..study.controllers.len())
        .filter(|&i| study.controllers[i].role.in_monte_carlo())
        .collect();
    let mut panels = Vec::new();
    for kind in CurrentKind::ALL {
        let lines = compared
            .iter()
            .map(|&ci| {
                let c = &study.controllers[ci];
                let mut pts: Vec<(f64, f64)> = results
                    .iter()
                    .filter(|r| {
                        let j = &study.jobs[r.job];
                        j.group == Group::MonteCarlo && j.current == kind && j.controller == ci
                    })
                    .map(|r| {
                        let j = &study.jobs[r.job];
                        (j.mass_perturbation * 100.0, r.metrics.iae())
                    })
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut l = line(c, pts);
                l.scatter = true;
                l
            })
            .collect();
        panels.push(panel(
            &format!("{} (V_c = 0.3 m/s)", kind.words()),
            "plant inertia perturbation δ_m (%)",
            "IAE of x_e + y_e (s)",
            lines,
        ));
    }
    Plot {
        name: "fig12_monte_carlo".into(),
        title: "Fig. 12: model-uncertainty Monte Carlo, constant and time-varying current".into(),
        caption: format!(
            "Fig. 12: Monte Carlo: IAE (x_e + y_e) per draw against the plant inertia perturbation, upper panel constant current, lower panel time-varying current ({} draws, inertia and damping ±{:.0} % / ±{:.0} %, seed {})",
            study.settings.mc_count,
            study.settings.mc_mass_spread * 100.0,
            study.settings.mc_damping_spread * 100.0,
            study.settings.seed
        ),
        rows: 2,
        cols: 1,
        size: (900, 860),
        panels,
    }
}

/// Draw every figure into `dir`; return what was drawn.
pub fn draw_all(study: &Study, results: &[RunResult], dir: &Path) -> Result<Vec<FigureRecord>> {
    let mut plots = Vec::new();
    for (kind, base) in [(CurrentKind::Constant, 4), (CurrentKind::Varying, 7)] {
        let runs = scenario_runs(study, results, kind);
        plots.push(trajectory_plot(study, &runs, kind, base)?);
        plots.push(sideslip_plot(&runs, kind, base + 1));
        plots.push(errors_plot(&runs, kind, base + 2));
    }
    plots.push(robustness_plot(study, results, CurrentKind::Constant, 10));
    plots.push(robustness_plot(study, results, CurrentKind::Varying, 11));
    if study.settings.mc_count > 0 {
        plots.push(monte_carlo_plot(study, results));
    }
    // Figures are independent: draw them in parallel on the caller's pool.
    use rayon::prelude::*;
    plots.par_iter().map(|p| write_plot(p, dir)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The low-pass against its analytic step response 1 − e^(−ρt), and its fixed point.
    #[test]
    fn low_pass_is_the_first_order_step_response() {
        let s: Vec<(f64, f64)> = (0..=400).map(|k| (k as f64 * 0.1, 0.2)).collect();
        let y = low_pass_beta(&s, 0.05, 0.0);
        for &(t, v) in &y {
            let exact = 0.2 * (1.0 - (-0.05 * t).exp());
            assert!((v - exact).abs() < 1e-12, "t {t}: {v} vs {exact}");
        }
        let z = low_pass_beta(&s, 0.05, 0.2);
        assert!(z.iter().all(|p| (p.1 - 0.2).abs() < 1e-15));
    }
}
