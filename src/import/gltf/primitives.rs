//! The skinned mesh: its primitives merged into one vertex list, with their joint influences,
//! and the skin's inverse bind matrices.
//!
//! A glTF mesh is a list of *primitives*, each its own vertex arrays (POSITION, TEXCOORD_0,
//! JOINTS_n/WEIGHTS_n) and topology (triangles, strips, fans). Skinning gives every vertex
//! four (joint, weight) slots per JOINTS_n/WEIGHTS_n set; here every vertex gets as many slots
//! as the richest primitive, a poorer one padded with zero weights. Primitives are appended in
//! file order (indices offset by the vertices before them) and each one's place is kept as a
//! [`PrimitiveRange`]. Welding comes after, in `super::weld`.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use glam::{Affine3A, Mat4, Vec3, Vec4};

use super::accessors::{check_accessor, read_indices, read_positions, unreadable};
use super::{Influences, PrimitiveRange};
use crate::error::{Error, Result};

/// The skinned mesh's primitives, merged but not welded.
pub(super) struct Merged {
    /// Every primitive's positions, appended in file order.
    pub positions: Vec<Vec3>,
    /// Triangles over the merged vertices.
    pub triangles: Vec<[u32; 3]>,
    /// `TEXCOORD_0` of the merged vertices, when every primitive has one.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Influences of the merged vertices.
    pub influences: Influences,
    /// Where each primitive landed.
    pub ranges: Vec<PrimitiveRange>,
}

/// Reads the skinned mesh's primitives in file order and merges them (not welded).
pub(super) fn read_primitives<'s>(
    mesh: &::gltf::Mesh,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    mesh_loc: &str,
    joint_count: usize,
    warnings: &mut Vec<String>,
) -> Result<Merged> {
    let prims: Vec<_> = mesh.primitives().collect();
    let sets = influence_sets(&prims);
    let per_vertex = 4 * sets;
    let all_uv = texcoords_everywhere(&prims, warnings);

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
        read_primitive(p, get, mesh_loc, sets, joint_count, &mut m, warnings)?;
    }
    if m.positions.is_empty() {
        return Err(Error::input(mesh_loc, "the skinned mesh has no primitives"));
    }
    Ok(m)
}

/// Influence sets per vertex: as many JOINTS_n/WEIGHTS_n sets as the richest primitive has.
fn influence_sets(prims: &[::gltf::Primitive]) -> usize {
    prims
        .iter()
        .map(|p| {
            (0..)
                .take_while(|&s| p.get(&Semantic::Joints(s)).is_some())
                .count()
        })
        .max()
        .unwrap_or(0)
}

/// Whether every primitive has TEXCOORD_0 (warned when only some do).
fn texcoords_everywhere(prims: &[::gltf::Primitive], warnings: &mut Vec<String>) -> bool {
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
    all_uv
}

/// Appends primitive `p` to `m`: positions, texture coordinates, influences, triangles, range.
fn read_primitive<'s>(
    p: &::gltf::Primitive,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    mesh_loc: &str,
    sets: usize,
    joint_count: usize,
    m: &mut Merged,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let loc = format!("{mesh_loc}.primitives[{}]", p.index());
    let reader = p.reader(get.clone());

    let base = m.positions.len();
    let first_triangle = m.triangles.len();
    let n = read_positions(p, get, &loc, &mut m.positions)?;

    if let Some(uv) = m.texcoords.as_mut() {
        read_texcoords(p, &reader, &loc, n, uv)?;
    }

    let per_vertex = m.influences.per_vertex;
    let (joints, weights) = read_influences(p, &reader, &loc, n, sets, per_vertex, joint_count)?;
    m.influences.joints.extend(joints);
    m.influences.weights.extend(weights);

    // Triangles, whatever the topology they are stored in.
    let idx = read_indices(p, &reader, n, &loc)?;
    append_triangles(
        p.mode(),
        &idx,
        base as u32,
        &loc,
        &mut m.triangles,
        warnings,
    )?;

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
    Ok(())
}

