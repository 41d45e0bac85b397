//! The attachments (unskinned meshes under the joints, [`crate::import::gltf::attachments`]) in a
//! run's outputs: each is carried by one body segment, placed rigidly every frame, and written
//! after the skin.
//!
//! - **Which segment.** A rig made from a glTF names its segments after the joints, so an
//!   attachment is carried by the first segment named in its `joint_path` (its joint, else the
//!   nearest ancestor the rig kept). One whose path names no segment cannot move with the body:
//!   it is left out, with a warning.
//! - **Where.** With `W(t)` the segment's FK world transform this frame and `W(rest)` at the
//!   rig's rest pose (the glTF's bind pose), `x(t) = W(t) · W(rest)⁻¹ · x_bind`.
//! - **OBJ.** Each attachment follows the skin in the frame's file as its own `o` object: its
//!   `v`, `vt` and `vn` lines, then its faces, indices offset past the skin's, so the skin's
//!   lines are exactly what they are without attachments.

use std::io::Write;
use std::path::Path;

use glam::{Affine3A, Vec3};

use crate::body::Skeleton;
use crate::error::Result;
use crate::import::Attachment;
use crate::io::obj::ObjMesh;
use crate::render::{AnatomyMeshes, PartKind};

/// An attachment with the segment that carries it.
#[derive(Clone, Debug)]
pub struct Carried<'a> {
    /// The attachment as imported, its positions in the glTF's bind pose.
    pub attachment: &'a Attachment,
    /// Index of the carrying body segment (the first of the attachment's `joint_path` the rig
    /// has).
    pub segment: usize,
    /// The segment's world transform at rest.
    pub rest: Affine3A,
}

/// The attachments this skeleton can carry, and a warning for each it cannot.
pub fn carriers<'a>(
    attachments: &'a [Attachment],
    skeleton: &Skeleton,
) -> (Vec<Carried<'a>>, Vec<String>) {
    let rest = skeleton.rest_world();
    let mut carried = Vec::new();
    let mut warnings = Vec::new();
    for a in attachments {
        match a.joint_path.iter().find_map(|n| skeleton.index_of(n)) {
            Some(segment) => carried.push(Carried {
                attachment: a,
                segment,
                rest: rest[segment],
            }),
            None => warnings.push(format!(
                "attachment \"{}\": no segment of the rig is named after its joint \"{}\" or a joint above it; left out",
                a.name,
                a.joint_path.first().map_or("", String::as_str)
            )),
        }
    }
    (carried, warnings)
}

/// One attachment's positions and normals in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// The attachment's vertices moved rigidly with its segment, in its own order.
    pub positions: Vec<[f32; 3]>,
    /// Per vertex, its area-weighted unit normal on `positions` (`render::vertex_normals`;
    /// zero where the vertex touches no area).
    pub normals: Vec<[f32; 3]>,
}

/// Every carried attachment in the pose whose segment world transforms are `segment_world`.
pub fn place_all(carried: &[Carried], segment_world: &[Affine3A]) -> Vec<Placed> {
    carried
        .iter()
        .map(|c| {
            let positions = c.attachment.moved(&segment_world[c.segment], &c.rest);
            placed(positions, &c.attachment.triangles)
        })
        .collect()
}

/// Positions with their area-weighted vertex normals.
pub fn placed(positions: Vec<Vec3>, triangles: &[[u32; 3]]) -> Placed {
    let positions: Vec<[f32; 3]> = positions.iter().map(|p| p.to_array()).collect();
    let normals = crate::render::vertex_normals(&positions, triangles)
        .iter()
        .map(|n| [n[0], n[1], n[2]])
        .collect();
    Placed { positions, normals }
}

/// The attachments as picture parts (drawn in the skin's colour).
pub fn meshes(carried: &[Carried], placed: &[Placed]) -> AnatomyMeshes {
    let mut m = AnatomyMeshes::default();
    for (c, p) in carried.iter().zip(placed) {
        m.push(
            p.positions.clone(),
            c.attachment.triangles.clone(),
            PartKind::Attachment,
        );
    }
    m
}

/// A frame's OBJ: the skin as `io::obj::write_obj` writes it, then each attachment as an
/// object of its own. Written whole or not at all.
pub fn write_obj_frame(
    path: &Path,
    positions: &[Vec3],
    normals: &[Vec3],
    mesh: &ObjMesh,
    carried: &[Carried],
    placed: &[Placed],
) -> Result<()> {
    if carried.is_empty() {
        return crate::io::obj::write_obj(path, positions, normals, mesh);
    }
    // The attachments' faces name normals by vertex index, so the skin needs all of its own.
    if positions.len() != mesh.positions.len() || normals.len() != positions.len() {
        return Err(crate::io::obj::size_mismatch(
            path,
            mesh,
            positions.len(),
            normals.len(),
        ));
    }
    crate::io::write_atomically(path, |w| {
        crate::io::obj::write_obj_to(w, positions, normals, mesh)?;
        let mut offsets = [positions.len(), mesh.texcoords.len()];
        for (c, p) in carried.iter().zip(placed) {
            write_object(w, c.attachment, p, &mut offsets)?;
        }
        Ok(())
    })
}

/// One attachment as an OBJ object; `offsets` (vertices, texture coordinates written so far;
/// normals are one per vertex) advance past it.
fn write_object(
    w: &mut impl Write,
    a: &Attachment,
    p: &Placed,
    offsets: &mut [usize; 2],
) -> std::io::Result<()> {
    let name = crate::io::obj::object_name(&a.name);
    writeln!(w, "o {name}")?;
    for q in &p.positions {
        writeln!(w, "v {} {} {}", q[0], q[1], q[2])?;
    }
    for t in a.texcoords.iter().flatten() {
        writeln!(w, "vt {} {}", t[0], t[1])?;
    }
    for n in &p.normals {
        writeln!(w, "vn {} {} {}", n[0], n[1], n[2])?;
    }
    let [v0, t0] = *offsets;
    for t in &a.triangles {
        w.write_all(b"f")?;
        for &i in t {
            let v = v0 + i as usize + 1;
            match a.texcoords {
                Some(_) => write!(w, " {v}/{}/{v}", t0 + i as usize + 1)?,
                None => write!(w, " {v}//{v}")?,
            }
        }
        w.write_all(b"\n")?;
    }
    offsets[0] += p.positions.len();
    offsets[1] += a.texcoords.as_ref().map_or(0, Vec::len);
    Ok(())
}
