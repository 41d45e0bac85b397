//! From rig-file text to the engine's types: parse (with the JSON path and line of any shape
//! error), validate, load the referenced meshes, and build the `Body`, skin mesh, parameters and
//! animation.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};

use super::schema::*;
use super::validate::{validate, Locator, Resolved};
use super::Rig;
use crate::anchor::BoneRestriction;
use crate::animation::{Animation, Interpolation, Key};
use crate::body::{
    Body, Ellipsoid, MeshBone, Muscle, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use crate::error::{Error, Result};
use crate::import::{load_gltf, GltfAsset};
use crate::io::obj::{load_obj, ObjMesh, ObjStatement};
use crate::math::{quat_from_euler_deg, v3};

/// Parses rig-file text. `file` is what errors call it. Shape errors name the JSON path, the
/// line and the column; syntax errors the line and column.
pub fn parse_rig(text: &str, file: &str) -> Result<RigFile> {
    check_header(text, file)?;
    let mut de = serde_json::Deserializer::from_str(text);
    let rig: RigFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        json_error(e.inner(), file, Some(&path))
    })?;
    // Nothing but whitespace may follow the rig's object.
    de.end().map_err(|e| json_error(&e, file, None))?;
    Ok(rig)
}

/// Reads `format` and `version` alone first, so that a file that is not a rig at all (a glTF, a
/// report) is told so instead of getting "unknown field" for its first key.
fn check_header(text: &str, file: &str) -> Result<()> {
    #[derive(serde::Deserialize)]
    struct Header {
        format: Option<serde_json::Value>,
        version: Option<serde_json::Value>,
    }
    let h: Header = serde_json::from_str(text).map_err(|e| json_error(&e, file, None))?;
    let at = Locator { file };
    match &h.format {
        Some(serde_json::Value::String(s)) if s == "sinew-rig" => {}
        None => {
            return Err(at.err(
                "format",
                "missing: a rig file starts with \"format\": \"sinew-rig\", \"version\": 1",
            ))
        }
        Some(other) => {
            return Err(at.err("format", format!("expected \"sinew-rig\", found {other}")))
        }
    }
    match &h.version {
        Some(v) if v.as_u64() == Some(1) => Ok(()),
        None => Err(at.err("version", "missing: this sinew reads \"version\": 1")),
        Some(other) => Err(at.err(
            "version",
            format!("version {other} is not supported (this sinew reads version 1)"),
        )),
    }
}

/// A serde_json error as ours: `file:line:column` for syntax errors, `file: path` with the
/// line and column in the message for shape errors.
fn json_error(e: &serde_json::Error, file: &str, path: Option<&str>) -> Error {
    let full = e.to_string();
    // serde_json appends " at line L column C"; we put the position where it belongs.
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    match (e.classify(), path) {
        (serde_json::error::Category::Data, Some(p)) if p != "." => Error::input(
            format!("{file}: {p}"),
            format!("{message} (line {}, column {})", e.line(), e.column()),
        ),
        _ => Error::input(format!("{file}:{}:{}", e.line(), e.column()), message),
    }
}

/// Loads, validates and builds a rig (see `rig::load_rig`).
pub fn load_rig(path: &Path) -> Result<Rig> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let file = path.display().to_string();
    let source = parse_rig(&text, &file)?;
    build_rig(source, path)
}

/// Builds the engine's types from a parsed rig file; `path` is the rig file's path (meshes are
/// relative to its directory, and errors name it).
pub fn build_rig(source: RigFile, path: &Path) -> Result<Rig> {
    let file = path.display().to_string();
    let at = Locator { file: &file };
    let names = validate(&source, &at)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();

    let (skin_gltf, skin_mesh, extent) = load_skin(&source, &dir, &at)?;
    let body = build_body(&source, &names, &dir, extent, &at)?;
    let (animation, animation_warnings) =
        build_rig_animation(&source, &skin_gltf, &names, &dir, extent, &at)?;

    let bone_restriction = match (source.skin.bones_by_weights, &skin_gltf) {
        (Some(fraction), Some((_, asset))) => Some(bones_by_weights(asset, &body, fraction)),
        _ => None,
    };

    let skin_weights = skin_gltf
        .as_ref()
        .map(|(_, asset)| weights_by_segment(asset, &body));
    let mut warnings = Vec::new();
    if let Some((name, asset)) = &skin_gltf {
        warnings.extend(asset.warnings.iter().map(|w| format!("{name}: {w}")));
    }
    warnings.extend(animation_warnings);
    // The asset ends here: its look and attachments move into the rig (images uncopied).
    let (gltf_surface, attachments) = match skin_gltf {
        Some((_, mut a)) => (
            Some(crate::output::surface::OutputSurface::take_from_gltf(
                &mut a,
            )),
            a.attachments,
        ),
        None => (None, Vec::new()),
    };
    Ok(Rig {
        warnings,
        attachments,
        gltf_surface,
        skin_weights,
        params: source.skin_params.clone(),
        bone_restriction,
        body,
        skin_mesh,
        animation,
        path: path.to_path_buf(),
        source,
    })
}

