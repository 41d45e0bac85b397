//! Checks a parsed rig file for meaning before anything is built from it: names that exist and
//! are unique, a hierarchy without cycles, positive sizes, ranges. Every error names the file,
//! the item and the field (`rig.json: muscles[3].origins[1].bone: no bone named "femur_l"`).
//!
//! What needs the referenced files (mesh-bone boxes, the skin's size, muscle rest lengths) is
//! checked while loading (`rig::load`), with the same kind of path.

use std::collections::HashMap;
use std::fmt::Display;

use super::schema::*;
use crate::error::{Error, Result};

/// Most slices or ring vertices a muscle may have: far past any use, and it keeps a typo from
/// allocating gigabytes.
pub const MAX_MUSCLE_DIVISIONS: u32 = 1024;

/// The names a valid file resolves to.
#[derive(Debug)]
pub(crate) struct Resolved {
    /// File indices of the segments in body order (every parent before its children; otherwise
    /// the file's order).
    pub order: Vec<usize>,
    /// Segment name -> body index.
    pub segment: HashMap<String, usize>,
    /// Bone name -> index in `bones`.
    pub bone: HashMap<String, usize>,
}

/// Builds errors located in one file.
pub(crate) struct Locator<'a> {
    /// The file's name as errors give it.
    pub file: &'a str,
}

impl Locator<'_> {
    /// A bad-input error at `item` of the file (`file: item`), saying `message`.
    pub fn err(&self, item: impl Display, message: impl Into<String>) -> Error {
        Error::input(format!("{}: {item}", self.file), message)
    }
}

/// Checks the whole file. Errors come in file order: the first problem is the one reported.
pub(crate) fn validate(rig: &RigFile, at: &Locator) -> Result<Resolved> {
    if rig.format != "sinew-rig" {
        return Err(at.err(
            "format",
            format!("expected \"sinew-rig\", found \"{}\"", rig.format),
        ));
    }
    if rig.version != 1 {
        return Err(at.err(
            "version",
            format!(
                "version {} is not supported (this sinew reads version 1)",
                rig.version
            ),
        ));
    }
    check_skin(&rig.skin, at)?;
    let (order, segment) = check_segments(&rig.segments, at)?;
    let bone = check_components(rig, &segment, at)?;
    check_muscles(rig, &bone, at)?;
    check_skin_params(&rig.skin_params, at)?;
    if let Some(anim) = &rig.animation {
        check_animation(anim, &segment, at)?;
    }
    Ok(Resolved {
        order,
        segment,
        bone,
    })
}

fn check_skin(skin: &SkinDef, at: &Locator) -> Result<()> {
    match (&skin.obj, &skin.gltf) {
        (Some(p), None) => non_empty_path(p, "skin.obj", at)?,
        (None, Some(p)) => non_empty_path(p, "skin.gltf", at)?,
        _ => return Err(at.err("skin", "give exactly one of \"obj\" and \"gltf\"")),
    }
    if let Some(w) = skin.bones_by_weights {
        if skin.gltf.is_none() {
            return Err(at.err(
                "skin.bones_by_weights",
                "needs a \"gltf\" skin: the weights are its skinning weights",
            ));
        }
        if !(0.0..1.0).contains(&w) {
            return Err(at.err(
                "skin.bones_by_weights",
                format!("{w} is not in [0, 1): a fraction of each vertex's skin weight"),
            ));
        }
    }
    Ok(())
}

fn non_empty_path(p: &str, item: impl Display, at: &Locator) -> Result<()> {
    if p.trim().is_empty() {
        return Err(at.err(item, "the file name is empty"));
    }
    Ok(())
}

/// The largest magnitude a coordinate, size or angle may have. The engine works in f32 and
/// squares distances (edge lengths, anchoring), which overflow past ~1.8e19; this leaves room
/// for sums along a hierarchy and for products with scales.
pub const MAX_MAGNITUDE: f32 = 1e15;

