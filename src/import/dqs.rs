//! Dual-quaternion skinning (DQS; Kavan, Collins, Žára & O'Sullivan, *Skinning with Dual
//! Quaternions*, 2007): the second baseline, twin of [`super::lbs`].
//!
//! LBS averages the joints' *matrices*, and an average of rotations is not a rotation: where
//! two joints twist against each other the blended matrix shrinks the skin toward the axis
//! (the "candy wrapper"), and a bend loses volume on its inside. DQS averages *rigid motions*
//! instead. A rotation `r` (unit quaternion) followed by a translation `t` is the unit dual
//! quaternion
//!
//! ```text
//! q̂ = r + ε d,   d = ½ (0, t) r            (ε² = 0)
//! ```
//!
//! Per vertex, with weights `w_k` on joints `k` (the same skinning matrices
//! [`super::lbs::joint_matrices`] as LBS):
//!
//! ```text
//! b̂ = Σ_k w_k s_k q̂_k,    s_k = sign⟨r_k, r_p⟩   (p: the vertex's heaviest influence)
//! b̂ ← b̂ / ‖b_real‖,       x = R(b_real) x̄ + 2 vec(b_dual b_real*)
//! ```
//!
//! `q̂` and `−q̂` are the same motion; `s_k` puts every joint's quaternion in the hemisphere of
//! the heaviest one, so the blend takes the short way round (SPEC §10 pins the sign to the
//! first influence: the same one wherever influences are listed heaviest first, as exporters
//! write them). Normalizing by the real part makes the blend a rigid motion again: a twist
//! between two joints is a twist by the weighted angle, with the radius kept.
//!
//! DQS moves rigidly, so joint *scale* is not part of it: a skinning matrix `M = [A | t]`
//! contributes the rotation of the polar decomposition `A = R P` (`R` orthogonal, `P`
//! symmetric positive definite: the rotation nearest `A`) and its own translation `t`, and
//! the scale `P` is dropped. The skinning matrices of a rig without scaled joints are rigid up
//! to rounding, and `R` is then `A` itself. A mirroring `A` (det < 0) contributes the rotation
//! of `−A` (DQS cannot mirror); a singular one (a joint scaled to zero) the identity.
//! A vertex with no weight at all keeps its bind position.

use glam::{DAffine3, DMat3, DQuat, DVec3, DVec4, Vec3};
use rayon::prelude::*;

use super::clip::LocalTrs;
use super::gltf::{GltfAsset, Influences};

/// A unit dual quaternion `real + ε dual`: the rigid motion `x → R(real) x + 2 vec(dual real*)`.
/// Stored as `[x, y, z, w]` vectors, because blending adds and scales them like vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuat {
    /// The rotation's unit quaternion `r`, `[x, y, z, w]`.
    pub real: DVec4,
    /// `½ t r` for the translation `t` (as a pure quaternion), `[x, y, z, w]`.
    pub dual: DVec4,
}

impl DualQuat {
    /// The rotation `r` (unit) followed by the translation `t`.
    pub fn from_rotation_translation(r: DQuat, t: DVec3) -> DualQuat {
        let d = DQuat::from_xyzw(t.x, t.y, t.z, 0.0) * r * 0.5;
        DualQuat {
            real: DVec4::from(r),
            dual: DVec4::from(d),
        }
    }

    /// The rigid part of a skinning matrix: the rotation of its polar decomposition (see the
    /// module docs) and its translation.
    pub fn from_affine(m: &DAffine3) -> DualQuat {
        let r = DQuat::from_mat3(&rotation_of(m.matrix3)).normalize();
        DualQuat::from_rotation_translation(r, m.translation)
    }

    /// The same motion with the opposite sign (the antipodal quaternion).
    pub fn neg(&self) -> DualQuat {
        DualQuat {
            real: -self.real,
            dual: -self.dual,
        }
    }

    /// Applies the motion to `x`, after normalizing by the real part's length (a blend's
    /// real part is not of unit length). `None` when the real part vanishes.
    pub fn transform_point(&self, x: DVec3) -> Option<DVec3> {
        let n = self.real.length();
        if !(n > 0.0 && n.is_finite()) {
            return None;
        }
        let (r, d) = (self.real / n, self.dual / n);
        let (rv, dv) = (r.truncate(), d.truncate());
        let t = 2.0 * (r.w * dv - d.w * rv + rv.cross(dv));
        Some(DQuat::from_vec4(r) * x + t)
    }
}

