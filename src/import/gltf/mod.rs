//! glTF 2.0 import of a skinned mesh, its joint hierarchy and its clips.
//!
//! What is read, and how (each stage in its own module):
//!
//! - **The skinned mesh**: the first node with both a mesh and a skin. Its primitives are merged
//!   in file order (vertices appended, indices offset), then *welded by exact position*, the
//!   first occurrence winning, exactly as [`crate::skin::Skin::new`] welds an OBJ. The welded
//!   vertex keeps the joints, weights and texture coordinates of its first occurrence; duplicates
//!   whose influences differ are counted (`weld_disagreements`). Per glTF, the mesh node's own
//!   transform does not apply to a skinned mesh: positions are taken as stored (the bind pose).
//!   See `primitives` and `weld`.
//! - **The joint hierarchy**: the skin's joints and all their ancestors, parents first (a
//!   depth-first walk from the roots in child order). Joints need not form one chain: in the
//!   Quaternius horse the hoof joints hang off root-level IK controllers, and the common
//!   ancestor (the armature node, not itself a joint) becomes the root. See `hierarchy`.
//! - **Clips**: every animation's translation, rotation and scale channels on those nodes
//!   (morph-weight channels are skipped with a warning), sampled by [`crate::import::clip`].
//!   See `clips`.
//! - **Attachments**: the unskinned meshes hung under the joints (antlers, a hat, eyes), which
//!   move rigidly with their joint. See [`attachments`].
//!
//! What the `gltf` crate's readers assume of an accessor (type, dimensions, stride, at least one
//! element) is checked before reading (`accessors`), so a malformed file gives an error, not a
//! panic; errors name the file and the item, e.g. `Horse.gltf: meshes[0].primitives[3]: ...`.
//! Sparse accessors are expanded by the crate. Required extensions that change how geometry is
//! stored (Draco, mesh quantization, ...) are refused; material-only ones are ignored with a
//! warning (`document`).

mod accessors;
pub mod attachments;
mod clips;
mod document;
mod hierarchy;
mod primitives;
mod weld;

use std::collections::HashMap;
use std::path::Path;

use glam::{Affine3A, Vec3};

use super::clip::{Clip, LocalTrs};
use crate::error::{Error, Result};

pub(super) use self::accessors::{check_accessor, read_indices, read_positions};
pub use self::hierarchy::global_transforms;

/// One node of the joint hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct JointNode {
    /// The node's name (unnamed nodes: `node<index>`; a repeated name gets `#<index>` appended
    /// so names stay unique, with a warning).
    pub name: String,
    /// Index of the node in the file's `nodes`.
    pub node: usize,
    /// Parent in this hierarchy; parents come before children.
    pub parent: Option<usize>,
    /// The node's own local transform in the file (its rest transform).
    pub rest: LocalTrs,
    /// Index in the skin's `joints` (what `JOINTS_n` attributes refer to); `None` for an
    /// ancestor that is not itself a joint.
    pub skin_joint: Option<usize>,
}

/// Per-vertex joint influences: vertex `v` has `per_vertex` slots
/// `joints[v * per_vertex + k]` (skin joint indices) with `weights[v * per_vertex + k]`.
/// `per_vertex` is 4 times the number of `JOINTS_n`/`WEIGHTS_n` sets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Influences {
    /// Influence slots per vertex (4 per `JOINTS_n`/`WEIGHTS_n` set).
    pub per_vertex: usize,
    /// Each slot's skin joint index (0 where the weight is 0).
    pub joints: Vec<u16>,
    /// Each slot's weight.
    pub weights: Vec<f32>,
}

impl Influences {
    /// The (skin joint, weight) slots of vertex `v`, zero weights included.
    pub fn of(&self, v: usize) -> impl Iterator<Item = (u16, f32)> + '_ {
        let r = v * self.per_vertex..(v + 1) * self.per_vertex;
        self.joints[r.clone()]
            .iter()
            .copied()
            .zip(self.weights[r].iter().copied())
    }
}

/// Where one primitive of the skinned mesh landed in the merged (unwelded) vertex and triangle
/// lists.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveRange {
    /// The primitive's material name, if it has a named one.
    pub material: Option<String>,
    /// Its first vertex in the merged vertices.
    pub first_vertex: usize,
    /// How many vertices it has.
    pub vertex_count: usize,
    /// Its first triangle in the merged triangles.
    pub first_triangle: usize,
    /// How many triangles it gave.
    pub triangle_count: usize,
}