fn finite<const N: usize>(v: &[f32; N], item: impl Display, at: &Locator) -> Result<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(at.err(
            item,
            format!("component {i} is not a finite number ({})", v[i]),
        ));
    }
    if let Some(i) = v.iter().position(|x| x.abs() > MAX_MAGNITUDE) {
        return Err(at.err(item, out_of_range(i, v[i])));
    }
    Ok(())
}

/// The largest `volume_exponent` a muscle may have.
pub const MAX_VOLUME_EXPONENT: f32 = 10.0;

/// The smallest radius an ellipsoid may have: its inverse must stay within `MAX_MAGNITUDE`.
pub const MIN_SIZE: f32 = 1.0 / MAX_MAGNITUDE;

/// The message for a finite number too large for f32 geometry.
pub(crate) fn out_of_range(component: usize, x: f32) -> String {
    format!(
        "component {component} is {x:e}, beyond ±{MAX_MAGNITUDE:e}: distances would overflow f32; check the units"
    )
}

fn name(n: &str, item: impl Display, at: &Locator) -> Result<()> {
    if n.trim().is_empty() {
        return Err(at.err(item, "the name is empty"));
    }
    Ok(())
}

/// Segments: their fields, their parents and an order with every parent before its children;
/// returns that order (file indices) and segment name -> body index.
fn check_segments(
    segments: &[SegmentDef],
    at: &Locator,
) -> Result<(Vec<usize>, HashMap<String, usize>)> {
    if segments.is_empty() {
        return Err(at.err("segments", "a rig needs at least one segment"));
    }
    let by_name = check_segment_fields(segments, at)?;
    let parent = resolve_parents(segments, &by_name, at)?;
    let order = parents_first(segments, &parent, at)?;
    let index = order
        .iter()
        .enumerate()
        .map(|(body, &file)| (segments[file].name.clone(), body))
        .collect();
    Ok((order, index))
}

/// Each segment's name (present, unique), rest pose and limits; returns name -> file index.
fn check_segment_fields<'a>(
    segments: &'a [SegmentDef],
    at: &Locator,
) -> Result<HashMap<&'a str, usize>> {
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, s) in segments.iter().enumerate() {
        let item = format!("segments[{i}]");
        name(&s.name, format_args!("{item}.name"), at)?;
        if let Some(first) = by_name.insert(&s.name, i) {
            return Err(at.err(
                format_args!("{item}.name"),
                format!("\"{}\" is already the name of segments[{first}]", s.name),
            ));
        }
        finite(
            &s.rest.translation,
            format_args!("{item}.rest.translation"),
            at,
        )?;
        finite(
            &s.rest.rotation_deg,
            format_args!("{item}.rest.rotation_deg"),
            at,
        )?;
        if let Some(l) = &s.limits_deg {
            check_limits(l, &item, at)?;
        }
    }
    Ok(by_name)
}

/// A segment's joint limits: finite, `min <= max`, and containing the rest pose.
fn check_limits(l: &LimitsDef, item: &str, at: &Locator) -> Result<()> {
    finite(&l.min, format_args!("{item}.limits_deg.min"), at)?;
    finite(&l.max, format_args!("{item}.limits_deg.max"), at)?;
    for (d, axis) in ["X", "Y", "Z"].iter().enumerate() {
        if l.min[d] > l.max[d] {
            return Err(at.err(
                format_args!("{item}.limits_deg"),
                format!("min {} > max {} for the {axis} angle", l.min[d], l.max[d]),
            ));
        }
        // Anchoring happens at the rest pose (all angles 0); a joint that cannot reach
        // it would be clamped away from the pose the skin was modelled in.
        if l.min[d] > 0.0 || l.max[d] < 0.0 {
            return Err(at.err(
                format_args!("{item}.limits_deg"),
                format!(
                    "the {axis} range [{}, {}] does not contain 0: the rest pose (all angles 0) must be inside the limits",
                    l.min[d], l.max[d]
                ),
            ));
        }
    }
    Ok(())
}

