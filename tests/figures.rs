//! The figures, read as text: the legend lists only nonempty sub-robots and counts the empty
//! ones, an empty slice says so, box-clipped boundary is dashed, many sub-robots give the count
//! map, colours are hex, and the text is large enough for a paper.

use cdpr_boundary::{
    builtin, compute_slice, needs_faces, write_sampled_svg, write_slice_svg, Robot, SliceSpec,
    SvgOptions,
};

fn svg_of(robot: &Robot, mut spec: SliceSpec, opts: SvgOptions) -> String {
    let nsub = cdpr_boundary::MinorSet::new(robot.cable_count(), robot.dof())
        .unwrap()
        .sub_robots
        .len();
    spec.faces = needs_faces(nsub, opts);
    let s = compute_slice(robot, &spec).unwrap();
    let mut buf = Vec::new();
    write_slice_svg(&s, &mut buf, opts).unwrap();
    flat(String::from_utf8(buf).unwrap())
}

/// The SVG with each text element's content on the line of its tags (the writer puts it on
/// its own line).
fn flat(svg: String) -> String {
    svg.replace(">\n", ">").replace("\n<", "<")
}

fn legend_entries(svg: &str) -> usize {
    svg.matches(">without cable").count()
}

#[test]
fn legend_lists_only_nonempty_sub_robots_and_counts_the_empty_ones() {
    let r = builtin("kntu8").unwrap();
    // At z = 0.25 the sub-robots without cable 3 and without cable 2 are empty.
    let svg = svg_of(&r, SliceSpec::z(0.25), SvgOptions::default());
    assert_eq!(legend_entries(&svg), 6, "{svg}");
    assert!(!svg.contains(">without cable 3<") && !svg.contains(">without cable 2<"));
    assert!(svg.contains(">without cable 8<"));
    assert!(svg.contains("2 of 8 sub-robots empty in this slice"));
    // At z = -0.05 all eight are nonempty, and nothing is said about empty ones.
    let svg = svg_of(&r, SliceSpec::z(-0.05), SvgOptions::default());
    assert_eq!(legend_entries(&svg), 8);
    assert!(!svg.contains("empty"));
}

#[test]
fn an_empty_slice_says_empty() {
    let r = builtin("ipanema1").unwrap();
    let svg = svg_of(&r, SliceSpec::z(2.0), SvgOptions::default());
    assert_eq!(svg.matches(">empty<").count(), 2, "both panels");
    assert!(svg.contains("all 8 sub-robots are empty in this slice"));
    assert_eq!(legend_entries(&svg), 0);
}

#[test]
fn boundary_on_the_box_is_dashed_and_explained() {
    let r = builtin("kntu8").unwrap();
    let mut spec = SliceSpec::z(-0.05);
    spec.bounds = Some([-0.2, 0.2, -0.2, 0.2]);
    let svg = svg_of(&r, spec, SvgOptions::default());
    assert!(svg.contains("stroke-dasharray"), "{svg}");
    assert!(svg.contains("on the box: clipped, not a workspace boundary"));
    // The full box holds the whole workspace: nothing dashed.
    let svg = svg_of(&r, SliceSpec::z(-0.05), SvgOptions::default());
    assert!(!svg.contains("stroke-dasharray"));
}

#[test]
fn many_sub_robots_give_the_count_map_and_hex_colours() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/robots/cube10.toml");
    let r = Robot::load(path).unwrap();
    let svg = svg_of(&r, SliceSpec::z(0.1), SvgOptions::default());
    assert!(svg.contains("(a) faces by number of sub-robots (120 sub-robots)"));
    assert!(svg.contains("sub-robots containing the face:"));
    assert_eq!(legend_entries(&svg), 0, "no 120-entry legend");
    assert!(!svg.contains("hsl("), "hex colours only");
    for i in 0..40 {
        let c = cdpr_boundary::palette(i, 40);
        assert!(
            c.len() == 7 && c.starts_with('#') && c[1..].chars().all(|h| h.is_ascii_hexdigit()),
            "{c}"
        );
    }
}

