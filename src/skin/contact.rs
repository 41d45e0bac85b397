//! What the contact term (`skin_params.contact_*`, `cpu::contact`) knows of the rest skin:
//! its constants, each vertex's rest normal and the most one step may move it, and the rest
//! distance from each vertex to the nearest other skin (`rest_gaps`, for `Model::set_lbs_blend`).
//!
//! The pairs themselves are found anew every step, on the positions of that step, by a hash of
//! the skin's triangles (`cpu::contact`, the math and the passes): what a pair may do is read
//! from the rest pose there — how close it may come (`MEMORY_THICKNESSES`), whether the
//! triangle was the vertex's own smooth skin (`SAME_FACING_COS`) — so nothing is stored per
//! pair, skin that meets only in a pose (a hand on a thigh) is seen, and any skin size runs.
//!
//! `rest_gaps` walks a bounding-volume hierarchy of the rest skin nearest box first
//! (`crate::bvh::TriangleBvh::k_nearest`), skipping every node whose triangles all face the
//! vertex's way (their normal cone, `NearSkin`): the result is the brute-force definition,
//! exactly (`tests/contact.rs`).

use glam::Vec3;
use rayon::prelude::*;

use super::Skin;
use crate::bvh::TriangleBvh;

/// Rest distance, in thicknesses, below which a pair keeps the side and gap it had at rest.
pub const MEMORY_THICKNESSES: f32 = 10.0;
/// How far behind a triangle, in thicknesses, a vertex is still pushed out (deeper, it is
/// taken to be there by right), and never deeper than the frame's contact steps can move it
/// (`contact_steps × max_push`: from deeper it would be pushed without coming out, its edges
/// strained for nothing): `ContactRest::points`' `w`. On a fine skin that limit is the smaller,
/// and the hash's reach (`ContactParams::reach`), with its cells, falls to the thickness.
pub const DEPTH_THICKNESSES: f32 = 4.0;
/// The most one step moves a vertex, as a fraction of its shortest rest edge: a vertex pushed
/// farther than its edges are long tears them. Measured on the dev clips (a probe that searched
/// every triangle, `examples/solve_probe.rs`): without a limit the human's largest edge strain
/// reached 6.1 (LBS 0.95), at half an edge 1.06, at a quarter 0.94.
pub const MAX_PUSH_EDGES: f32 = 0.25;
/// A triangle whose rest normal is within about 45° of the vertex's own (the cosine above
/// this) is the vertex's own smooth skin, not skin it could meet: no pair. Without it, a fine
/// skin's nearest triangles are all its own neighbourhood (the 19k creature's rest lists, when
/// there were lists, were full of them). Measured on the dev clips (most crossings, frames with more
/// strain than LBS): no filter wolf Gallop 82 and human Walk 211 with 2 frames; 0.9: 83 and 211
/// with 2; 0.7: 84 and 211 with 1; 0.5: 86 and 216 with 1; 0: 91 (more than LBS's 87).
pub const SAME_FACING_COS: f32 = 0.7;
/// Largest skin whose rest gaps are searched (`rest_gaps`, for `Model::set_lbs_blend`): about
/// ten seconds on two cores; larger skins blend by their weights alone.
pub const REST_GAPS_MAX_VERTICES: usize = 150_000;
/// Triangles per bucket of a skin's table (`table_buckets`): a cell is about the contact's
/// reach wide and holds many triangles, so most buckets hold one cell or none (at 1M vertices
/// about 0.4 occupied cells a bucket).
pub const TRIANGLES_PER_BUCKET: usize = 16;

/// Buckets of a skin's per-frame hash (`ContactParams::buckets`): a power of two, at least 64,
/// about one per `TRIANGLES_PER_BUCKET` triangles. Collisions cost time, never a pair.
pub fn table_buckets(triangle_count: usize) -> u32 {
    (triangle_count / TRIANGLES_PER_BUCKET)
        .max(64)
        .next_power_of_two() as u32
}

