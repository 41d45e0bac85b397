//! Checks a parsed rig file for meaning before anything is built from it: names that exist and
//! are unique, a hierarchy without cycles, positive sizes, ranges. Every error names the file,
//! the item and the field (`rig.json: muscles[3].origins[1].bone: no bone named "femur_l"`).
//!
//! What needs the referenced files (mesh-bone boxes, the skin's size, muscle rest lengths) is
//! checked while loading (`rig::load`), with the same kind of path.
//!
//! This file holds the entry point [`validate`], the error [`Locator`], the limits on sizes and
//! the checks every item shares (names, paths, finite numbers), and the skin's and animation's
//! checks; `segments` checks the hierarchy, `components` the bones, stuffing and muscles, and
//! `skin_params` the skin parameters.

mod components;
mod segments;
mod skin_params;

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
    let (order, segment) = segments::check_segments(&rig.segments, at)?;
    let bone = components::check_components(rig, &segment, at)?;
    components::check_muscles(rig, &bone, at)?;
    skin_params::check_skin_params(&rig.skin_params, at)?;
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