#[test]
fn overlapping_outlines_are_drawn_after_every_fill_with_decreasing_widths() {
    let r = builtin("kntu8").unwrap();
    let svg = svg_of(&r, SliceSpec::z(-0.05), SvgOptions::default());
    let last_fill = svg.rfind("fill-opacity=\"0.12\"").unwrap();
    let first_outline = svg.find("stroke-linejoin=\"round\"").unwrap();
    assert!(last_fill < first_outline, "fills first, outlines on top");
    let widths: Vec<f64> = svg
        .match_indices("stroke-linejoin=\"round\" stroke-width=\"")
        .map(|(i, m)| {
            let rest = &svg[i + m.len()..];
            rest[..rest.find('"').unwrap()].parse().unwrap()
        })
        .collect();
    assert!(widths.len() >= 8, "{widths:?}");
    assert!(widths[..8].windows(2).all(|w| w[0] > w[1]), "{widths:?}");
}

#[test]
fn text_is_legible_at_paper_size() {
    // Printed 7 in wide (a two-panel figure across the page), every font is at least 7 pt.
    let r = builtin("kntu8").unwrap();
    let svg = svg_of(&r, SliceSpec::z(-0.05), SvgOptions::default());
    let width: f64 = {
        let i = svg.find("width=\"").unwrap() + 7;
        svg[i..i + svg[i..].find('"').unwrap()].parse().unwrap()
    };
    let pt_per_px = 7.0 * 72.0 / width;
    for (i, m) in svg.match_indices("font-size=\"") {
        let rest = &svg[i + m.len()..];
        let px: f64 = rest[..rest.find('"').unwrap()].parse().unwrap();
        assert!(px * pt_per_px >= 7.0, "{px} px is {} pt", px * pt_per_px);
    }
}

#[test]
fn sampled_titles_carry_orientation_and_resolution_units() {
    let r = builtin("kntu8").unwrap();
    let mut spec = SliceSpec::z(-0.05);
    spec.orientation_deg = [5.0, 0.0, 0.0];
    for s in [
        cdpr_boundary::grid_slice(&r, &spec, 20).unwrap(),
        cdpr_boundary::ray_slice(&r, &spec, 30).unwrap(),
    ] {
        let mut buf = Vec::new();
        write_sampled_svg(&s, &mut buf).unwrap();
        let svg = flat(String::from_utf8(buf).unwrap());
        assert!(svg.contains("orientation (5°, 0°, 0°)"), "{svg}");
        assert!(svg.contains(" mm<"), "spacing with its unit");
        assert!(svg.contains("20 × 20 points") || svg.contains("30 rays"));
    }
}

/// Regression (issue reproduction): ipanema1's legend listed 8 sub-robots while 4 regions showed
/// (the sub-robots pair up on identical regions). Coinciding regions are one entry.
#[test]
fn coinciding_sub_robot_regions_share_one_legend_entry() {
    let r = builtin("ipanema1").unwrap();
    let svg = svg_of(&r, SliceSpec::z(1.0), SvgOptions::default());
    assert_eq!(svg.matches("(same region)").count(), 4, "{svg}");
    assert!(
        svg.contains(">without cable 1 = without cable 5 (same region)<"),
        "{svg}"
    );
    assert_eq!(legend_entries(&svg), 4);
    // kntu8's eight regions all differ: eight entries, none merged.
    let svg = svg_of(
        &builtin("kntu8").unwrap(),
        SliceSpec::z(-0.05),
        SvgOptions::default(),
    );
    assert!(!svg.contains("same region"));
}

