//! SVG figures: the slice in the paper's Fig. 3 layout (sub-robots, and the union with its
//! corners), and sampled slices with the same axes. Deterministic: coordinates are rounded to
//! hundredths of a pixel and every element is written in a fixed order.

use crate::sampled::SampledSlice;
use crate::slice::arrangement::{Arc, ArcLabel, Regions};
use crate::slice::{orientation_label, plane_label, SliceResult};
use std::io::{self, Write};
use svg::node::element::{
    Circle, Definitions, Group, Line, LinearGradient, Path as SvgPath, Rectangle, Stop, Text,
};
use svg::Document;

/// Options for [`write_slice_svg`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SvgOptions {
    /// Colour each face of the arrangement by how many sub-robots contain it (needs the slice
    /// computed with `faces`).
    pub count: bool,
}

/// Above this many sub-robots, panel (a) shows the count map (each face coloured by how many
/// sub-robots contain it) instead of one colour and legend entry per sub-robot: beyond about a
/// dozen, colours are no longer told apart and the legend outgrows the figure.
pub const MAX_LEGEND_SUB_ROBOTS: usize = 12;

/// Whether [`write_slice_svg`] needs the slice's faces (`SliceSpec::faces`) for a robot with
/// `sub_robots` sub-robots: for `count`, and for the count map of panel (a).
pub fn needs_faces(sub_robots: usize, opts: SvgOptions) -> bool {
    opts.count || sub_robots > MAX_LEGEND_SUB_ROBOTS
}

/// Larger side of each panel, px.
const PANEL: f64 = 400.0;
/// Font sizes, px. A two-panel figure is about 1000 px wide: printed across a page (7 in) its
/// smallest text is 7.5 pt; a one-panel figure (about 510 px) in one column (3.5 in) likewise.
const FONT_TITLE: f64 = 20.0;
const FONT_PANEL: f64 = 17.0;
const FONT_LABEL: f64 = 16.0;
const FONT_TICK: f64 = 15.0;
const FONT_LEGEND: f64 = 15.0;
/// Legend layout under panel (a): entries per row and their pitch, px.
const LEGEND_COLUMNS: usize = 2;
const LEGEND_PITCH: [f64; 2] = [200.0, 24.0];
/// Width of the sub-robots' outlines in panel (a), px: from the first drawn to the last.
const OUTLINE_WIDTH: [f64; 2] = [4.5, 1.5];
/// Dash pattern of boundary pieces on the box: the box clips the workspace there, it is not
/// the workspace's own boundary.
const BOX_DASH: &str = "7 5";

/// Colour of sub-robot i of n: a fixed ten-colour palette, then evenly spaced hues (as hex:
/// some renderers draw `hsl()` black).
pub fn palette(i: usize, n: usize) -> String {
    const TAB10: [&str; 10] = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
        "#bcbd22", "#17becf",
    ];
    if n <= TAB10.len() {
        TAB10[i].to_string()
    } else {
        hsl_hex(i as f64 * 360.0 / n as f64, 0.65, 0.45)
    }
}

/// `#rrggbb` of a colour given by hue (degrees), saturation and lightness (0..1).
fn hsl_hex(h: f64, s: f64, l: f64) -> String {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h.rem_euclid(360.0) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let byte = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    format!("#{:02x}{:02x}{:02x}", byte(r), byte(g), byte(b))
}

/// Sequential colour for a count 0..=max, light to dark (#f7fbff to #2171b5: the largest count
/// stays a mid blue, so that a map where most faces have it is not a block of navy).
fn count_colour(c: usize, max: usize) -> String {
    let t = if max == 0 { 0.0 } else { c as f64 / max as f64 };
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        lerp(247.0, 33.0),
        lerp(251.0, 113.0),
        lerp(255.0, 181.0)
    )
}

/// An empty drawing with a white background.
fn canvas(width: f64, height: f64) -> Document {
    Document::new()
        .set("width", r2(width))
        .set("height", r2(height))
        .set("viewBox", (0, 0, r2(width), r2(height)))
        .add(
            Rectangle::new()
                .set("width", "100%")
                .set("height", "100%")
                .set("fill", "white"),
        )
}

struct Panel {
    x0: f64,
    y0: f64,
    k: f64,
    b: [[f64; 2]; 2],
}

impl Panel {
    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        (
            r2(self.x0 + (p[0] - self.b[0][0]) * self.k),
            r2(self.y0 + (self.b[1][1] - p[1]) * self.k),
        )
    }

    fn width(&self) -> f64 {
        (self.b[0][1] - self.b[0][0]) * self.k
    }

    fn height(&self) -> f64 {
        (self.b[1][1] - self.b[1][0]) * self.k
    }

    /// A large grey word in the middle of the panel (`empty`).
    fn centre_text(&self, text: &str) -> Text {
        Text::new(text)
            .set("x", r2(self.x0 + self.width() / 2.0))
            .set("y", r2(self.y0 + self.height() / 2.0 + FONT_TITLE / 2.0))
            .set("text-anchor", "middle")
            .set("font-family", "sans-serif")
            .set("font-size", 2.0 * FONT_TITLE)
            .set("fill", "#999")
    }
}

/// A figure's bold title, centred at `x`, on the first line.
fn title(text: impl Into<String>, x: f64) -> Text {
    Text::new(text.into())
        .set("x", r2(x))
        .set("y", 30)
        .set("text-anchor", "middle")
        .set("font-family", "sans-serif")
        .set("font-size", FONT_TITLE)
        .set("font-weight", "bold")
}

/// A centred line of panel-sized text (panel titles, subtitles).
fn caption(text: impl Into<String>, x: f64, y: f64) -> Text {
    Text::new(text.into())
        .set("x", r2(x))
        .set("y", r2(y))
        .set("text-anchor", "middle")
        .set("font-family", "sans-serif")
        .set("font-size", FONT_PANEL)
}

