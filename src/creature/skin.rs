//! The creature's skin: an implicit surface of its own, polygonized.
//!
//! A production skin is modelled by an artist around the skeleton, not derived from the
//! deformer's bones and muscles, and sinew must not rely on the two agreeing. So the skin here
//! is its own shape: a smooth union of tapered capsules ("round cones") and ellipsoids laid out
//! over the same joint landmarks as the anatomy, with its own radii — a barrel, rump and chest,
//! a neck, a head with a muzzle and jowls, tapered legs with a point of hock and hooves, and a
//! tail. `skin::implicit::polygonize` turns its zero set into a closed, welded triangle mesh.
//!
//! Every piece is 1-Lipschitz (round cones are exact signed distances; an ellipsoid is written
//! `r_min (|q / r| - 1)`, a lower bound of its distance), and so is their polynomial smooth
//! union. That lets the polygonizer skip blocks the surface cannot reach, and lets each
//! evaluation skip pieces that are provably too far to change the union (a cheap bound on a
//! piece's value against the running minimum), which changes no value, only the cost.

use glam::Vec3;

use super::anatomy::{landmarks as lm, Side};
use crate::error::{Error, Result};
use crate::skin::implicit::{self, PolygonizeOptions};

/// One piece of the skin's shape.
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    /// Tapered capsule from `a` (radius `ra`) to `b` (radius `rb`).
    RoundCone { a: Vec3, b: Vec3, ra: f32, rb: f32 },
    /// Axis-aligned ellipsoid.
    Ellipsoid { center: Vec3, radii: Vec3 },
}

/// A piece and the blend radius with which it joins the pieces before it.
#[derive(Clone, Debug, PartialEq)]
struct Piece {
    shape: Shape,
    blend: f32,
    /// A sphere holding the piece, and the slope of the lower bound of its value outside it:
    /// `value(p) >= (|p - center| - radius) * slope`.
    bound_center: Vec3,
    bound_radius: f32,
    bound_slope: f32,
}

impl Piece {
    fn new(shape: Shape, blend: f32) -> Piece {
        let (bound_center, bound_radius, bound_slope) = match &shape {
            // Exact distance: at least the distance to the bounding sphere.
            Shape::RoundCone { a, b, ra, rb } => {
                ((*a + *b) * 0.5, (*b - *a).length() * 0.5 + ra.max(*rb), 1.0)
            }
            // r_min (|q/r| - 1) >= r_min (|q| / r_max - 1) = (|q| - r_max) r_min / r_max.
            Shape::Ellipsoid { center, radii } => (
                *center,
                radii.max_element(),
                radii.min_element() / radii.max_element(),
            ),
        };
        Piece {
            shape,
            blend,
            bound_center,
            bound_radius,
            bound_slope,
        }
    }

    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        match &self.shape {
            Shape::RoundCone { a, b, ra, rb } => implicit::round_cone(p, *a, *b, *ra, *rb),
            Shape::Ellipsoid { center, radii } => {
                radii.min_element() * (((p - *center) / *radii).length() - 1.0)
            }
        }
    }

    #[inline]
    fn lower_bound(&self, p: Vec3) -> f32 {
        ((p - self.bound_center).length() - self.bound_radius) * self.bound_slope
    }
}

/// The skin's implicit function: negative inside, zero on the skin, 1-Lipschitz.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinShape {
    pieces: Vec<Piece>,
    lo: Vec3,
    hi: Vec3,
}

impl Default for SkinShape {
    fn default() -> Self {
        SkinShape::new()
    }
}

