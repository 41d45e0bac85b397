//! Linear blend skinning (LBS), the deformation every glTF viewer applies:
//!
//! ```text
//! x = Σ_j w_j · (global(joint_j) · inverse_bind_j) · x_bind
//! ```
//!
//! `inverse_bind_j` takes a bind-pose point into joint `j`'s frame at bind time and
//! `global(joint_j)` takes it back out at the current pose, so the bind pose reproduces the
//! mesh as stored, and each vertex follows a weighted average of its joints' rigid motions.
//! Transforms are chained and blended in f64 and rounded once to f32, so a long chain (the
//! horse's tail is 8 nodes deep under 3 more) adds no error of its own.

use glam::{DAffine3, DVec3, Vec3};
use rayon::prelude::*;

use super::clip::LocalTrs;
use super::gltf::{global_transforms, GltfAsset, Influences};

/// Per skin joint, the skinning matrix `global(joint) * inverse_bind`.
pub fn joint_matrices(asset: &GltfAsset, locals: &[LocalTrs]) -> Vec<DAffine3> {
    let globals = global_transforms(&asset.joints, locals);
    asset
        .skin_joints
        .iter()
        .zip(&asset.inverse_bind)
        .map(|(&j, ibm)| globals[j] * ibm.as_daffine3())
        .collect()
}

/// The welded skin's positions under linear blend skinning at these joint locals.
pub fn skin_positions(asset: &GltfAsset, locals: &[LocalTrs]) -> Vec<Vec3> {
    skin_points(
        &asset.positions,
        &asset.influences,
        &joint_matrices(asset, locals),
    )
}

/// Linear blend skinning of plain inputs: each point `positions[v]` moved by its influences'
/// (`influences.of(v)`: skin joint, weight) matrices `mats`, weights used as given. Joint
/// indices of nonzero weights must index `mats` (the glTF loader checks them).
pub fn skin_points(positions: &[Vec3], influences: &Influences, mats: &[DAffine3]) -> Vec<Vec3> {
    (0..positions.len())
        .into_par_iter()
        .map(|v| {
            let x = positions[v].as_dvec3();
            let mut acc = DVec3::ZERO;
            for (j, w) in influences.of(v) {
                if w != 0.0 {
                    acc += w as f64 * mats[j as usize].transform_point3(x);
                }
            }
            acc.as_vec3()
        })
        .collect()
}

/// Linear blend skinning of clip `clip` at time `t`.
pub fn skin_clip(asset: &GltfAsset, clip: &str, t: f32) -> crate::Result<Vec<Vec3>> {
    Ok(skin_positions(asset, &asset.sample_clip(clip, t)?))
}
