//! Moving a polygonized mesh's vertices on the surface `f = 0`: Newton steps onto it (for the
//! vertices the edge search left off it) and tangential smoothing along it, each move undone
//! around any triangle it would fold or flatten.
//!
//! The gradient is taken by central differences of a twentieth of the grid's cell, so any `f`
//! will do; a step of half a cell or more is refused (a vertex is already within a fraction of
//! a cell of the surface, so such a step means `f` is not a distance there).

use glam::Vec3;
use rayon::prelude::*;

/// Newton steps onto `f = 0` for the flagged vertices, undoing any step that folds or flattens
/// one of the triangles around it.
pub(super) fn project_onto_surface(
    f: &(impl Fn(Vec3) -> f32 + Sync),
    cell: f32,
    passes: u32,
    vertices: &mut [Vec3],
    flagged: &[bool],
    triangles: &[[u32; 3]],
) {
    let before = vertices.to_vec();
    vertices
        .par_iter_mut()
        .zip(flagged.par_iter())
        .for_each(|(x, &flag)| {
            if flag {
                *x = newton_steps(f, cell, passes, *x);
            }
        });
    // Undo moves that fold or flatten a triangle, until none does; with every vertex back where
    // the edge search put it no triangle is folded, so this ends.
    undo_folds(vertices, &before, triangles);
}

/// The gradient of `f` at `p` by central differences of a twentieth of the grid's `cell`.
fn gradient(f: &impl Fn(Vec3) -> f32, cell: f32, p: Vec3) -> Vec3 {
    let h = 0.05 * cell;
    Vec3::new(
        f(p + Vec3::X * h) - f(p - Vec3::X * h),
        f(p + Vec3::Y * h) - f(p - Vec3::Y * h),
        f(p + Vec3::Z * h) - f(p - Vec3::Z * h),
    ) / (2.0 * h)
}

/// Up to `steps` Newton steps `p -= f(p) ∇f / |∇f|²` from `p`, stopping before a step where
/// `f` or its gradient is not finite, the gradient vanishes, or the step would go half a
/// `cell` or more.
fn newton_steps(f: &impl Fn(Vec3) -> f32, cell: f32, steps: u32, mut p: Vec3) -> Vec3 {
    for _ in 0..steps {
        let v = f(p);
        let g = gradient(f, cell, p);
        let g2 = g.length_squared();
        if !(g2.is_finite() && g2 > 0.0 && v.is_finite()) {
            break;
        }
        let step = g * (v / g2);
        // A projection is a touch-up of a vertex already within a fraction of a cell.
        if step.length().is_nan() || step.length() >= 0.5 * cell {
            break;
        }
        p -= step;
    }
    p
}

/// Puts back (to `before`) the vertices of every triangle that the move from `before` to
/// `vertices` folded or flattened, until no triangle is; triangles none of whose vertices moved
/// are skipped. With every vertex back, nothing is folded, so this ends.
fn undo_folds(vertices: &mut [Vec3], before: &[Vec3], triangles: &[[u32; 3]]) {
    loop {
        let mut undo = vec![false; vertices.len()];
        for t in triangles {
            if t.iter()
                .all(|&i| vertices[i as usize] == before[i as usize])
            {
                continue;
            }
            let [a0, b0, c0] = t.map(|i| before[i as usize]);
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            // Not strictly the same side (NaN included) means folded or flat.
            let side = (b - a).cross(c - a).dot((b0 - a0).cross(c0 - a0));
            if side.is_nan() || side <= 0.0 {
                for &i in t {
                    undo[i as usize] = true;
                }
            }
        }
        let mut changed = false;
        for (i, u) in undo.into_iter().enumerate() {
            if u && vertices[i] != before[i] {
                vertices[i] = before[i];
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// Evens out a polygonized surface: `passes` rounds of tangential Laplacian smoothing (each
/// vertex moves half-way toward the centroid of its 1-ring, within the surface's tangent plane)
/// followed by Newton projection back onto `f = 0`; a round's move is undone for the vertices of
/// any triangle it would fold or flatten.
///
/// Marching tetrahedra leaves clusters of tiny triangles where the surface passes near a grid
/// point. As springs, their very short edges get very stiff area weights and make Jacobi
/// relaxation oscillate (two ends jumping over each other each iteration); evened out, the
/// edges are of comparable length. The connectivity is unchanged.
pub fn smooth_onto_surface(
    f: &(impl Fn(Vec3) -> f32 + Sync),
    cell: f32,
    passes: u32,
    vertices: &mut [Vec3],
    triangles: &[[u32; 3]],
) {
    let n = vertices.len();
    // 1-ring as CSR, ascending, so that centroids are summed in a fixed order.
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in triangles {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            ring[a as usize].push(b);
            ring[b as usize].push(a);
        }
    }
    for r in &mut ring {
        r.sort_unstable();
        r.dedup();
    }
    for _ in 0..passes {
        let before = vertices.to_vec();
        vertices.par_iter_mut().enumerate().for_each(|(i, x)| {
            let r = &ring[i];
            if r.is_empty() {
                return;
            }
            let c = r.iter().fold(Vec3::ZERO, |s, &j| s + before[j as usize]) / r.len() as f32;
            let g = gradient(f, cell, *x);
            let g2 = g.length_squared();
            if !(g2.is_finite() && g2 > 0.0) {
                return;
            }
            let d = c - *x;
            let p = newton_steps(f, cell, 2, *x + (d - g * (d.dot(g) / g2)) * 0.5);
            if p.is_finite() {
                *x = p;
            }
        });
        // Undo the moves around folded or flattened triangles until none is.
        undo_folds(vertices, &before, triangles);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skin::implicit::{polygonize, sphere};

    /// Smoothing keeps the mesh on the surface and lengthens the shortest edges.
    #[test]
    fn smoothing_evens_out_edges_and_stays_on_the_sphere() {
        let r = 1.0f32;
        let f = |p: Vec3| sphere(p, Vec3::ZERO, r);
        let cell = 0.1;
        let (mut v, t) = polygonize(f, Vec3::splat(-1.3), Vec3::splat(1.3), cell).unwrap();
        let shortest = |v: &[Vec3]| {
            let mut e: Vec<f32> = t
                .iter()
                .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
                .map(|(a, b)| (v[a as usize] - v[b as usize]).length())
                .collect();
            e.sort_by(f32::total_cmp);
            e[e.len() / 1000]
        };
        let before = shortest(&v);
        smooth_onto_surface(&f, cell, 4, &mut v, &t);
        let after = shortest(&v);
        assert!(
            after > 3.0 * before,
            "0.1% shortest edge {before} -> {after}"
        );
        for p in &v {
            assert!(
                (p.length() - r).abs() < 1e-4,
                "off the sphere: {}",
                p.length()
            );
        }
        // Still closed and outward: volume within 1% of the ball's.
        let vol = crate::body::muscle::enclosed_volume(&v, &t);
        let ball = 4.0 / 3.0 * std::f64::consts::PI;
        assert!(((vol - ball) / ball).abs() < 0.01, "{vol}");
    }
}
