//! Unskinned meshes that hang under the skeleton — antlers under the head, a hat, eyes — and
//! move rigidly with the joint they hang under.
//!
//! A glTF character is often more than its skinned mesh: props and small parts are plain mesh
//! nodes placed *in the joint hierarchy*, so a viewer moves each one with the node above it,
//! rigidly, without skin weights. sinew reads every such node as an [`Attachment`]:
//!
//! - **Which nodes.** A node with a mesh and no skin, at or below a node of the joint hierarchy
//!   ([`GltfAsset::joints`]: the skin's joints and their ancestors). Its `joint` is the nearest
//!   such node at or above it. A mesh node under no joint at all (a static prop at the scene
//!   root) is not part of the character: it is ignored, with a warning naming it.
//! - **Where its vertices are.** In world space at the *bind pose*, the frame the skinned mesh is
//!   stored in: the joint's bind-pose global ([`bind_globals`](super::GltfAsset::bind_globals)) times the local
//!   transforms of the nodes from below the joint down to the mesh node itself, applied to the
//!   mesh's positions (all primitives merged, triangulated, not welded).
//! - **How it moves.** Nodes between the joint and the mesh are not animated by anything sinew
//!   reads, so the attachment is rigid in its joint's frame. With `W(t)` the joint's world
//!   transform at time `t` and `W(bind)` at the bind pose,
//!
//!   ```text
//!   x(t) = W(t) · W(bind)⁻¹ · x_bind
//!   ```
//!
//!   ([`Attachment::moved`], [`place`]). A sinew rig made from the glTF has one segment per
//!   joint node with the joint's name, rest = bind pose, so `W` is the segment's FK world
//!   transform; [`Attachment::joint_path`] lists the joint and its ancestors so that a rig
//!   without a segment for the joint itself finds the nearest one above it (a joint the rig
//!   dropped does not move relative to its parent, or the clip would not load).
//!
//! Reading applies the same checks as the skinned mesh (accessor types, counts, index ranges),
//! so a malformed file gives an error naming `file: meshes[i].primitives[k]`, never a panic.
//! Primitives that are not surfaces (points, lines) are skipped with a warning.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use glam::{Affine3A, DAffine3, DQuat, Quat, Vec3};

use super::{check_accessor, read_indices, read_positions, GltfAsset};
use crate::error::{Error, Result};

/// An unskinned mesh that moves rigidly with a joint of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// The mesh node's name (an unnamed node: `node<index>`).
    pub name: String,
    /// Index of the mesh node in the file's `nodes`.
    pub node: usize,
    /// The nearest node of the joint hierarchy at or above the mesh node: an index into
    /// [`GltfAsset::joints`].
    pub joint: usize,
    /// The names of `joint` and of its ancestors in the hierarchy, nearest first: a rig finds
    /// the segment that carries the attachment as the first of these it has.
    pub joint_path: Vec<String>,
    /// World-space positions at the bind pose, the primitives' vertices in file order (not
    /// welded: a cube keeps its sharp edges).
    pub positions: Vec<Vec3>,
    /// Triangles over `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// `TEXCOORD_0` per vertex, when every primitive has one.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// The name of the first named material among its primitives.
    pub material: Option<String>,
}

impl Attachment {
    /// The positions after the joint moved from its bind-pose world transform `bind` to
    /// `now`: `now · bind⁻¹ · x_bind`, composed in f64.
    pub fn moved(&self, now: &Affine3A, bind: &Affine3A) -> Vec<Vec3> {
        let m = now.as_daffine3() * bind.as_daffine3().inverse();
        self.positions
            .iter()
            .map(|p| m.transform_point3(p.as_dvec3()).as_vec3())
            .collect()
    }
}

/// Every attachment's positions for one frame: attachment `i` is carried by the joint whose
/// world transforms are `now(i)` at this frame and `bind(i)` at the bind pose.
pub fn place(
    attachments: &[Attachment],
    now: impl Fn(usize) -> Affine3A,
    bind: impl Fn(usize) -> Affine3A,
) -> Vec<Vec<Vec3>> {
    attachments
        .iter()
        .enumerate()
        .map(|(i, a)| a.moved(&now(i), &bind(i)))
        .collect()
}

