//! Pictures of a run, as PNG (plotters, with the DejaVu Sans font shipped by the `dejavu`
//! crate, so no system font is needed):
//!
//! - `map_top.png`: the attention map seen from above, each point coloured by its attention on
//!   the viridis ramp (the ramp of attention_map.ply and viz.mcap too: [`viridis`]), hottest
//!   points drawn last; the mixture's components as 2σ ellipses with their names;
//! - `map_view.png`: the map from a viewpoint (by default the mean head pose), in perspective;
//! - `timeline.png`: the tracked target against time (and the truth, when labels are given),
//!   with the posterior of each name beneath;
//! - `dwell.png`: the dwell per target, as bars.

use std::path::{Path, PathBuf};

use attn_core::GaussianMixture;
use attn_core::eval::Label;
use attn_core::tracker::TargetSummary;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::{Error, Result};
use crate::write::TrackTable;

/// The colour ramp of every attention picture and file: viridis, `t` in 0–1 (0 for no
/// attention, 1 for the most attended point).
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let c: RGBColor = ViridisRGB.get_color(t);
    [c.0, c.1, c.2]
}

/// Where a perspective picture looks from: a position and a line of sight (world frame).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Viewpoint {
    /// The eye, metres.
    pub position: [f64; 3],
    /// The direction looked in (need not be unit).
    pub forward: [f64; 3],
}

/// What the pictures show.
#[derive(Debug, Clone, Copy)]
pub struct Pictures<'a> {
    /// The scene's points.
    pub points: &'a [[f32; 3]],
    /// Their attention (same order).
    pub attention: &'a [f32],
    /// The mixture, if one was fitted.
    pub model: Option<&'a GaussianMixture>,
    /// The per-frame track.
    pub track: &'a TrackTable,
    /// Per target: dwell, visits.
    pub targets: &'a [TargetSummary],
    /// Seconds attending none of the targets.
    pub none_s: f64,
    /// The viewpoint of `map_view.png` (none: that picture is not drawn).
    pub view: Option<Viewpoint>,
    /// Ground truth for the timeline.
    pub labels: Option<&'a [Label]>,
}

/// Pixels of the map pictures.
const MAP_SIZE: (u32, u32) = (1000, 800);
/// At most this many points are drawn (the hottest first, then an even sample of the rest).
const MAX_POINTS: usize = 400_000;

