//! Import of CASPR model files (`NAME_cables.xml` with `NAME_bodies.xml` beside it), the format of
//! the CASPR model library (Cable-robot Analysis and Simulation Platform for Research).
//!
//! Read: the chosen cable set (the file's `default_cable_set`, or one named by the caller); each
//! `cable_ideal`'s two attachments (link 0 is the frame, link 1 the platform; with
//! `attachment_reference="com"` the platform attachment is relative to the link's
//! `com_location`, with `"joint"` to the joint frame); `force_min`/`force_max`; the joint type of
//! the single rigid link (`SPATIAL_EULER_XYZ` → spatial, `PLANAR_XY` → planar, `TRANSLATIONAL_XYZ`
//! → point-spatial, `TRANSLATIONAL_XY` → point-planar) and its `q_min`/`q_max` as the default box.
//! The DOCTYPE line (a path into CASPR's own tree) is not resolved.
//!
//! Refused with the element named: spring and other non-ideal cables, several links, other joint
//! types, several cable sets with none chosen, and XML that is not a CASPR file. The result goes
//! through the same validation as a robot file (so six cables for six DOF are refused there).

use super::{BoundsFile, CableFile, RobotError, RobotFile};
use std::path::{Path, PathBuf};

/// The bodies file beside a cables file: `NAME_cables.xml` → `NAME_bodies.xml`.
pub fn bodies_beside(cables: &Path) -> Option<PathBuf> {
    let name = cables.file_name()?.to_string_lossy().to_string();
    let stem = name.strip_suffix("_cables.xml")?;
    Some(cables.with_file_name(format!("{stem}_bodies.xml")))
}

fn read(path: &Path) -> Result<String, RobotError> {
    let file = path.display().to_string();
    let bytes = std::fs::metadata(path)
        .map_err(|source| RobotError::Io {
            file: file.clone(),
            source,
        })?
        .len();
    if bytes > super::MAX_FILE_BYTES {
        return Err(RobotError::TooLarge {
            file,
            bytes,
            max: super::MAX_FILE_BYTES,
        });
    }
    std::fs::read_to_string(path).map_err(|source| RobotError::Io { file, source })
}

fn parse<'a>(text: &'a str, file: &str) -> Result<roxmltree::Document<'a>, RobotError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(text, opts).map_err(|e| RobotError::Syntax {
        file: file.to_string(),
        message: format!("not well-formed XML: {e}"),
    })
}

fn invalid(
    file: &str,
    field: impl Into<String>,
    value: impl Into<String>,
    reason: &str,
) -> RobotError {
    RobotError::Invalid {
        file: file.to_string(),
        field: field.into(),
        value: value.into(),
        reason: reason.to_string(),
    }
}

/// The numbers of a whitespace-separated list.
fn numbers(text: &str, file: &str, field: &str) -> Result<Vec<f64>, RobotError> {
    text.split_whitespace()
        .map(|t| {
            t.parse::<f64>().map_err(|_| {
                invalid(
                    file,
                    field,
                    text.trim(),
                    "expected numbers separated by spaces",
                )
            })
        })
        .collect()
}

fn child<'a, 'b>(n: roxmltree::Node<'a, 'b>, name: &str) -> Option<roxmltree::Node<'a, 'b>> {
    n.children().find(|c| c.has_tag_name(name))
}

fn text_of(n: roxmltree::Node, name: &str) -> Option<String> {
    child(n, name)
        .and_then(|c| c.text())
        .map(|t| t.trim().to_string())
}

/// What the bodies file says: the kind, the default box and the platform's centre of mass.
struct Bodies {
    kind: &'static str,
    bounds: Option<BoundsFile>,
    com: [f64; 3],
    name: String,
}