/// Regression (issue reproduction): `--count` panels were an almost uniform dark navy with the
/// candidate curves drawn over the count map. The map is now light to mid blue, the curves under
/// it and the faces' edges not drawn, with the union's outline on top.
#[test]
fn the_count_map_lies_over_faint_curves_in_a_light_palette() {
    let r = builtin("kntu8").unwrap();
    let svg = svg_of(&r, SliceSpec::z(-0.05), SvgOptions { count: true });
    assert!(!svg.contains("#08306b"), "navy is gone");
    assert!(svg.contains("#2171b5"), "the largest count's colour");
    // Panel (a)'s candidate curves, and the map's own, drawn just before its faces.
    assert_eq!(svg.matches("stroke=\"#c4c4c4\"").count(), 2);
    let curves = svg.rfind("stroke=\"#c4c4c4\"").unwrap();
    let faces = svg.rfind("fill-opacity=\"0.85\"").unwrap();
    assert!(
        curves < faces,
        "the candidate curves are drawn first, under the map"
    );
    let plain = svg_of(&r, SliceSpec::z(-0.05), SvgOptions::default());
    assert_eq!(plain.matches("stroke=\"#c4c4c4\"").count(), 1);
    assert!(svg.contains("sub-robots containing the face:"));
    // A colour bar, light to the largest count's colour, ticked from 0 to that count.
    assert!(svg.contains("<linearGradient id=\"count-ramp\""), "{svg}");
    assert!(svg.contains("stop-color=\"#f7fbff\"") && svg.contains("stop-color=\"#2171b5\""));
    assert!(svg.contains("fill=\"url(#count-ramp)\""));
    assert!(!plain.contains("count-ramp"), "no bar without a count map");
    let max = svg_max_tick(&svg);
    assert!(max > 0 && svg.contains(&format!(">{max}</text>")));
}

/// The largest tick label of the count map's colour bar.
fn svg_max_tick(svg: &str) -> usize {
    let bar = svg.find("url(#count-ramp)").unwrap();
    svg[bar..]
        .split("</text>")
        .filter_map(|t| t.rsplit('>').next()?.trim().parse::<usize>().ok())
        .max()
        .unwrap()
}

/// The mesh preview, read as text: a legend naming the largest surfaces by their cable sets and
/// the box faces, tick values on the top view, triangles stroked in their own colour (the
/// triangulation does not show), and "empty" for an empty mesh.
#[test]
fn the_mesh_preview_has_a_legend_ticks_and_no_triangle_edges() {
    use cdpr_boundary::{compute_mesh, write_mesh_svg, MeshSpec};
    let tetra = builtin("point-tetra").unwrap();
    let m = compute_mesh(&tetra, &MeshSpec::default()).unwrap();
    let mut out = Vec::new();
    write_mesh_svg(&m, &mut out).unwrap();
    let svg = String::from_utf8(out).unwrap();
    assert!(svg.contains("surfaces (largest first), on the minor of the cables:"));
    for cables in [
        "cables 1, 2, 3 (",
        "cables 1, 2, 4 (",
        "cables 1, 3, 4 (",
        "cables 2, 3, 4 (",
    ] {
        assert_eq!(svg.matches(cables).count(), 1, "{cables}");
    }
    // The largest surface (the slanted face, area √3/2) first.
    let first = svg.find("cables 2, 3, 4 (0.866 m²)").unwrap();
    assert!(first < svg.find("cables 1, 2, 3 (").unwrap());
    assert!(
        !svg.contains("box faces"),
        "the tetrahedron does not touch its box"
    );
    assert!(
        svg.contains("\nx (m)\n") && svg.contains("\ny (m)\n"),
        "the top view's axes"
    );
    assert!(
        svg.contains("\n0.4\n") && svg.contains("\n1.0\n"),
        "tick values"
    );
    assert!(svg.contains("stroke-width=\"0.9\""));
    // An empty mesh says so.
    let outside = MeshSpec {
        bounds: Some([2.0, 3.0, 2.0, 3.0, 2.0, 3.0]),
        ..MeshSpec::default()
    };
    let empty = compute_mesh(&tetra, &outside).unwrap();
    let mut out = Vec::new();
    write_mesh_svg(&empty, &mut out).unwrap();
    assert!(String::from_utf8(out).unwrap().contains("empty: no pose"));
}