/// Rounds pixel coordinates to 0.01 px: smaller files, same picture.
fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn polyline_d(pn: &Panel, pts: &[[f64; 2]], close: bool) -> String {
    let mut d = String::new();
    for (i, p) in pts.iter().enumerate() {
        let (x, y) = pn.px(*p);
        d.push_str(&format!("{}{x} {y}", if i == 0 { "M" } else { "L" }));
    }
    if close {
        d.push('Z');
    }
    d
}

fn loop_d(pn: &Panel, arcs: &[Arc]) -> String {
    let pts: Vec<[f64; 2]> = arcs.iter().flat_map(|a| a.points.iter().copied()).collect();
    polyline_d(pn, &pts, true)
}

fn regions_d(pn: &Panel, r: &Regions) -> String {
    let mut d = String::new();
    for g in &r.regions {
        d.push_str(&loop_d(pn, &g.outer));
        for h in &g.holes {
            d.push_str(&loop_d(pn, h));
        }
    }
    d
}

/// The boundary of regions as strokes: arcs on minors solid, arcs on the box dashed. Returns
/// the group and whether any box arc was drawn.
fn boundary_strokes(pn: &Panel, r: &Regions, colour: &str, width: f64) -> (Group, bool) {
    let (mut solid, mut dashed) = (String::new(), String::new());
    for g in &r.regions {
        for lp in std::iter::once(&g.outer).chain(&g.holes) {
            for a in lp {
                let d = polyline_d(pn, &a.points, false);
                match a.label {
                    ArcLabel::Minor(_) => solid.push_str(&d),
                    ArcLabel::Box(_) => dashed.push_str(&d),
                }
            }
        }
    }
    let mut grp = Group::new()
        .set("fill", "none")
        .set("stroke", colour)
        .set("stroke-width", width)
        .set("stroke-linejoin", "round");
    let boxed = !dashed.is_empty();
    if !solid.is_empty() {
        grp = grp.add(SvgPath::new().set("d", solid));
    }
    if boxed {
        grp = grp.add(
            SvgPath::new()
                .set("d", dashed)
                .set("stroke-dasharray", BOX_DASH),
        );
    }
    (grp, boxed)
}

fn nice_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    let dec = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{:.*}", dec, v);
    if s.starts_with("-0") && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

/// Ticks closer than this fraction of a step to the box's end are drawn (rounding of the sum).
const TICK_SLACK: f64 = 1e-9;

fn axes(pn: &Panel, names: [&str; 2]) -> Group {
    let mut g = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", FONT_TICK)
        .set("fill", "#222");
    g = g.add(
        Rectangle::new()
            .set("x", r2(pn.x0))
            .set("y", r2(pn.y0))
            .set("width", r2(pn.width()))
            .set("height", r2(pn.height()))
            .set("fill", "none")
            .set("stroke", "#333")
            .set("stroke-width", 1),
    );
    for ax in 0..2 {
        let (lo, hi) = (pn.b[ax][0], pn.b[ax][1]);
        let step = nice_step(hi - lo);
        let mut v = (lo / step).ceil() * step;
        while v <= hi + TICK_SLACK * step {
            let (x, y, x2, y2, tx, ty, anchor) = if ax == 0 {
                let (x, y) = pn.px([v, pn.b[1][0]]);
                (x, y, x, y + 5.0, x, y + 6.0 + FONT_TICK, "middle")
            } else {
                let (x, y) = pn.px([pn.b[0][0], v]);
                (x, y, x - 5.0, y, x - 8.0, y + FONT_TICK / 3.0, "end")
            };
            g = g.add(
                Line::new()
                    .set("x1", x)
                    .set("y1", y)
                    .set("x2", x2)
                    .set("y2", y2)
                    .set("stroke", "#333"),
            );
            g = g.add(
                Text::new(fmt_tick(v, step))
                    .set("x", r2(tx))
                    .set("y", r2(ty))
                    .set("text-anchor", anchor),
            );
            v += step;
        }
    }
    let (cx, by) = (
        pn.x0 + pn.width() / 2.0,
        pn.y0 + pn.height() + 12.0 + 2.0 * FONT_TICK,
    );
    g = g.add(
        Text::new(format!("{} (m)", names[0]))
            .set("x", r2(cx))
            .set("y", r2(by))
            .set("font-size", FONT_LABEL)
            .set("text-anchor", "middle"),
    );
    let (lx, ly) = (pn.x0 - 62.0, pn.y0 + pn.height() / 2.0);
    g.add(
        Text::new(format!("{} (m)", names[1]))
            .set("x", r2(lx))
            .set("y", r2(ly))
            .set("font-size", FONT_LABEL)
            .set("text-anchor", "middle")
            .set("transform", format!("rotate(-90 {} {})", r2(lx), r2(ly))),
    )
}

/// Every traced branch of every minor, thin and light grey: the candidate curves under a panel.
fn candidate_curves(pn: &Panel, s: &SliceResult) -> Group {
    let mut g = Group::new()
        .set("fill", "none")
        .set("stroke", "#c4c4c4")
        .set("stroke-width", 0.7);
    for m in &s.minors {
        for b in &m.branches {
            g = g.add(SvgPath::new().set("d", polyline_d(pn, &b.points, false)));
        }
    }
    g
}

/// The faces coloured by how many sub-robots contain them, over the faint candidate curves, with
/// the union's outline on top.
fn count_map(pn: &Panel, s: &SliceResult) -> (Group, usize) {
    let max = s.faces.iter().map(|f| f.count).max().unwrap_or(0);
    // The candidate curves faint and under the map (the faces' own edges are not drawn, so the
    // triangulation of the arrangement does not show), then the union's outline on top.
    let curves = candidate_curves(pn, s);
    let mut faces = Group::new().set("stroke", "none").set("fill-opacity", 0.85);
    for f in &s.faces {
        faces = faces.add(
            SvgPath::new()
                .set("d", loop_d(pn, &f.boundary))
                .set("fill", count_colour(f.count, max)),
        );
    }
    let outline = SvgPath::new()
        .set("d", regions_d(pn, &s.workspace))
        .set("fill", "none")
        .set("stroke", "#1a3d6d")
        .set("stroke-width", 1.5);
    (Group::new().add(curves).add(faces).add(outline), max)
}