/// The orthogonal factor `R` of the polar decomposition `A = R P`, by the scaled Newton
/// iteration `X ← ½ (γ X + X⁻ᵀ / γ)`, `γ = √(‖X⁻¹‖ / ‖X‖)` (Higham 1986), which converges to
/// it quadratically from any nonsingular `A`; a rigid `A` is a fixed point. Mirroring (det < 0)
/// gives the rotation of `−A`, singular or non-finite the identity.
pub fn rotation_of(a: DMat3) -> DMat3 {
    let det = a.determinant();
    if !(det.is_finite() && det.abs() > 1e-300) {
        return DMat3::IDENTITY;
    }
    let mut x = if det < 0.0 { -a } else { a };
    let norm = |m: DMat3| {
        (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt()
    };
    for _ in 0..100 {
        let inv = x.inverse();
        let gamma = (norm(inv) / norm(x)).sqrt();
        let next = (x * gamma + inv.transpose() * (1.0 / gamma)) * 0.5;
        let step = norm(next - x);
        x = next;
        if !x.is_finite() {
            return DMat3::IDENTITY;
        }
        if step <= 1e-15 * 3f64.sqrt() {
            break;
        }
    }
    x
}

/// Every skinning matrix as a unit dual quaternion.
pub fn dual_quats(mats: &[DAffine3]) -> Vec<DualQuat> {
    mats.iter().map(DualQuat::from_affine).collect()
}

/// One vertex: its influences' dual quaternions, flipped into the heaviest one's hemisphere,
/// blended, normalized and applied to `x`. No weight: `x` itself.
fn skin_vertex(x: DVec3, influences: &Influences, v: usize, dqs: &[DualQuat]) -> DVec3 {
    // The heaviest influence (the first of equals).
    let Some((pivot, _)) = influences.of(v).filter(|&(_, w)| w > 0.0).fold(
        None,
        |best: Option<(u16, f32)>, (j, w)| match best {
            Some((_, bw)) if bw >= w => best,
            _ => Some((j, w)),
        },
    ) else {
        return x;
    };
    let pivot = dqs[pivot as usize].real;
    let mut blend = DualQuat {
        real: DVec4::ZERO,
        dual: DVec4::ZERO,
    };
    for (j, w) in influences.of(v).filter(|&(_, w)| w > 0.0) {
        let q = dqs[j as usize];
        let s = if q.real.dot(pivot) < 0.0 {
            -(w as f64)
        } else {
            w as f64
        };
        blend.real += s * q.real;
        blend.dual += s * q.dual;
    }
    blend.transform_point(x).unwrap_or(x)
}

/// Dual-quaternion skinning of plain inputs with per-joint dual quaternions `dqs`: each point
/// `positions[v]` moved by the blend of its influences (`influences.of(v)`: skin joint,
/// weight). Joint indices of nonzero weights must index `dqs` (the glTF loader checks them).
pub fn skin_points_dq(positions: &[Vec3], influences: &Influences, dqs: &[DualQuat]) -> Vec<Vec3> {
    (0..positions.len())
        .into_par_iter()
        .map(|v| skin_vertex(positions[v].as_dvec3(), influences, v, dqs).as_vec3())
        .collect()
}

/// Dual-quaternion skinning of plain inputs with per-joint skinning matrices `mats` (the
/// twin of [`super::lbs::skin_points`]).
pub fn skin_points(positions: &[Vec3], influences: &Influences, mats: &[DAffine3]) -> Vec<Vec3> {
    skin_points_dq(positions, influences, &dual_quats(mats))
}

/// The welded skin's positions under dual-quaternion skinning at these joint locals.
pub fn skin_positions(asset: &GltfAsset, locals: &[LocalTrs]) -> Vec<Vec3> {
    skin_points(
        &asset.positions,
        &asset.influences,
        &super::lbs::joint_matrices(asset, locals),
    )
}

/// Dual-quaternion skinning of clip `clip` at time `t`.
pub fn skin_clip(asset: &GltfAsset, clip: &str, t: f32) -> crate::Result<Vec<Vec3>> {
    Ok(skin_positions(asset, &asset.sample_clip(clip, t)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_rotation_drops_scale_and_keeps_rigid_matrices() {
        let r = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0));
        let scaled = r * DMat3::from_diagonal(DVec3::new(2.0, 0.5, 3.0));
        assert!(rotation_of(scaled).abs_diff_eq(r, 1e-12));
        assert!(rotation_of(r).abs_diff_eq(r, 1e-15));
        assert!(rotation_of(-scaled).abs_diff_eq(r, 1e-12));
        assert_eq!(rotation_of(DMat3::ZERO), DMat3::IDENTITY);
    }

    #[test]
    fn a_dual_quaternion_applies_its_motion() {
        let r = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.8);
        let t = DVec3::new(0.3, -2.0, 5.0);
        let x = DVec3::new(1.5, -0.25, 2.0);
        let q = DualQuat::from_rotation_translation(r, t);
        assert!((q.transform_point(x).unwrap() - (r * x + t)).length() < 1e-14);
        assert!((q.neg().transform_point(x).unwrap() - (r * x + t)).length() < 1e-14);
    }
}