/// Each segment's parent names a segment; returns the parents' file indices.
fn resolve_parents(
    segments: &[SegmentDef],
    by_name: &HashMap<&str, usize>,
    at: &Locator,
) -> Result<Vec<Option<usize>>> {
    let mut parent = Vec::with_capacity(segments.len());
    for (i, s) in segments.iter().enumerate() {
        parent.push(match &s.parent {
            None => None,
            Some(p) => Some(*by_name.get(p.as_str()).ok_or_else(|| {
                at.err(
                    format_args!("segments[{i}].parent"),
                    format!("no segment named \"{p}\""),
                )
            })?),
        });
    }
    Ok(parent)
}

/// The hierarchy has no cycle; returns the file indices with every parent before its children.
fn parents_first(
    segments: &[SegmentDef],
    parent: &[Option<usize>],
    at: &Locator,
) -> Result<Vec<usize>> {
    // Order parents before children, keeping the file's order otherwise: visit segments in file
    // order, emitting a segment's unvisited ancestors first. Meeting a segment that is still on
    // the current ancestor chain means the chain loops.
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        OnChain,
        Done,
    }
    let mut mark = vec![Mark::New; segments.len()];
    let mut order = Vec::with_capacity(segments.len());
    for start in 0..segments.len() {
        let mut chain = Vec::new();
        let mut s = Some(start);
        while let Some(i) = s {
            match mark[i] {
                Mark::Done => break,
                Mark::OnChain => {
                    let from = chain.iter().position(|&c| c == i).unwrap_or(0);
                    let names: Vec<&str> = chain[from..]
                        .iter()
                        .chain([&i])
                        .map(|&c| segments[c].name.as_str())
                        .collect();
                    return Err(at.err(
                        format_args!("segments[{i}].parent"),
                        format!(
                            "the hierarchy has a cycle: {} (each is the parent of the one before)",
                            names.join(" -> ")
                        ),
                    ));
                }
                Mark::New => {
                    mark[i] = Mark::OnChain;
                    chain.push(i);
                    s = parent[i];
                }
            }
        }
        for &c in chain.iter().rev() {
            mark[c] = Mark::Done;
            order.push(c);
        }
    }
    Ok(order)
}

fn check_ellipsoid(e: &EllipsoidDef, item: &str, at: &Locator) -> Result<()> {
    finite(&e.center, format_args!("{item}.center"), at)?;
    finite(&e.rotation_deg, format_args!("{item}.rotation_deg"), at)?;
    finite(&e.radii, format_args!("{item}.radii"), at)?;
    if let Some(i) = e.radii.iter().position(|&r| r <= 0.0) {
        return Err(at.err(
            format_args!("{item}.radii"),
            format!("radius {i} is {}; radii must be positive", e.radii[i]),
        ));
    }
    // Anchors are the skin in the ellipsoid's unit-sphere parameters, `x / r`: that must stay
    // finite and well away from overflow.
    if let Some(i) = e.radii.iter().position(|&r| r < MIN_SIZE) {
        return Err(at.err(
            format_args!("{item}.radii"),
            format!(
                "radius {i} is {:e}; radii must be at least {MIN_SIZE:e} (check the units)",
                e.radii[i]
            ),
        ));
    }
    Ok(())
}