/// The skin's glTF file name and asset, when it is a glTF skin.
type SkinGltf<'a> = Option<(&'a String, GltfAsset)>;

/// Loads the skin: its glTF asset (if any), its mesh (checked within range) and the length of
/// its box's diagonal.
fn load_skin<'a>(
    source: &'a RigFile,
    dir: &Path,
    at: &Locator,
) -> Result<(SkinGltf<'a>, ObjMesh, f32)> {
    // A glTF skin is read once, and reused when the animation names the same file.
    let skin_gltf = match (&source.skin.obj, &source.skin.gltf) {
        (None, Some(g)) => Some((g, load_referenced_gltf(dir, g, "skin.gltf", at)?)),
        _ => None,
    };
    let skin_mesh = match (&source.skin.obj, &skin_gltf) {
        (Some(obj), _) => load_referenced_obj(dir, obj, "skin.obj", at)?,
        (None, Some((_, asset))) => gltf_skin_mesh(asset),
        (None, None) => return Err(at.err("skin", "give exactly one of \"obj\" and \"gltf\"")),
    };
    within_range(
        &skin_mesh.positions,
        if skin_gltf.is_some() {
            "skin.gltf"
        } else {
            "skin.obj"
        },
        at,
    )?;
    let extent =
        crate::skin::bounding_box(&skin_mesh.positions).map_or(0.0, |(lo, hi)| (hi - lo).length());
    Ok((skin_gltf, skin_mesh, extent))
}

/// Builds the body: the skeleton, the bones (loading mesh bones), the stuffing and the muscles.
fn build_body(
    source: &RigFile,
    names: &Resolved,
    dir: &Path,
    extent: f32,
    at: &Locator,
) -> Result<Body> {
    let skeleton = build_skeleton(source, names);
    let mut body = Body {
        skeleton,
        bone_count: source.bones.len(),
        ..Default::default()
    };
    for (i, b) in source.bones.iter().enumerate() {
        let shape = match (&b.ellipsoid, &b.mesh) {
            (Some(e), _) => RigidShape::Ellipsoid(ellipsoid(e)),
            (None, Some(m)) => {
                RigidShape::Mesh(mesh_bone(dir, m, &format!("bones[{i}].mesh.obj"), at)?)
            }
            (None, None) => {
                return Err(at.err(format_args!("bones[{i}]"), "give \"ellipsoid\" or \"mesh\""))
            }
        };
        body.rigids.push(Rigid {
            name: b.name.clone(),
            kind: TissueKind::Bone,
            segment: names.segment[&b.segment],
            shape,
        });
    }
    for s in &source.stuffing {
        body.rigids.push(Rigid {
            name: s.name.clone(),
            kind: TissueKind::Stuffing,
            segment: names.segment[&s.segment],
            shape: RigidShape::Ellipsoid(ellipsoid(&s.ellipsoid)),
        });
    }
    let rest_world = body.skeleton.rest_world();
    for (i, m) in source.muscles.iter().enumerate() {
        let muscle = build_muscle(&body, &rest_world, names, m, i, extent, at)?;
        body.muscles.push(muscle);
    }
    Ok(body)
}

