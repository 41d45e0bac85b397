//! glTF 2.0 import of a skinned mesh, its joint hierarchy and its clips.
//!
//! What is read, and how:
//!
//! - **The skinned mesh**: the first node with both a mesh and a skin. Its primitives are merged
//!   in file order (vertices appended, indices offset), then *welded by exact position*, the
//!   first occurrence winning, exactly as [`crate::skin::Skin::new`] welds an OBJ. The welded
//!   vertex keeps the joints, weights and texture coordinates of its first occurrence; duplicates
//!   whose influences differ are counted (`weld_disagreements`). Per glTF, the mesh node's own
//!   transform does not apply to a skinned mesh: positions are taken as stored (the bind pose).
//! - **The joint hierarchy**: the skin's joints and all their ancestors, parents first (a
//!   depth-first walk from the roots in child order). Joints need not form one chain: in the
//!   Quaternius horse the hoof joints hang off root-level IK controllers, and the common
//!   ancestor (the armature node, not itself a joint) becomes the root.
//! - **Clips**: every animation's translation, rotation and scale channels on those nodes
//!   (morph-weight channels are skipped with a warning), sampled by [`crate::import::clip`].
//!
//! What the `gltf` crate's readers assume of an accessor (type, dimensions, stride, at least one
//! element) is checked before reading, so a malformed file gives an error, not a panic; errors
//! name the file and the item, e.g. `Horse.gltf: meshes[0].primitives[3]: ...`. Sparse
//! accessors are expanded by the crate. Required extensions that change how geometry is stored
//! (Draco, mesh quantization, ...) are refused; material-only ones are ignored with a warning.

use std::collections::HashMap;
use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::animation::util::ReadOutputs;
use ::gltf::mesh::{Mode, Semantic};
use glam::{Affine3A, Mat4, Quat, Vec3, Vec4};

use super::clip::{Channel, ChannelTarget, Clip, Interpolation, LocalTrs};
use crate::error::{Error, Result};

/// Required extensions that only concern materials, textures or lights: geometry, skinning and
/// animation read the same without them, so a file that requires them still loads (warned).
const HARMLESS_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_clearcoat",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
    "KHR_texture_basisu",
    "KHR_texture_transform",
    "EXT_texture_webp",
    "MSFT_texture_dds",
];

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
    pub per_vertex: usize,
    pub joints: Vec<u16>,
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
    pub material: Option<String>,
    pub first_vertex: usize,
    pub vertex_count: usize,
    pub first_triangle: usize,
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
    pub primitives: Vec<PrimitiveRange>,
    /// Welded duplicates whose influences differ from the first occurrence's.
    pub weld_disagreements: usize,
    /// The joint hierarchy, parents first.
    pub joints: Vec<JointNode>,
    /// For each skin joint (the skin's `joints` order), its index in `joints`.
    pub skin_joints: Vec<usize>,
    /// For each skin joint, its inverse bind matrix (identity where the file has none).
    pub inverse_bind: Vec<Affine3A>,
    pub clips: Vec<Clip>,
    /// What was ignored or repaired while loading, one line each.
    pub warnings: Vec<String>,
    /// Unskinned meshes under the joints, which move rigidly with them
    /// ([`super::attachments`]).
    pub attachments: Vec<super::attachments::Attachment>,
    /// Materials, textures, images and vertex colours, for the glTF output.
    pub appearance: super::appearance::Appearance,
}