/// Bones and stuffing; returns bone name -> bone index. Component names (bones, stuffing and
/// muscles together) must be unique, since reports and attachments name them.
fn check_components(
    rig: &RigFile,
    segment: &HashMap<String, usize>,
    at: &Locator,
) -> Result<HashMap<String, usize>> {
    let mut names: HashMap<String, String> = HashMap::new();
    let mut unique = |n: &str, item: &str| -> Result<()> {
        name(n, format_args!("{item}.name"), at)?;
        if let Some(first) = names.get(n) {
            return Err(at.err(
                format_args!("{item}.name"),
                format!("\"{n}\" is already the name of {first}"),
            ));
        }
        names.insert(n.to_string(), item.to_string());
        Ok(())
    };
    let seg = |s: &str, item: &str| -> Result<()> {
        if !segment.contains_key(s) {
            return Err(at.err(
                format_args!("{item}.segment"),
                format!("no segment named \"{s}\""),
            ));
        }
        Ok(())
    };
    for (i, b) in rig.bones.iter().enumerate() {
        let item = format!("bones[{i}]");
        unique(&b.name, &item)?;
        seg(&b.segment, &item)?;
        match (&b.ellipsoid, &b.mesh) {
            (Some(e), None) => check_ellipsoid(e, &format!("{item}.ellipsoid"), at)?,
            (None, Some(m)) => {
                non_empty_path(&m.obj, format_args!("{item}.mesh.obj"), at)?;
                finite(&m.translation, format_args!("{item}.mesh.translation"), at)?;
                finite(
                    &m.rotation_deg,
                    format_args!("{item}.mesh.rotation_deg"),
                    at,
                )?;
                finite(&m.scale, format_args!("{item}.mesh.scale"), at)?;
                if let Some(k) = m.scale.iter().position(|&s| s == 0.0) {
                    return Err(at.err(
                        format_args!("{item}.mesh.scale"),
                        format!("scale {k} is 0; a zero scale flattens the bone"),
                    ));
                }
            }
            _ => return Err(at.err(&item, "give exactly one of \"ellipsoid\" and \"mesh\"")),
        }
    }
    for (i, s) in rig.stuffing.iter().enumerate() {
        let item = format!("stuffing[{i}]");
        unique(&s.name, &item)?;
        seg(&s.segment, &item)?;
        check_ellipsoid(&s.ellipsoid, &format!("{item}.ellipsoid"), at)?;
    }
    for (i, m) in rig.muscles.iter().enumerate() {
        unique(&m.name, &format!("muscles[{i}]"))?;
    }
    if rig.bones.is_empty() && rig.stuffing.is_empty() {
        return Err(at.err(
            "bones",
            "a rig needs at least one bone or piece of stuffing for the skin to follow",
        ));
    }
    Ok(rig
        .bones
        .iter()
        .enumerate()
        .map(|(i, b)| (b.name.clone(), i))
        .collect())
}

/// Muscles: their ends, their shape and their per-slice profiles, muscle by muscle.
fn check_muscles(rig: &RigFile, bone: &HashMap<String, usize>, at: &Locator) -> Result<()> {
    for (i, m) in rig.muscles.iter().enumerate() {
        let item = format!("muscles[{i}]");
        check_muscle_ends(rig, m, &item, bone, at)?;
        check_muscle_shape(m, &item, at)?;
        check_muscle_profiles(m, &item, at)?;
    }
    Ok(())
}

/// A muscle's origins and insertions: each names a bone (not stuffing) at a finite point, and
/// no insertion shares a bone with an origin.
fn check_muscle_ends(
    rig: &RigFile,
    m: &MuscleDef,
    item: &str,
    bone: &HashMap<String, usize>,
    at: &Locator,
) -> Result<()> {
    let mut ends = [[0usize; 2]; 2];
    for (e, (field, points)) in [("origins", &m.origins), ("insertions", &m.insertions)]
        .into_iter()
        .enumerate()
    {
        for (k, p) in points.iter().enumerate() {
            let here = format!("{item}.{field}[{k}]");
            ends[e][k] = match bone.get(&p.bone) {
                Some(&b) => b,
                None if rig.stuffing.iter().any(|s| s.name == p.bone) => {
                    return Err(at.err(
                        format_args!("{here}.bone"),
                        format!("\"{}\" is stuffing; muscles attach to bones", p.bone),
                    ))
                }
                None => {
                    return Err(at.err(
                        format_args!("{here}.bone"),
                        format!("no bone named \"{}\"", p.bone),
                    ))
                }
            };
            finite(&p.at, format_args!("{here}.at"), at)?;
        }
    }
    for k in 0..2 {
        if ends[0].contains(&ends[1][k]) {
            return Err(at.err(
                format_args!("{item}.insertions[{k}].bone"),
                format!(
                    "\"{}\" also holds an origin; a muscle runs between two different bones",
                    m.insertions[k].bone
                ),
            ));
        }
    }
    Ok(())
}