/// Builds muscle `i` on the body's bones, refusing one of zero rest length.
fn build_muscle(
    body: &Body,
    rest_world: &[Affine3A],
    names: &Resolved,
    m: &MuscleDef,
    i: usize,
    extent: f32,
    at: &Locator,
) -> Result<Muscle> {
    let attach = |a: &AttachDef| body.attachment(names.bone[&a.bone], v3(a.at));
    let origins = [attach(&m.origins[0]), attach(&m.origins[1])];
    let insertions = [attach(&m.insertions[0]), attach(&m.insertions[1])];
    // A muscle of zero rest length has no axis to slice; this needs the bones' rest places.
    let world = |a: &crate::body::Attachment| rest_world[a.segment].transform_point3(a.local);
    let o = (world(&origins[0]) + world(&origins[1])) * 0.5;
    let ins = (world(&insertions[0]) + world(&insertions[1])) * 0.5;
    let length = (ins - o).length();
    if length.is_nan() || length <= 1e-6 * extent.max(f32::MIN_POSITIVE) {
        return Err(at.err(
            format_args!("muscles[{i}]"),
            format!(
                "rest length {length}: at the rest pose the insertions' midpoint {ins} is on the origins' midpoint {o}; move an end"
            ),
        ));
    }
    let mut muscle = Muscle::new(&m.name, origins, insertions, m.belly_width);
    muscle.slices = m.slices as usize;
    muscle.ring = m.ring as usize;
    muscle.thickness_ratio = m.thickness_ratio;
    muscle.scale = m.scale.clone().unwrap_or_default();
    muscle.offset = m.offset.iter().flatten().map(|&o| v3(o)).collect();
    muscle.twist = m
        .twist_deg
        .iter()
        .flatten()
        .map(|t| t.to_radians())
        .collect();
    muscle.volume_exponent = m.volume_exponent;
    Ok(muscle)
}

/// Builds the rig's animation (none, keys, or a glTF clip, reusing the skin's asset when it is
/// the same file); returns it with the warnings of a separately loaded animation glTF.
fn build_rig_animation(
    source: &RigFile,
    skin_gltf: &SkinGltf,
    names: &Resolved,
    dir: &Path,
    extent: f32,
    at: &Locator,
) -> Result<(Animation, Vec<String>)> {
    let mut animation_warnings = Vec::new();
    let animation = match &source.animation {
        None => Animation::default(),
        Some(a) => match &a.gltf {
            None => build_animation(a, names),
            Some(g) => match skin_gltf {
                Some((skin_file, asset)) if *skin_file == g => {
                    gltf_animation(a, asset, names, extent, at)?
                }
                _ => {
                    let asset = load_referenced_gltf(dir, g, "animation.gltf", at)?;
                    animation_warnings.extend(asset.warnings.iter().map(|w| format!("{g}: {w}")));
                    gltf_animation(a, &asset, names, extent, at)?
                }
            },
        },
    };
    Ok((animation, animation_warnings))
}

fn build_skeleton(source: &RigFile, names: &Resolved) -> Skeleton {
    let segments = names
        .order
        .iter()
        .map(|&f| {
            let s = &source.segments[f];
            let (min, max) = match &s.limits_deg {
                Some(l) => (crate::math::radians(l.min), crate::math::radians(l.max)),
                None => (Vec3::NEG_INFINITY, Vec3::INFINITY),
            };
            Segment {
                name: s.name.clone(),
                parent: s.parent.as_ref().map(|p| names.segment[p]),
                rest_translation: v3(s.rest.translation),
                rest_rotation: quat_from_euler_deg(s.rest.rotation_deg),
                limits_min: min,
                limits_max: max,
            }
        })
        .collect();
    Skeleton { segments }
}

fn ellipsoid(e: &EllipsoidDef) -> Ellipsoid {
    Ellipsoid {
        center: v3(e.center),
        rotation: quat_from_euler_deg(e.rotation_deg),
        radii: v3(e.radii),
    }
}

/// Loads a mesh bone's OBJ and places it in its segment's frame: `T(translation) R(rotation)
/// S(scale)` applied to the file's vertices.
fn mesh_bone(dir: &Path, m: &MeshDef, item: &str, at: &Locator) -> Result<MeshBone> {
    let mesh = load_referenced_obj(dir, &m.obj, item, at)?;
    let place = Affine3A::from_scale_rotation_translation(
        v3(m.scale),
        quat_from_euler_deg(m.rotation_deg),
        v3(m.translation),
    );
    let vertices: Vec<Vec3> = mesh
        .positions
        .iter()
        .map(|&p| place.transform_point3(p))
        .collect();
    within_range(&vertices, item, at)?;
    Ok(MeshBone::new(vertices, mesh.triangles))
}