/// Loads the skinned mesh, its joint hierarchy and every clip of a `.gltf` or `.glb` file.
pub fn load_gltf(path: &Path) -> Result<GltfAsset> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let mut warnings = Vec::new();

    let raw = ::gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| Error::input(&file, format!("not a readable glTF 2.0 file: {e}")))?;
    let blob = raw.blob;
    let mut root = raw.document.into_json();

    // Required extensions: refuse the ones that change how geometry or animation is stored,
    // drop the harmless ones so the validator accepts the file.
    for (i, ext) in root.extensions_required.iter().enumerate() {
        if !HARMLESS_EXTENSIONS.contains(&ext.as_str()) {
            return Err(Error::input(
                format!("{file}: extensionsRequired[{i}]"),
                format!(
                    "the file requires extension {ext}, which sinew does not support \
                     (re-export without it, e.g. without mesh compression or quantization)"
                ),
            ));
        }
        warnings.push(format!("extension {ext} (materials/textures only) ignored"));
    }
    root.extensions_required.clear();
    let look = super::appearance::AppearanceJson::of(&root);
    let doc = ::gltf::Document::from_json(root).map_err(|e| validation_error(&file, e))?;

    let base = path.parent();
    let mut blob = blob;
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in doc.buffers() {
        let loc = format!("{file}: buffers[{}]", buffer.index());
        let what = match buffer.source() {
            ::gltf::buffer::Source::Bin => "the GLB binary chunk".to_string(),
            ::gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                "its embedded data".to_string()
            }
            ::gltf::buffer::Source::Uri(uri) => format!("\"{uri}\""),
        };
        let data = ::gltf::buffer::Data::from_source_and_blob(buffer.source(), base, &mut blob)
            .map_err(|e| Error::input(&loc, format!("cannot load {what}: {e}")))?;
        if data.len() < buffer.length() {
            return Err(Error::input(
                &loc,
                format!(
                    "{what} holds {} bytes but the buffer declares {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data.0);
    }
    let get = |b: ::gltf::Buffer| buffers.get(b.index()).map(|d| d.as_slice());

    // The skinned mesh.
    let mut skinned = doc.nodes().filter_map(|n| Some((n.mesh()?, n.skin()?, n)));
    let Some((mesh, skin, mesh_node)) = skinned.next() else {
        let (m, s) = (doc.meshes().count(), doc.skins().count());
        let msg = if m == 0 {
            "no mesh: the file holds no meshes".to_string()
        } else {
            format!("no skin: no node has both a mesh and a skin (meshes: {m}, skins: {s}); sinew needs a rigged (skinned) mesh")
        };
        return Err(Error::input(&file, msg));
    };
    let extra = skinned.count();
    if extra > 0 {
        warnings.push(format!(
            "{extra} more skinned mesh node(s) ignored; using nodes[{}]",
            mesh_node.index()
        ));
    }
    let mesh_loc = format!("{file}: meshes[{}]", mesh.index());
    let skin_loc = format!("{file}: skins[{}]", skin.index());
    let skin_nodes: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    if skin_nodes.is_empty() {
        return Err(Error::input(&skin_loc, "the skin has no joints"));
    }

    let merged = read_primitives(&mesh, &get, &mesh_loc, skin_nodes.len(), &mut warnings)?;
    let appearance =
        super::appearance::read_appearance(look, &doc, &mesh, &get, base, &mut warnings);
    let welded = weld(&merged);
    if welded.disagreements > 0 {
        warnings.push(format!(
            "{} welded duplicate vertices carry influences that differ from their first occurrence (the first is kept)",
            welded.disagreements
        ));
    }

    // Inverse bind matrices.
    let inverse_bind = match skin.inverse_bind_matrices() {
        None => vec![Affine3A::IDENTITY; skin_nodes.len()],
        Some(acc) => {
            let loc = format!("{skin_loc}.inverseBindMatrices");
            check_accessor(&acc, &[Dimensions::Mat4], &[DataType::F32], &loc)?;
            if acc.count() < skin_nodes.len() {
                return Err(Error::input(
                    &loc,
                    format!("{} matrices for {} joints", acc.count(), skin_nodes.len()),
                ));
            }
            let mats = skin
                .reader(get)
                .read_inverse_bind_matrices()
                .ok_or_else(|| unreadable(&loc, &acc))?;
            let mut out = Vec::with_capacity(skin_nodes.len());
            for (j, m) in mats.take(skin_nodes.len()).enumerate() {
                let m = Mat4::from_cols_array_2d(&m);
                if !m.is_finite() || m.row(3).distance(Vec4::W) > 1e-5 {
                    return Err(Error::input(
                        &loc,
                        format!("matrix {j} is not a finite affine transform"),
                    ));
                }
                out.push(Affine3A::from_mat4(m));
            }
            out
        }
    };

    let joints = build_hierarchy(&doc, &skin_nodes, &file, &mut warnings)?;
    let node_to_joint: HashMap<usize, usize> = joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.node, i))
        .collect();
    let skin_joints: Vec<usize> = skin_nodes.iter().map(|n| node_to_joint[n]).collect();
    let clips = read_clips(&doc, &get, &node_to_joint, &file, &mut warnings)?;

    // Uniform node scales are baked into the rigid skeleton exactly (`convert::rigid_locals`);
    // a non-uniform one is approximated by its rotation, so say where.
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
    let (attachments, ignored) = super::attachments::read_attachments(&doc, &get, &asset)?;
    asset.attachments = attachments;
    asset.warnings.extend(ignored);
    Ok(asset)
}

