//! Conversions from an imported [`GltfAsset`] into sinew's own types, and back into another
//! file's vertex numbering.
//!
//! sinew's skeleton turns each segment about a 3-DOF joint relative to a fixed rest transform;
//! a glTF clip instead gives each node's whole local transform. So a clip frame becomes a
//! [`Pose`] *relative to the rest*: the rotation from rest to animated as XYZ Euler angles, and
//! the translation offset in the rest frame. The rest is the *bind pose* (where the inverse
//! bind matrices put the joints), so the skeleton at rest fits the skin as stored.

use std::collections::HashMap;

use glam::{DAffine3, DQuat, EulerRot, IVec3, Vec3};

use super::clip::LocalTrs;
use super::gltf::{GltfAsset, Influences};
use crate::body::{Pose, Segment, Skeleton};
use crate::error::{Error, Result};

impl GltfAsset {
    /// Rigid local transforms of the bind pose, every skin joint exactly where
    /// `global(j) = inverse_bind_j⁻¹` puts it (nodes that are no joints where their rest
    /// transforms put them): see [`rigid_locals`]. At the bind pose every joint matrix is the
    /// identity and skinning returns the mesh as stored.
    ///
    /// The nodes' own rest transforms need not be the bind pose: in the horse, BackShoulder.L/R
    /// rest turned 0.68° from where the mesh was bound, which moves the hind legs by up to
    /// 0.007 (1e-3 of the extent). Where a file's inverse bind matrices are not rigid (the
    /// horse's tail carries a 1.1e-5 non-uniform scale), the TRS locals hold the nearest TRS.
    pub fn bind_locals(&self) -> Vec<LocalTrs> {
        rigid_locals(&self.joints, &self.bind_globals())
    }

    /// The joint hierarchy as sinew's skeleton: one segment per joint node, same index and
    /// name, its rest translation and rotation from [`GltfAsset::bind_locals`], so the
    /// skeleton's rest pose is the pose the skin was bound in (the mesh as stored, sinew's rest
    /// skin). Node scales are baked in: the joints sit where the scaled hierarchy puts them.
    /// [`GltfAsset::skeleton_with_rest`] takes other rest locals, e.g. `rest_locals()`.
    ///
    /// Limits are ±180° on every degree of freedom: a glTF rig carries no joint limits, and
    /// XYZ Euler angles of any rotation lie within ±180° (the middle one within ±90°), so
    /// nothing an imported clip does is clamped. Tighten them in the rig file.
    pub fn skeleton(&self) -> Skeleton {
        self.skeleton_with_rest(&self.bind_locals())
    }

    /// The skeleton with the given local transforms as its rest (their scale, 1 for
    /// [`rigid_locals`], dropped).
    pub fn skeleton_with_rest(&self, rest: &[LocalTrs]) -> Skeleton {
        let pi = std::f32::consts::PI;
        Skeleton {
            segments: self
                .joints
                .iter()
                .zip(rest)
                .map(|(j, r)| Segment {
                    name: j.name.clone(),
                    parent: j.parent,
                    rest_translation: r.translation,
                    rest_rotation: r.rotation,
                    limits_min: Vec3::splat(-pi),
                    limits_max: Vec3::splat(pi),
                })
                .collect(),
        }
    }

    /// The clip's pose at time `t` for [`GltfAsset::skeleton`] (relative to the bind pose).
    ///
    /// FK builds `T(t_rest) R(r_rest) T(p) R_xyz(angles)` per segment; the clip's local is
    /// `T(t_anim) R(r_anim)` (scale ~1). Equal rotations need `R_xyz(angles) = r_rest⁻¹ r_anim`;
    /// then equal translations need `t_rest + r_rest p = t_anim`, so `p = r_rest⁻¹ (t_anim - t_rest)`.
    pub fn pose_at(&self, clip: &str, t: f32) -> Result<Pose> {
        let locals = self.sample_clip(clip, t)?;
        let globals = super::gltf::global_transforms(&self.joints, &locals);
        Ok(self.pose_from_locals(&self.bind_locals(), &rigid_locals(&self.joints, &globals)))
    }

    /// The pose (angles, offsets) that makes the FK of `skeleton_with_rest(rest)` reproduce
    /// these locals (up to their scale).
    pub fn pose_from_locals(&self, rest: &[LocalTrs], locals: &[LocalTrs]) -> Pose {
        let mut pose = Pose::rest(rest.len());
        for (i, (r, l)) in rest.iter().zip(locals).enumerate() {
            let rest_inv = r.rotation.as_dquat().inverse();
            // Euler extraction in f64: it is ill-conditioned near the middle angle's ±90°.
            let rel: DQuat = (rest_inv * l.rotation.as_dquat()).normalize();
            let (a, b, c) = rel.to_euler(EulerRot::XYZ);
            pose.angles[i] = Vec3::new(a as f32, b as f32, c as f32);
            pose.translations[i] =
                (rest_inv * (l.translation - r.translation).as_dvec3()).as_vec3();
        }
        pose
    }

    /// The welded skin as sinew's spring network.
    pub fn skin(&self) -> crate::skin::Skin {
        crate::skin::Skin::new(&self.positions, &self.triangles)
    }

