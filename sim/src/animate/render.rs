//! Drawing one frame: the parts that never change (background, grid, labels, the time
//! histories) once, then per frame the bodies, the tether, the anchor and the numbers.

use nalgebra::{Matrix3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::error::AnimateError;
use super::options::Options;
use super::scene::Scene;
use super::track::Track;
use super::track::{Pose, Snapshot};
use super::view::View;
use super::view::{Camera, Projection, Rect};

/// The drawing area of a frame.
pub(super) type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

const fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

// Colours. Every colour a frame draws exactly is in the GIF palette (`PALETTE_EXTRA` or
// the 6×6×6 cube), so that the GIF shows it unchanged.
const BG: [u8; 3] = [16, 22, 36];
const PLOT_BG: [u8; 3] = [24, 32, 50];
const GRID: [u8; 3] = [40, 52, 74];
const FRAME_LINE: [u8; 3] = [70, 84, 110];
const TEXT: [u8; 3] = [222, 228, 238];
const TEXT_DIM: [u8; 3] = [150, 160, 180];
const AXIS_X: [u8; 3] = [255, 90, 90];
const AXIS_Y: [u8; 3] = [90, 220, 110];
const AXIS_Z: [u8; 3] = [100, 160, 255];
/// the tether, taut
pub const TETHER: [u8; 3] = [255, 153, 0];
const TETHER_SLACK: [u8; 3] = [130, 100, 70];
/// the tug's tether attachment `P1`
pub const TUG_ANCHOR: [u8; 3] = [0, 255, 255];
/// the debris' tether attachment `P2`
pub const DEBRIS_ANCHOR: [u8; 3] = [255, 51, 204];
const TRAIL: [[u8; 3]; 3] = [[90, 40, 90], [160, 50, 140], [220, 60, 180]];
const TRAVEL: [u8; 3] = [190, 150, 230];
const TUG: [u8; 3] = [110, 160, 225];
const DEBRIS: [u8; 3] = [215, 175, 100];
const GOOD: [u8; 3] = [90, 220, 110];
const WARN: [u8; 3] = [255, 170, 60];
const BAD: [u8; 3] = [255, 90, 90];
const SERIES: [[u8; 3]; 3] = [[100, 180, 255], [255, 153, 0], [90, 220, 110]];
const THRESHOLD: [u8; 3] = [120, 130, 150];
const CURSOR: [u8; 3] = [255, 255, 255];

const fn shade(c: [u8; 3], k: usize) -> [u8; 3] {
    // integer form of c × SHADE[k] (const fn: no float maths)
    let f = [42u32, 60, 80, 100][k];
    [
        (c[0] as u32 * f / 100) as u8,
        (c[1] as u32 * f / 100) as u8,
        (c[2] as u32 * f / 100) as u8,
    ]
}

const fn edge(c: [u8; 3]) -> [u8; 3] {
    [c[0] / 4, c[1] / 4, c[2] / 4]
}

/// Colours added to the GIF palette.
pub const PALETTE_EXTRA: [[u8; 3]; 38] = [
    BG,
    PLOT_BG,
    GRID,
    FRAME_LINE,
    TEXT,
    TEXT_DIM,
    AXIS_X,
    AXIS_Y,
    AXIS_Z,
    TETHER,
    TETHER_SLACK,
    TUG_ANCHOR,
    DEBRIS_ANCHOR,
    TRAIL[0],
    TRAIL[1],
    TRAIL[2],
    TRAVEL,
    shade(TUG, 0),
    shade(TUG, 1),
    shade(TUG, 2),
    shade(TUG, 3),
    edge(TUG),
    shade(DEBRIS, 0),
    shade(DEBRIS, 1),
    shade(DEBRIS, 2),
    shade(DEBRIS, 3),
    edge(DEBRIS),
    GOOD,
    WARN,
    BAD,
    SERIES[0],
    SERIES[1],
    SERIES[2],
    THRESHOLD,
    CURSOR,
    [60, 70, 90],
    [100, 110, 130],
    [190, 196, 206],
];

/// Everything a frame is drawn from.
pub(super) struct Ctx<'a> {
    pub view: &'a View,
    pub scene: &'a Scene,
    pub track: &'a Track,
    pub options: &'a Options,
}