fn validation_error(file: &str, e: ::gltf::Error) -> Error {
    match e {
        ::gltf::Error::Validation(list) if !list.is_empty() => {
            let (path, err) = &list[0];
            let more = match list.len() {
                1 => String::new(),
                n => format!(
                    " (and {} more problems, e.g. {})",
                    n - 1,
                    list[1..]
                        .iter()
                        .take(3)
                        .map(|(p, e)| format!("{p}: {e}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
            };
            Error::input(
                format!("{file}: {path}"),
                format!("invalid glTF: {err}{more}"),
            )
        }
        e => Error::input(file, format!("invalid glTF: {e}")),
    }
}

/// The primitive's indices (`0..n` when it has none), each checked against its `n` vertices.
pub(super) fn read_indices<'a, 's, F>(
    p: &::gltf::Primitive,
    reader: &::gltf::mesh::Reader<'a, 's, F>,
    n: usize,
    loc: &str,
) -> Result<Vec<u32>>
where
    F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let Some(acc) = p.indices() else {
        return Ok((0..n as u32).collect());
    };
    let iloc = format!("{loc}.indices");
    let types = [DataType::U8, DataType::U16, DataType::U32];
    check_accessor(&acc, &[Dimensions::Scalar], &types, &iloc)?;
    let v: Vec<u32> = reader
        .read_indices()
        .ok_or_else(|| unreadable(&iloc, &acc))?
        .into_u32()
        .collect();
    if let Some((k, &i)) = v.iter().enumerate().find(|&(_, &i)| i as usize >= n) {
        return Err(Error::input(
            &iloc,
            format!("index {k} is {i}, past the {n} vertices"),
        ));
    }
    Ok(v)
}

fn unreadable(loc: &str, acc: &::gltf::Accessor) -> Error {
    Error::input(
        loc,
        format!(
            "accessor {} cannot be read: its buffer view is missing or runs past its buffer",
            acc.index()
        ),
    )
}

/// Checks what the `gltf` crate's readers assume (and would panic or misread on otherwise);
/// the attachments' reader (`super::attachments`) checks its accessors with it too.
pub(super) fn check_accessor(
    acc: &::gltf::Accessor,
    dims: &[Dimensions],
    types: &[DataType],
    loc: &str,
) -> Result<()> {
    let bad = |m: String| Err(Error::input(loc, format!("accessor {}: {m}", acc.index())));
    if !dims.contains(&acc.dimensions()) {
        return bad(format!("is {:?}, expected {:?}", acc.dimensions(), dims));
    }
    if !types.contains(&acc.data_type()) {
        return bad(format!("holds {:?}, expected {:?}", acc.data_type(), types));
    }
    if acc.count() == 0 {
        return bad("is empty".into());
    }
    if let Some(view) = acc.view() {
        if let Some(stride) = view.stride() {
            if stride < acc.size() {
                return bad(format!(
                    "byteStride {stride} is smaller than an element ({} bytes)",
                    acc.size()
                ));
            }
        }
    }
    if let Some(sparse) = acc.sparse() {
        if sparse.count() == 0 {
            return bad("has an empty sparse section".into());
        }
    }
    Ok(())
}

/// Primitive `p`'s POSITION (at `loc`, `file: meshes[i].primitives[k]`), checked, read and
/// appended to `out`, every coordinate finite; returns how many. The skinned mesh and the
/// attachments (`super::attachments`) read theirs with it.
pub(super) fn read_positions<'s>(
    p: &::gltf::Primitive,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    loc: &str,
    out: &mut Vec<Vec3>,
) -> Result<usize> {
    let Some(acc) = p.get(&Semantic::Positions) else {
        return Err(Error::input(loc, "has no POSITION attribute"));
    };
    check_accessor(
        &acc,
        &[Dimensions::Vec3],
        &[DataType::F32],
        &format!("{loc}.attributes.POSITION"),
    )?;
    let read = p
        .reader(get.clone())
        .read_positions()
        .ok_or_else(|| unreadable(loc, &acc))?;
    for (i, q) in read.enumerate() {
        let q = Vec3::from(q);
        if !q.is_finite() {
            return Err(Error::input(
                loc,
                format!("POSITION of vertex {i} is not finite: {q}"),
            ));
        }
        out.push(q);
    }
    Ok(acc.count())
}

/// The skinned mesh's primitives, merged but not welded.
struct Merged {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    texcoords: Option<Vec<[f32; 2]>>,
    influences: Influences,
    ranges: Vec<PrimitiveRange>,
}

fn read_primitives<'s>(
    mesh: &::gltf::Mesh,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    mesh_loc: &str,
    joint_count: usize,
    warnings: &mut Vec<String>,
) -> Result<Merged> {
    let prims: Vec<_> = mesh.primitives().collect();
    // Influence slots: four per JOINTS_n/WEIGHTS_n set, as many sets as the richest primitive.
    let sets = prims
        .iter()
        .map(|p| {
            (0..)
                .take_while(|&s| p.get(&Semantic::Joints(s)).is_some())
                .count()
        })
        .max()
        .unwrap_or(0);
    let per_vertex = 4 * sets;
    let all_uv = prims
        .iter()
        .all(|p| p.get(&Semantic::TexCoords(0)).is_some());
    if !all_uv
        && prims
            .iter()
            .any(|p| p.get(&Semantic::TexCoords(0)).is_some())
    {
        warnings
            .push("TEXCOORD_0 is missing on some primitives; texture coordinates dropped".into());
    }

    let mut m = Merged {
        positions: Vec::new(),
        triangles: Vec::new(),
        texcoords: all_uv.then(Vec::new),
        influences: Influences {
            per_vertex,
            joints: Vec::new(),
            weights: Vec::new(),
        },
        ranges: Vec::new(),
    };
    for p in &prims {
        let loc = format!("{mesh_loc}.primitives[{}]", p.index());
        let reader = p.reader(get.clone());

        let base = m.positions.len();
        let first_triangle = m.triangles.len();
        let n = read_positions(p, get, &loc, &mut m.positions)?;

        // Every other per-vertex attribute must have one element per position.
        let same_count = |acc: &::gltf::Accessor, name: &str| -> Result<()> {
            if acc.count() != n {
                return Err(Error::input(
                    &loc,
                    format!("{name} has {} elements but POSITION has {n}", acc.count()),
                ));
            }
            Ok(())
        };

        if let Some(uv) = m.texcoords.as_mut() {
            let acc = p.get(&Semantic::TexCoords(0)).expect("all_uv");
            let uloc = format!("{loc}.attributes.TEXCOORD_0");
            check_accessor(
                &acc,
                &[Dimensions::Vec2],
                &[DataType::F32, DataType::U8, DataType::U16],
                &uloc,
            )?;
            same_count(&acc, "TEXCOORD_0")?;
            uv.extend(
                reader
                    .read_tex_coords(0)
                    .ok_or_else(|| unreadable(&uloc, &acc))?
                    .into_f32(),
            );
        }

        // Influences, set by set; a primitive with fewer sets is padded with zero weights.
        let mut joints = vec![0u16; n * per_vertex];
        let mut weights = vec![0f32; n * per_vertex];
        let mut sets_here = 0;
        for s in 0..sets as u32 {
            let (ja, wa) = (p.get(&Semantic::Joints(s)), p.get(&Semantic::Weights(s)));
            let (ja, wa) = match (ja, wa) {
                (None, None) => break,
                (Some(ja), Some(wa)) => (ja, wa),
                (Some(_), None) => {
                    return Err(Error::input(
                        &loc,
                        format!("has JOINTS_{s} but no WEIGHTS_{s}"),
                    ))
                }
                (None, Some(_)) => {
                    return Err(Error::input(
                        &loc,
                        format!("has WEIGHTS_{s} but no JOINTS_{s}"),
                    ))
                }
            };
            let jloc = format!("{loc}.attributes.JOINTS_{s}");
            let wloc = format!("{loc}.attributes.WEIGHTS_{s}");
            check_accessor(
                &ja,
                &[Dimensions::Vec4],
                &[DataType::U8, DataType::U16],
                &jloc,
            )?;
            check_accessor(
                &wa,
                &[Dimensions::Vec4],
                &[DataType::F32, DataType::U8, DataType::U16],
                &wloc,
            )?;
            same_count(&ja, &format!("JOINTS_{s}"))?;
            same_count(&wa, &format!("WEIGHTS_{s}"))?;
            let js = reader
                .read_joints(s)
                .ok_or_else(|| unreadable(&jloc, &ja))?
                .into_u16();
            let ws = reader
                .read_weights(s)
                .ok_or_else(|| unreadable(&wloc, &wa))?
                .into_f32();
            for (i, (j4, w4)) in js.zip(ws).enumerate() {
                for k in 0..4 {
                    let (j, w) = (j4[k], w4[k]);
                    if !w.is_finite() || w < 0.0 {
                        return Err(Error::input(
                            &wloc,
                            format!("vertex {i}: weight {w} is not a finite non-negative number"),
                        ));
                    }
                    if w > 0.0 && j as usize >= joint_count {
                        return Err(Error::input(
                            &jloc,
                            format!("vertex {i}: joint {j} is out of range (the skin has {joint_count} joints)"),
                        ));
                    }
                    // A zero weight's joint is irrelevant; keep it in range for consumers.
                    let slot = i * per_vertex + 4 * s as usize + k;
                    joints[slot] = if w > 0.0 { j } else { 0 };
                    weights[slot] = w;
                }
            }
            sets_here += 1;
        }
        if sets_here == 0 {
            return Err(Error::input(
                &loc,
                "has no JOINTS_0/WEIGHTS_0 although its mesh is skinned; its vertices would not move",
            ));
        }
        m.influences.joints.extend(joints);
        m.influences.weights.extend(weights);

        // Triangles, whatever the topology they are stored in.
        let idx = read_indices(p, &reader, n, &loc)?;
        let b = base as u32;
        match p.mode() {
            Mode::Triangles => {
                if !idx.len().is_multiple_of(3) {
                    warnings.push(format!(
                        "{loc}: {} indices is not a multiple of 3; the last ones ignored",
                        idx.len()
                    ));
                }
                m.triangles
                    .extend(idx.chunks_exact(3).map(|c| [c[0] + b, c[1] + b, c[2] + b]));
            }
            Mode::TriangleStrip => {
                // Every other triangle of a strip is flipped to keep one winding.
                for k in 2..idx.len() {
                    let t = if k % 2 == 0 {
                        [idx[k - 2], idx[k - 1], idx[k]]
                    } else {
                        [idx[k - 1], idx[k - 2], idx[k]]
                    };
                    m.triangles.push(t.map(|i| i + b));
                }
            }
            Mode::TriangleFan => {
                for k in 2..idx.len() {
                    m.triangles.push([idx[0] + b, idx[k - 1] + b, idx[k] + b]);
                }
            }
            other => {
                return Err(Error::input(
                    &loc,
                    format!("mode {other:?} is not a surface; sinew needs triangles"),
                ));
            }
        }

        if p.morph_targets().next().is_some() {
            warnings.push(format!(
                "{loc}: morph targets ignored (the skin is taken in its base shape)"
            ));
        }
        m.ranges.push(PrimitiveRange {
            material: p.material().name().map(str::to_string),
            first_vertex: base,
            vertex_count: n,
            first_triangle,
            triangle_count: m.triangles.len() - first_triangle,
        });
    }
    if m.positions.is_empty() {
        return Err(Error::input(mesh_loc, "the skinned mesh has no primitives"));
    }
    Ok(m)
}

