//! SVG figures: the slice in the paper's Fig. 3 layout (sub-robots, and the union with its
//! corners), and sampled slices with the same axes. Deterministic: coordinates are rounded to
//! hundredths of a pixel and every element is written in a fixed order.

use crate::sampled::SampledSlice;
use crate::slice::arrangement::{Arc, Regions};
use crate::slice::{orientation_label, plane_label, SliceResult};
use std::io::{self, Write};
use svg::node::element::{Circle, Group, Line, Path as SvgPath, Rectangle, Text};
use svg::Document;

/// Options for [`write_slice_svg`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SvgOptions {
    /// Colour each face of the arrangement by how many sub-robots contain it (needs the slice
    /// computed with `faces`).
    pub count: bool,
}

/// Colour of sub-robot i of n: a fixed ten-colour palette, then evenly spaced hues.
pub fn palette(i: usize, n: usize) -> String {
    const TAB10: [&str; 10] = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
        "#bcbd22", "#17becf",
    ];
    if n <= TAB10.len() {
        TAB10[i].to_string()
    } else {
        let h = (i as f64 * 360.0 / n as f64).round() as i64;
        format!("hsl({h},65%,45%)")
    }
}

/// Sequential colour for a count 0..=max (white to dark blue).
fn count_colour(c: usize, max: usize) -> String {
    let t = if max == 0 { 0.0 } else { c as f64 / max as f64 };
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        lerp(255.0, 8.0),
        lerp(255.0, 48.0),
        lerp(255.0, 107.0)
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

fn axes(pn: &Panel, names: [&str; 2]) -> Group {
    let mut g = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", 11)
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
        while v <= hi + 1e-9 * step {
            let (x, y, x2, y2, tx, ty, anchor) = if ax == 0 {
                let (x, y) = pn.px([v, pn.b[1][0]]);
                (x, y, x, y + 5.0, x, y + 18.0, "middle")
            } else {
                let (x, y) = pn.px([pn.b[0][0], v]);
                (x, y, x - 5.0, y, x - 8.0, y + 4.0, "end")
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
    let (cx, by) = (pn.x0 + pn.width() / 2.0, pn.y0 + pn.height() + 34.0);
    g = g.add(
        Text::new(format!("{} (m)", names[0]))
            .set("x", r2(cx))
            .set("y", r2(by))
            .set("text-anchor", "middle"),
    );
    let (lx, ly) = (pn.x0 - 44.0, pn.y0 + pn.height() / 2.0);
    g.add(
        Text::new(format!("{} (m)", names[1]))
            .set("x", r2(lx))
            .set("y", r2(ly))
            .set("text-anchor", "middle")
            .set("transform", format!("rotate(-90 {} {})", r2(lx), r2(ly))),
    )
}

/// Writes the slice as SVG: (a) each sub-robot's region in its colour with its curves and active
/// points, (b) the union filled with its boundary and active intersection points (or, with
/// `count`, every face coloured by how many sub-robots contain it).
pub fn write_slice_svg(s: &SliceResult, mut w: impl Write, opts: SvgOptions) -> io::Result<()> {
    let names = [s.axes[0].name(), s.axes[1].name()];
    let span = [
        s.bounds[0][1] - s.bounds[0][0],
        s.bounds[1][1] - s.bounds[1][0],
    ];
    let side = 420.0;
    let k = side / span[0].max(span[1]);
    let (pw, ph) = (span[0] * k, span[1] * k);
    let (ml, mt, gap) = (70.0, 60.0, 90.0);
    let nsub = s.sub_robots.len();
    let legend_rows = nsub.div_ceil(4);
    let width = ml + pw + gap + pw + 30.0;
    let height = mt + ph + 50.0 + 18.0 * legend_rows as f64 + 20.0;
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
    doc = doc.add(
        Text::new(format!("{} — {}{}", s.robot, fixed, orient))
            .set("x", r2(width / 2.0))
            .set("y", 24)
            .set("text-anchor", "middle")
            .set("font-family", "sans-serif")
            .set("font-size", 16)
            .set("font-weight", "bold"),
    );
    for (pn, t) in [
        (&pa, "(a) sub-robots and candidate curves"),
        (
            &pb,
            if opts.count {
                "(b) faces by number of sub-robots"
            } else {
                "(b) workspace (union)"
            },
        ),
    ] {
        doc = doc.add(
            Text::new(t)
                .set("x", r2(pn.x0 + pn.width() / 2.0))
                .set("y", r2(mt - 10.0))
                .set("text-anchor", "middle")
                .set("font-family", "sans-serif")
                .set("font-size", 12),
        );
    }
    // (a) background curves, then each sub-robot's region and boundary.
    let mut bg = Group::new()
        .set("fill", "none")
        .set("stroke", "#bbb")
        .set("stroke-width", 0.6);
    for m in &s.minors {
        for b in &m.branches {
            bg = bg.add(SvgPath::new().set("d", polyline_d(&pa, &b.points, false)));
        }
    }
    doc = doc.add(bg);
    for (i, r) in s.sub_robots.iter().enumerate() {
        let c = palette(i, nsub);
        let d = regions_d(&pa, &r.regions);
        if d.is_empty() {
            continue;
        }
        doc = doc.add(
            SvgPath::new()
                .set("d", d)
                .set("fill", c.clone())
                .set("fill-opacity", 0.12)
                .set("fill-rule", "evenodd")
                .set("stroke", c.clone())
                .set("stroke-width", 1.4),
        );
        let mut dots = Group::new().set("fill", c);
        for &(p, _) in &r.regions.corners {
            let (x, y) = pa.px(p);
            dots = dots.add(Circle::new().set("cx", x).set("cy", y).set("r", 2.6));
        }
        doc = doc.add(dots);
    }
    // (b)
    if opts.count {
        let max = s.faces.iter().map(|f| f.count).max().unwrap_or(0);
        let mut g = Group::new().set("stroke", "#999").set("stroke-width", 0.4);
        for f in &s.faces {
            g = g.add(
                SvgPath::new()
                    .set("d", loop_d(&pb, &f.boundary))
                    .set("fill", count_colour(f.count, max)),
            );
        }
        doc = doc.add(g);
        // Count legend.
        let mut lg = Group::new()
            .set("font-family", "sans-serif")
            .set("font-size", 11);
        for c in 0..=max {
            let x = pb.x0 + c as f64 * 34.0;
            let y = pb.y0 + ph + 44.0;
            lg = lg
                .add(
                    Rectangle::new()
                        .set("x", r2(x))
                        .set("y", r2(y))
                        .set("width", 12)
                        .set("height", 12)
                        .set("fill", count_colour(c, max))
                        .set("stroke", "#666"),
                )
                .add(
                    Text::new(format!("{c}"))
                        .set("x", r2(x + 16.0))
                        .set("y", r2(y + 10.0)),
                );
        }
        doc = doc.add(lg);
    } else {
        let d = regions_d(&pb, &s.workspace);
        if !d.is_empty() {
            doc = doc.add(
                SvgPath::new()
                    .set("d", d)
                    .set("fill", "#4a90d9")
                    .set("fill-opacity", 0.35)
                    .set("fill-rule", "evenodd")
                    .set("stroke", "#1a3d6d")
                    .set("stroke-width", 1.6),
            );
        }
    }
    let mut dots = Group::new().set("fill", "#000");
    for i in s.intersections.iter().filter(|i| i.active) {
        let (x, y) = pb.px(i.point);
        dots = dots.add(Circle::new().set("cx", x).set("cy", y).set("r", 2.8));
    }
    doc = doc.add(dots);
    doc = doc.add(axes(&pa, names)).add(axes(&pb, names));
    // Legend of sub-robots.
    let mut lg = Group::new()
        .set("font-family", "sans-serif")
        .set("font-size", 11);
    for (i, r) in s.sub_robots.iter().enumerate() {
        let (row, col) = (i / 4, i % 4);
        let x = pa.x0 + col as f64 * 120.0;
        let y = mt + ph + 44.0 + row as f64 * 18.0;
        let removed: Vec<String> = r.removed.iter().map(|c| c.to_string()).collect();
        let label = if r.removed.is_empty() {
            "all cables".to_string()
        } else if r.removed.len() == 1 {
            format!("without cable {}", removed[0])
        } else {
            format!("without {}", removed.join(","))
        };
        lg = lg
            .add(
                Line::new()
                    .set("x1", r2(x))
                    .set("y1", r2(y + 6.0))
                    .set("x2", r2(x + 16.0))
                    .set("y2", r2(y + 6.0))
                    .set("stroke", palette(i, nsub))
                    .set("stroke-width", 3),
            )
            .add(
                Text::new(label)
                    .set("x", r2(x + 20.0))
                    .set("y", r2(y + 10.0)),
            );
    }
    doc = doc.add(lg);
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
    let k = 420.0 / span[0].max(span[1]);
    let (pw, ph) = (span[0] * k, span[1] * k);
    let (ml, mt) = (70.0, 60.0);
    let (width, height) = (ml + pw + 30.0, mt + ph + 60.0);
    let pn = Panel {
        x0: ml,
        y0: mt,
        k,
        b: s.bounds,
    };
    let fixed = plane_label(s.fixed, "the (x, y) plane");
    let mut doc = canvas(width, height).add(
        Text::new(format!(
            "{} — {} — method {} ({})",
            s.robot, fixed, s.method, s.resolution
        ))
        .set("x", r2(width / 2.0))
        .set("y", 24)
        .set("text-anchor", "middle")
        .set("font-family", "sans-serif")
        .set("font-size", 14)
        .set("font-weight", "bold"),
    );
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