/// What the pair test reads of the rest skin, per vertex (`cpu::contact`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactRest {
    /// The rest position, and in `w` how deep behind a triangle the vertex is still pushed out
    /// (`DEPTH_THICKNESSES`).
    pub points: Vec<[f32; 4]>,
    /// `rest_normals`.
    pub normals: Vec<[f32; 4]>,
    /// `ContactParams::reach`: the thickness or the deepest `w`, whichever is more.
    pub reach: f32,
}

impl ContactRest {
    /// The rest side of `skin` for `contact_thickness` = `thickness` (skin units) and
    /// `contact_steps` = `steps`, which cap each `w` at `steps × max_push`.
    pub fn new(skin: &Skin, thickness: f32, steps: u32) -> ContactRest {
        let normals = rest_normals(skin);
        let full = DEPTH_THICKNESSES * thickness;
        let points: Vec<[f32; 4]> = skin
            .positions
            .iter()
            .zip(&normals)
            .map(|(p, n)| [p.x, p.y, p.z, full.min(steps as f32 * n[3])])
            .collect();
        let reach = points.iter().map(|p| p[3]).fold(thickness, f32::max);
        ContactRest {
            points,
            normals,
            reach,
        }
    }
}

/// Per vertex, its unit area-weighted rest normal and in `w` the most one contact step may
/// move it (`max_push`): the rest side of the pair test and its limit, one buffer.
pub fn rest_normals(skin: &Skin) -> Vec<[f32; 4]> {
    let near = NearSkin::normals_of(skin);
    near.into_iter()
        .zip(max_push(skin))
        .map(|(n, m)| [n.x, n.y, n.z, m])
        .collect()
}

/// The rest skin in a bounding-volume hierarchy whose every node knows the cone of its
/// triangles' normals, and the rest vertex normals: for finding the other skin near a vertex.
///
/// The cones are what makes the search scale. Most triangles near a vertex are its own smooth
/// skin, which `SAME_FACING_COS` leaves out; a node whose normals all lie within that angle of
/// the vertex's normal (the angle to the cone's axis plus the cone's half-angle) holds none of
/// the other skin and is not entered, so a query reads the few nodes of its own sheet and the
/// triangles of the others instead of every triangle within the reach (which grows with the
/// resolution: 6.8 s for the 19k creature's pairs with a grid, quadratic beyond).
struct NearSkin<'a> {
    skin: &'a Skin,
    bvh: TriangleBvh,
    /// Per node: the unit axis of its triangles' rest normals, and the cosine and sine of the
    /// widest angle between that axis and one of them (no axis where a triangle has no normal).
    cones: Vec<Option<(Vec3, f32, f32)>>,
    /// Unit rest normal of every triangle (zero for a degenerate one).
    triangle_normals: Vec<Vec3>,
    /// Unit area-weighted vertex normals of the rest skin.
    normals: Vec<Vec3>,
}

impl<'a> NearSkin<'a> {
    /// Unit area-weighted vertex normals of the rest skin.
    fn normals_of(skin: &Skin) -> Vec<Vec3> {
        let mut normals = vec![Vec3::ZERO; skin.vertex_count()];
        for t in &skin.triangles {
            let [a, b, c] = t.map(|k| skin.positions[k as usize]);
            let n = (b - a).cross(c - a);
            for &k in t {
                normals[k as usize] += n;
            }
        }
        normals.iter().map(|n| n.normalize_or_zero()).collect()
    }