/// Refuses a mesh (a skin, or a mesh bone as placed) with a coordinate past
/// `validate::MAX_MAGNITUDE`: its box, edge lengths and distances would overflow f32.
fn within_range(points: &[Vec3], item: &str, at: &Locator) -> Result<()> {
    let limit = super::validate::MAX_MAGNITUDE;
    match points.iter().position(|p| p.abs().max_element() > limit) {
        None => Ok(()),
        Some(i) => {
            let p = points[i];
            let c = (0..3).find(|&c| p[c].abs() > limit).unwrap_or(0);
            Err(at.err(
                item,
                format!(
                    "vertex {} is at {p}: {}",
                    i + 1,
                    super::validate::out_of_range(c, p[c])
                ),
            ))
        }
    }
}

/// Loads an OBJ named by the rig (relative to its directory); any failure, a missing file
/// included, is bad input located at the rig item that names it.
fn load_referenced_obj(dir: &Path, name: &str, item: &str, at: &Locator) -> Result<ObjMesh> {
    let path: PathBuf = dir.join(name);
    load_obj(&path).map_err(|e| at.err(item, e.to_string()))
}

fn build_animation(a: &AnimationDef, names: &Resolved) -> Animation {
    let n = names.order.len();
    let keys = a
        .keys
        .iter()
        .flatten()
        .map(|k| {
            let mut key = Key {
                time: k.time,
                angles: vec![Vec3::ZERO; n],
                translations: vec![Vec3::ZERO; n],
            };
            for (name, deg) in &k.angles_deg {
                key.angles[names.segment[name]] = crate::math::radians(*deg);
            }
            for (name, t) in &k.translations {
                key.translations[names.segment[name]] = v3(*t);
            }
            key
        })
        .collect();
    animation_of(a, keys)
}

/// The animation of `keys` with the timing the rig's `animation` item gives (`fps`,
/// `interpolation`, `looping`), wherever the keys came from (the file or a glTF clip).
fn animation_of(a: &AnimationDef, keys: Vec<Key>) -> Animation {
    Animation {
        fps: a.fps,
        interpolation: match a.interpolation {
            InterpolationDef::Linear => Interpolation::Linear,
            InterpolationDef::Smooth => Interpolation::Smooth,
        },
        looping: a.looping,
        keys,
    }
}

/// Loads a glTF named by the rig (relative to its directory); any failure is bad input located
/// at the rig item that names it.
fn load_referenced_gltf(dir: &Path, name: &str, item: &str, at: &Locator) -> Result<GltfAsset> {
    load_gltf(&dir.join(name)).map_err(|e| at.err(item, e.to_string()))
}

/// A glTF skin as the engine's mesh: the welded vertices (`GltfAsset::positions`, the order
/// frames are written in) and triangles; texture coordinates keep the file's seams, since an
/// OBJ face indexes positions and texture coordinates separately.
fn gltf_skin_mesh(asset: &GltfAsset) -> ObjMesh {
    let mut mesh = ObjMesh::from_triangles(asset.positions.clone(), asset.triangles.clone());
    if let Some(uv) = &asset.source_texcoords {
        mesh.texcoords = uv.clone();
        mesh.face_texcoords = asset.source_triangles.iter().flatten().copied().collect();
        mesh.texcoord_indices = asset.source_triangles.clone();
    }
    let name = crate::io::obj::object_name(&asset.mesh_node);
    if !name.is_empty() {
        mesh.statements.push(ObjStatement {
            before_face: 0,
            text: format!("o {name}"),
        });
    }
    mesh
}