struct Welded {
    positions: Vec<Vec3>,
    texcoords: Option<Vec<[f32; 2]>>,
    influences: Influences,
    source_to_vertex: Vec<u32>,
    disagreements: usize,
}

/// Welds by exact position, first occurrence first: the same rule as `Skin::new`, so the skin
/// built from these positions welds nothing further and keeps this order.
fn weld(m: &Merged) -> Welded {
    let k = m.influences.per_vertex;
    let mut by_bits: HashMap<[u32; 3], u32> = HashMap::with_capacity(m.positions.len());
    let mut first: Vec<usize> = Vec::new();
    let mut disagreements = 0;
    let source_to_vertex = m
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // +0.0 and -0.0 are the same place.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
            *by_bits
                .entry(key)
                .and_modify(|&mut w| {
                    if influence_set(&m.influences, first[w as usize])
                        != influence_set(&m.influences, i)
                    {
                        disagreements += 1;
                    }
                })
                .or_insert_with(|| {
                    first.push(i);
                    (first.len() - 1) as u32
                })
        })
        .collect();
    let pick = |v: &[f32]| {
        first
            .iter()
            .flat_map(|&i| v[i * k..(i + 1) * k].iter().copied())
            .collect()
    };
    Welded {
        positions: first.iter().map(|&i| m.positions[i]).collect(),
        texcoords: m
            .texcoords
            .as_ref()
            .map(|uv| first.iter().map(|&i| uv[i]).collect()),
        influences: Influences {
            per_vertex: k,
            joints: first
                .iter()
                .flat_map(|&i| m.influences.joints[i * k..(i + 1) * k].iter().copied())
                .collect(),
            weights: pick(&m.influences.weights),
        },
        source_to_vertex,
        disagreements,
    }
}