/// A muscle's divisions (slices, ring), belly width, thickness ratio and volume exponent.
fn check_muscle_shape(m: &MuscleDef, item: &str, at: &Locator) -> Result<()> {
    if m.slices < 2 || m.slices > MAX_MUSCLE_DIVISIONS {
        return Err(at.err(
            format_args!("{item}.slices"),
            format!(
                "{}; a muscle needs 2 to {MAX_MUSCLE_DIVISIONS} slices",
                m.slices
            ),
        ));
    }
    if m.ring < 3 || m.ring > MAX_MUSCLE_DIVISIONS {
        return Err(at.err(
            format_args!("{item}.ring"),
            format!(
                "{}; a ring needs 3 to {MAX_MUSCLE_DIVISIONS} vertices",
                m.ring
            ),
        ));
    }
    if !(m.belly_width.is_finite() && m.belly_width > 0.0) {
        return Err(at.err(
            format_args!("{item}.belly_width"),
            format!("{}; the belly width must be positive", m.belly_width),
        ));
    }
    if !(m.thickness_ratio > 0.0 && m.thickness_ratio <= 1.0) {
        return Err(at.err(
            format_args!("{item}.thickness_ratio"),
            format!(
                "{}; it must be in (0, 1] (the Y radius over the X radius)",
                m.thickness_ratio
            ),
        ));
    }
    if !(m.volume_exponent.is_finite() && m.volume_exponent >= 0.0) {
        return Err(at.err(
            format_args!("{item}.volume_exponent"),
            format!(
                "{}; it must be 0 (volume not kept) or positive",
                m.volume_exponent
            ),
        ));
    }
    // Interior slices scale by (L0/L)^(γ/2): past a few units a modest stretch already
    // makes the radii overflow (γ = 1 keeps the volume; the paper uses nothing larger).
    if m.volume_exponent > MAX_VOLUME_EXPONENT {
        return Err(at.err(
            format_args!("{item}.volume_exponent"),
            format!(
                "{:e}; it must be at most {MAX_VOLUME_EXPONENT} (1 keeps the volume)",
                m.volume_exponent
            ),
        ));
    }
    Ok(())
}

/// A muscle's per-slice scale, offset and twist: one entry per slice, each a usable value.
fn check_muscle_profiles(m: &MuscleDef, item: &str, at: &Locator) -> Result<()> {
    let n = m.slices as usize;
    let per_slice = |field: &str, len: Option<usize>| -> Result<()> {
        match len {
            Some(l) if l != n => Err(at.err(
                format_args!("{item}.{field}"),
                format!("{l} entries for {n} slices; give one per slice (or null)"),
            )),
            _ => Ok(()),
        }
    };
    per_slice("scale", m.scale.as_ref().map(Vec::len))?;
    per_slice("offset", m.offset.as_ref().map(Vec::len))?;
    per_slice("twist_deg", m.twist_deg.as_ref().map(Vec::len))?;
    for (k, s) in m.scale.iter().flatten().enumerate() {
        if !s.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(at.err(
                format_args!("{item}.scale[{k}]"),
                format!("{s:?}; scales must be positive"),
            ));
        }
    }
    for (k, o) in m.offset.iter().flatten().enumerate() {
        finite(o, format_args!("{item}.offset[{k}]"), at)?;
    }
    for (k, t) in m.twist_deg.iter().flatten().enumerate() {
        if !t.is_finite() {
            return Err(at.err(
                format_args!("{item}.twist_deg[{k}]"),
                format!("{t} is not a finite angle"),
            ));
        }
    }
    Ok(())
}

/// The skin parameters, group by group in the order they are documented.
fn check_skin_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    check_relaxation_params(p, at)?;
    check_seam_params(p, at)?;
    check_volume_params(p, at)?;
    check_blend_params(p, at)?;
    check_contact_params(p, at)?;
    check_pass_counts(p, at)
}

/// The item naming skin parameter `f`.
fn param(f: &str) -> String {
    format!("skin_params.{f}")
}