/// Draws every picture into `dir`; returns the files written.
///
/// # Errors
/// [`Error::Write`].
pub fn render(dir: &Path, p: &Pictures<'_>) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    register_font();
    let mut written = Vec::new();
    let path = dir.join("map_top.png");
    draw(&path, MAP_SIZE, |root| map_top(root, p))?;
    written.push(path);
    if let Some(view) = p.view {
        let path = dir.join("map_view.png");
        draw(&path, MAP_SIZE, |root| map_view(root, p, view))?;
        written.push(path);
    }
    let path = dir.join("timeline.png");
    draw(&path, (1400, 300 + 40 * p.track.names.len() as u32), |root| timeline(root, p))?;
    written.push(path);
    let path = dir.join("dwell.png");
    draw(&path, (900, 120 + 40 * (p.targets.len() as u32 + 1)), |root| dwell(root, p))?;
    written.push(path);
    Ok(written)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

fn draw(path: &Path, size: (u32, u32), f: impl FnOnce(&Area<'_>) -> DrawResult) -> Result<()> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    let result = root.fill(&WHITE).map_err(Into::into).and_then(|()| f(&root)).and_then(|()| Ok(root.present()?));
    result.map_err(|e| Error::write(path, std::io::Error::other(e.to_string())))
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the only font used; a failure leaves text undrawn, never a picture unwritten
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The points to draw, coldest first (so the hottest are drawn on top), at most
/// [`MAX_POINTS`]; with the colour scale's maximum.
fn drawn_points(p: &Pictures<'_>) -> (Vec<usize>, f32) {
    let max = p.attention.iter().copied().filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    let mut order: Vec<usize> = (0..p.points.len()).filter(|&i| p.points[i].iter().all(|c| c.is_finite())).collect();
    order.sort_by(|&a, &b| p.attention[a].total_cmp(&p.attention[b]));
    if order.len() > MAX_POINTS {
        // keep the hottest half of the budget, and an even sample of the rest
        let hot = order.split_off(order.len() - MAX_POINTS / 2);
        let step = order.len().div_ceil(MAX_POINTS / 2);
        order = order.into_iter().step_by(step).chain(hot).collect();
    }
    (order, max)
}

/// The range of `values` padded by 5 %.
fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(0.05);
    lo - pad..hi + pad
}

fn map_top(root: &Area<'_>, p: &Pictures<'_>) -> DrawResult {
    let (order, max) = drawn_points(p);
    let (mut xr, mut yr) = (
        padded(order.iter().map(|&i| f64::from(p.points[i][0]))),
        padded(order.iter().map(|&i| f64::from(p.points[i][1]))),
    );
    // equal scales on both axes: widen the narrower range to the picture's aspect
    let (w, h) = (f64::from(MAP_SIZE.0 - 110), f64::from(MAP_SIZE.1 - 90));
    let scale = ((xr.end - xr.start) / w).max((yr.end - yr.start) / h);
    let widen = |r: std::ops::Range<f64>, px: f64| {
        let (c, half) = ((r.start + r.end) / 2.0, scale * px / 2.0);
        c - half..c + half
    };
    (xr, yr) = (widen(xr, w), widen(yr, h));
    let mut chart = ChartBuilder::on(root)
        .caption("attention map from above (viridis: none → most attended)", ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xr, yr)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").disable_mesh().draw()?;
    chart.draw_series(order.iter().map(|&i| {
        let q = p.points[i];
        let t = if max > 0.0 { p.attention[i] / max } else { 0.0 };
        Pixel::new((f64::from(q[0]), f64::from(q[1])), rgb(viridis(t)))
    }))?;
    if let Some(model) = p.model {
        for c in &model.components {
            let ring = ellipse_xy(c.mean, c.covariance, 2.0);
            let named = c.name != "none";
            let style = if named { BLACK.stroke_width(2) } else { RGBColor(150, 150, 150).stroke_width(1) };
            chart.draw_series(std::iter::once(PathElement::new(ring, style)))?;
            if named {
                chart.draw_series(std::iter::once(Text::new(
                    c.name.clone(),
                    (c.mean[0], c.mean[1]),
                    ("sans-serif", 16).into_font().color(&BLACK),
                )))?;
            }
        }
    }
    Ok(())
}

/// The 2σ (`k`σ) ellipse of a component's x–y marginal, as a closed polyline.
fn ellipse_xy(mean: [f64; 3], cov: [[f64; 3]; 3], k: f64) -> Vec<(f64, f64)> {
    let (a, b, c) = (cov[0][0], cov[0][1], cov[1][1]);
    // eigen-decomposition of [[a, b], [b, c]]
    let mid = (a + c) / 2.0;
    let d = (((a - c) / 2.0).powi(2) + b * b).sqrt();
    let (l1, l2) = ((mid + d).max(0.0), (mid - d).max(0.0));
    let angle = 0.5 * (2.0 * b).atan2(a - c);
    let (s, co) = angle.sin_cos();
    (0..=64)
        .map(|i| {
            let t = f64::from(i) / 64.0 * std::f64::consts::TAU;
            let (u, v) = (k * l1.sqrt() * t.cos(), k * l2.sqrt() * t.sin());
            (mean[0] + co * u - s * v, mean[1] + s * u + co * v)
        })
        .collect()
}

/// The camera of `map_view.png`: a 90° horizontal field of view at `view`, world z up.
struct Camera {
    eye: [f64; 3],
    /// Right, down, forward.
    axes: [[f64; 3]; 3],
    focal: f64,
    centre: (f64, f64),
}

impl Camera {
    fn new(view: Viewpoint, size: (u32, u32)) -> Option<Self> {
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let unit = |v: [f64; 3]| {
            let n = norm(v);
            (n > 1e-9).then(|| v.map(|x| x / n))
        };
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        };
        let f = unit(view.forward)?;
        let right = unit(cross(f, [0.0, 0.0, 1.0]))?;
        let down = cross(f, right);
        let w = f64::from(size.0);
        Some(Camera {
            eye: view.position,
            axes: [right, down, f],
            focal: w / 2.0,
            centre: (w / 2.0, f64::from(size.1) / 2.0),
        })
    }

    /// Pixel and depth of a point, if in front of the camera.
    fn project(&self, p: [f64; 3]) -> Option<((i32, i32), f64)> {
        let d = [p[0] - self.eye[0], p[1] - self.eye[1], p[2] - self.eye[2]];
        let [x, y, z] = self.axes.map(|a| a[0] * d[0] + a[1] * d[1] + a[2] * d[2]);
        (z > 0.05).then(|| {
            let (u, v) = (self.centre.0 + self.focal * x / z, self.centre.1 + self.focal * y / z);
            ((u.round() as i32, v.round() as i32), z)
        })
    }
}

fn map_view(root: &Area<'_>, p: &Pictures<'_>, view: Viewpoint) -> DrawResult {
    let Some(camera) = Camera::new(view, MAP_SIZE) else { return Ok(()) };
    // a dark ground, on which the ramp's cold end still shows and white text reads
    root.fill(&RGBColor(25, 25, 25))?;
    let (order, max) = drawn_points(p);
    // far to near, so that nearer points cover farther ones
    let mut drawn: Vec<((i32, i32), f64, f32)> = order
        .iter()
        .filter_map(|&i| {
            let (px, z) = camera.project(p.points[i].map(f64::from))?;
            Some((px, z, if max > 0.0 { p.attention[i] / max } else { 0.0 }))
        })
        .collect();
    drawn.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (px, z, t) in drawn {
        let c = rgb(viridis(t));
        // a nearer point covers more pixels
        let r = if z < 1.0 { 1 } else { 0 };
        for dx in -r..=r {
            for dy in -r..=r {
                root.draw_pixel((px.0 + dx, px.1 + dy), &c)?;
            }
        }
    }
    if let Some(model) = p.model {
        for c in model.components.iter().filter(|c| c.name != "none") {
            if let Some((px, _)) = camera.project(c.mean) {
                root.draw(&Text::new(c.name.clone(), px, ("sans-serif", 18).into_font().color(&WHITE)))?;
            }
        }
    }
    let title = format!(
        "attention map from the mean head pose ({:.2}, {:.2}, {:.2}) m",
        view.position[0], view.position[1], view.position[2]
    );
    root.draw(&Text::new(title, (10, 10), ("sans-serif", 22).into_font().color(&WHITE)))?;
    Ok(())
}

/// The names of a chart's rows (row `k` from the top spans `n − 1 − k` to `n − k` in y),
/// right-aligned left of the axis, at the middle of their bars.
fn row_labels<'a>(
    area: &Area<'a>,
    chart: &ChartContext<
        'a,
        BitMapBackend<'a>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    names: &[String],
) -> DrawResult {
    let n = names.len();
    let style = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
    for (k, name) in names.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(chart.x_range().start, (n - 1 - k) as f64 + 0.55));
        let (left, top) = area.get_base_pixel();
        area.draw(&Text::new(name.clone(), (x - left - 8, y - top), style.clone()))?;
    }
    Ok(())
}