/// A time-history chart's mapping from (t, value) to pixels, kept for its cursor.
pub(super) struct ChartMap {
    t: (f64, f64),
    y: (f64, f64),
    px: (f64, f64),
    py: (f64, f64),
    value: fn(&Snapshot) -> f64,
    colour: [u8; 3],
}

impl ChartMap {
    fn pixel(&self, t: f64, v: f64) -> (i32, i32) {
        let fx = (t - self.t.0) / (self.t.1 - self.t.0);
        let fy = (v.clamp(self.y.0, self.y.1) - self.y.0) / (self.y.1 - self.y.0);
        (
            (self.px.0 + fx * (self.px.1 - self.px.0)).round() as i32,
            (self.py.0 + fy * (self.py.1 - self.py.0)).round() as i32,
        )
    }
}

fn err<E: std::fmt::Display>(e: E) -> AnimateError {
    AnimateError::Draw(e.to_string())
}

fn font(size: f64, c: [u8; 3]) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&rgb(c))
}

fn bold(size: f64, c: [u8; 3]) -> TextStyle<'static> {
    // FontDesc::new, not `.style(Bold)`: plotters 0.3.7's `style` keeps the normal glyphs
    ("sans-serif", size, FontStyle::Bold)
        .into_font()
        .color(&rgb(c))
}

fn px(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

fn text(root: &Area, s: &str, at: (i32, i32), style: &TextStyle) -> Result<(), AnimateError> {
    root.draw(&Text::new(s.to_string(), at, style.clone()))
        .map_err(err)
}

fn line(root: &Area, a: (f64, f64), b: (f64, f64), c: [u8; 3], w: u32) -> Result<(), AnimateError> {
    root.draw(&PathElement::new(
        vec![px(a), px(b)],
        rgb(c).stroke_width(w),
    ))
    .map_err(err)
}

fn fill_rect(root: &Area, r: &Rect, c: [u8; 3]) -> Result<(), AnimateError> {
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1() - 1, r.y1() - 1)],
        rgb(c).filled(),
    ))
    .map_err(err)
}

fn outline_rect(root: &Area, r: &Rect, c: [u8; 3]) -> Result<(), AnimateError> {
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1() - 1, r.y1() - 1)],
        rgb(c).stroke_width(1),
    ))
    .map_err(err)
}

/// An arrow from `a` to `b` with a head of `head` pixels.
fn arrow(
    root: &Area,
    a: (f64, f64),
    b: (f64, f64),
    c: [u8; 3],
    w: u32,
    head: f64,
) -> Result<(), AnimateError> {
    line(root, a, b, c, w)?;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let n = (dx * dx + dy * dy).sqrt();
    if n < 2.0 {
        return Ok(());
    }
    let (ux, uy) = (dx / n, dy / n);
    let h = head.min(0.5 * n);
    let base = (b.0 - ux * h, b.1 - uy * h);
    let pts = vec![
        px(b),
        px((base.0 - uy * 0.5 * h, base.1 + ux * 0.5 * h)),
        px((base.0 + uy * 0.5 * h, base.1 - ux * 0.5 * h)),
    ];
    root.draw(&Polygon::new(pts, rgb(c).filled())).map_err(err)
}