/// `skin.bones_by_weights`: per welded glTF vertex (the skin mesh's order), the segments whose
/// bones may hold it. A joint's weight counts for the nearest bone at or above it (a joint
/// without a bone moves with that one); a segment qualifies with more than no weight and at
/// least `fraction` of the vertex's total. Joints that are not segments of the rig are ignored.
fn bones_by_weights(asset: &GltfAsset, body: &Body, fraction: f32) -> BoneRestriction {
    const NO_BONE: u32 = u32::MAX;
    let segments = &body.skeleton.segments;
    let mut has_bone = vec![false; segments.len()];
    for b in body.bones() {
        has_bone[b.segment] = true;
    }
    let bone_at_or_above = |mut s: usize| -> Option<usize> {
        loop {
            if has_bone[s] {
                return Some(s);
            }
            s = segments[s].parent?;
        }
    };
    let bone_of_skin_joint: Vec<Option<usize>> = asset
        .skin_joints
        .iter()
        .map(|&j| {
            let name = &asset.joints[j].name;
            segments
                .iter()
                .position(|s| &s.name == name)
                .and_then(bone_at_or_above)
        })
        .collect();
    let lists: Vec<Vec<u32>> = (0..asset.positions.len())
        .map(|v| {
            let mut shares: Vec<(u32, f32)> = Vec::new();
            let mut total = 0.0f32;
            for (k, w) in asset.influences.of(v) {
                if w.is_nan() || w <= 0.0 {
                    continue;
                }
                total += w;
                if let Some(s) = bone_of_skin_joint.get(k as usize).copied().flatten() {
                    match shares.iter_mut().find(|e| e.0 == s as u32) {
                        Some(e) => e.1 += w,
                        None => shares.push((s as u32, w)),
                    }
                }
            }
            let mut l: Vec<u32> = shares
                .into_iter()
                .filter(|&(_, w)| w > 0.0 && w >= fraction * total)
                .map(|(s, _)| s)
                .collect();
            l.sort_unstable();
            // Weighted, but to no joint with a bone at or above it: no bone may hold it (an
            // empty list would allow every bone).
            if l.is_empty() && total > 0.0 {
                l.push(NO_BONE);
            }
            l
        })
        .collect();
    BoneRestriction::from_lists(&lists)
}

/// Per skin vertex, its glTF weights as `(segment, weight)`: each skin joint on the segment of
/// its name or, when it has none, on the nearest ancestor joint's (a joint without a segment
/// does not move relative to its parent: the loader refuses clips that move one); weights of
/// joints with no segment at or above them are dropped.
fn weights_by_segment(asset: &GltfAsset, body: &Body) -> Vec<Vec<(u32, f32)>> {
    let segments = &body.skeleton.segments;
    let segment_of_joint = |mut j: usize| -> Option<u32> {
        loop {
            let name = &asset.joints[j].name;
            if let Some(s) = segments.iter().position(|s| &s.name == name) {
                return Some(s as u32);
            }
            j = asset.joints[j].parent?;
        }
    };
    let of_skin_joint: Vec<Option<u32>> = asset
        .skin_joints
        .iter()
        .map(|&j| segment_of_joint(j))
        .collect();
    (0..asset.positions.len())
        .map(|v| {
            let mut shares: Vec<(u32, f32)> = Vec::new();
            for (k, w) in asset.influences.of(v) {
                if w.is_nan() || w <= 0.0 {
                    continue;
                }
                if let Some(s) = of_skin_joint.get(k as usize).copied().flatten() {
                    match shares.iter_mut().find(|e| e.0 == s) {
                        Some(e) => e.1 += w,
                        None => shares.push((s, w)),
                    }
                }
            }
            shares
        })
        .collect()
}

/// Most frames a glTF clip is sampled into (an hour at 24 fps is 86,400): past any real clip,
/// and it keeps a typo in `fps` from allocating gigabytes of keys.
const MAX_CLIP_FRAMES: usize = 100_000;