    fn new(skin: &'a Skin) -> NearSkin<'a> {
        let triangle_normals: Vec<Vec3> = skin
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| skin.positions[k as usize]);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let bvh = TriangleBvh::new(&skin.positions, &skin.triangles);
        let cones = (0..bvh.node_count())
            .into_par_iter()
            .map(|node| {
                let members = bvh.node_triangles(node);
                let normal = |t: &u32| triangle_normals[*t as usize];
                let axis = members.iter().map(normal).sum::<Vec3>().normalize_or_zero();
                if axis == Vec3::ZERO || members.iter().any(|t| normal(t) == Vec3::ZERO) {
                    return None;
                }
                let cos = members
                    .iter()
                    .map(|t| axis.dot(normal(t)).clamp(-1.0, 1.0))
                    .fold(1.0f32, f32::min);
                Some((axis, cos, (1.0 - cos * cos).max(0.0).sqrt()))
            })
            .collect();
        NearSkin {
            skin,
            bvh,
            cones,
            triangle_normals,
            normals: NearSkin::normals_of(skin),
        }
    }

    /// Whether every triangle under `node` faces within `SAME_FACING_COS` of `normal` (so none
    /// is other skin), with room for rounding: the angle from `normal` to each is at most the
    /// angle α to the cone's axis plus the cone's half-angle θ, and cos(α + θ) = cos α cos θ −
    /// sin α sin θ while α + θ < π (both cosines positive make that so).
    fn all_same_facing(&self, node: usize, normal: Vec3) -> bool {
        let Some((axis, cos_t, sin_t)) = self.cones[node] else {
            return false;
        };
        if normal == Vec3::ZERO {
            return false;
        }
        let cos_a = normal.dot(axis).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        cos_a > 0.0 && cos_t > 0.0 && cos_a * cos_t - sin_a * sin_t > SAME_FACING_COS + 1e-4
    }

    /// The `k` nearest triangles within `reach` of vertex `v` at rest that are not its own skin
    /// (none of their corners in `own`, and not facing `v`'s way, `SAME_FACING_COS`), as
    /// `(distance, triangle)`, nearest first and equal distances by triangle: the first `k` of
    /// sorting every such triangle.
    fn other_skin(&self, v: usize, own: &[u32], reach: f32, k: usize) -> Vec<(f32, u32)> {
        let skin = self.skin;
        let x = skin.positions[v];
        let normal = self.normals[v];
        self.bvh.k_nearest(
            x,
            k,
            reach,
            |node| self.all_same_facing(node, normal),
            |t| {
                let tri = skin.triangles[t as usize];
                if tri.iter().any(|k| own.contains(k))
                    || normal.dot(self.triangle_normals[t as usize]) > SAME_FACING_COS
                {
                    return None;
                }
                let [a, b, c] = tri.map(|k| skin.positions[k as usize].to_array());
                Some(crate::math::point_triangle_distance(x.to_array(), a, b, c))
            },
        )
    }
}

/// Per vertex, the rest distance to the nearest other skin within `reach` (`f32::INFINITY`
/// where there is none): triangles that touch the vertex or its neighbours, and triangles
/// that face its way (`SAME_FACING_COS`), are its own skin and do not count. Where this is
/// small the skin nearly touches itself at rest — the base of an ear against the neck, an
/// armpit — and any motion the glTF's weights did not make may fold it (`Model::set_lbs_blend`).
pub fn rest_gaps(skin: &Skin, reach: f32) -> Vec<f32> {
    let near = NearSkin::new(skin);
    (0..skin.vertex_count())
        .into_par_iter()
        .map(|v| {
            let mut own: Vec<u32> = vec![v as u32];
            own.extend(skin.ring(v).map(|e| skin.neighbours[e]));
            near.other_skin(v, &own, reach, 1)
                .first()
                .map_or(f32::INFINITY, |&(d, _)| d)
        })
        .collect()
}

/// Per vertex, the most one contact step may move it: `MAX_PUSH_EDGES` of its shortest rest
/// edge (0 for a vertex without edges).
pub fn max_push(skin: &Skin) -> Vec<f32> {
    (0..skin.vertex_count())
        .map(|v| {
            let shortest = skin
                .ring(v)
                .map(|e| skin.rest_lengths[e])
                .fold(f32::INFINITY, f32::min);
            if shortest.is_finite() {
                MAX_PUSH_EDGES * shortest
            } else {
                0.0
            }
        })
        .collect()
}