/// The attachments of a loaded asset (its `joints` and `inverse_bind` read), and one warning
/// per mesh node that is ignored.
pub(crate) fn read_attachments<'s>(
    doc: &::gltf::Document,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    asset: &GltfAsset,
) -> Result<(Vec<Attachment>, Vec<String>)> {
    let file = &asset.source;
    let parent = parents(doc);
    let joint_of_node: std::collections::HashMap<usize, usize> = asset
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.node, i))
        .collect();
    let bind = asset.bind_globals();
    let nodes: Vec<::gltf::Node> = doc.nodes().collect();
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    for node in doc.nodes().filter(|n| n.skin().is_none()) {
        let Some(mesh) = node.mesh() else { continue };
        let name = node
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("node{}", node.index()));
        // Climb to the nearest hierarchy node, collecting the nodes passed on the way.
        let mut below = Vec::new();
        let mut at = Some(node.index());
        while let Some(i) = at.filter(|i| !joint_of_node.contains_key(i)) {
            if below.len() > nodes.len() {
                at = None; // a cycle of parents away from the joints
                break;
            }
            below.push(i);
            at = parent[i];
        }
        let Some(joint) = at.map(|i| joint_of_node[&i]) else {
            warnings.push(format!(
                "node \"{name}\" (a mesh without a skin, under no joint) is not part of the character; ignored"
            ));
            continue;
        };
        let mut world = bind[joint];
        for &i in below.iter().rev() {
            world *= local_transform(&nodes[i], file)?;
        }
        let loc = format!("{file}: meshes[{}]", mesh.index());
        let m = read_mesh(&mesh, get, &loc, &mut warnings)?;
        if m.triangles.is_empty() {
            warnings.push(format!(
                "node \"{name}\": its mesh has no triangles; ignored"
            ));
            continue;
        }
        out.push(Attachment {
            name,
            node: node.index(),
            joint,
            joint_path: joint_path(asset, joint),
            positions: m
                .positions
                .iter()
                .map(|p| world.transform_point3(p.as_dvec3()).as_vec3())
                .collect(),
            triangles: m.triangles,
            texcoords: m.texcoords,
            material: m.material,
        });
    }
    Ok((out, warnings))
}