/// Clip the segment `a–b` to `r` (Liang–Barsky); `None` when it misses.
fn clip(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (x0, y0) = (f64::from(r.x0) + 1.0, f64::from(r.y0) + 1.0);
    let (x1, y1) = (f64::from(r.x1()) - 2.0, f64::from(r.y1()) - 2.0);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Whether the point `p_o_m` of `O` is hidden from the viewer by the box of a body (the
/// ray toward the viewer passes through it).
fn hidden_by(p_o_m: &Vector3<f64>, pose: &Pose, edges_m: &[f64; 3], camera: &Camera) -> bool {
    let r_bo = pose.r_ob.transpose();
    let p = r_bo * (p_o_m - pose.r_o_m);
    let d = r_bo * camera.toward_viewer_o;
    let (mut t0, mut t1) = (0.0_f64, f64::INFINITY);
    for k in 0..3 {
        let h = 0.5 * edges_m[k];
        if d[k].abs() < 1e-12 {
            if p[k].abs() > h {
                return false;
            }
        } else {
            let (a, b) = ((-h - p[k]) / d[k], (h - p[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    // a point on a face counts as visible from the face's side
    t1 > t0.max(1e-6)
}

/// A body as drawn.
struct Body<'a> {
    pose: &'a Pose,
    /// [m] the body's origin relative to the projection's centre of coordinates
    origin_o_m: Vector3<f64>,
    edges_m: [f64; 3],
    colour: [u8; 3],
}

/// Draw a box with its body axes: the axes pointing away from the viewer first (the faces
/// cover what the body hides), then the visible faces, then the axes pointing toward the
/// viewer. `labels`: the axis names at the tips.
fn draw_body(
    root: &Area,
    proj: &Projection,
    b: &Body,
    axis_extra_m: f64,
    head_px: f64,
    labels: Option<[&str; 3]>,
) -> Result<(), AnimateError> {
    let cam = &proj.camera;
    let h = b.edges_m.map(|e| 0.5 * e);
    let at = |v_b: Vector3<f64>| proj.pixel(&(b.origin_o_m + b.pose.r_ob * v_b));
    let axis = |k: usize| -> Result<(), AnimateError> {
        let mut dir = Vector3::zeros();
        dir[k] = 1.0;
        let (from, to) = (at(dir * h[k]), at(dir * (h[k] + axis_extra_m)));
        let c = [AXIS_X, AXIS_Y, AXIS_Z][k];
        arrow(root, from, to, c, 2, head_px)?;
        if let Some(l) = labels {
            let (dx, dy) = (to.0 - from.0, to.1 - from.1);
            let n = (dx * dx + dy * dy).sqrt().max(1.0);
            let p = (to.0 + 12.0 * dx / n, to.1 + 12.0 * dy / n);
            let style = font(14.0, c).pos(Pos::new(HPos::Center, VPos::Center));
            text(root, l[k], px(p), &style)?;
        }
        Ok(())
    };
    let toward = |k: usize| (b.pose.r_ob.column(k)).dot(&cam.toward_viewer_o);
    for k in 0..3 {
        if toward(k) < 0.0 {
            axis(k)?;
        }
    }
    // light from the viewer's upper left
    let light = (cam.toward_viewer_o * 0.8 + cam.up_o * 0.5 - cam.right_o * 0.3).normalize();
    for k in 0..3 {
        for sign in [-1.0, 1.0] {
            let n_o = b.pose.r_ob.column(k) * sign;
            if n_o.dot(&cam.toward_viewer_o) <= 1e-9 {
                continue;
            }
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let corner = |si: f64, sj: f64| {
                let mut v = Vector3::zeros();
                v[k] = sign * h[k];
                v[i] = si * h[i];
                v[j] = sj * h[j];
                px(at(v))
            };
            let pts = vec![
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            ];
            let lit = n_o.dot(&light).max(0.0);
            let level = ((lit * 3.0).round() as usize).min(3);
            root.draw(&Polygon::new(
                pts.clone(),
                rgb(shade(b.colour, level)).filled(),
            ))
            .map_err(err)?;
            let mut closed = pts;
            closed.push(closed[0]);
            root.draw(&PathElement::new(
                closed,
                rgb(edge(b.colour)).stroke_width(1),
            ))
            .map_err(err)?;
        }
    }
    for k in 0..3 {
        if toward(k) >= 0.0 {
            axis(k)?;
        }
    }
    Ok(())
}

fn anchor_marker(
    root: &Area,
    p: (f64, f64),
    c: [u8; 3],
    visible: bool,
) -> Result<(), AnimateError> {
    let style = if visible {
        rgb(c).filled()
    } else {
        rgb(c).stroke_width(2)
    };
    root.draw(&Circle::new(px(p), 4, style)).map_err(err)
}

// ---------------------------------------------------------------------------------------
// The parts that never change
// ---------------------------------------------------------------------------------------

/// Background, titles, grid, triad, scale bar and the time histories.
pub(super) fn draw_static(root: &Area, ctx: &Ctx) -> Result<Vec<ChartMap>, AnimateError> {
    let l = &ctx.view.layout;
    root.fill(&rgb(BG)).map_err(err)?;
    let title = if ctx.scene.orbit {
        format!(
            "{} — orbital frame O of the system centre of mass (x zenith, z orbit normal)",
            ctx.scene.scenario
        )
    } else {
        format!(
            "{} — no orbit: inertial axes N about the system centre of mass",
            ctx.scene.scenario
        )
    };
    text(root, &title, (12, 8), &bold(18.0, TEXT))?;

    // main view
    let m = &l.main;
    outline_rect(
        root,
        &Rect {
            x0: m.x0 + 4,
            y0: m.y0,
            w: m.w - 6,
            h: m.h - 4,
        },
        FRAME_LINE,
    )?;
    text(
        root,
        "whole system, to scale",
        (m.x0 + 14, m.y0 + 8),
        &font(14.0, TEXT_DIM),
    )?;
    draw_grid(root, &ctx.view.main, m)?;
    draw_triad(
        root,
        &ctx.view.main.camera,
        ctx.scene.orbit,
        (f64::from(m.x0) + 120.0, f64::from(m.y1()) - 56.0),
    )?;
    draw_scale_bar(root, &ctx.view.main, m)?;
    // the system centre of mass, the origin of O
    let c = ctx.view.main.pixel(&Vector3::zeros());
    line(root, (c.0 - 6.0, c.1), (c.0 + 6.0, c.1), TEXT_DIM, 1)?;
    line(root, (c.0, c.1 - 6.0), (c.0, c.1 + 6.0), TEXT_DIM, 1)?;
    text(
        root,
        "centre of mass",
        px((c.0 + 8.0, c.1 + 4.0)),
        &font(12.0, TEXT_DIM),
    )?;

    // inset
    let i = &l.inset;
    let inner = Rect {
        x0: i.x0 + 2,
        y0: i.y0,
        w: i.w - 6,
        h: i.h - 4,
    };
    fill_rect(root, &inner, PLOT_BG)?;
    outline_rect(root, &inner, FRAME_LINE)?;
    let zoom = ctx.view.inset.px_per_m / ctx.view.main.px_per_m;
    text(
        root,
        &format!("debris, zoom ×{zoom:.1}, about its centre of mass"),
        (i.x0 + 12, i.y0 + 8),
        &font(14.0, TEXT_DIM),
    )?;
    let legend_y = i.y1() - 24;
    let mut x = i.x0 + 14;
    root.draw(&Circle::new(
        (x, legend_y + 7),
        4,
        rgb(DEBRIS_ANCHOR).filled(),
    ))
    .map_err(err)?;
    text(
        root,
        "anchor a2 + offset",
        (x + 9, legend_y),
        &font(12.0, TEXT_DIM),
    )?;
    x += 130;
    line(
        root,
        (f64::from(x), f64::from(legend_y + 7)),
        (f64::from(x + 18), f64::from(legend_y + 7)),
        TRAIL[2],
        2,
    )?;
    text(
        root,
        &format!("last {:.0} s", ctx.options.trail_s),
        (x + 23, legend_y),
        &font(12.0, TEXT_DIM),
    )?;
    x += 85;
    outline_rect(
        root,
        &Rect {
            x0: x,
            y0: legend_y + 2,
            w: 11,
            h: 11,
        },
        TRAVEL,
    )?;
    text(
        root,
        "offset travel",
        (x + 16, legend_y),
        &font(12.0, TEXT_DIM),
    )?;

    // panel
    let p = &l.panel;
    outline_rect(
        root,
        &Rect {
            x0: p.x0 + 2,
            y0: p.y0 + 2,
            w: p.w - 6,
            h: p.h - 6,
        },
        FRAME_LINE,
    )?;

    draw_charts(root, ctx)
}

/// Grid lines in the orbital plane (`z_O = 0`) every few metres.
fn draw_grid(root: &Area, proj: &Projection, r: &Rect) -> Result<(), AnimateError> {
    let step_m = nice_step(120.0 / proj.px_per_m);
    // reach: the main view's half diagonal, in metres, around the view's centre
    let reach_m = 0.5 * f64::from(r.w.max(r.h)) / proj.px_per_m * 1.6;
    let n = (reach_m / step_m).ceil() as i32;
    let c = proj.centre_o_m;
    let (cx, cy) = ((c.x / step_m).round(), (c.y / step_m).round());
    for k in -n..=n {
        for (a, b) in [
            (
                Vector3::new(
                    (cx + f64::from(k)) * step_m,
                    (cy - f64::from(n)) * step_m,
                    0.0,
                ),
                Vector3::new(
                    (cx + f64::from(k)) * step_m,
                    (cy + f64::from(n)) * step_m,
                    0.0,
                ),
            ),
            (
                Vector3::new(
                    (cx - f64::from(n)) * step_m,
                    (cy + f64::from(k)) * step_m,
                    0.0,
                ),
                Vector3::new(
                    (cx + f64::from(n)) * step_m,
                    (cy + f64::from(k)) * step_m,
                    0.0,
                ),
            ),
        ] {
            let inner = Rect {
                x0: r.x0 + 5,
                y0: r.y0 + 1,
                w: r.w - 8,
                h: r.h - 6,
            };
            if let Some((p, q)) = clip(proj.pixel(&a), proj.pixel(&b), &inner) {
                line(root, p, q, GRID, 1)?;
            }
        }
    }
    Ok(())
}

/// 1, 2 or 5 × 10^k not below `x`.
fn nice_step(x: f64) -> f64 {
    let e = 10f64.powf(x.max(1e-9).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|&s| s >= x)
        .unwrap_or(10.0 * e)
}

fn draw_triad(root: &Area, cam: &Camera, orbit: bool, at: (f64, f64)) -> Result<(), AnimateError> {
    let (frame, names) = if orbit {
        (
            "frame O",
            ["x_O zenith", "y_O velocity", "z_O orbit normal"],
        )
    } else {
        ("axes of N", ["x_N", "y_N", "z_N"])
    };
    text(
        root,
        frame,
        px((at.0 + 10.0, at.1 - 2.0)),
        &font(12.0, TEXT_DIM),
    )?;
    let colours = [AXIS_X, AXIS_Y, AXIS_Z];
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        let (x, y, _) = cam.screen(&e);
        let tip = (at.0 + 38.0 * x, at.1 - 38.0 * y);
        arrow(root, at, tip, colours[k], 2, 8.0)?;
        let n = (x * x + y * y).sqrt().max(0.2);
        let lp = (tip.0 + 10.0 * x / n, tip.1 - 10.0 * y / n);
        let h = if x / n > 0.3 {
            HPos::Left
        } else if x / n < -0.3 {
            HPos::Right
        } else {
            HPos::Center
        };
        text(
            root,
            names[k],
            px(lp),
            &font(12.0, colours[k]).pos(Pos::new(h, VPos::Center)),
        )?;
    }
    Ok(())
}

fn draw_scale_bar(root: &Area, proj: &Projection, r: &Rect) -> Result<(), AnimateError> {
    let len_m = nice_step(90.0 / proj.px_per_m);
    let w = len_m * proj.px_per_m;
    let (x1, y) = (f64::from(r.x1()) - 24.0, f64::from(r.y1()) - 28.0);
    line(root, (x1 - w, y), (x1, y), TEXT_DIM, 2)?;
    line(root, (x1 - w, y - 5.0), (x1 - w, y + 5.0), TEXT_DIM, 1)?;
    line(root, (x1, y - 5.0), (x1, y + 5.0), TEXT_DIM, 1)?;
    let style = font(12.0, TEXT_DIM).pos(Pos::new(HPos::Center, VPos::Bottom));
    text(
        root,
        &format!("{len_m} m"),
        px((x1 - 0.5 * w, y - 6.0)),
        &style,
    )
}

fn draw_charts(root: &Area, ctx: &Ctx) -> Result<Vec<ChartMap>, AnimateError> {
    type Def = (&'static str, fn(&Snapshot) -> f64, Option<f64>);
    let defs: [Def; 3] = [
        ("ω⊥ [deg/s]", |s| s.w_perp_deg_s, Some(0.2)),
        ("anchor angle [deg]", |s| s.anchor_angle_deg, Some(5.0)),
        ("tension [N]", |s| s.tension_n, None),
    ];
    let st = &ctx.view.layout.strip;
    let (t0, t1) = ctx.track.time_range_s();
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let w = st.w / 3;
    let mut maps = Vec::new();
    for (k, (name, value, threshold)) in defs.into_iter().enumerate() {
        let area = root
            .clone()
            .shrink((st.x0 + k as i32 * w, st.y0), (w, st.h));
        let ymax = ctx
            .track
            .snapshots
            .iter()
            .map(value)
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let ymax = if ymax > 0.0 { ymax * 1.08 } else { 1.0 };
        let colour = SERIES[k];
        let mut chart = ChartBuilder::on(&area)
            .margin_left(6)
            .margin_right(14)
            .margin_top(6)
            .margin_bottom(4)
            .caption(name, font(14.0, TEXT))
            .x_label_area_size(30)
            .y_label_area_size(44)
            .build_cartesian_2d(t0..t1, 0.0..ymax)
            .map_err(err)?;
        chart.plotting_area().fill(&rgb(PLOT_BG)).map_err(err)?;
        chart
            .configure_mesh()
            .bold_line_style(rgb(GRID))
            .light_line_style(rgb(PLOT_BG))
            .axis_style(rgb(FRAME_LINE))
            .label_style(font(11.0, TEXT_DIM))
            .x_labels(6)
            .y_labels(4)
            .x_label_formatter(&|t| format!("{t:.0}"))
            .y_label_formatter(&|v| {
                if ymax >= 10.0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.1}")
                }
            })
            .x_desc("t [s]")
            .draw()
            .map_err(err)?;
        if let Some(y) = threshold.filter(|&y| y < ymax) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(t0, y), (t1, y)],
                    4,
                    4,
                    rgb(THRESHOLD).stroke_width(1),
                ))
                .map_err(err)?;
        }
        chart
            .draw_series(LineSeries::new(
                ctx.track
                    .snapshots
                    .iter()
                    .map(|s| (s.t_s, value(s)))
                    .filter(|p| p.1.is_finite()),
                rgb(colour).stroke_width(1),
            ))
            .map_err(err)?;
        let (a, b) = (
            chart.backend_coord(&(t0, 0.0)),
            chart.backend_coord(&(t1, ymax)),
        );
        maps.push(ChartMap {
            t: (t0, t1),
            y: (0.0, ymax),
            px: (f64::from(a.0), f64::from(b.0)),
            py: (f64::from(a.1), f64::from(b.1)),
            value,
            colour,
        });
    }
    Ok(maps)
}