/// A vertex's influences as a set: nonzero (joint, weight bits) pairs, sorted, so the same
/// influences stored in another slot order compare equal.
fn influence_set(inf: &Influences, v: usize) -> Vec<(u16, u32)> {
    let mut s: Vec<(u16, u32)> = inf
        .of(v)
        .filter(|&(_, w)| w > 0.0)
        .map(|(j, w)| (j, w.to_bits()))
        .collect();
    s.sort_unstable();
    s
}

/// The skin's joints and all their ancestors, parents first.
fn build_hierarchy(
    doc: &::gltf::Document,
    skin_nodes: &[usize],
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<JointNode>> {
    let node_count = doc.nodes().count();
    let mut parent: Vec<Option<usize>> = vec![None; node_count];
    for n in doc.nodes() {
        for c in n.children() {
            if let Some(p) = parent[c.index()] {
                return Err(Error::input(
                    format!("{file}: nodes[{}]", c.index()),
                    format!("is a child of both nodes[{p}] and nodes[{}]; a node has at most one parent", n.index()),
                ));
            }
            parent[c.index()] = Some(n.index());
        }
    }
    // Mark joints and their ancestors.
    let mut wanted = vec![false; node_count];
    for &j in skin_nodes {
        let mut n = Some(j);
        while let Some(i) = n.filter(|&i| !wanted[i]) {
            wanted[i] = true;
            n = parent[i];
        }
    }
    // Roots: those of the default scene first, in its order, then any other, by index.
    let mut roots: Vec<usize> = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .map(|s| {
            s.nodes()
                .map(|n| n.index())
                .filter(|&i| wanted[i] && parent[i].is_none())
                .collect()
        })
        .unwrap_or_default();
    for i in 0..node_count {
        if wanted[i] && parent[i].is_none() && !roots.contains(&i) {
            roots.push(i);
        }
    }

    let nodes: Vec<::gltf::Node> = doc.nodes().collect();
    let skin_index: HashMap<usize, usize> = skin_nodes
        .iter()
        .enumerate()
        .map(|(k, &n)| (n, k))
        .collect();
    let mut out: Vec<JointNode> = Vec::new();
    let mut index_of: HashMap<usize, usize> = HashMap::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    // Depth-first, children in file order: for a typical armature this is the skin's own order.
    let mut stack: Vec<usize> = roots.into_iter().rev().collect();
    while let Some(i) = stack.pop() {
        let node = &nodes[i];
        let (t, r, s) = node.transform().decomposed();
        let rotation = Quat::from_array(r);
        let rest = LocalTrs {
            translation: Vec3::from(t),
            rotation: if rotation.length_squared() > 0.0 {
                rotation.normalize()
            } else {
                Quat::IDENTITY
            },
            scale: Vec3::from(s),
        };
        if !(rest.translation.is_finite() && rest.rotation.is_finite() && rest.scale.is_finite()) {
            return Err(Error::input(
                format!("{file}: nodes[{i}]"),
                "has a non-finite transform",
            ));
        }
        if matches!(node.transform(), ::gltf::scene::Transform::Matrix { .. }) {
            warnings.push(format!(
                "nodes[{i}]: transform given as a matrix, decomposed into TRS"
            ));
        }
        let mut name = node
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("node{i}"));
        if let Some(&other) = names.get(&name) {
            warnings.push(format!(
                "nodes[{i}] repeats the name \"{name}\" of nodes[{}]; renamed \"{name}#{i}\"",
                out[other].node
            ));
            name = format!("{name}#{i}");
        }
        names.insert(name.clone(), out.len());
        index_of.insert(i, out.len());
        out.push(JointNode {
            name,
            node: i,
            parent: parent[i].map(|p| index_of[&p]),
            rest,
            skin_joint: skin_index.get(&i).copied(),
        });
        let kids: Vec<usize> = node
            .children()
            .map(|c| c.index())
            .filter(|&c| wanted[c])
            .collect();
        stack.extend(kids.into_iter().rev());
    }
    // A marked node the walk from the roots never reached hangs in a cycle of parents (one
    // parent each, so no root above it).
    if let Some(mut i) = (0..node_count).find(|&i| wanted[i] && !index_of.contains_key(&i)) {
        // Climb until a node repeats: that one is on the cycle.
        let mut seen = vec![false; node_count];
        while !seen[i] {
            seen[i] = true;
            i = parent[i].expect("an unreached node has a parent");
        }
        return Err(Error::input(
            format!("{file}: nodes[{i}]"),
            "is its own ancestor (the node graph has a cycle)",
        ));
    }
    Ok(out)
}