/// A rigged, animated skin read from a glTF file.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfAsset {
    /// The file, as given, for messages.
    pub source: String,
    /// Name of the skinned mesh's node.
    pub mesh_node: String,
    /// Welded bind-pose positions (first occurrence order over the merged primitives).
    pub positions: Vec<Vec3>,
    /// Triangles over welded vertices, in file order (none dropped here; `Skin::new` drops
    /// degenerate ones).
    pub triangles: Vec<[u32; 3]>,
    /// `TEXCOORD_0` of each welded vertex's first occurrence, when every primitive has one.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Joint influences of each welded vertex (from its first occurrence).
    pub influences: Influences,
    /// For every merged (unwelded) vertex, its welded vertex: outputs in the file's own vertex
    /// order are `positions[source_to_vertex[i]]`.
    pub source_to_vertex: Vec<u32>,
    /// The merged vertices' texture coordinates (seams keep their own), when present.
    pub source_texcoords: Option<Vec<[f32; 2]>>,
    /// The merged triangles over unwelded vertices.
    pub source_triangles: Vec<[u32; 3]>,
    /// Where each primitive landed in the merged (unwelded) lists, in file order.
    pub primitives: Vec<PrimitiveRange>,
    /// Welded duplicates whose influences differ from the first occurrence's.
    pub weld_disagreements: usize,
    /// The joint hierarchy, parents first.
    pub joints: Vec<JointNode>,
    /// For each skin joint (the skin's `joints` order), its index in `joints`.
    pub skin_joints: Vec<usize>,
    /// For each skin joint, its inverse bind matrix (identity where the file has none).
    pub inverse_bind: Vec<Affine3A>,
    /// Every animation, as a clip over `joints`, in file order.
    pub clips: Vec<Clip>,
    /// What was ignored or repaired while loading, one line each.
    pub warnings: Vec<String>,
    /// Unskinned meshes under the joints, which move rigidly with them
    /// ([`attachments`]).
    pub attachments: Vec<attachments::Attachment>,
    /// Materials, textures, images and vertex colours, for the glTF output.
    pub appearance: super::appearance::Appearance,
}

/// Loads the skinned mesh, its joint hierarchy and every clip of a `.gltf` or `.glb` file.
pub fn load_gltf(path: &Path) -> Result<GltfAsset> {
    let file = path.display().to_string();
    let mut warnings = Vec::new();
    let document::Opened { doc, look, blob } = document::open_document(path, &file, &mut warnings)?;

    let base = path.parent();
    let buffers = document::load_buffers(&doc, base, blob, &file)?;
    let get = |b: ::gltf::Buffer| buffers.get(b.index()).map(|d| d.as_slice());

    let (mesh, skin, mesh_node) = find_skinned_mesh(&doc, &file, &mut warnings)?;
    let mesh_loc = format!("{file}: meshes[{}]", mesh.index());
    let skin_loc = format!("{file}: skins[{}]", skin.index());
    let skin_nodes: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    if skin_nodes.is_empty() {
        return Err(Error::input(&skin_loc, "the skin has no joints"));
    }

    let merged =
        primitives::read_primitives(&mesh, &get, &mesh_loc, skin_nodes.len(), &mut warnings)?;
    let appearance =
        super::appearance::read_appearance(look, &doc, &mesh, &get, base, &mut warnings);
    let welded = weld::weld(&merged);
    if welded.disagreements > 0 {
        warnings.push(format!(
            "{} welded duplicate vertices carry influences that differ from their first occurrence (the first is kept)",
            welded.disagreements
        ));
    }
    let inverse_bind = primitives::read_inverse_bind(&skin, &get, &skin_loc, skin_nodes.len())?;

    let joints = hierarchy::build_hierarchy(&doc, &skin_nodes, &file, &mut warnings)?;
    let node_to_joint: HashMap<usize, usize> = joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.node, i))
        .collect();
    let skin_joints: Vec<usize> = skin_nodes.iter().map(|n| node_to_joint[n]).collect();
    let clips = clips::read_clips(&doc, &get, &node_to_joint, &file, &mut warnings)?;
    warn_non_uniform_scale(&joints, &mut warnings);

    let mut asset = GltfAsset {
        source: file,
        mesh_node: mesh_node
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("node{}", mesh_node.index())),
        positions: welded.positions,
        triangles: merged
            .triangles
            .iter()
            .map(|t| t.map(|i| welded.source_to_vertex[i as usize]))
            .collect(),
        texcoords: welded.texcoords,
        influences: welded.influences,
        source_to_vertex: welded.source_to_vertex,
        source_texcoords: merged.texcoords,
        source_triangles: merged.triangles,
        primitives: merged.ranges,
        weld_disagreements: welded.disagreements,
        appearance,
        joints,
        skin_joints,
        inverse_bind,
        clips,
        warnings,
        attachments: Vec::new(),
    };
    let (attachments, ignored) = attachments::read_attachments(&doc, &get, &asset)?;
    asset.attachments = attachments;
    asset.warnings.extend(ignored);
    Ok(asset)
}

