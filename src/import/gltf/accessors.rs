//! Checked reads of glTF accessors.
//!
//! An *accessor* is a typed view into a buffer: element type (`SCALAR`, `VEC3`, `MAT4`, ...),
//! component type (`FLOAT`, `UNSIGNED_SHORT`, ...), a count and an optional byte stride. The
//! `gltf` crate's readers trust all of that and panic or misread when it is wrong, so every
//! accessor is checked here first ([`check_accessor`]) and a failed read becomes an error
//! naming the item ([`unreadable`]). The skinned mesh and the attachments
//! (`crate::import::gltf::attachments`) share these readers.

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::Semantic;
use glam::Vec3;

use crate::error::{Error, Result};

/// The primitive's indices (`0..n` when it has none), each checked against its `n` vertices.
pub(in crate::import) fn read_indices<'a, 's, F>(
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

/// The error for an accessor whose data the reader could not reach.
pub(super) fn unreadable(loc: &str, acc: &::gltf::Accessor) -> Error {
    Error::input(
        loc,
        format!(
            "accessor {} cannot be read: its buffer view is missing or runs past its buffer",
            acc.index()
        ),
    )
}

/// Checks what the `gltf` crate's readers assume (and would panic or misread on otherwise);
/// the attachments' reader (`crate::import::gltf::attachments`) checks its accessors with it too.
pub(in crate::import) fn check_accessor(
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
/// attachments (`crate::import::gltf::attachments`) read theirs with it.
pub(in crate::import) fn read_positions<'s>(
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