/// Relaxation: the anchor and edge stiffnesses, compression ratio and prestretch.
fn check_relaxation_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    if !(p.anchor_stiffness.is_finite() && p.anchor_stiffness > 0.0) {
        return Err(at.err(
            param("anchor_stiffness"),
            format!(
                "{}; it must be positive (it holds every vertex to its anchor)",
                p.anchor_stiffness
            ),
        ));
    }
    if !(p.edge_stiffness.is_finite() && p.edge_stiffness >= 0.0) {
        return Err(at.err(
            param("edge_stiffness"),
            format!("{}; it must be 0 or positive", p.edge_stiffness),
        ));
    }
    // Relaxation sums stiffness x position over a vertex's springs in f32.
    for (name, k) in [
        ("anchor_stiffness", p.anchor_stiffness),
        ("edge_stiffness", p.edge_stiffness),
    ] {
        if k > MAX_MAGNITUDE {
            return Err(at.err(
                param(name),
                format!("{k:e}; stiffnesses must be at most {MAX_MAGNITUDE:e} (only their ratio matters)"),
            ));
        }
    }
    if !(0.0..=1.0).contains(&p.compress_ratio) {
        return Err(at.err(
            param("compress_ratio"),
            format!("{}; it must be in [0, 1] (the stiffness of a compressed spring relative to a stretched one)", p.compress_ratio),
        ));
    }
    if !(p.prestretch >= 0.0 && p.prestretch < 1.0) {
        return Err(at.err(
            param("prestretch"),
            format!("{}; it must be in [0, 1) (springs rest at (1 - prestretch) times their rest length)", p.prestretch),
        ));
    }
    Ok(())
}

/// Seams and bands: the seam and blend bands and the seam stiffness.
fn check_seam_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    for (name, band) in [("seam_band", p.seam_band), ("blend_band", p.blend_band)] {
        if !(band.is_finite() && band >= 0.0) {
            return Err(at.err(
                param(name),
                format!("{band}; it must be 0 (off) or a positive length in skin units"),
            ));
        }
    }
    if !(p.seam_stiffness > 0.0 && p.seam_stiffness <= 1.0) {
        return Err(at.err(
            param("seam_stiffness"),
            format!(
                "{}; it must be in (0, 1] (the anchor stiffness at a seam relative to elsewhere)",
                p.seam_stiffness
            ),
        ));
    }
    Ok(())
}

/// Volume preservation: its stiffness, locality and clearance.
fn check_volume_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    if !(p.volume_stiffness > 0.0 && p.volume_stiffness <= 1.0) {
        return Err(at.err(
            param("volume_stiffness"),
            format!(
                "{}; it must be in (0, 1] (the fraction of the volume error one projection removes)",
                p.volume_stiffness
            ),
        ));
    }
    if !(p.volume_locality.is_finite() && p.volume_locality >= 0.0) {
        return Err(at.err(
            param("volume_locality"),
            format!(
                "{}; it must be a finite distance >= 0 (skin units; 0 spreads the volume correction over the whole skin)",
                p.volume_locality
            ),
        ));
    }
    if !(p.volume_clearance.is_finite() && p.volume_clearance >= 0.0) {
        return Err(at.err(
            param("volume_clearance"),
            format!(
                "{}; it must be a finite distance >= 0 (skin units; 0 turns the clearance off)",
                p.volume_clearance
            ),
        ));
    }
    Ok(())
}

/// The blend toward linear blend skinning: its amount and gap.
fn check_blend_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    if !(p.lbs_blend.is_finite() && p.lbs_blend >= 0.0) {
        return Err(at.err(
            param("lbs_blend"),
            format!(
                "{}; it must be a finite number >= 0 (0 off; 1 blends skin shared half and half between two joints halfway toward LBS)",
                p.lbs_blend
            ),
        ));
    }
    if !(p.lbs_blend_gap.is_finite() && p.lbs_blend_gap >= 0.0) {
        return Err(at.err(
            param("lbs_blend_gap"),
            format!(
                "{}; it must be a finite distance >= 0 (skin units; 0 turns it off)",
                p.lbs_blend_gap
            ),
        ));
    }
    Ok(())
}