// ---------------------------------------------------------------------------------------
// One frame
// ---------------------------------------------------------------------------------------

/// The moving parts for row `i` of the track.
pub(super) fn draw_frame(
    root: &Area,
    ctx: &Ctx,
    charts: &[ChartMap],
    i: usize,
) -> Result<(), AnimateError> {
    let s = &ctx.track.snapshots[i];
    draw_main(root, ctx, s)?;
    draw_inset(root, ctx, i)?;
    draw_panel(root, ctx, s)?;
    for c in charts {
        let (x, y_bottom) = c.pixel(s.t_s, c.y.0);
        let (_, y_top) = c.pixel(s.t_s, c.y.1);
        root.draw(&PathElement::new(
            vec![(x, y_bottom), (x, y_top)],
            rgb([100, 110, 130]).stroke_width(1),
        ))
        .map_err(err)?;
        let v = (c.value)(s);
        if v.is_finite() {
            root.draw(&Circle::new(c.pixel(s.t_s, v), 4, rgb(CURSOR).filled()))
                .map_err(err)?;
            root.draw(&Circle::new(c.pixel(s.t_s, v), 2, rgb(c.colour).filled()))
                .map_err(err)?;
        }
    }
    Ok(())
}

fn tether_colour(s: &Snapshot) -> [u8; 3] {
    if s.tension_n > 0.0 {
        TETHER
    } else {
        TETHER_SLACK
    }
}