/// The count map's key: a swatch per count, `0 … max` (at most 12 swatches, evenly spaced).
fn count_key(x0: f64, y: f64, max: usize) -> Group {
    let mut lg = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", FONT_LEGEND);
    lg = lg.add(
        Text::new("sub-robots containing the face:")
            .set("x", r2(x0))
            .set("y", r2(y + 12.0)),
    );
    // A colour bar from 0 to the largest count, ticked at about a dozen counts.
    let yy = y + 20.0;
    let ramp = LinearGradient::new()
        .set("id", COUNT_RAMP_ID)
        .set("x1", 0)
        .set("x2", 1)
        .set("y1", 0)
        .set("y2", 0)
        .add(
            Stop::new()
                .set("offset", 0)
                .set("stop-color", count_colour(0, max)),
        )
        .add(
            Stop::new()
                .set("offset", 1)
                .set("stop-color", count_colour(max, max)),
        );
    lg = lg.add(Definitions::new().add(ramp)).add(
        Rectangle::new()
            .set("x", r2(x0))
            .set("y", r2(yy))
            .set("width", COUNT_BAR_WIDTH)
            .set("height", 14)
            .set("fill", format!("url(#{COUNT_RAMP_ID})"))
            .set("stroke", "#666"),
    );
    let step = max.div_ceil(11).max(1);
    let counts: Vec<usize> = (0..=max)
        .step_by(step)
        .chain((max % step != 0).then_some(max))
        .collect();
    let mut ticks = Group::new().set("stroke", "#666").set("stroke-width", 1);
    let mut labels = Group::new().set("text-anchor", "middle");
    for &c in &counts {
        let x = x0 + COUNT_BAR_WIDTH * if max == 0 { 0.0 } else { c as f64 / max as f64 };
        ticks = ticks.add(
            Line::new()
                .set("x1", r2(x))
                .set("x2", r2(x))
                .set("y1", r2(yy + 14.0))
                .set("y2", r2(yy + 18.0)),
        );
        labels = labels.add(
            Text::new(format!("{c}"))
                .set("x", r2(x))
                .set("y", r2(yy + 18.0 + FONT_LEGEND)),
        );
    }
    lg.add(ticks).add(labels)
}

/// The count map's colour bar: its width (px) and its gradient's id.
const COUNT_BAR_WIDTH: f64 = 360.0;
const COUNT_RAMP_ID: &str = "count-ramp";