/// The parent of every node (`None` for roots). The hierarchy reader has already refused a
/// node with two parents.
fn parents(doc: &::gltf::Document) -> Vec<Option<usize>> {
    let mut parent = vec![None; doc.nodes().count()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    parent
}

/// `joint` and its ancestors' names, nearest first.
fn joint_path(asset: &GltfAsset, joint: usize) -> Vec<String> {
    std::iter::successors(Some(joint), |&j| asset.joints[j].parent)
        .map(|j| asset.joints[j].name.clone())
        .collect()
}

/// A node's local transform, f64 (the rotation normalized, as the hierarchy reader does).
fn local_transform(node: &::gltf::Node, file: &str) -> Result<DAffine3> {
    let (t, r, s) = node.transform().decomposed();
    let (t, s) = (Vec3::from(t).as_dvec3(), Vec3::from(s).as_dvec3());
    let q = Quat::from_array(r).as_dquat();
    if !(t.is_finite() && s.is_finite() && q.is_finite()) {
        return Err(Error::input(
            format!("{file}: nodes[{}]", node.index()),
            "has a non-finite transform",
        ));
    }
    let q = if q.length_squared() > 0.0 {
        q.normalize()
    } else {
        DQuat::IDENTITY
    };
    Ok(DAffine3::from_scale_rotation_translation(s, q, t))
}

/// One attachment mesh's primitives, merged (positions in the mesh's own frame).
struct MeshData {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    texcoords: Option<Vec<[f32; 2]>>,
    material: Option<String>,
}

fn read_mesh<'s>(
    mesh: &::gltf::Mesh,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    mesh_loc: &str,
    warnings: &mut Vec<String>,
) -> Result<MeshData> {
    let surfaces: Vec<_> = mesh
        .primitives()
        .filter(|p| {
            let keep = matches!(
                p.mode(),
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            );
            if !keep {
                warnings.push(format!(
                    "{mesh_loc}.primitives[{}]: mode {:?} is not a surface; ignored",
                    p.index(),
                    p.mode()
                ));
            }
            keep
        })
        .collect();
    let all_uv = surfaces
        .iter()
        .all(|p| p.get(&Semantic::TexCoords(0)).is_some());
    let mut m = MeshData {
        positions: Vec::new(),
        triangles: Vec::new(),
        texcoords: all_uv.then(Vec::new),
        material: surfaces
            .iter()
            .find_map(|p| p.material().name().map(str::to_string)),
    };
    for p in &surfaces {
        let loc = format!("{mesh_loc}.primitives[{}]", p.index());
        let reader = p.reader(get.clone());
        let base = m.positions.len() as u32;
        let n = read_positions(p, get, &loc, &mut m.positions)?;
        if let Some(uv) = m.texcoords.as_mut() {
            let acc = p.get(&Semantic::TexCoords(0)).expect("all_uv");
            let uloc = format!("{loc}.attributes.TEXCOORD_0");
            let types = [DataType::F32, DataType::U8, DataType::U16];
            check_accessor(&acc, &[Dimensions::Vec2], &types, &uloc)?;
            if acc.count() != n {
                return Err(Error::input(
                    &loc,
                    format!(
                        "TEXCOORD_0 has {} elements but POSITION has {n}",
                        acc.count()
                    ),
                ));
            }
            let read = reader.read_tex_coords(0).ok_or_else(|| unreadable(&uloc))?;
            uv.extend(read.into_f32());
        }
        let idx = read_indices(p, &reader, n, &loc)?;
        m.triangles
            .extend(triangulate(p.mode(), &idx, &loc, warnings).map(|t| t.map(|i| i + base)));
    }
    Ok(m)
}

/// Triangles of a triangle list, strip or fan, one winding throughout.
fn triangulate<'i>(
    mode: Mode,
    idx: &'i [u32],
    loc: &str,
    warnings: &mut Vec<String>,
) -> Box<dyn Iterator<Item = [u32; 3]> + 'i> {
    match mode {
        Mode::TriangleStrip => Box::new((2..idx.len()).map(move |k| {
            // Every other triangle of a strip is flipped to keep one winding.
            if k % 2 == 0 {
                [idx[k - 2], idx[k - 1], idx[k]]
            } else {
                [idx[k - 1], idx[k - 2], idx[k]]
            }
        })),
        Mode::TriangleFan => Box::new((2..idx.len()).map(move |k| [idx[0], idx[k - 1], idx[k]])),
        _ => {
            if !idx.len().is_multiple_of(3) {
                warnings.push(format!(
                    "{loc}: {} indices is not a multiple of 3; the last ones ignored",
                    idx.len()
                ));
            }
            Box::new(idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]))
        }
    }
}

fn unreadable(loc: &str) -> Error {
    Error::input(loc, "its data cannot be read (a buffer or view is missing)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moved_is_now_times_bind_inverse() {
        let a = Attachment {
            name: "hat".into(),
            node: 0,
            joint: 0,
            joint_path: vec!["Head".into()],
            positions: vec![Vec3::new(1.0, 2.0, 3.0)],
            triangles: vec![],
            texcoords: None,
            material: None,
        };
        let bind = Affine3A::from_rotation_translation(Quat::from_rotation_y(0.3), Vec3::X);
        let now = Affine3A::from_rotation_translation(Quat::from_rotation_z(1.1), Vec3::Y * 2.0);
        // At the bind pose nothing moves.
        assert!(a.moved(&bind, &bind)[0].distance(a.positions[0]) < 1e-6);
        // Otherwise: the point's coordinates in the joint's bind frame, put in its frame now.
        let local = bind.inverse().transform_point3(a.positions[0]);
        let expected = now.transform_point3(local);
        assert!(a.moved(&now, &bind)[0].distance(expected) < 1e-5);
        let placed = place(std::slice::from_ref(&a), |_| now, |_| bind);
        assert_eq!(placed, vec![a.moved(&now, &bind)]);
    }
}