/// A colour per name: a qualitative palette, `none` grey.
fn name_colour(names: &[String], k: usize) -> RGBColor {
    if names[k] == "none" {
        return RGBColor(160, 160, 160);
    }
    let (r, g, b) = Palette99::pick(k).to_rgba().rgb();
    RGBColor(r, g, b)
}

fn timeline(root: &Area<'_>, p: &Pictures<'_>) -> DrawResult {
    let t = p.track;
    let Some(first) = t.rows.first().map(|r| r.timestamp_ns) else { return Ok(()) };
    let secs = |ns: u64| ns.saturating_sub(first) as f64 * 1e-9;
    let end = t.rows.last().map_or(1.0, |r| secs(r.timestamp_ns)).max(1e-3);
    let names = &t.names;
    let n = names.len();
    let (top, bottom) = root.split_vertically(80 + 40 * n as u32);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            if p.labels.is_some() {
                "tracked target (thick) and truth (thin) over time"
            } else {
                "tracked target over time"
            },
            ("sans-serif", 22),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..end, 0.0..n as f64)?;
    chart.configure_mesh().disable_mesh().y_labels(0).x_desc("time (s)").draw()?;
    row_labels(&top, &chart, names)?;
    let row_of = |name: &str| names.iter().position(|m| m == name).map(|k| (n - 1 - k) as f64);
    // one bar per frame, from its time to the next frame's
    let spans = t.rows.windows(2).map(|w| (&w[0], secs(w[1].timestamp_ns)));
    chart.draw_series(spans.filter(|(r, _)| !r.target.is_empty()).filter_map(|(r, next)| {
        let k = names.iter().position(|m| *m == r.target)?;
        let y = row_of(&r.target)?;
        Some(Rectangle::new([(secs(r.timestamp_ns), y + 0.3), (next, y + 0.9)], name_colour(names, k).filled()))
    }))?;
    if let Some(labels) = p.labels {
        let spans = labels.windows(2).map(|w| (&w[0], secs(w[1].timestamp_ns)));
        chart.draw_series(spans.filter_map(|(l, next)| {
            let y = row_of(&l.target)?;
            Some(Rectangle::new([(secs(l.timestamp_ns), y + 0.1), (next, y + 0.22)], BLACK.mix(0.8).filled()))
        }))?;
    }
    let mut post = ChartBuilder::on(&bottom)
        .caption("posterior per name", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..end, 0.0..1.0)?;
    post.configure_mesh().disable_mesh().x_desc("time (s)").y_desc("p").draw()?;
    // at most ~2,000 points per line
    let step = t.rows.len().div_ceil(2000).max(1);
    for (k, name) in names.iter().enumerate() {
        let line =
            t.rows.iter().step_by(step).map(|r| (secs(r.timestamp_ns), r.posterior.get(k).copied().unwrap_or(0.0)));
        let colour = name_colour(names, k);
        post.draw_series(LineSeries::new(line, colour.stroke_width(1)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    post.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(())
}

fn dwell(root: &Area<'_>, p: &Pictures<'_>) -> DrawResult {
    let mut bars: Vec<(String, f64, u32)> = p.targets.iter().map(|t| (t.name.clone(), t.dwell_s, t.visits)).collect();
    bars.push(("none".to_owned(), p.none_s, 0));
    let n = bars.len();
    let most = bars.iter().map(|b| b.1).fold(0.0, f64::max).max(1e-3);
    let mut chart = ChartBuilder::on(root)
        .caption("dwell per target (s)", ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..most * 1.15, 0.0..n as f64)?;
    chart.configure_mesh().disable_y_mesh().y_labels(0).x_desc("seconds").draw()?;
    let names: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
    row_labels(root, &chart, &names)?;
    for (k, (name, s, visits)) in bars.iter().enumerate() {
        let y = (n - 1 - k) as f64;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y + 0.2), (*s, y + 0.8)],
            name_colour(&names, k).filled(),
        )))?;
        let text = if name == "none" { format!("{s:.1} s") } else { format!("{s:.1} s, {visits} visits") };
        chart.draw_series(std::iter::once(Text::new(text, (*s, y + 0.35), ("sans-serif", 15).into_font())))?;
    }
    Ok(())
}