fn draw_main(root: &Area, ctx: &Ctx, s: &Snapshot) -> Result<(), AnimateError> {
    let proj = &ctx.view.main;
    let cam = &proj.camera;
    let scene = ctx.scene;
    let bodies = [
        Body {
            pose: &s.tug,
            origin_o_m: s.tug.r_o_m,
            edges_m: scene.tug_box_b1_m,
            colour: TUG,
        },
        Body {
            pose: &s.debris,
            origin_o_m: s.debris.r_o_m,
            edges_m: scene.debris_box_b2_m,
            colour: DEBRIS,
        },
    ];
    let anchors = [s.p1_o_m, s.p2_o_m];
    let visible = [
        !hidden_by(&s.p1_o_m, &s.tug, &scene.tug_box_b1_m, cam),
        !hidden_by(&s.p2_o_m, &s.debris, &scene.debris_box_b2_m, cam),
    ];
    let (p1, p2) = (proj.pixel(&s.p1_o_m), proj.pixel(&s.p2_o_m));
    let colour = tether_colour(s);
    // a lumped tether is a curve through its beads: its end segments take the place of
    // the straight line's halves, the rest is drawn over the bodies
    let beads: Vec<(f64, f64)> = s.beads_o_m.iter().map(|b| proj.pixel(b)).collect();
    let ends = match (beads.first(), beads.last()) {
        (Some(&a), Some(&b)) => [a, b],
        _ => {
            let mid = (0.5 * (p1.0 + p2.0), 0.5 * (p1.1 + p2.1));
            [mid, mid]
        }
    };
    // each half of the tether is drawn before its body when the body hides its end
    for k in 0..2 {
        if !visible[k] {
            line(root, [p1, p2][k], ends[k], colour, 2)?;
        }
    }
    let mut order = [0usize, 1];
    order.sort_by(|&a, &b| {
        let da = cam.screen(&bodies[a].origin_o_m).2;
        let db = cam.screen(&bodies[b].origin_o_m).2;
        da.total_cmp(&db)
    });
    let axis_extra_m = 0.9;
    for k in order {
        draw_body(root, proj, &bodies[k], axis_extra_m, 5.0, None)?;
    }
    for k in 0..2 {
        if visible[k] {
            line(root, [p1, p2][k], ends[k], colour, 2)?;
        }
    }
    for w in beads.windows(2) {
        line(root, w[0], w[1], colour, 2)?;
    }
    for k in 0..2 {
        anchor_marker(
            root,
            proj.pixel(&anchors[k]),
            [TUG_ANCHOR, DEBRIS_ANCHOR][k],
            visible[k],
        )?;
    }
    // names above the bodies
    for (k, name) in ["tug", "debris"].into_iter().enumerate() {
        let e = bodies[k].edges_m;
        let half_diag = 0.5 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let c = proj.pixel(&bodies[k].origin_o_m);
        let at = (c.0, c.1 - (half_diag + axis_extra_m) * proj.px_per_m - 10.0);
        let style = font(14.0, TEXT).pos(Pos::new(HPos::Center, VPos::Bottom));
        text(root, name, px(at), &style)?;
    }
    Ok(())
}