/// Every other per-vertex attribute must have one element per position (`n` of them).
fn same_count(acc: &::gltf::Accessor, name: &str, n: usize, loc: &str) -> Result<()> {
    if acc.count() != n {
        return Err(Error::input(
            loc,
            format!("{name} has {} elements but POSITION has {n}", acc.count()),
        ));
    }
    Ok(())
}

/// Primitive `p`'s TEXCOORD_0 (which it has), checked and appended to `uv`.
fn read_texcoords<'a, 's, F>(
    p: &::gltf::Primitive,
    reader: &::gltf::mesh::Reader<'a, 's, F>,
    loc: &str,
    n: usize,
    uv: &mut Vec<[f32; 2]>,
) -> Result<()>
where
    F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let acc = p.get(&Semantic::TexCoords(0)).expect("all_uv");
    let uloc = format!("{loc}.attributes.TEXCOORD_0");
    check_accessor(
        &acc,
        &[Dimensions::Vec2],
        &[DataType::F32, DataType::U8, DataType::U16],
        &uloc,
    )?;
    same_count(&acc, "TEXCOORD_0", n, loc)?;
    uv.extend(
        reader
            .read_tex_coords(0)
            .ok_or_else(|| unreadable(&uloc, &acc))?
            .into_f32(),
    );
    Ok(())
}

/// Primitive `p`'s `n` vertices' influences, set by set, `per_vertex` slots each; a primitive
/// with fewer sets is padded with zero weights, one with none is an error.
fn read_influences<'a, 's, F>(
    p: &::gltf::Primitive,
    reader: &::gltf::mesh::Reader<'a, 's, F>,
    loc: &str,
    n: usize,
    sets: usize,
    per_vertex: usize,
    joint_count: usize,
) -> Result<(Vec<u16>, Vec<f32>)>
where
    F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let mut joints = vec![0u16; n * per_vertex];
    let mut weights = vec![0f32; n * per_vertex];
    let mut sets_here = 0;
    for s in 0..sets as u32 {
        let Some((ja, wa)) = influence_accessors(p, s, loc)? else {
            break;
        };
        let set = InfluenceSet {
            s,
            loc,
            n,
            per_vertex,
            joint_count,
        };
        set.read(reader, &ja, &wa, &mut joints, &mut weights)?;
        sets_here += 1;
    }
    if sets_here == 0 {
        return Err(Error::input(
            loc,
            "has no JOINTS_0/WEIGHTS_0 although its mesh is skinned; its vertices would not move",
        ));
    }
    Ok((joints, weights))
}

/// Set `s`'s JOINTS_s and WEIGHTS_s accessors; `None` when the primitive has neither, an error
/// when it has only one.
fn influence_accessors<'a>(
    p: &::gltf::Primitive<'a>,
    s: u32,
    loc: &str,
) -> Result<Option<(::gltf::Accessor<'a>, ::gltf::Accessor<'a>)>> {
    let (ja, wa) = (p.get(&Semantic::Joints(s)), p.get(&Semantic::Weights(s)));
    match (ja, wa) {
        (None, None) => Ok(None),
        (Some(ja), Some(wa)) => Ok(Some((ja, wa))),
        (Some(_), None) => Err(Error::input(
            loc,
            format!("has JOINTS_{s} but no WEIGHTS_{s}"),
        )),
        (None, Some(_)) => Err(Error::input(
            loc,
            format!("has WEIGHTS_{s} but no JOINTS_{s}"),
        )),
    }
}

/// One JOINTS_s/WEIGHTS_s set of a primitive with `n` vertices, and where its slots go.
struct InfluenceSet<'l> {
    s: u32,
    loc: &'l str,
    n: usize,
    per_vertex: usize,
    joint_count: usize,
}