/// A meeting's pictures into `dir`: `looking_at.png` (the share of each person's time spent
/// looking at each person, target or nobody, as a matrix) and `timeline.png` (one lane per
/// person, coloured by the focus). Returns the file names.
///
/// # Errors
/// [`Error::Write`].
pub fn render_meeting(dir: &Path, r: &attn_core::meeting::MeetingResult) -> Result<Vec<&'static str>> {
    register_font();
    let g = &r.group;
    let (rows, cols) = (g.rows.len() as u32, g.columns.len() as u32);
    draw(&dir.join("looking_at.png"), (220 + 110 * cols, 160 + 60 * rows), |root| looking_at(root, g))?;
    draw(&dir.join("timeline.png"), (1400, 160 + 50 * rows), |root| meeting_timeline(root, r))?;
    Ok(vec!["looking_at.png", "timeline.png"])
}

fn looking_at(root: &Area<'_>, g: &attn_core::meeting::GroupSummary) -> DrawResult {
    let (n_rows, n_cols) = (g.rows.len(), g.columns.len());
    let mut chart = ChartBuilder::on(root)
        .caption("share of each person's time looking at (columns)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..n_cols as f64, 0.0..n_rows as f64)?;
    chart.configure_mesh().disable_mesh().x_labels(0).y_labels(0).draw()?;
    row_labels(root, &chart, &g.rows)?;
    let style = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (c, name) in g.columns.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(c as f64 + 0.5, 0.0));
        let (left, top) = root.get_base_pixel();
        root.draw(&Text::new(name.clone(), (x - left, y - top + 15), style.clone()))?;
    }
    for (a, row) in g.looking_at.iter().enumerate() {
        let y = (n_rows - 1 - a) as f64;
        for (b, &share) in row.iter().enumerate() {
            let fill = if a == b { RGBColor(235, 235, 235) } else { rgb(viridis(share as f32)) };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(b as f64, y), (b as f64 + 1.0, y + 1.0)],
                fill.filled(),
            )))?;
            if a != b {
                let ink = if share > 0.6 { BLACK } else { WHITE };
                chart.draw_series(std::iter::once(Text::new(
                    format!("{:.0} %", 100.0 * share),
                    (b as f64 + 0.35, y + 0.6),
                    ("sans-serif", 16).into_font().color(&ink),
                )))?;
            }
        }
    }
    Ok(())
}

