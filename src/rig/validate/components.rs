//! The components the skin follows: bones (an ellipsoid or a mesh each) and stuffing on named
//! segments, with names unique across bones, stuffing and muscles; and muscles, whose ends must
//! sit on two different bones and whose shape and per-slice profiles must be usable.

use std::collections::HashMap;

use super::{
    finite, name, non_empty_path, Locator, MAX_MUSCLE_DIVISIONS, MAX_VOLUME_EXPONENT, MIN_SIZE,
};
use crate::error::Result;
use crate::rig::schema::{EllipsoidDef, MuscleDef, RigFile};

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
pub(super) fn check_components(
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
pub(super) fn check_muscles(
    rig: &RigFile,
    bone: &HashMap<String, usize>,
    at: &Locator,
) -> Result<()> {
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