impl SkinShape {
    /// The creature's skin shape (rest pose, world coordinates).
    pub fn new() -> SkinShape {
        let cone = |a: Vec3, b: Vec3, ra: f32, rb: f32, blend: f32| {
            Piece::new(Shape::RoundCone { a, b, ra, rb }, blend)
        };
        let ell = |center: Vec3, radii: Vec3, blend: f32| {
            Piece::new(Shape::Ellipsoid { center, radii }, blend)
        };
        let v = Vec3::new;
        let mut pieces = vec![
            // Trunk: barrel, rump, chest and breast, and the withers' ridge.
            ell(v(0.0, 0.745, -0.03), v(0.175, 0.215, 0.45), 0.0),
            ell(v(0.0, 0.79, -0.41), v(0.17, 0.18, 0.21), 0.08),
            ell(v(0.0, 0.78, 0.27), v(0.16, 0.195, 0.2), 0.08),
            ell(v(0.0, 0.70, 0.37), v(0.13, 0.15, 0.11), 0.06),
            cone(v(0.0, 0.93, 0.05), v(0.0, 0.95, 0.30), 0.05, 0.06, 0.08),
            // Neck, from the chest up to the poll.
            cone(
                v(0.0, 0.89, 0.36),
                lm::HEAD + v(0.0, -0.02, -0.01),
                0.125,
                0.075,
                0.08,
            ),
            // Head: cranium to muzzle, jowls, and the nose end.
            cone(
                lm::HEAD + v(0.0, 0.01, 0.0),
                lm::MUZZLE + v(0.0, 0.0, 0.02),
                0.078,
                0.055,
                0.04,
            ),
            ell(v(0.0, 1.16, 0.72), v(0.065, 0.075, 0.075), 0.04),
            ell(lm::MUZZLE + v(0.0, 0.005, 0.0), v(0.052, 0.05, 0.06), 0.03),
            // Tail.
            cone(
                lm::TAIL_1 + v(0.0, 0.0, 0.02),
                lm::TAIL_2,
                0.062,
                0.054,
                0.05,
            ),
            cone(lm::TAIL_2, lm::TAIL_3, 0.054, 0.051, 0.03),
            cone(lm::TAIL_3, lm::TAIL_END, 0.051, 0.05, 0.02),
        ];
        for side in Side::BOTH {
            let p = |q: Vec3| side.place(q);
            // Pastern and hoof, alike on all four legs: from the fetlock down to the hoof's top.
            let pastern = |fetlock: Vec3, hoof: Vec3| {
                cone(p(fetlock), p(hoof + v(0.0, 0.052, 0.0)), 0.051, 0.052, 0.02)
            };
            pieces.extend([
                // Front leg: shoulder and arm, forearm, cannon, pastern and hoof.
                ell(p(v(0.10, 0.68, 0.33)), v(0.075, 0.15, 0.12), 0.06),
                cone(p(lm::SHOULDER), p(lm::ELBOW), 0.085, 0.07, 0.06),
                cone(p(lm::ELBOW), p(lm::KNEE), 0.07, 0.054, 0.03),
                cone(p(lm::KNEE), p(lm::FRONT_FETLOCK), 0.054, 0.05, 0.02),
                pastern(lm::FRONT_FETLOCK, lm::FRONT_HOOF),
                // Hind leg: haunch, thigh, gaskin, point of hock, cannon, pastern and hoof.
                ell(p(v(0.085, 0.66, -0.44)), v(0.085, 0.15, 0.11), 0.06),
                cone(p(lm::HIP), p(lm::STIFLE), 0.12, 0.085, 0.06),
                cone(p(lm::STIFLE), p(lm::HOCK), 0.092, 0.058, 0.03),
                ell(
                    p(lm::HOCK + v(0.0, 0.04, -0.04)),
                    v(0.05, 0.08, 0.058),
                    0.02,
                ),
                cone(p(lm::HOCK), p(lm::HIND_FETLOCK), 0.056, 0.05, 0.02),
                pastern(lm::HIND_FETLOCK, lm::HIND_HOOF),
            ]);
        }
        // The box of every piece's bounding sphere. Blends only fill the creases between
        // pieces, inside their convex hull, so the whole surface lies in it.
        let mut lo = Vec3::splat(f32::MAX);
        let mut hi = Vec3::splat(f32::MIN);
        for q in &pieces {
            lo = lo.min(q.bound_center - Vec3::splat(q.bound_radius));
            hi = hi.max(q.bound_center + Vec3::splat(q.bound_radius));
        }
        SkinShape { pieces, lo, hi }
    }

    /// The implicit function at `p`: smooth union of the pieces in order.
    pub fn value(&self, p: Vec3) -> f32 {
        let mut f = f32::INFINITY;
        for q in &self.pieces {
            // smooth_min(f, d, k) = f whenever d >= f + k: skip pieces whose lower bound says so.
            if q.lower_bound(p) >= f + q.blend {
                continue;
            }
            f = implicit::smooth_min(f, q.value(p), q.blend);
        }
        f
    }

    /// A box holding the whole surface with `f > 0` on its boundary.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.lo, self.hi)
    }

    /// The radius of the thinnest part: the grid must be finer than this for the legs and the
    /// tail tip to come out whole.
    pub fn thinnest_radius(&self) -> f32 {
        self.pieces
            .iter()
            .map(|q| match &q.shape {
                Shape::RoundCone { ra, rb, .. } => ra.min(*rb),
                Shape::Ellipsoid { radii, .. } => radii.min_element(),
            })
            .fold(f32::MAX, f32::min)
    }
}

/// The largest cell allowed: a fraction of the thinnest radius, so that every part is crossed
/// by several grid points and the polygonized skin stays one closed piece.
pub fn max_cell(shape: &SkinShape) -> f32 {
    0.9 * shape.thinnest_radius()
}

/// The cell of the pilot run that calibrates vertex count against cell size.
const PILOT_CELL: f32 = 0.04;

/// Polygonizes the skin with about `target_vertices` vertices (more when that is too coarse to
/// resolve the thinnest part; see `max_cell`). Returns vertices, outward triangles and the cell.
///
/// The count of a polygonized surface is close to `area / cell²` times a constant, so one pilot
/// run at a coarse cell gives the cell for any target. The result depends only on the target.
pub fn polygonize(
    shape: &SkinShape,
    target_vertices: usize,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>, f32)> {
    if target_vertices == 0 {
        return Err(Error::input(
            "creature: resolution",
            "must be at least 1 vertex",
        ));
    }
    let opts = PolygonizeOptions {
        lipschitz: Some(1.0),
        ..PolygonizeOptions::default()
    };
    let f = |p: Vec3| shape.value(p);
    let (lo, hi) = shape.bounds();
    let margin = Vec3::splat(2.0 * PILOT_CELL);
    let (pilot, _) = implicit::polygonize_with(f, lo - margin, hi + margin, PILOT_CELL, &opts)?;
    let ratio = pilot.len().max(1) as f64 / target_vertices as f64;
    let cell = ((PILOT_CELL as f64 * ratio.sqrt()) as f32).min(max_cell(shape));
    let margin = Vec3::splat(2.0 * cell);
    let (vertices, triangles) =
        implicit::polygonize_with(f, lo - margin, hi + margin, cell, &opts)?;
    // Sampling near the grid's resolution can leave specks apart from the body; keep the body.
    let (mut vertices, triangles) = implicit::largest_component(&vertices, &triangles);
    // Even out the polygonizer's clusters of tiny triangles (see `smooth_onto_surface`).
    implicit::smooth_onto_surface(&f, cell, 4, &mut vertices, &triangles);
    Ok((vertices, triangles, cell))
}