    /// For each vertex of `reference` (the same surface exported elsewhere, e.g. an OBJ that
    /// prints fewer digits or lists the vertices in another order), the welded vertex of this
    /// asset at that position, within `tolerance` per coordinate. It must be one-to-one.
    ///
    /// `horse.obj` is such a file: the same 1,093 welded vertices, sorted by their coordinates
    /// rounded to 6 decimals; `reordered(&order_matching(obj, ..)?)` gives its numbering.
    pub fn order_matching(&self, reference: &[Vec3], tolerance: f32) -> Result<Vec<u32>> {
        let loc = format!("{}: skinned mesh", self.source);
        if reference.len() != self.positions.len() {
            return Err(Error::input(
                &loc,
                format!(
                    "{} welded vertices, but the reference has {}",
                    self.positions.len(),
                    reference.len()
                ),
            ));
        }
        // A grid of cells twice the tolerance: a match lies in the cell or a neighbour.
        let cell = (2.0 * tolerance).max(f32::MIN_POSITIVE);
        let key = |p: Vec3| (p / cell).floor().as_ivec3();
        let mut grid: HashMap<IVec3, Vec<u32>> = HashMap::with_capacity(self.positions.len());
        for (i, &p) in self.positions.iter().enumerate() {
            grid.entry(key(p)).or_default().push(i as u32);
        }
        let mut taken = vec![u32::MAX; self.positions.len()];
        let mut order = Vec::with_capacity(reference.len());
        for (r, &q) in reference.iter().enumerate() {
            let k = key(q);
            let mut best: Option<(f32, u32)> = None;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &i in grid
                            .get(&(k + IVec3::new(dx, dy, dz)))
                            .into_iter()
                            .flatten()
                        {
                            let d = (self.positions[i as usize] - q).abs().max_element();
                            if d <= tolerance && best.is_none_or(|(bd, _)| d < bd) {
                                best = Some((d, i));
                            }
                        }
                    }
                }
            }
            let Some((_, i)) = best else {
                return Err(Error::input(
                    &loc,
                    format!("reference vertex {r} at {q} has no vertex within {tolerance}"),
                ));
            };
            if taken[i as usize] != u32::MAX {
                return Err(Error::input(
                    &loc,
                    format!(
                        "reference vertices {} and {r} both match welded vertex {i}",
                        taken[i as usize]
                    ),
                ));
            }
            taken[i as usize] = r as u32;
            order.push(i);
        }
        Ok(order)
    }

    /// The asset with its welded vertices renumbered: new vertex `k` is old vertex `order[k]`
    /// (`order` a permutation, e.g. from [`GltfAsset::order_matching`]). Triangles,
    /// influences, texture coordinates and `source_to_vertex` follow.
    pub fn reordered(&self, order: &[u32]) -> Result<GltfAsset> {
        let n = self.positions.len();
        let mut new_of_old = vec![u32::MAX; n];
        for (k, &o) in order.iter().enumerate() {
            if o as usize >= n || new_of_old[o as usize] != u32::MAX {
                return Err(Error::input(
                    &self.source,
                    "vertex order is not a permutation of the welded vertices",
                ));
            }
            new_of_old[o as usize] = k as u32;
        }
        if order.len() != n {
            return Err(Error::input(
                &self.source,
                "vertex order is not a permutation of the welded vertices",
            ));
        }
        let k = self.influences.per_vertex;
        let slots = |v: &[u16]| {
            order
                .iter()
                .flat_map(|&o| v[o as usize * k..(o as usize + 1) * k].iter().copied())
                .collect()
        };
        let weights = order
            .iter()
            .flat_map(|&o| {
                self.influences.weights[o as usize * k..(o as usize + 1) * k]
                    .iter()
                    .copied()
            })
            .collect();
        Ok(GltfAsset {
            positions: order.iter().map(|&o| self.positions[o as usize]).collect(),
            triangles: self
                .triangles
                .iter()
                .map(|t| t.map(|v| new_of_old[v as usize]))
                .collect(),
            texcoords: self
                .texcoords
                .as_ref()
                .map(|uv| order.iter().map(|&o| uv[o as usize]).collect()),
            influences: Influences {
                per_vertex: k,
                joints: slots(&self.influences.joints),
                weights,
            },
            source_to_vertex: self
                .source_to_vertex
                .iter()
                .map(|&v| new_of_old[v as usize])
                .collect(),
            ..self.clone()
        })
    }
}

/// Rigid local transforms that put every node where `globals` puts it, with the world scale
/// baked out: each global `T R S` keeps its translation and rotation (`S` dropped), and each
/// local is the rigid parent's inverse times the rigid child.
///
/// sinew's segments are rigid, but rigs that went through FBX often scale the armature by
/// 0.01 or 0.0254 and give the joints' translations in the scaled units. Dropping each
/// *local* scale would put every joint 100 times too far; dropping the *world* scale keeps
/// each joint's position and orientation, and under a uniform scale that is constant in time
/// (the usual case) each joint's skinning matrix `global · inverse_bind` is exactly the rigid
/// motion of the joint, so nothing is lost. A non-uniform world scale keeps the rotation of
/// its polar decomposition (the loader warns).
pub fn rigid_locals(joints: &[super::gltf::JointNode], globals: &[DAffine3]) -> Vec<LocalTrs> {
    let rigid: Vec<DAffine3> = globals
        .iter()
        .map(|g| {
            let (_, rotation, translation) = g.to_scale_rotation_translation();
            DAffine3::from_rotation_translation(rotation.normalize(), translation)
        })
        .collect();
    joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let local = match j.parent {
                Some(p) => rigid[p].inverse() * rigid[i],
                None => rigid[i],
            };
            let (_, rotation, translation) = local.to_scale_rotation_translation();
            LocalTrs {
                translation: translation.as_vec3(),
                rotation: rotation.normalize().as_quat(),
                scale: Vec3::ONE,
            }
        })
        .collect()
}
