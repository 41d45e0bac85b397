//! The rig file (SPEC §6): a JSON description of a body, its skin and an animation.
//!
//! - `schema`: the file as written, serde structs with the file's names and units.
//! - `validate`: what the values must mean, with `file: item.field: message` errors.
//! - `load`: parsing and building the engine's types (`Body`, skin mesh, `SkinParams`,
//!   `Animation`).
//!
//! Loading keeps the parsed file (`Rig::source`) so a rig can be edited and saved again;
//! `save_rig` writes it back in a stable, readable layout and load -> save -> load gives an equal
//! rig. Paths inside a rig are relative to the rig file, so a rig saved into another directory
//! must have its paths adjusted by the caller.

pub mod load;
pub mod schema;
mod validate;

use std::path::{Path, PathBuf};

pub use load::{build_rig, load_rig, parse_rig};
pub use schema::RigFile;
pub use validate::MAX_MUSCLE_DIVISIONS;

use crate::anchor::{BoneRestriction, BuildOptions};
use crate::animation::Animation;
use crate::body::Body;
use crate::error::{Error, Result};
use crate::io::obj::ObjMesh;
use crate::model::SkinParams;
use crate::skin::Skin;

/// A loaded rig: the engine's types and the file they came from.
#[derive(Clone, Debug)]
pub struct Rig {
    /// Segments in body order (every parent before its children); components are bones in file
    /// order, then stuffing, then muscles.
    pub body: Body,
    /// The skin as read, in the file's own vertex order (for writing frames back).
    pub skin_mesh: ObjMesh,
    /// The file's `skin_params`, ranges checked (`rig::validate`); absent fields take
    /// `SkinParams::default`.
    pub params: SkinParams,
    /// Keys indexed by body segment order.
    pub animation: Animation,
    /// The parsed file, for editing and saving.
    pub source: RigFile,
    /// Where the rig was loaded from.
    pub path: PathBuf,
    /// Per skin vertex (the file's order), the segments whose bones may hold it, from
    /// `skin.bones_by_weights`; `None`: every bone may.
    pub bone_restriction: Option<BoneRestriction>,
    /// What the loaders noticed and handled rather than refused (a referenced glTF's ignored
    /// nodes, non-uniform scales, ...), one line each, prefixed with the file: `deform` and
    /// `anchor` print them and `report.json` carries them.
    pub warnings: Vec<String>,
    /// The glTF skin's unskinned meshes under its joints, which move rigidly with them
    /// (`crate::import::gltf::attachments`); empty for an OBJ skin.
    pub attachments: Vec<crate::import::Attachment>,
    /// A glTF skin's output layout and look (seams, materials, textures, vertex colours), for
    /// the glTF output; `None` for an OBJ skin.
    pub gltf_surface: Option<crate::output::surface::OutputSurface>,
    /// Per skin vertex (the file's order), a glTF skin's weights as `(segment, weight)`, each
    /// joint counted on its own segment or, without one, its nearest ancestor's; for
    /// `skin_params.lbs_blend`. `None` for an OBJ skin.
    pub skin_weights: Option<Vec<Vec<(u32, f32)>>>,
}

impl Rig {
    /// The skin's spring network (welded seams, 1-ring, rest lengths).
    pub fn skin(&self) -> Skin {
        Skin::new(&self.skin_mesh.positions, &self.skin_mesh.triangles)
    }

    /// What [`build_model`](crate::anchor::build_model) needs of the rig besides its body,
    /// skin and parameters: the bones each welded vertex of `skin` (the rig's skin,
    /// [`Rig::skin`], or one like it) may follow, from `skin.bones_by_weights`, and the glTF
    /// skin's weights for `skin_params.lbs_blend`.
    pub fn build_options(&self, skin: &Skin) -> BuildOptions {
        BuildOptions {
            bones: self
                .bone_restriction
                .as_ref()
                .map(|r| welded_bone_restriction(r, skin)),
            lbs_weights: self.skin_weights.clone(),
            anchors: None,
        }
    }
}