/// A glTF clip as keys of the rig's segments: one key per frame of the rig's `fps` over the
/// clip (and one at its end when that falls between frames), so every frame is a key and
/// plays the clip exactly. Each key holds `GltfAsset::pose_at`: angles relative to the glTF
/// bind pose (so the segments' rest must be that pose, as `sinew fit` writes it) and
/// translation offsets. Segments are matched to joints by name; a joint the clip moves that is
/// not a segment is an error.
///
/// XYZ Euler angles name every rotation twice, `(a, b, c)` and `(a + π, π - b, c + π)`; each
/// key takes the one nearer the previous key, so that angles interpolate without a flip where
/// the middle angle passes ±90°. Both stay within ±180°, where `sinew fit` puts the limits.
fn gltf_animation(
    a: &AnimationDef,
    asset: &GltfAsset,
    names: &Resolved,
    extent: f32,
    at: &Locator,
) -> Result<Animation> {
    let Some(clip_name) = &a.clip else {
        return Err(at.err(
            "animation.clip",
            format!(
                "missing: name the clip to play; {} has: {}",
                asset.source,
                asset.clip_names().join(", ")
            ),
        ));
    };
    let clip = asset
        .clip(clip_name)
        .map_err(|e| at.err("animation.clip", e.to_string()))?;
    let duration = clip.duration() as f64;
    let frames = (duration * a.fps as f64 + 1e-4).floor();
    if frames > MAX_CLIP_FRAMES as f64 {
        return Err(at.err(
            "animation.fps",
            format!(
                "{} frames per second over the {} s of clip \"{clip_name}\" make {frames} frames; at most {MAX_CLIP_FRAMES} are sampled",
                a.fps,
                clip.duration()
            ),
        ));
    }
    let frames = frames as usize;
    // The same expression as `Animation::frame_time`, so keys land exactly on frames.
    let mut times: Vec<f32> = (0..=frames)
        .map(|k| (k as f64 / a.fps as f64) as f32)
        .collect();
    if (*times.last().expect("one key at least") as f64) < duration - 1e-6 {
        times.push(duration as f32);
    }
    let n = names.order.len();
    let segment_of: Vec<Option<usize>> = asset
        .joints
        .iter()
        .map(|j| names.segment.get(&j.name).copied())
        .collect();
    let mut previous = vec![Vec3::ZERO; n];
    let mut keys = Vec::with_capacity(times.len());
    for &time in &times {
        let pose = asset
            .pose_at(clip_name, time)
            .map_err(|e| at.err("animation.clip", e.to_string()))?;
        let mut key = Key {
            time,
            angles: vec![Vec3::ZERO; n],
            translations: vec![Vec3::ZERO; n],
        };
        for (j, s) in segment_of.iter().enumerate() {
            let (angles, offset) = (pose.angles[j], pose.translations[j]);
            match s {
                Some(s) => {
                    key.angles[*s] = nearer_euler(angles, previous[*s]);
                    key.translations[*s] = offset;
                    previous[*s] = key.angles[*s];
                }
                None if angles.abs().max_element() > 1e-6
                    || offset.abs().max_element() > 1e-6 * extent =>
                {
                    return Err(at.err(
                        "animation.clip",
                        format!(
                            "clip \"{clip_name}\" moves joint \"{}\" of {}, which is not a segment of this rig",
                            asset.joints[j].name, asset.source
                        ),
                    ))
                }
                None => {}
            }
        }
        keys.push(key);
    }
    Ok(animation_of(a, keys))
}

/// Of the two XYZ Euler triples of one rotation, `e` and `(a + π, π - b, c + π)` (each angle
/// wrapped into (-π, π]), the one nearer to `previous`.
fn nearer_euler(e: Vec3, previous: Vec3) -> Vec3 {
    use std::f32::consts::PI;
    let wrap = |x: f32| {
        let y = (x + PI).rem_euclid(2.0 * PI) - PI;
        if y <= -PI {
            y + 2.0 * PI
        } else {
            y
        }
    };
    let other = Vec3::new(wrap(e.x + PI), wrap(PI - e.y), wrap(e.z + PI));
    if (other - previous).length_squared() < (e - previous).length_squared() {
        other
    } else {
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quat_from_euler_rad;

    #[test]
    fn the_nearer_euler_triple_is_the_same_rotation() {
        for e in [
            Vec3::new(0.3, -0.2, 1.1),
            Vec3::new(-2.9, 1.55, 3.0),  // middle angle near +90°
            Vec3::new(1.0, -1.56, -0.4), // and near -90°
            Vec3::new(3.0, 0.1, -3.0),
        ] {
            let q = quat_from_euler_rad(e);
            let wrap = |x: f32| x.sin().atan2(x.cos());
            let pi = std::f32::consts::PI;
            let other = Vec3::new(wrap(e.x + pi), wrap(pi - e.y), wrap(e.z + pi));
            // Near the other triple, the other one comes back.
            let got = nearer_euler(e, other * 0.9);
            assert_ne!(got, e);
            assert!(
                got.abs().max_element() <= std::f32::consts::PI + 1e-6,
                "{got}"
            );
            assert!(
                quat_from_euler_rad(got).dot(q).abs() > 1.0 - 1e-6,
                "{e} -> {got}"
            );
            // Near itself, itself.
            assert_eq!(nearer_euler(e, e), e);
        }
    }
}