fn draw_inset(root: &Area, ctx: &Ctx, i: usize) -> Result<(), AnimateError> {
    let proj = &ctx.view.inset;
    let cam = &proj.camera;
    let scene = ctx.scene;
    let rect = &ctx.view.layout.inset;
    let s = &ctx.track.snapshots[i];
    let c2 = s.debris.r_o_m;
    let rel = |p: &Vector3<f64>| proj.pixel(&(p - c2));

    let visible = !hidden_by(&s.p2_o_m, &s.debris, &scene.debris_box_b2_m, cam);
    let p2 = rel(&s.p2_o_m);
    let toward_tug = rel(&(s.p2_o_m + (s.p1_o_m - s.p2_o_m)));
    let colour = tether_colour(s);
    let tether = clip(p2, toward_tug, rect);
    if let (false, Some((a, b))) = (visible, tether) {
        line(root, a, b, colour, 3)?;
    }
    let body = Body {
        pose: &s.debris,
        origin_o_m: Vector3::zeros(),
        edges_m: scene.debris_box_b2_m,
        colour: DEBRIS,
    };
    draw_body(root, proj, &body, 1.0, 9.0, Some(["x_B2", "y_B2", "z_B2"]))?;
    // the offset's travel square about a2, on the anchor's face
    let a2_b = Vector3::from(scene.debris_anchor_b2_m);
    let a2_o = s.debris.r_o_m + s.debris.r_ob * a2_b;
    if !hidden_by(&a2_o, &s.debris, &scene.debris_box_b2_m, cam) {
        let [mu, mv] = scene.offset_axes_b2.map(Vector3::from);
        let d = scene.offset_travel_m;
        let r_ob: &Matrix3<f64> = &s.debris.r_ob;
        let corner =
            |su: f64, sv: f64| px(proj.pixel(&(r_ob * (a2_b + mu * su * d + mv * sv * d))));
        let pts = vec![
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
            corner(-1.0, -1.0),
        ];
        root.draw(&PathElement::new(pts, rgb(TRAVEL).stroke_width(1)))
            .map_err(err)?;
        line(root, proj.pixel(&(r_ob * a2_b)), p2, TRAVEL, 1)?;
    }
    // the anchor's recent path relative to the debris centre of mass, oldest faintest;
    // on top of the body: the path lies on the body's surface, mostly in front of it
    let t_from = s.t_s - ctx.options.trail_s;
    let first = ctx.track.snapshots[..=i].partition_point(|q| q.t_s < t_from);
    let trail = &ctx.track.snapshots[first..=i];
    let n = trail.len();
    for (k, w) in trail.windows(2).enumerate() {
        let (ra, rb) = (
            w[0].p2_o_m - w[0].debris.r_o_m,
            w[1].p2_o_m - w[1].debris.r_o_m,
        );
        // where the body now hides the path, faint and thin
        let hidden = hidden_by(
            &(c2 + 0.5 * (ra + rb)),
            &s.debris,
            &scene.debris_box_b2_m,
            cam,
        );
        let (c, width) = if hidden {
            (TRAIL[0], 1)
        } else {
            (TRAIL[(3 * (k + 1) / n.max(1)).min(2)], 2)
        };
        if let Some((a, b)) = clip(proj.pixel(&ra), proj.pixel(&rb), rect) {
            line(root, a, b, c, width)?;
        }
    }

    if let (true, Some((a, b))) = (visible, tether) {
        line(root, a, b, colour, 3)?;
    }
    anchor_marker(root, p2, DEBRIS_ANCHOR, visible)?;
    if let Some((_, b)) = tether {
        // beside the tether where it leaves the inset, on the side away from the centre
        let style = font(12.0, TEXT_DIM).pos(Pos::new(HPos::Center, VPos::Center));
        let (dx, dy) = (b.0 - p2.0, b.1 - p2.1);
        let n = (dx * dx + dy * dy).sqrt().max(1.0);
        let (ux, uy) = (dx / n, dy / n);
        let side = if uy * proj.centre_px.0 - ux * proj.centre_px.1 > uy * b.0 - ux * b.1 {
            -1.0
        } else {
            1.0
        };
        // 17 px off the line: clear of an axis label centred on it (stable: x_B2 ∥ tether)
        let at = (
            b.0 - 28.0 * ux - side * 17.0 * uy,
            b.1 - 28.0 * uy + side * 17.0 * ux,
        );
        text(root, "to tug", px(at), &style)?;
    }
    Ok(())
}