impl InfluenceSet<'_> {
    /// Checks and reads the set into slots `4 s .. 4 s + 4` of each vertex.
    fn read<'a, 's, F>(
        &self,
        reader: &::gltf::mesh::Reader<'a, 's, F>,
        ja: &::gltf::Accessor,
        wa: &::gltf::Accessor,
        joints: &mut [u16],
        weights: &mut [f32],
    ) -> Result<()>
    where
        F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
    {
        let (s, loc, n, per_vertex) = (self.s, self.loc, self.n, self.per_vertex);
        let joint_count = self.joint_count;
        let jloc = format!("{loc}.attributes.JOINTS_{s}");
        let wloc = format!("{loc}.attributes.WEIGHTS_{s}");
        check_accessor(
            ja,
            &[Dimensions::Vec4],
            &[DataType::U8, DataType::U16],
            &jloc,
        )?;
        check_accessor(
            wa,
            &[Dimensions::Vec4],
            &[DataType::F32, DataType::U8, DataType::U16],
            &wloc,
        )?;
        same_count(ja, &format!("JOINTS_{s}"), n, loc)?;
        same_count(wa, &format!("WEIGHTS_{s}"), n, loc)?;
        let js = reader
            .read_joints(s)
            .ok_or_else(|| unreadable(&jloc, ja))?
            .into_u16();
        let ws = reader
            .read_weights(s)
            .ok_or_else(|| unreadable(&wloc, wa))?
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
        Ok(())
    }
}

/// Appends the triangles that `idx` (in topology `mode`) describes, offset by `b`, to `out`.
fn append_triangles(
    mode: Mode,
    idx: &[u32],
    b: u32,
    loc: &str,
    out: &mut Vec<[u32; 3]>,
    warnings: &mut Vec<String>,
) -> Result<()> {
    match mode {
        Mode::Triangles => {
            if !idx.len().is_multiple_of(3) {
                warnings.push(format!(
                    "{loc}: {} indices is not a multiple of 3; the last ones ignored",
                    idx.len()
                ));
            }
            out.extend(idx.chunks_exact(3).map(|c| [c[0] + b, c[1] + b, c[2] + b]));
        }
        Mode::TriangleStrip => {
            // Every other triangle of a strip is flipped to keep one winding.
            for k in 2..idx.len() {
                let t = if k % 2 == 0 {
                    [idx[k - 2], idx[k - 1], idx[k]]
                } else {
                    [idx[k - 1], idx[k - 2], idx[k]]
                };
                out.push(t.map(|i| i + b));
            }
        }
        Mode::TriangleFan => {
            for k in 2..idx.len() {
                out.push([idx[0] + b, idx[k - 1] + b, idx[k] + b]);
            }
        }
        other => {
            return Err(Error::input(
                loc,
                format!("mode {other:?} is not a surface; sinew needs triangles"),
            ));
        }
    }
    Ok(())
}

/// The skin's inverse bind matrices, one per joint (identity where the file has none), each a
/// finite affine transform.
pub(super) fn read_inverse_bind<'s>(
    skin: &::gltf::Skin,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    skin_loc: &str,
    joint_count: usize,
) -> Result<Vec<Affine3A>> {
    let Some(acc) = skin.inverse_bind_matrices() else {
        return Ok(vec![Affine3A::IDENTITY; joint_count]);
    };
    let loc = format!("{skin_loc}.inverseBindMatrices");
    check_accessor(&acc, &[Dimensions::Mat4], &[DataType::F32], &loc)?;
    if acc.count() < joint_count {
        return Err(Error::input(
            &loc,
            format!("{} matrices for {} joints", acc.count(), joint_count),
        ));
    }
    let mats = skin
        .reader(get.clone())
        .read_inverse_bind_matrices()
        .ok_or_else(|| unreadable(&loc, &acc))?;
    let mut out = Vec::with_capacity(joint_count);
    for (j, m) in mats.take(joint_count).enumerate() {
        let m = Mat4::from_cols_array_2d(&m);
        if !m.is_finite() || m.row(3).distance(Vec4::W) > 1e-5 {
            return Err(Error::input(
                &loc,
                format!("matrix {j} is not a finite affine transform"),
            ));
        }
        out.push(Affine3A::from_mat4(m));
    }
    Ok(out)
}
