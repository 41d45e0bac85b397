//! CPU twin of `shaders/forward_map.wgsl`: each skin vertex's virtual anchor in world space
//! (SPEC §5.3). Rigid anchors are one affine map of the component's parameters; muscle anchors
//! are the tri-affine map of their section with this frame's corners. A vertex that blends
//! across a seam (`anchor`) is carried by two anchors: `A = A1 + β (A2 - A1)`.
//!
//! With `skin_params.lbs_blend` the anchor is then pulled toward the skin's own linear blend
//! skinning ([`lbs_blended`]): `A' = A + Σ_k w_k (W_k x_k − A)`, where `W_k` is this frame's
//! world transform of the vertex's k-th segment, `x_k` its rest position in that segment's
//! rest frame, and the weights `w_k` sum to the vertex's blend `γ = min(1, blend (1 − w_max))`
//! (`Model::set_lbs_blend`). So `A' = (1 − γ) A + γ LBS(x)`: skin that one joint owns keeps
//! the anatomy's anchor; skin the author's weights share between joints (hips, shoulders, the
//! neck) follows the joints as weighted, where anchors on separate rigid parts would pull it
//! apart (edge strain) or through the skin of the next part (crossings).

use rayon::prelude::*;

use crate::layout::{Affine34, SkinInfluence, SliceFrame, VertexAnchor};

use crate::math::vec3::{add, scale, sub, xyz};

/// Bilinear blend of a slice's four corners at (s, t), in the shader's order of operations.
///
/// Written around the corners' mean `M` as `M + s dS + t dT + (s t) dST`: the same map as the
/// corner weights `((1±s)/2)((1±t)/2)`, better conditioned. Skin far outside a muscle has
/// |s t| in the thousands; the corner-weight form then sums terms that much larger than its
/// result, loses their precision, and a shader compiler's (legal) reassociation changes the
/// answer by as much. Here every term is about the size of the offset it stands for.
#[inline]
fn bilinear(c: &[[f32; 4]; 4], s: f32, t: f32) -> [f32; 3] {
    let [p0, p1, p2, p3] = c.map(xyz);
    let mean = scale(add(add(p0, p1), add(p2, p3)), 0.25);
    let ds = scale(add(sub(p1, p0), sub(p3, p2)), 0.25);
    let dt = scale(add(sub(p2, p0), sub(p3, p1)), 0.25);
    let dst = scale(sub(sub(p3, p2), sub(p1, p0)), 0.25);
    add(
        add(mean, scale(ds, s)),
        add(scale(dt, t), scale(dst, s * t)),
    )
}

/// World position of one virtual anchor (`.w` = 1; `forward_map` puts the vertex's
/// anchor-stiffness multiplier there).
#[inline]
pub fn forward_map_vertex(
    components: &[Affine34],
    frames: &[SliceFrame],
    anchor: &VertexAnchor,
) -> [f32; 4] {
    let q = anchor.q;
    let p = if anchor.is_muscle() {
        let k = anchor.index() as usize;
        let b0 = bilinear(&frames[k].corners, q[0], q[1]);
        let b1 = bilinear(&frames[k + 1].corners, q[0], q[1]);
        add(scale(b0, 1.0 - q[2]), scale(b1, q[2]))
    } else {
        components[anchor.index() as usize].point(q)
    };
    [p[0], p[1], p[2], 1.0]
}

/// One vertex's anchor, blended toward its second anchor `b` with weight `beta` (exactly the
/// first when `beta` is 0), in the shader's order of operations.
#[inline]
pub fn blended_anchor(
    components: &[Affine34],
    frames: &[SliceFrame],
    a: &VertexAnchor,
    b: &VertexAnchor,
    beta: f32,
) -> [f32; 3] {
    let p = xyz(forward_map_vertex(components, frames, a));
    if beta > 0.0 {
        let p2 = xyz(forward_map_vertex(components, frames, b));
        add(p, scale(sub(p2, p), beta))
    } else {
        p
    }
}

/// The anchor `a` pulled toward the skin's own LBS: `a + Σ_k w_k (W_k x_k − a)` over the
/// slots with a weight, in slot order (exactly `a` when no slot has one).
#[inline]
pub fn lbs_blended(
    segments: &[Affine34],
    influence: &SkinInfluence,
    local: &[[f32; 4]],
    a: [f32; 3],
) -> [f32; 3] {
    let w = influence.weights;
    if w[0] + w[1] + w[2] + w[3] <= 0.0 {
        return a;
    }
    let mut d = [0.0f32; 3];
    for k in 0..4 {
        if w[k] > 0.0 {
            let q = segments[influence.segments[k] as usize].point(xyz(local[k]));
            d = add(d, scale(sub(q, a), w[k]));
        }
    }
    add(a, d)
}

/// All vertices; parallel, and each output depends only on its own inputs. `influences` and
/// `lbs_local` are empty when the model does not blend toward LBS.
#[expect(
    clippy::too_many_arguments,
    reason = "the binding order of forward_map.wgsl"
)]
pub fn forward_map(
    components: &[Affine34],
    frames: &[SliceFrame],
    anchors: &[VertexAnchor],
    anchor_weights: &[f32],
    blend_anchors: &[VertexAnchor],
    blend_weights: &[f32],
    segments: &[Affine34],
    influences: &[SkinInfluence],
    lbs_local: &[[f32; 4]],
    out: &mut [[f32; 4]],
) {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(i, o)| {
            let mut p = blended_anchor(
                components,
                frames,
                &anchors[i],
                &blend_anchors[i],
                blend_weights[i],
            );
            if i < influences.len() {
                p = lbs_blended(segments, &influences[i], &lbs_local[4 * i..4 * i + 4], p);
            }
            *o = [p[0], p[1], p[2], anchor_weights[i]];
        });
}