fn draw_panel(root: &Area, ctx: &Ctx, s: &Snapshot) -> Result<(), AnimateError> {
    let p = &ctx.view.layout.panel;
    let (x0, x1, y0) = (p.x0 + 14, p.x0 + 190, p.y0 + 12);
    let dy = 27;
    let (_, t_end) = ctx.track.time_range_s();
    let label = font(15.0, TEXT_DIM);
    let ok = |good: bool| if good { GOOD } else { WARN };
    let value = |c: [u8; 3]| bold(16.0, c);
    let row = |y: i32, x: i32, name: &str, v: String, c: [u8; 3]| -> Result<(), AnimateError> {
        text(root, name, (x, y), &label)?;
        let w = root.estimate_text_size(name, &label).map_err(err)?.0 as i32;
        text(root, &v, (x + w + 6, y - 1), &value(c))
    };
    row(y0, x0, "t", format!("{:.1} / {t_end:.0} s", s.t_s), TEXT)?;
    let mode_colour = match s.mode.as_str() {
        "stable" => GOOD,
        "detumble" | "check" => WARN,
        "safe" => BAD,
        _ => TEXT,
    };
    row(y0, x1, "mode", s.mode.clone(), mode_colour)?;
    row(
        y0 + dy,
        x0,
        "ω⊥",
        format!("{:.3} deg/s", s.w_perp_deg_s),
        ok(s.w_perp_deg_s < 0.2),
    )?;
    row(
        y0 + dy,
        x1,
        "ω∥",
        format!("{:.3} deg/s", s.w_par_deg_s),
        TEXT,
    )?;
    row(
        y0 + 2 * dy,
        x0,
        "anchor angle",
        format!("{:.1}°", s.anchor_angle_deg),
        ok(s.anchor_angle_deg < 5.0),
    )?;
    row(
        y0 + 2 * dy,
        x1,
        "tension",
        format!("{:.1} N", s.tension_n),
        if s.tension_n > 0.0 { TEXT } else { BAD },
    )?;
    row(y0 + 3 * dy, x0, "length", format!("{:.2} m", s.len_m), TEXT)?;
    row(
        y0 + 3 * dy,
        x1,
        "offset",
        format!("{:+.2}, {:+.2} m", s.offset_m[0], s.offset_m[1]),
        TEXT,
    )
}