fn read_clips<'s>(
    doc: &::gltf::Document,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    node_to_joint: &HashMap<usize, usize>,
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<Clip>> {
    let mut clips: Vec<Clip> = Vec::new();
    let mut ignored_nodes = 0;
    for anim in doc.animations() {
        let a = anim.index();
        let mut name = anim
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("animation{a}"));
        if clips.iter().any(|c| c.name == name) {
            warnings.push(format!(
                "animations[{a}] repeats the clip name \"{name}\"; renamed \"{name}#{a}\""
            ));
            name = format!("{name}#{a}");
        }
        let mut channels = Vec::new();
        for ch in anim.channels() {
            let target = match ch.target().property() {
                ::gltf::animation::Property::Translation => ChannelTarget::Translation,
                ::gltf::animation::Property::Rotation => ChannelTarget::Rotation,
                ::gltf::animation::Property::Scale => ChannelTarget::Scale,
                ::gltf::animation::Property::MorphTargetWeights => {
                    warnings.push(format!(
                        "animations[{a}] (\"{name}\"): morph-target weight channel ignored"
                    ));
                    continue;
                }
            };
            let Some(&joint) = node_to_joint.get(&ch.target().node().index()) else {
                // Not a joint nor an ancestor of one: it cannot move the skin.
                ignored_nodes += 1;
                continue;
            };
            let sampler = ch.sampler();
            let sloc = format!("{file}: animations[{a}].samplers[{}]", sampler.index());
            let interpolation = match sampler.interpolation() {
                ::gltf::animation::Interpolation::Linear => Interpolation::Linear,
                ::gltf::animation::Interpolation::Step => Interpolation::Step,
                ::gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            let (input, output) = (sampler.input(), sampler.output());
            check_accessor(
                &input,
                &[Dimensions::Scalar],
                &[DataType::F32],
                &format!("{sloc}.input"),
            )?;
            let (dims, types): (Dimensions, &[DataType]) = match target {
                ChannelTarget::Rotation => (
                    Dimensions::Vec4,
                    &[
                        DataType::F32,
                        DataType::I8,
                        DataType::U8,
                        DataType::I16,
                        DataType::U16,
                    ],
                ),
                _ => (Dimensions::Vec3, &[DataType::F32]),
            };
            check_accessor(&output, &[dims], types, &format!("{sloc}.output"))?;

            let reader = ch.reader(get.clone());
            let times: Vec<f32> = reader
                .read_inputs()
                .ok_or_else(|| unreadable(&format!("{sloc}.input"), &input))?
                .collect();
            if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
                return Err(Error::input(
                    format!("{sloc}.input"),
                    format!(
                        "key times must increase: key {} is {} after {}",
                        k + 1,
                        times[k + 1],
                        times[k]
                    ),
                ));
            }
            if let Some(t) = times.iter().find(|t| !t.is_finite()) {
                return Err(Error::input(
                    format!("{sloc}.input"),
                    format!("key time {t} is not finite"),
                ));
            }
            let outputs = reader
                .read_outputs()
                .ok_or_else(|| unreadable(&format!("{sloc}.output"), &output))?;
            let values: Vec<Vec4> = match outputs {
                ReadOutputs::Translations(it) | ReadOutputs::Scales(it) => {
                    it.map(|v| Vec3::from(v).extend(0.0)).collect()
                }
                ReadOutputs::Rotations(r) => r.into_f32().map(Vec4::from).collect(),
                ReadOutputs::MorphTargetWeights(_) => unreachable!("skipped above"),
            };
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            if values.len() != per_key * times.len() {
                return Err(Error::input(
                    &sloc,
                    format!(
                        "{} output values for {} keys; {:?} needs {}",
                        values.len(),
                        times.len(),
                        interpolation,
                        per_key * times.len()
                    ),
                ));
            }
            if values.iter().any(|v| !v.is_finite()) {
                return Err(Error::input(
                    format!("{sloc}.output"),
                    "holds a non-finite value",
                ));
            }
            let values = if target == ChannelTarget::Rotation
                && interpolation != Interpolation::CubicSpline
            {
                // Keys may be stored slightly off unit length; the spline's tangents are not unit.
                values
                    .into_iter()
                    .map(|q| {
                        if q.length() > 0.0 {
                            q.normalize()
                        } else {
                            Vec4::W
                        }
                    })
                    .collect()
            } else {
                values
            };
            channels.push(Channel {
                joint,
                target,
                interpolation,
                times,
                values,
            });
        }
        let start = channels
            .iter()
            .map(|c| c.times[0])
            .fold(f32::INFINITY, f32::min);
        let end = channels
            .iter()
            .map(|c| *c.times.last().expect("non-empty"))
            .fold(0.0f32, f32::max);
        clips.push(Clip {
            name,
            channels,
            start: if start.is_finite() { start } else { 0.0 },
            end,
        });
    }
    if ignored_nodes > 0 {
        warnings.push(format!(
            "{ignored_nodes} animation channels target nodes that do not move the skin; ignored"
        ));
    }
    Ok(clips)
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
        super::lbs::global_transforms(&self.joints, locals)
            .iter()
            .map(|m| m.as_affine3a())
            .collect()
    }
}