/// The skinned mesh: the first node with both a mesh and a skin (more are warned about).
fn find_skinned_mesh<'d>(
    doc: &'d ::gltf::Document,
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<(::gltf::Mesh<'d>, ::gltf::Skin<'d>, ::gltf::Node<'d>)> {
    let mut skinned = doc.nodes().filter_map(|n| Some((n.mesh()?, n.skin()?, n)));
    let Some((mesh, skin, mesh_node)) = skinned.next() else {
        let (m, s) = (doc.meshes().count(), doc.skins().count());
        let msg = if m == 0 {
            "no mesh: the file holds no meshes".to_string()
        } else {
            format!("no skin: no node has both a mesh and a skin (meshes: {m}, skins: {s}); sinew needs a rigged (skinned) mesh")
        };
        return Err(Error::input(file, msg));
    };
    let extra = skinned.count();
    if extra > 0 {
        warnings.push(format!(
            "{extra} more skinned mesh node(s) ignored; using nodes[{}]",
            mesh_node.index()
        ));
    }
    Ok((mesh, skin, mesh_node))
}

/// Uniform node scales are baked into the rigid skeleton exactly (`convert::rigid_locals`);
/// a non-uniform one is approximated by its rotation, so say where (the first such node).
fn warn_non_uniform_scale(joints: &[JointNode], warnings: &mut Vec<String>) {
    if let Some(j) = joints.iter().find(|j| {
        let s = j.rest.scale;
        (s.max_element() - s.min_element()).abs() > 1e-3 * s.abs().max_element()
    }) {
        warnings.push(format!(
            "node \"{}\" has a non-uniform scale {:?}: sinew's segments are rigid, so joints under it keep its rotation and position but not its stretch (skin weights still follow it under LBS)",
            j.name,
            j.rest.scale.to_array()
        ));
    }
}

impl GltfAsset {
    /// Names of the clips, in file order.
    pub fn clip_names(&self) -> Vec<&str> {
        self.clips.iter().map(|c| c.name.as_str()).collect()
    }

    /// The clip called `name`; the error lists the ones there are.
    pub fn clip(&self, name: &str) -> Result<&Clip> {
        self.clips.iter().find(|c| c.name == name).ok_or_else(|| {
            Error::input(
                format!("{}: animations", self.source),
                format!(
                    "no clip named \"{name}\"; the file has: {}",
                    self.clip_names().join(", ")
                ),
            )
        })
    }

    /// The clip's last key time, seconds.
    pub fn clip_duration(&self, name: &str) -> Result<f32> {
        Ok(self.clip(name)?.duration())
    }

    /// The rest (file) local transform of every joint node.
    pub fn rest_locals(&self) -> Vec<LocalTrs> {
        self.joints.iter().map(|j| j.rest).collect()
    }

    /// Local transforms of every joint node at time `t` of clip `name` (times clamp to each
    /// channel's keys).
    pub fn sample_clip(&self, name: &str, t: f32) -> Result<Vec<LocalTrs>> {
        Ok(self.clip(name)?.sample(&self.rest_locals(), t))
    }

    /// Global (world) transforms of the joint nodes for the given locals, f32.
    pub fn global_transforms(&self, locals: &[LocalTrs]) -> Vec<Affine3A> {
        global_transforms(&self.joints, locals)
            .iter()
            .map(|m| m.as_affine3a())
            .collect()
    }
}