/// Contact: its thickness, stiffness and number of steps.
fn check_contact_params(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    if !(p.contact_thickness.is_finite() && p.contact_thickness >= 0.0) {
        return Err(at.err(
            param("contact_thickness"),
            format!(
                "{}; it must be a finite distance >= 0 (skin units; 0 turns contact off)",
                p.contact_thickness
            ),
        ));
    }
    if !(p.contact_stiffness > 0.0 && p.contact_stiffness <= 1.0) {
        return Err(at.err(
            param("contact_stiffness"),
            format!(
                "{}; it must be in (0, 1] (the fraction of a penetration one contact step removes)",
                p.contact_stiffness
            ),
        ));
    }
    if p.contact_steps > crate::cpu::contact::MAX_STEPS {
        return Err(at.err(
            param("contact_steps"),
            format!(
                "{}; at most {} (each is three GPU passes; 0 turns contact off)",
                p.contact_steps,
                crate::cpu::contact::MAX_STEPS
            ),
        ));
    }
    Ok(())
}

/// Pass counts and convergence: volume projections, iterations, check interval and tolerance.
fn check_pass_counts(p: &crate::model::SkinParams, at: &Locator) -> Result<()> {
    if p.volume_projections > crate::cpu::volume::MAX_PROJECTIONS {
        return Err(at.err(
            param("volume_projections"),
            format!(
                "{}; use 0 (off) to {} (each projection is three GPU passes; 2 or 3 restore the volume to rounding)",
                p.volume_projections,
                crate::cpu::volume::MAX_PROJECTIONS
            ),
        ));
    }
    if p.iterations == 0 {
        return Err(at.err(
            param("iterations"),
            "0; relaxation needs at least 1 iteration",
        ));
    }
    if p.check_every == 0 {
        return Err(at.err(
            param("check_every"),
            "0; the convergence check runs every N iterations, N >= 1",
        ));
    }
    if !(p.tolerance.is_finite() && p.tolerance >= 0.0) {
        return Err(at.err(
            param("tolerance"),
            format!("{}; it must be 0 or positive", p.tolerance),
        ));
    }
    Ok(())
}

fn check_animation(a: &AnimationDef, segment: &HashMap<String, usize>, at: &Locator) -> Result<()> {
    if !(a.fps.is_finite() && a.fps > 0.0) {
        return Err(at.err(
            "animation.fps",
            format!("{}; frames per second must be positive", a.fps),
        ));
    }
    match (&a.keys, &a.gltf) {
        (Some(_), Some(_)) => {
            return Err(at.err(
                "animation",
                "give either \"keys\" or \"gltf\" (with \"clip\"), not both",
            ))
        }
        (None, None) => return Err(at.err("animation", "give \"keys\", or \"gltf\" and \"clip\"")),
        (None, Some(g)) => {
            non_empty_path(g, "animation.gltf", at)?;
            return Ok(());
        }
        (Some(_), None) => {}
    }
    if a.clip.is_some() {
        return Err(at.err(
            "animation.clip",
            "a clip is read from a glTF file; give \"gltf\" too, or remove \"clip\"",
        ));
    }
    let mut previous: Option<f32> = None;
    for (i, k) in a.keys.iter().flatten().enumerate() {
        let item = format!("animation.keys[{i}]");
        if !(k.time.is_finite() && k.time >= 0.0) {
            return Err(at.err(
                format_args!("{item}.time"),
                format!("{}; key times must be 0 or positive seconds", k.time),
            ));
        }
        if let Some(p) = previous {
            if k.time <= p {
                return Err(at.err(
                    format_args!("{item}.time"),
                    format!("{} is not after the previous key's {p}; keys must be in increasing time order", k.time),
                ));
            }
        }
        previous = Some(k.time);
        for (field, map) in [
            ("angles_deg", &k.angles_deg),
            ("translations", &k.translations),
        ] {
            for (name, v) in map {
                let here = format!("{item}.{field}.{name}");
                if !segment.contains_key(name) {
                    return Err(at.err(&here, format!("no segment named \"{name}\"")));
                }
                finite(v, &here, at)?;
            }
        }
    }
    Ok(())
}