fn bodies(path: &Path) -> Result<Bodies, RobotError> {
    let file = path.display().to_string();
    let text = read(path)?;
    let doc = parse(&text, &file)?;
    let root = doc.root_element();
    if !root.has_tag_name("bodies_system") {
        return Err(invalid(
            &file,
            "(root element)",
            format!("<{}>", root.tag_name().name()),
            "not a CASPR bodies file (expected <bodies_system>)",
        ));
    }
    let links: Vec<_> = child(root, "links")
        .map(|l| l.children().filter(|c| c.is_element()).collect())
        .unwrap_or_default();
    let [link] = links.as_slice() else {
        return Err(invalid(
            &file,
            "links",
            format!("{} links", links.len()),
            "only robots with one rigid platform (one link) are supported",
        ));
    };
    if !link.has_tag_name("link_rigid") {
        return Err(invalid(
            &file,
            "links",
            format!("<{}>", link.tag_name().name()),
            "only <link_rigid> platforms are supported",
        ));
    }
    let joint = child(*link, "joint").ok_or_else(|| {
        invalid(
            &file,
            "link_rigid/joint",
            "(missing)",
            "the link has no joint",
        )
    })?;
    let jtype = joint.attribute("type").unwrap_or("");
    let (kind, dims) = match jtype {
        "SPATIAL_EULER_XYZ" => ("spatial", 3),
        "PLANAR_XY" => ("planar", 2),
        "TRANSLATIONAL_XYZ" => ("point-spatial", 3),
        "TRANSLATIONAL_XY" => ("point-planar", 2),
        other => {
            return Err(invalid(
                &file,
                "joint type",
                other,
                "supported: SPATIAL_EULER_XYZ, PLANAR_XY, TRANSLATIONAL_XYZ, TRANSLATIONAL_XY",
            ))
        }
    };
    let range = |attr: &str| -> Result<Option<Vec<f64>>, RobotError> {
        joint
            .attribute(attr)
            .map(|t| numbers(t, &file, &format!("joint {attr}")))
            .transpose()
    };
    let bounds = match (range("q_min")?, range("q_max")?) {
        (Some(lo), Some(hi)) if lo.len() >= dims && hi.len() >= dims => Some(BoundsFile {
            x: vec![lo[0], hi[0]],
            y: vec![lo[1], hi[1]],
            z: (dims == 3).then(|| vec![lo[2], hi[2]]),
        }),
        _ => None,
    };
    let com = match child(*link, "physical").and_then(|p| text_of(p, "com_location")) {
        Some(t) => {
            let v = numbers(&t, &file, "physical/com_location")?;
            if v.len() != 3 {
                return Err(invalid(
                    &file,
                    "physical/com_location",
                    t,
                    "expected 3 numbers",
                ));
            }
            [v[0], v[1], v[2]]
        }
        None => [0.0; 3],
    };
    Ok(Bodies {
        kind,
        bounds,
        com,
        name: link.attribute("name").unwrap_or("").to_string(),
    })
}