/// A file-vertex bone restriction on the welded vertices of `skin`: a welded vertex may use
/// the bones of any of its file vertices (any bone at all when one of them is unrestricted,
/// an empty list).
fn welded_bone_restriction(r: &BoneRestriction, skin: &Skin) -> BoneRestriction {
    let mut lists: Vec<Option<Vec<u32>>> = vec![Some(Vec::new()); skin.vertex_count()];
    let mut unrestricted = vec![false; skin.vertex_count()];
    for (file_vertex, &v) in skin.source_to_vertex.iter().enumerate() {
        let own = r.of(file_vertex);
        if own.is_empty() {
            unrestricted[v as usize] = true;
        }
        if let Some(l) = &mut lists[v as usize] {
            l.extend_from_slice(own);
        }
    }
    for (l, &any) in lists.iter_mut().zip(&unrestricted) {
        if any {
            *l = None;
        }
    }
    let lists: Vec<Vec<u32>> = lists
        .into_iter()
        .map(|l| {
            let mut l = l.unwrap_or_default();
            l.sort_unstable();
            l.dedup();
            l
        })
        .collect();
    BoneRestriction::from_lists(&lists)
}

/// Writes a rig file, whole or not at all (temporary file, then rename).
pub fn save_rig(path: &Path, rig: &RigFile) -> Result<()> {
    let text = to_json(rig)?;
    crate::io::write_bytes_atomically(path, text.as_bytes())
}

/// The rig file's JSON text: serde_json's pretty layout, with every array or object whose
/// contents fit on one line (`[0.0, 1.2, 0.0]`, `{ "bone": "tibia", "at": [0.6, 0.9, 0.2] }`)
/// joined onto it, so a rig reads and diffs like a hand-written one.
pub fn to_json(rig: &RigFile) -> Result<String> {
    let pretty = serde_json::to_string_pretty(rig)
        .map_err(|e| Error::Runtime(format!("writing a rig: {e}")))?;
    let mut text = compact_short_blocks(&pretty, 100);
    text.push('\n');
    Ok(text)
}

/// Joins each block (array or object) of serde_json's pretty output onto one line when all its
/// children are single lines and the result fits in `width` columns. Works bottom up: a block
/// closes after its children, which were joined first.
///
/// It relies only on the pretty printer's layout: a line ending in `[` or `{` opens a block, a
/// line starting with `]` or `}` closes one, every other line is one complete value (strings
/// are escaped onto a single line), and items are separated by a trailing comma.
fn compact_short_blocks(pretty: &str, width: usize) -> String {
    let mut out: Vec<String> = Vec::new();
    // Per open block: index of its opening line in `out`, and whether a child stayed multi-line.
    let mut open: Vec<(usize, bool)> = Vec::new();
    for line in pretty.lines() {
        let t = line.trim_start();
        if t.starts_with(']') || t.starts_with('}') {
            let (start, has_block) = open.pop().unwrap_or((0, true));
            let items: Vec<&str> = out[start + 1..]
                .iter()
                .map(|l| {
                    let l = l.trim();
                    l.strip_suffix(',').unwrap_or(l)
                })
                .collect();
            let (lo, hi) = if t.starts_with(']') {
                ("", "")
            } else {
                (" ", " ")
            };
            let joined = format!("{}{lo}{}{hi}{}", out[start], items.join(", "), t);
            if !has_block && joined.len() <= width {
                out.truncate(start);
                out.push(joined);
            } else {
                out.push(line.to_string());
                if let Some(parent) = open.last_mut() {
                    parent.1 = true;
                }
            }
        } else {
            out.push(line.to_string());
            if t.ends_with('[') || t.ends_with('{') {
                open.push((out.len() - 1, false));
            }
        }
    }
    out.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_blocks_join_long_ones_stay() {
        let v = serde_json::json!({
            "a": [1.5, 2, 3],
            "b": { "c": [[1, 1], [2, 2]], "d": "x, ] {" },
            "long": (0..40).collect::<Vec<_>>(),
            "e": [],
        });
        let pretty = serde_json::to_string_pretty(&v).unwrap();
        let text = compact_short_blocks(&pretty, 60);
        // The same JSON value, whatever the layout.
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
        assert!(text.contains("\"a\": [1.5, 2, 3],"), "{text}");
        assert!(
            text.contains("\"b\": { \"c\": [[1, 1], [2, 2]], \"d\": \"x, ] {\" },"),
            "{text}"
        );
        // 40 numbers do not fit in 60 columns: one per line, as serde_json wrote them.
        assert!(text.contains("\"long\": [\n"), "{text}");
        assert!(
            text.lines().all(|l| l.len() <= 60 || !l.contains('[')),
            "{text}"
        );
    }
}