fn meeting_timeline(root: &Area<'_>, r: &attn_core::meeting::MeetingResult) -> DrawResult {
    let times = &r.timeline.times;
    let Some(&first) = times.first() else { return Ok(()) };
    let secs = |ns: u64| (ns - first) as f64 * 1e-9;
    let period = r.timeline.period_ns as f64 * 1e-9;
    let end = times.last().map_or(1.0, |&t| secs(t) + period).max(1e-3);
    let mut names = r.names.clone();
    names.push("none".into());
    let people: Vec<String> = r.people.iter().map(|p| p.name.clone()).collect();
    let n = people.len();
    // the legend in a column of its own on the right, clear of the lanes
    let (width, _) = root.dim_in_pixel();
    let (lanes, legend) = root.split_horizontally(width.saturating_sub(150));
    let root = &lanes;
    let mut chart = ChartBuilder::on(root)
        .caption("each person's focus over time (grey: nobody, white: no pose)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..end, 0.0..n as f64)?;
    chart.configure_mesh().disable_mesh().y_labels(0).x_desc("time (s)").draw()?;
    row_labels(root, &chart, &people)?;
    for (p, person) in r.people.iter().enumerate() {
        let y = (n - 1 - p) as f64;
        // runs of one focus, as one bar each
        let mut start = 0;
        for f in 1..=person.frames.len() {
            let same = f < person.frames.len()
                && person.frames[f].target == person.frames[start].target
                && person.frames[f].status == person.frames[start].status;
            if same {
                continue;
            }
            let frame = &person.frames[start];
            if frame.status == attn_core::FrameStatus::Ok {
                let k = frame.target.unwrap_or(r.names.len());
                let (x0, x1) = (secs(frame.timestamp_ns), secs(person.frames[f - 1].timestamp_ns) + period);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, y + 0.15), (x1, y + 0.85)],
                    name_colour(&names, k).filled(),
                )))?;
            }
            start = f;
        }
    }
    let style = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, name) in names.iter().enumerate() {
        let y = 50 + 24 * k as i32;
        legend.draw(&Rectangle::new([(10, y - 7), (28, y + 7)], name_colour(&names, k).filled()))?;
        legend.draw(&Text::new(name.clone(), (36, y), style.clone()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_is_viridis_from_dark_purple_to_yellow() {
        // matplotlib's viridis: #440154 at 0, #fde725 at 1 (plotters' table ends at 254, 232, 37)
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [254, 232, 37]);
        assert_eq!(viridis(f32::NAN), viridis(0.0));
        assert_eq!(viridis(2.0), viridis(1.0));
    }

    #[test]
    fn the_ellipse_has_the_components_axes() {
        // σx = 0.2, σy = 0.1, no correlation: the 2σ ellipse spans ±0.4 in x and ±0.2 in y
        let cov = [[0.04, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 1.0]];
        let ring = ellipse_xy([1.0, 2.0, 0.0], cov, 2.0);
        let xs = ring.iter().map(|p| p.0).fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| (a.0.min(x), a.1.max(x)));
        let ys = ring.iter().map(|p| p.1).fold((f64::INFINITY, f64::NEG_INFINITY), |a, y| (a.0.min(y), a.1.max(y)));
        assert!((xs.0 - 0.6).abs() < 1e-9 && (xs.1 - 1.4).abs() < 1e-9, "{xs:?}");
        assert!((ys.0 - 1.8).abs() < 1e-3 && (ys.1 - 2.2).abs() < 1e-3, "{ys:?}");
    }

    #[test]
    fn the_camera_puts_what_it_looks_at_in_the_middle() {
        let c = Camera::new(Viewpoint { position: [0.0, 0.0, 1.0], forward: [1.0, 0.0, 0.0] }, (1000, 800)).unwrap();
        assert_eq!(c.project([2.0, 0.0, 1.0]).unwrap().0, (500, 400));
        // left of the line of sight (+y in the world) is left in the picture; up is up
        let (left, _) = c.project([2.0, 1.0, 1.0]).unwrap();
        let (up, _) = c.project([2.0, 0.0, 2.0]).unwrap();
        assert!(left.0 < 500 && up.1 < 400);
        assert!(c.project([-1.0, 0.0, 1.0]).is_none(), "behind");
    }
}