/// Groups of the nonempty sub-robots whose regions coincide (symmetric robots: ipanema1's pairs):
/// the same number of regions, the same area to 1e-9 of it and the same bounding box to the
/// tolerance. Each group is one legend entry, "without cable 3 = without cable 7 (same region)".
fn coinciding_groups(s: &SliceResult, nonempty: &[usize]) -> Vec<Vec<usize>> {
    let bbox = |i: usize| {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for r in &s.sub_robots[i].regions.regions {
            for a in &r.outer {
                for p in &a.points {
                    b = [
                        b[0].min(p[0]),
                        b[1].max(p[0]),
                        b[2].min(p[1]),
                        b[3].max(p[1]),
                    ];
                }
            }
        }
        b
    };
    let boxes: Vec<[f64; 4]> = (0..s.sub_robots.len()).map(bbox).collect();
    let same = |i: usize, j: usize| {
        let (ri, rj) = (&s.sub_robots[i].regions, &s.sub_robots[j].regions);
        let (bi, bj) = (boxes[i], boxes[j]);
        ri.regions.len() == rj.regions.len()
            && (ri.area - rj.area).abs() <= 1e-9 * ri.area.abs().max(rj.area.abs())
            && bi
                .iter()
                .zip(&bj)
                .all(|(x, y)| (x - y).abs() <= 2.0 * s.tolerance)
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in nonempty {
        match groups.iter_mut().find(|g| same(g[0], i)) {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
}

/// Legend places of the groups: a single entry takes one of the [`LEGEND_COLUMNS`] columns, a
/// merged one a whole row. Returns `(row, column)` per group and the rows used.
fn legend_layout(groups: &[Vec<usize>]) -> (Vec<(usize, usize)>, usize) {
    let (mut row, mut col) = (0, 0);
    let mut at = Vec::with_capacity(groups.len());
    for g in groups {
        if g.len() > 1 && col > 0 {
            row += 1;
            col = 0;
        }
        at.push((row, col));
        if g.len() > 1 {
            row += 1;
            col = 0;
        } else {
            col += 1;
            if col == LEGEND_COLUMNS {
                row += 1;
                col = 0;
            }
        }
    }
    (at, row + usize::from(col > 0))
}

/// The label of a sub-robot in the legend: which cables it leaves out.
fn sub_robot_label(removed: &[usize]) -> String {
    let removed: Vec<String> = removed.iter().map(|c| c.to_string()).collect();
    match removed.len() {
        0 => "all cables".to_string(),
        1 => format!("without cable {}", removed[0]),
        _ => format!("without cables {}", removed.join(",")),
    }
}

/// Writes the slice as SVG: (a) each nonempty sub-robot's region in its colour (fills first,
/// outlines on top, so overlaps stay visible) with the candidate curves and active points, or,
/// with more than [`MAX_LEGEND_SUB_ROBOTS`] sub-robots, the count map; (b) the union with its
/// boundary and active intersection points (or, with `count`, the count map). Boundary pieces
/// on the box are dashed; an empty workspace says so.
pub fn write_slice_svg(s: &SliceResult, mut w: impl Write, opts: SvgOptions) -> io::Result<()> {
    let names = [s.axes[0].name(), s.axes[1].name()];
    let span = [
        s.bounds[0][1] - s.bounds[0][0],
        s.bounds[1][1] - s.bounds[1][0],
    ];
    let k = PANEL / span[0].max(span[1]);
    let (pw, ph) = (span[0] * k, span[1] * k);
    let (ml, mt, gap) = (90.0, 70.0, 110.0);
    let nsub = s.sub_robots.len();
    let nonempty: Vec<usize> = (0..nsub)
        .filter(|&i| !s.sub_robots[i].regions.regions.is_empty())
        .collect();
    let many = nsub > MAX_LEGEND_SUB_ROBOTS;
    let map_a = many && !s.faces.is_empty();
    let map_b = opts.count && !many;
    // The legend's groups (only a legend needs them; past MAX_LEGEND_SUB_ROBOTS there is none).
    let groups = if many {
        Vec::new()
    } else {
        coinciding_groups(s, &nonempty)
    };
    let (places, group_rows) = legend_layout(&groups);
    let legend_rows = if many { 2 } else { group_rows + 1 };
    let width = ml + pw + gap + pw + 40.0;
    let legend_y = mt + ph + 30.0 + 2.0 * FONT_TICK;
    let height = legend_y + LEGEND_PITCH[1] * legend_rows as f64 + 20.0;
    let pa = Panel {
        x0: ml,
        y0: mt,
        k,
        b: s.bounds,
    };
    let pb = Panel {
        x0: ml + pw + gap,
        y0: mt,
        k,
        b: s.bounds,
    };
    let mut doc = canvas(width, height);
    let fixed = plane_label(s.fixed, "the (x, y) plane");
    let orient = orientation_label(&s.orientation_deg, "°", "");
    doc = doc.add(title(
        format!("{} — {}{}", s.robot, fixed, orient),
        width / 2.0,
    ));
    let title_a = if map_a {
        format!("(a) faces by number of sub-robots ({nsub} sub-robots)")
    } else {
        "(a) sub-robots and candidate curves".to_string()
    };
    let title_b = if map_b {
        "(b) faces by number of sub-robots"
    } else {
        "(b) workspace (union)"
    };
    for (pn, t) in [(&pa, title_a.as_str()), (&pb, title_b)] {
        doc = doc.add(caption(t, pn.x0 + pn.width() / 2.0, mt - 12.0));
    }
    let mut any_box = false;
    // (a)
    if map_a {
        let (g, max) = count_map(&pa, s);
        doc = doc.add(g).add(count_key(pa.x0, legend_y, max));
    } else {
        doc = doc.add(candidate_curves(&pa, s));
        let colour = |i: usize| {
            if many {
                "#555".to_string()
            } else {
                palette(i, nsub)
            }
        };
        // Every fill first, then every outline and its points on top.
        for &i in &nonempty {
            doc = doc.add(
                SvgPath::new()
                    .set("d", regions_d(&pa, &s.sub_robots[i].regions))
                    .set("fill", colour(i))
                    .set("fill-opacity", 0.12)
                    .set("fill-rule", "evenodd")
                    .set("stroke", "none"),
            );
        }
        // Outlines narrow from the first drawn to the last, so that sub-robots sharing a
        // boundary (symmetric robots have identical regions) show each colour along it.
        let ne = nonempty.len().max(2) - 1;
        for (j, &i) in nonempty.iter().enumerate() {
            let r = &s.sub_robots[i].regions;
            let wide =
                OUTLINE_WIDTH[0] + (OUTLINE_WIDTH[1] - OUTLINE_WIDTH[0]) * j as f64 / ne as f64;
            let (g, boxed) = boundary_strokes(&pa, r, &colour(i), r2(wide));
            any_box |= boxed;
            let mut dots = Group::new().set("fill", colour(i));
            for &(p, _) in &r.corners {
                let (x, y) = pa.px(p);
                dots = dots.add(Circle::new().set("cx", x).set("cy", y).set("r", 3.0));
            }
            doc = doc.add(g).add(dots);
        }
        if nonempty.is_empty() {
            doc = doc.add(pa.centre_text("empty"));
        }
        // Legend: the nonempty sub-robots, and how many are empty.
        let mut lg = Group::new()
            .set("font-family", "sans-serif")
            .set("font-size", FONT_LEGEND);
        let empty = nsub - nonempty.len();
        if many {
            lg = lg.add(
                Text::new(format!(
                    "{} of {nsub} sub-robots nonempty (outlines; faces not computed)",
                    nonempty.len()
                ))
                .set("x", r2(pa.x0))
                .set("y", r2(legend_y + 12.0)),
            );
        } else {
            for (g, &(row, col)) in groups.iter().zip(&places) {
                let x = pa.x0 + col as f64 * LEGEND_PITCH[0];
                let y = legend_y + row as f64 * LEGEND_PITCH[1];
                // One swatch per sub-robot of the group, side by side.
                let swatch = 20.0 / g.len() as f64;
                for (n, &i) in g.iter().enumerate() {
                    let x0 = x + n as f64 * swatch;
                    lg = lg.add(
                        Line::new()
                            .set("x1", r2(x0))
                            .set("y1", r2(y + 7.0))
                            .set("x2", r2(x0 + swatch))
                            .set("y2", r2(y + 7.0))
                            .set("stroke", palette(i, nsub))
                            .set("stroke-width", 3.5),
                    );
                }
                let mut by_cable: Vec<&Vec<usize>> =
                    g.iter().map(|&i| &s.sub_robots[i].removed).collect();
                by_cable.sort();
                let names: Vec<String> = by_cable.into_iter().map(|r| sub_robot_label(r)).collect();
                let text = if g.len() > 1 {
                    format!("{} (same region)", names.join(" = "))
                } else {
                    names.join("")
                };
                lg = lg.add(
                    Text::new(text)
                        .set("x", r2(x + 26.0))
                        .set("y", r2(y + 12.0)),
                );
            }
            if empty > 0 {
                let y = legend_y + group_rows as f64 * LEGEND_PITCH[1];
                let text = if nonempty.is_empty() {
                    format!("all {nsub} sub-robots are empty in this slice")
                } else {
                    format!("{empty} of {nsub} sub-robots empty in this slice (not drawn)")
                };
                lg = lg.add(
                    Text::new(text)
                        .set("x", r2(pa.x0))
                        .set("y", r2(y + 12.0))
                        .set("fill", "#555"),
                );
            }
        }
        doc = doc.add(lg);
    }
    // (b)
    if map_b {
        let (g, max) = count_map(&pb, s);
        doc = doc.add(g).add(count_key(pb.x0, legend_y, max));
    } else if s.workspace.regions.is_empty() {
        doc = doc.add(pb.centre_text("empty"));
    } else {
        doc = doc.add(
            SvgPath::new()
                .set("d", regions_d(&pb, &s.workspace))
                .set("fill", "#4a90d9")
                .set("fill-opacity", 0.35)
                .set("fill-rule", "evenodd")
                .set("stroke", "none"),
        );
        let (g, boxed) = boundary_strokes(&pb, &s.workspace, "#1a3d6d", 2.0);
        any_box |= boxed;
        doc = doc.add(g);
    }
    let mut dots = Group::new().set("fill", "#000");
    for i in s.intersections.iter().filter(|i| i.active) {
        let (x, y) = pb.px(i.point);
        dots = dots.add(Circle::new().set("cx", x).set("cy", y).set("r", 3.2));
    }
    doc = doc.add(dots);
    if any_box && !map_b {
        let y = legend_y;
        doc = doc.add(
            Group::new()
                .set("font-family", "sans-serif")
                .set("font-size", FONT_LEGEND)
                .add(
                    Line::new()
                        .set("x1", r2(pb.x0))
                        .set("y1", r2(y + 7.0))
                        .set("x2", r2(pb.x0 + 28.0))
                        .set("y2", r2(y + 7.0))
                        .set("stroke", "#1a3d6d")
                        .set("stroke-width", 2)
                        .set("stroke-dasharray", BOX_DASH),
                )
                .add(
                    Text::new("on the box: clipped, not a workspace boundary")
                        .set("x", r2(pb.x0 + 34.0))
                        .set("y", r2(y + 12.0)),
                ),
        );
    }
    doc = doc.add(axes(&pa, names)).add(axes(&pb, names));
    svg::write(&mut w, &doc)?;
    w.write_all(b"\n")
}

/// Writes a grid or ray slice as SVG: the inside runs filled (rows of grid cells, or ray
/// intervals), the sampled boundary on top, with the same axes and title as a traced slice.
pub fn write_sampled_svg(s: &SampledSlice, mut w: impl Write) -> io::Result<()> {
    let names = [s.axes[0].name(), s.axes[1].name()];
    let span = [
        s.bounds[0][1] - s.bounds[0][0],
        s.bounds[1][1] - s.bounds[1][0],
    ];
    let k = PANEL / span[0].max(span[1]);
    let (pw, ph) = (span[0] * k, span[1] * k);
    let (ml, mt) = (90.0, 110.0);
    let (width, height) = (ml + pw + 30.0, mt + ph + 30.0 + 2.0 * FONT_TICK + 20.0);
    let pn = Panel {
        x0: ml,
        y0: mt,
        k,
        b: s.bounds,
    };
    let fixed = plane_label(s.fixed, "the (x, y) plane");
    let orient = orientation_label(&s.orientation_deg, "°", "");
    let method = if s.method == "grid" {
        format!(
            "{n} × {n} points, spacing {:.3} mm",
            s.spacing * 1e3,
            n = s.resolution
        )
    } else {
        format!("{} rays, spacing {:.3} mm", s.resolution, s.spacing * 1e3)
    };
    let mut doc = canvas(width, height)
        .add(title(format!("{} — {}", s.robot, fixed), width / 2.0))
        .add(caption(orient.trim_start_matches(", "), width / 2.0, 56.0))
        .add(caption(
            format!("method {}: {method}", s.method),
            width / 2.0,
            80.0,
        ));
    if s.runs.iter().all(|(_, iv)| iv.is_empty()) {
        doc = doc.add(pn.centre_text("empty"));
    }
    let mut fill = String::new();
    let half = s.spacing / 2.0;
    for (at, ivs) in &s.runs {
        for iv in ivs {
            let (x0, y0) = pn.px([iv[0], at + half]);
            let (x1, y1) = pn.px([iv[1], at - half]);
            fill.push_str(&format!("M{x0} {y0}H{x1}V{y1}H{x0}Z"));
        }
    }
    if !fill.is_empty() {
        doc = doc.add(
            SvgPath::new()
                .set("d", fill)
                .set("fill", "#4a90d9")
                .set("fill-opacity", 0.35),
        );
    }
    let mut g = Group::new()
        .set("fill", "none")
        .set("stroke", "#1a3d6d")
        .set("stroke-width", 1.2);
    for line in &s.boundary {
        g = g.add(SvgPath::new().set("d", polyline_d(&pn, line, false)));
    }
    doc = doc.add(g);
    if s.boundary.is_empty() && s.boundary_points.len() <= 20_000 {
        let mut dots = Group::new().set("fill", "#1a3d6d");
        for p in &s.boundary_points {
            let (x, y) = pn.px(*p);
            dots = dots.add(Circle::new().set("cx", x).set("cy", y).set("r", 1.2));
        }
        doc = doc.add(dots);
    }
    doc = doc.add(axes(&pn, names));
    svg::write(&mut w, &doc)?;
    w.write_all(b"\n")
}

/// Direction the isometric panel of [`write_mesh_svg`] is seen from (a three-quarter view from
/// the front right, above).
const VIEW_FROM: [f64; 3] = [1.0, -1.3, 0.9];

/// Writes a preview of a mesh as SVG, the way the paper's Fig. 4 shows a workspace: (a) a
/// three-quarter view and (b) the top view, faces sorted back to front and shaded by their
/// normals, each patch (minor or box face) in its colour, creases (edges between patches)
/// drawn dark; the box in grey with its extent in metres; the title gives robot, orientation
/// and volume.
pub fn write_mesh_svg(mesh: &crate::mesh::Mesh, mut w: impl Write) -> io::Result<()> {
    use crate::mesh::PatchLabel;
    use crate::poly::{cross, dot, norm, sub};
    let unit = |a: [f64; 3]| {
        let n = norm(a);
        a.map(|x| x / n)
    };
    // Patch colours: by area, largest first.
    let mut patches = mesh.patch_areas();
    patches.sort_by(|a, b| b.1.total_cmp(&a.1));
    let minors: Vec<PatchLabel> = patches
        .iter()
        .map(|p| p.0)
        .filter(|l| matches!(l, PatchLabel::Minor(_)))
        .collect();
    let colour = |l: PatchLabel| -> [f64; 3] {
        match l {
            PatchLabel::Box(_) => [0.72, 0.72, 0.72],
            PatchLabel::Minor(_) => {
                let i = minors.iter().position(|&m| m == l).unwrap_or(0);
                let hex = palette(i % 10, 10);
                let c =
                    |k: usize| u8::from_str_radix(&hex[1 + 2 * k..3 + 2 * k], 16).unwrap_or(128);
                [c(0), c(1), c(2)].map(|x| x as f64 / 255.0)
            }
        }
    };
    // Edges between triangles of different patches are creases.
    let mut owner: std::collections::HashMap<(u32, u32), PatchLabel> = Default::default();
    for (t, l) in mesh.triangles.iter().zip(&mesh.labels) {
        for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            owner.insert(e, *l);
        }
    }
    let crease = |a: u32, b: u32, l: PatchLabel| owner.get(&(b, a)).is_some_and(|&m| m != l);
    let b = mesh.bounds;
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|c| [b[0][c & 1], b[1][(c >> 1) & 1], b[2][(c >> 2) & 1]])
        .collect();
    let side = 440.0;
    let (ml, mt, gap) = (150.0, 96.0, 150.0);
    let width = ml + 2.0 * side + gap + 150.0;
    // The legend under the views: the largest patches by their cable sets, and the box faces.
    let shown: Vec<(PatchLabel, f64)> = patches
        .iter()
        .filter(|p| matches!(p.0, PatchLabel::Minor(_)))
        .take(MESH_LEGEND_PATCHES)
        .copied()
        .collect();
    let box_area: f64 = patches
        .iter()
        .filter(|p| matches!(p.0, PatchLabel::Box(_)))
        .map(|p| p.1)
        .sum();
    let hidden = minors.len() - shown.len();
    let entries = shown.len() + usize::from(box_area > 0.0) + usize::from(hidden > 0);
    let legend_rows = entries.div_ceil(MESH_LEGEND_COLUMNS);
    let legend_y = mt + side + 70.0;
    let height = legend_y + 30.0 + LEGEND_PITCH[1] * legend_rows as f64 + 10.0;
    let mut doc = canvas(width, height);
    let orient = orientation_label(&mesh.orientation_deg, "°", "");
    doc = doc
        .add(title(
            format!("{} — constant-orientation workspace{}", mesh.robot, orient),
            width / 2.0,
        ))
        .add(caption(
            format!(
                "volume {:.6} m³, surface {:.4} m², {} triangles",
                mesh.volume(),
                mesh.area(),
                mesh.triangles.len()
            ),
            width / 2.0,
            56.0,
        ));
    let views: [([f64; 3], [f64; 3], &str); 2] = [
        (
            unit(VIEW_FROM),
            [0.0, 0.0, 1.0],
            "(a) view from the front right",
        ),
        (
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            "(b) top view (x right, y up)",
        ),
    ];
    let light = unit([0.4, -0.5, 1.0]);
    for (vi, (from, up0, title)) in views.iter().enumerate() {
        let f = from.map(|x| -x);
        let right = unit(cross(f, *up0));
        let up = cross(right, f);
        let proj = |p: [f64; 3]| (dot(p, right), dot(p, up));
        let pts: Vec<(f64, f64)> = corners.iter().map(|&c| proj(c)).collect();
        let (x0, x1) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (y0, y1) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        let k = side / (x1 - x0).max(y1 - y0);
        let ox = ml + vi as f64 * (side + gap) + (side - (x1 - x0) * k) / 2.0;
        let oy = mt + (side - (y1 - y0) * k) / 2.0;
        let px = |p: [f64; 3]| {
            let (x, y) = proj(p);
            (r2(ox + (x - x0) * k), r2(oy + (y1 - y) * k))
        };
        doc = doc.add(caption(
            *title,
            ml + vi as f64 * (side + gap) + side / 2.0,
            mt - 14.0,
        ));
        // The box, behind everything.
        let mut boxg = Group::new()
            .set("stroke", "#bbb")
            .set("stroke-width", 1)
            .set("fill", "none");
        for a in 0..8usize {
            for bit in [1usize, 2, 4] {
                let c = a | bit;
                if c != a {
                    let (p, q) = (px(corners[a]), px(corners[c]));
                    boxg = boxg.add(
                        Line::new()
                            .set("x1", p.0)
                            .set("y1", p.1)
                            .set("x2", q.0)
                            .set("y2", q.1),
                    );
                }
            }
        }
        doc = doc.add(boxg);
        // Faces seen from outside, far to near.
        let mut order: Vec<(f64, usize)> = mesh
            .triangles
            .iter()
            .enumerate()
            .filter_map(|(i, t)| {
                let [a, bb, c] = t.map(|j| mesh.vertices[j as usize]);
                let n = cross(sub(bb, a), sub(c, a));
                (dot(n, f) < 0.0).then(|| {
                    let m = [0, 1, 2].map(|x| (a[x] + bb[x] + c[x]) / 3.0);
                    (dot(m, f), i)
                })
            })
            .collect();
        order.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        // Each triangle stroked in its own fill, wide enough to close the anti-aliasing seams
        // between neighbours: the patches show, not the triangulation.
        let mut g = Group::new()
            .set("stroke-linejoin", "round")
            .set("stroke-width", 0.9);
        // Tens of thousands of elements: written as the text the svg crate makes of them
        // (attributes in name order, one per line), without building each as a node.
        use std::fmt::Write as _;
        let mut body = String::new();
        for (_, i) in order {
            let t = mesh.triangles[i];
            let l = mesh.labels[i];
            let [a, bb, c] = t.map(|j| mesh.vertices[j as usize]);
            let n = unit(cross(sub(bb, a), sub(c, a)));
            let shade = 0.45 + 0.55 * dot(n, light).max(0.0);
            let col = colour(l).map(|x| (x * shade * 255.0).round().clamp(0.0, 255.0) as u8);
            let hex = format!("#{:02x}{:02x}{:02x}", col[0], col[1], col[2]);
            let (p0, p1, p2) = (px(a), px(bb), px(c));
            if !body.is_empty() {
                body.push('\n');
            }
            let _ = write!(
                body,
                r#"<path d="M{} {}L{} {}L{} {}Z" fill="{hex}" stroke="{hex}"/>"#,
                p0.0, p0.1, p1.0, p1.1, p2.0, p2.1
            );
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                if crease(u, v, l) {
                    let (p, q) = (px(mesh.vertices[u as usize]), px(mesh.vertices[v as usize]));
                    let _ = write!(
                        body,
                        "\n<line stroke=\"#222\" stroke-width=\"1.1\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>",
                        p.0, q.0, p.1, q.1
                    );
                }
            }
        }
        if !body.is_empty() {
            g = g.add(svg::node::Blob::new(body));
        }
        doc = doc.add(g);
        if vi == 1 {
            // The top view is the box's (x, y) rectangle: ticks and axis names as in a slice.
            let pn = Panel {
                x0: ox,
                y0: oy,
                k,
                b: [b[0], b[1]],
            };
            doc = doc.add(axes(&pn, ["x", "y"]));
            continue;
        }
        // The box's extent: each axis named beside the middle of the box edge along it that
        // lies farthest out in the view (on the box's outline, so clear of the mesh), with its
        // range.
        let mut lg = Group::new()
            .set("font-family", "sans-serif")
            .set("font-size", FONT_TICK)
            .set("fill", "#444");
        let mid_box = [0, 1, 2].map(|k| (b[k][0] + b[k][1]) / 2.0);
        let c = px(mid_box);
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            if vi == 1 && axis == 2 {
                continue;
            }
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut best = (f64::MIN, (0.0, 0.0));
            for (iu, iv) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let mut m = mid_box;
                m[u] = b[u][iu];
                m[v] = b[v][iv];
                let q = px(m);
                let d = (q.0 - c.0).powi(2) + (q.1 - c.1).powi(2);
                if d > best.0 + 1e-6 {
                    best = (d, q);
                }
            }
            let q = best.1;
            let (dx, dy) = (q.0 - c.0, q.1 - c.1);
            let len = (dx * dx + dy * dy).sqrt().max(1.0);
            let anchor = if dx < -len / 4.0 {
                "end"
            } else if dx > len / 4.0 {
                "start"
            } else {
                "middle"
            };
            lg = lg.add(
                Text::new(format!(
                    "{name} {} … {} m",
                    fmt_tick(b[axis][0], 0.01),
                    fmt_tick(b[axis][1], 0.01)
                ))
                .set("x", r2(q.0 + 8.0 * dx / len))
                .set(
                    "y",
                    r2(q.1 + 8.0 * dy / len + FONT_TICK / 3.0 + 4.0 * dy.signum()),
                )
                .set("text-anchor", anchor),
            );
        }
        doc = doc.add(lg);
    }
    // The legend: a swatch (unshaded colour) and the cable set of each of the largest patches.
    let mut lg = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", FONT_LEGEND);
    lg = lg.add(
        Text::new(if mesh.triangles.is_empty() {
            "empty: no pose of this orientation is wrench-closed in the box".to_string()
        } else {
            "surfaces (largest first), on the minor of the cables:".to_string()
        })
        .set("x", r2(ml))
        .set("y", r2(legend_y + 12.0)),
    );
    let hex = |c: [f64; 3]| {
        let c = c.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8);
        format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
    };
    let mut items: Vec<(Option<String>, String)> = shown
        .iter()
        .map(|&(l, area)| {
            let cables = match l {
                PatchLabel::Minor(k) => mesh
                    .minor_cables
                    .get(k)
                    .map(|c| {
                        c.iter()
                            .map(|x| x.to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .unwrap_or_default(),
                PatchLabel::Box(_) => String::new(),
            };
            (
                Some(hex(colour(l))),
                format!("cables {cables} ({area:.3} m²)"),
            )
        })
        .collect();
    if box_area > 0.0 {
        items.push((
            Some(hex([0.72, 0.72, 0.72])),
            format!("box faces, clipped ({box_area:.3} m²)"),
        ));
    }
    if hidden > 0 {
        items.push((
            None,
            format!("… and {hidden} smaller surface(s); colours repeat"),
        ));
    }
    let pitch = (width - ml) / MESH_LEGEND_COLUMNS as f64;
    for (i, (swatch, text)) in items.into_iter().enumerate() {
        let x = ml + (i % MESH_LEGEND_COLUMNS) as f64 * pitch;
        let y = legend_y + 24.0 + (i / MESH_LEGEND_COLUMNS) as f64 * LEGEND_PITCH[1];
        if let Some(fill) = swatch {
            lg = lg.add(
                Rectangle::new()
                    .set("x", r2(x))
                    .set("y", r2(y))
                    .set("width", 14)
                    .set("height", 14)
                    .set("fill", fill)
                    .set("stroke", "#444"),
            );
        }
        lg = lg.add(
            Text::new(text)
                .set("x", r2(x + 20.0))
                .set("y", r2(y + 12.0)),
        );
    }
    doc = doc.add(lg);
    svg::write(&mut w, &doc)?;
    w.write_all(b"\n")
}

/// The mesh preview's legend: this many of the largest patches by name (the palette has ten
/// colours), in this many columns.
const MESH_LEGEND_PATCHES: usize = 10;
const MESH_LEGEND_COLUMNS: usize = 3;

/// The largest number of facets named in a feasible slice's legend (the rest are counted).
const MAX_FACET_LEGEND: usize = 12;

/// Writes a slice of the wrench-feasible workspace: the feasible region filled, its boundary
/// coloured by the facet (cable subset and side) that binds along it, the controllable
/// workspace's outline (`controllable`, when given) dashed over it for reference; the title gives
/// robot, plane and orientation, the captions the limits and the required wrench set.
pub fn write_feasible_svg(
    s: &crate::feasible::FeasibleSlice,
    controllable: Option<&Regions>,
    mut w: impl Write,
) -> io::Result<()> {
    let names = [s.axes[0].name(), s.axes[1].name()];
    let span = [
        s.bounds[0][1] - s.bounds[0][0],
        s.bounds[1][1] - s.bounds[1][0],
    ];
    let k = PANEL / span[0].max(span[1]);
    let (pw, ph) = (span[0] * k, span[1] * k);
    let (ml, mt) = (90.0, 130.0);
    let nf = s.facets.len();
    let shown = nf.min(MAX_FACET_LEGEND);
    let legend_rows = shown.div_ceil(2) + 2;
    let width = (ml + pw + 40.0).max(760.0);
    let legend_y = mt + ph + 30.0 + 2.0 * FONT_TICK;
    let height = legend_y + LEGEND_PITCH[1] * legend_rows as f64 + 20.0;
    let pn = Panel {
        x0: ((width - pw) / 2.0).max(ml),
        y0: mt,
        k,
        b: s.bounds,
    };
    let fixed = plane_label(s.fixed, "the (x, y) plane");
    let orient = orientation_label(&s.orientation_deg, "°", "");
    let req = &s.required;
    let (lo, hi) = req
        .limits
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), l| {
            (a.min(l[0]), b.max(l[1]))
        });
    // A caption is read, not parsed: six significant digits (a limit or payload of a generated
    // design, 107.62654284108301 N, ran off the figure's sides).
    let fig = |x: f64| crate::error::short(format!("{x:.5e}").parse().unwrap_or(x));
    let mut wrench = Vec::new();
    if let Some(m) = s.spec.payload {
        wrench.push(format!("payload {} kg", fig(m)));
    }
    if !s.spec.wrenches.is_empty() {
        wrench.push(format!("hull of {} wrench(es)", s.spec.wrenches.len()));
    }
    if s.spec.wrench_box.is_some() {
        wrench.push("a box of wrenches".to_string());
    }
    if wrench.is_empty() {
        wrench.push("zero wrench".to_string());
    }
    let mut doc = canvas(width, height)
        .add(title(
            format!("{} — {}{}", s.robot, fixed, orient),
            width / 2.0,
        ))
        .add(caption(
            format!(
                "wrench-feasible workspace: tensions in [{}, {}] N; {}",
                fig(lo),
                fig(hi),
                wrench.join(", ")
            ),
            width / 2.0,
            58.0,
        ))
        .add(caption(
            format!(
                "area {:.6} m²{}",
                s.workspace.area,
                controllable.map_or(String::new(), |c| format!(
                    " (controllable workspace, dashed: {:.6} m²)",
                    c.area
                ))
            ),
            width / 2.0,
            84.0,
        ));
    if s.workspace.regions.is_empty() {
        doc = doc.add(pn.centre_text("empty"));
    } else {
        doc = doc.add(
            SvgPath::new()
                .set("d", regions_d(&pn, &s.workspace))
                .set("fill", "#4a90d9")
                .set("fill-opacity", 0.3)
                .set("fill-rule", "evenodd")
                .set("stroke", "none"),
        );
    }
    // The boundary by facet: one path per facet, in the order of `facets`.
    let mut by_facet = vec![String::new(); nf];
    let mut boxed = String::new();
    for r in &s.workspace.regions {
        for lp in std::iter::once(&r.outer).chain(&r.holes) {
            for a in lp {
                let d = polyline_d(&pn, &a.points, false);
                match a.label {
                    ArcLabel::Minor(i) if i < nf => by_facet[i].push_str(&d),
                    _ => boxed.push_str(&d),
                }
            }
        }
    }
    let mut g = Group::new()
        .set("fill", "none")
        .set("stroke-width", 1.8)
        .set("stroke-linejoin", "round");
    for (i, d) in by_facet.iter().enumerate() {
        if !d.is_empty() {
            g = g.add(
                SvgPath::new()
                    .set("d", d.clone())
                    .set("stroke", palette(i.min(MAX_FACET_LEGEND), shown + 1)),
            );
        }
    }
    if !boxed.is_empty() {
        g = g.add(
            SvgPath::new()
                .set("d", boxed)
                .set("stroke", "#1a3d6d")
                .set("stroke-dasharray", BOX_DASH),
        );
    }
    doc = doc.add(g);
    if let Some(c) = controllable {
        let mut d = String::new();
        for r in &c.regions {
            for lp in std::iter::once(&r.outer).chain(&r.holes) {
                d.push_str(&loop_d(&pn, lp));
            }
        }
        if !d.is_empty() {
            doc = doc.add(
                SvgPath::new()
                    .set("d", d)
                    .set("fill", "none")
                    .set("stroke", "#333")
                    .set("stroke-width", 1.0)
                    .set("stroke-dasharray", "6 4"),
            );
        }
    }
    doc = doc.add(axes(&pn, names));
    // Legend: the facets binding along the boundary.
    let mut lg = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", FONT_LEGEND);
    for (i, f) in s.facets.iter().take(shown).enumerate() {
        let (col, row) = (i % 2, i / 2);
        let x = ml + col as f64 * LEGEND_PITCH[0];
        let y = legend_y + row as f64 * LEGEND_PITCH[1];
        let cables: Vec<String> = f.cables.iter().map(|c| c.to_string()).collect();
        lg = lg
            .add(
                Line::new()
                    .set("x1", r2(x))
                    .set("y1", r2(y - 5.0))
                    .set("x2", r2(x + 22.0))
                    .set("y2", r2(y - 5.0))
                    .set("stroke", palette(i, shown + 1))
                    .set("stroke-width", 3),
            )
            .add(
                Text::new(format!(
                    "facet {{{}}} {}",
                    cables.join(","),
                    if f.sign > 0 { "+" } else { "−" }
                ))
                .set("x", r2(x + 30.0))
                .set("y", r2(y)),
            );
    }
    let more_y = legend_y + shown.div_ceil(2) as f64 * LEGEND_PITCH[1];
    if nf > shown {
        lg = lg.add(
            Text::new(format!("… and {} more facets", nf - shown))
                .set("x", r2(ml))
                .set("y", r2(more_y)),
        );
    }
    doc = doc.add(lg);
    svg::write(&mut w, &doc)?;
    w.write_all(b"\n")
}