/// Reads a CASPR cables file, with its bodies file (`None`: the one beside it) and cable set
/// (`None`: the file's default, or its only set), as a robot file to validate.
pub fn import(
    cables: &Path,
    bodies_path: Option<&Path>,
    cable_set: Option<&str>,
) -> Result<RobotFile, RobotError> {
    let file = cables.display().to_string();
    let text = read(cables)?;
    let doc = parse(&text, &file)?;
    let root = doc.root_element();
    if !root.has_tag_name("cables") {
        return Err(invalid(
            &file,
            "(root element)",
            format!("<{}>", root.tag_name().name()),
            "not a CASPR cables file (expected <cables>; CASPR robots are read from NAME_cables.xml)",
        ));
    }
    let sets: Vec<_> = root
        .children()
        .filter(|c| c.has_tag_name("cable_set"))
        .collect();
    let wanted = cable_set.or_else(|| root.attribute("default_cable_set"));
    let set = match wanted {
        Some(id) => sets
            .iter()
            .find(|s| s.attribute("id") == Some(id))
            .ok_or_else(|| {
                let ids: Vec<&str> = sets.iter().filter_map(|s| s.attribute("id")).collect();
                invalid(
                    &file,
                    "cable_set",
                    id,
                    &format!("no such cable set (the file has: {})", ids.join(", ")),
                )
            })?,
        None => match sets.as_slice() {
            [only] => only,
            _ => {
                let ids: Vec<&str> = sets.iter().filter_map(|s| s.attribute("id")).collect();
                return Err(invalid(
                    &file,
                    "cable_set",
                    ids.join(", "),
                    "several cable sets and no default: choose one",
                ));
            }
        },
    };
    let set_id = set.attribute("id").unwrap_or("").to_string();
    // Unsupported cable models are named before anything else is read.
    for (i, c) in set.children().filter(|c| c.is_element()).enumerate() {
        if !c.has_tag_name("cable_ideal") {
            return Err(invalid(
                &file,
                format!("cable_set[{set_id}]/{}[{}]", c.tag_name().name(), i + 1),
                c.attribute("name").unwrap_or(""),
                "only <cable_ideal> cables are supported (springs and other cable models are not)",
            ));
        }
    }
    let bodies_file = match bodies_path {
        Some(p) => p.to_path_buf(),
        None => bodies_beside(cables).ok_or_else(|| {
            invalid(
                &file,
                "(file name)",
                &file,
                "cannot find the bodies file: name the cables file NAME_cables.xml or give the bodies file",
            )
        })?,
    };
    let body = bodies(&bodies_file)?;

    let planar = matches!(body.kind, "planar" | "point-planar");
    let rigid = matches!(body.kind, "spatial" | "planar");
    let mut out = Vec::new();
    for (i, c) in set.children().filter(|c| c.is_element()).enumerate() {
        let at = format!("cable_set[{set_id}]/{}[{}]", c.tag_name().name(), i + 1);
        if !c.has_tag_name("cable_ideal") {
            return Err(invalid(
                &file,
                at,
                c.attribute("name").unwrap_or(""),
                "only <cable_ideal> cables are supported (springs and other cable models are not)",
            ));
        }
        let reference = c.attribute("attachment_reference").unwrap_or("joint");
        let offset = match reference {
            "joint" => [0.0; 3],
            "com" => body.com,
            other => {
                return Err(invalid(
                    &file,
                    format!("{at}@attachment_reference"),
                    other,
                    "expected com or joint",
                ))
            }
        };
        let props = child(c, "properties");
        let force = |name: &str| -> Result<Option<f64>, RobotError> {
            props
                .and_then(|p| text_of(p, name))
                .map(|t| {
                    t.parse::<f64>().map_err(|_| {
                        invalid(
                            &file,
                            format!("{at}/properties/{name}"),
                            t.clone(),
                            "expected a number",
                        )
                    })
                })
                .transpose()
        };
        // Pulleys (CASPR's `base_rotating_pulley`) move the cable's exit point with the pose:
        // the structure matrix is no longer that of fixed anchors, so they are refused by name.
        if let Some(p) = child(c, "attachments").and_then(|a| {
            a.children()
                .find(|x| x.is_element() && !x.has_tag_name("attachment"))
        }) {
            let tag = p.tag_name().name();
            return Err(invalid(
                &file,
                format!("{at}/attachments/{tag}"),
                text_of(p, "fixed_location").unwrap_or_default(),
                "only fixed attachments (`attachment`) are modelled, not pulleys (their exit point moves with the pose); choose a cable set without them (--cable-set)",
            ));
        }
        let (mut base, mut platform) = (None, None);
        for a in child(c, "attachments")
            .map(|a| {
                a.children()
                    .filter(|x| x.has_tag_name("attachment"))
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default()
        {
            let link = text_of(a, "link").unwrap_or_default();
            let loc = text_of(a, "location").unwrap_or_default();
            let v = numbers(&loc, &file, &format!("{at}/attachment/location"))?;
            if v.len() != 3 {
                return Err(invalid(
                    &file,
                    format!("{at}/attachment/location"),
                    loc,
                    "expected 3 numbers",
                ));
            }
            match link.as_str() {
                "0" => base = Some(v),
                "1" => {
                    platform = Some([v[0] + offset[0], v[1] + offset[1], v[2] + offset[2]].to_vec())
                }
                other => {
                    return Err(invalid(
                        &file,
                        format!("{at}/attachment/link"),
                        other,
                        "only link 0 (the frame) and link 1 (the platform) are supported",
                    ))
                }
            }
        }
        let (Some(mut base), Some(mut platform)) = (base.take(), platform.take()) else {
            return Err(invalid(
                &file,
                format!("{at}/attachments"),
                "",
                "a cable needs one attachment on link 0 and one on link 1",
            ));
        };
        if planar {
            for (what, v) in [("frame", &base), ("platform", &platform)] {
                if v[2] != 0.0 {
                    return Err(invalid(
                        &file,
                        format!("{at}/attachment/location"),
                        format!("{v:?}"),
                        &format!("a planar robot's {what} attachment must have z = 0"),
                    ));
                }
            }
            base.truncate(2);
            platform.truncate(2);
        }
        out.push(CableFile {
            base,
            platform: rigid.then_some(platform),
            force_min: force("force_min")?,
            force_max: force("force_max")?,
        });
    }
    let stem = cables
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let name = stem
        .strip_suffix("_cables.xml")
        .or_else(|| stem.strip_suffix(".xml"))
        .unwrap_or(&stem)
        .to_string();
    let mut bounds = body.bounds;
    if planar {
        if let Some(b) = bounds.as_mut() {
            b.z = None;
        }
    }
    Ok(RobotFile {
        name,
        kind: body.kind.to_string(),
        description: format!(
            "{} (CASPR model, cable set `{set_id}`, from {})",
            if body.name.is_empty() {
                "robot"
            } else {
                &body.name
            },
            // The file's name only: no output may carry a path of the machine that wrote it.
            std::path::Path::new(&file)
                .file_name()
                .map_or_else(|| file.clone(), |n| n.to_string_lossy().to_string())
        ),
        bounds,
        cables: out,
    })
}
