//! Which other skin each vertex may touch, and on which side: the candidates of the contact
//! term (`skin_params.contact_*`, `cpu::contact`), found once at the rest pose.
//!
//! A vertex `v` and a triangle `t` of the skin that does not contain it are a candidate pair
//! when `t` lies within `REACH_THICKNESSES × thickness` of `v` at rest (at most
//! `MAX_CANDIDATES` a vertex, the nearest first, kept in ascending triangle order). Each pair
//! remembers how close it may come, from the rest pose:
//!
//! - far apart at rest (farther than `MEMORY_THICKNESSES × thickness`): the two are on the
//!   outsides of two parts of the body (a leg and the chest, a jaw and the neck); they keep
//!   `thickness` between them;
//! - near at rest and `v` in front of `t` (on the side its normal points to): the fold
//!   between them may close to its rest gap and no further, `min(thickness, gap)`, so the
//!   rest pose is a fixed point of the term;
//! - near at rest and `v` behind `t`: the two sheets of a thin part (an ear, an eyelid), or
//!   skin the author made to overlap. `v` belongs behind `t`; the pair is dropped.
//!
//! The neighbours of `v` are candidates too (only the triangles around `v` are not), unless
//! they face the way `v` faces at rest (`SAME_FACING_COS`: smooth skin around it): a fold
//! between neighbours is a common crossing on a coarse skin, and the per-frame test (the
//! sheets must face each other, `cpu::contact`) keeps the rest from pushing itself.
//! Skin that is farther than the reach at rest and meets only in a pose (a hand on a thigh)
//! is not seen; a per-frame spatial hash on the GPU would lift that.

use glam::DVec3;
use rayon::prelude::*;

use super::Skin;
use crate::quality::TriangleGrid;

/// Rest distance, in thicknesses, within which a triangle is a vertex's candidate.
pub const REACH_THICKNESSES: f32 = 20.0;
/// Rest distance, in thicknesses, below which a pair keeps the side and gap it had at rest.
pub const MEMORY_THICKNESSES: f32 = 10.0;
/// How far behind a triangle, in thicknesses, a vertex is still pushed out (deeper, it is
/// taken to be there by right): `ContactParams::depth`.
pub const DEPTH_THICKNESSES: f32 = 4.0;
/// The most one step moves a vertex, as a fraction of its shortest rest edge: a vertex pushed
/// farther than its edges are long tears them. Measured on the dev clips (a probe that searched
/// every triangle, `examples/solve_probe.rs`): without a limit the human's largest edge strain
/// reached 6.1 (LBS 0.95), at half an edge 1.06, at a quarter 0.94.
pub const MAX_PUSH_EDGES: f32 = 0.25;
/// A triangle whose rest normal is within about 45° of the vertex's own (the cosine above
/// this) is the vertex's own smooth skin, not skin it could meet: not a candidate. Without
/// it, a fine skin's 64 nearest triangles are all its own neighbourhood (the 19k creature's
/// lists were full of them). Measured on the dev clips (most crossings, frames with more
/// strain than LBS): no filter wolf Gallop 82 and human Walk 211 with 2 frames; 0.9: 83 and 211
/// with 2; 0.7: 84 and 211 with 1; 0.5: 86 and 216 with 1; 0: 91 (more than LBS's 87).
pub const SAME_FACING_COS: f32 = 0.7;
/// Most candidates a vertex keeps (the nearest at rest).
pub const MAX_CANDIDATES: usize = 64;
/// Largest skin whose candidates are searched (as `clearance::MAX_VERTICES`, for the same
/// reason: the rest search grows with the square of the resolution).
pub const MAX_VERTICES: usize = super::clearance::MAX_VERTICES;

/// Per vertex, the candidate pairs as a CSR index `(offsets, entries)`; each entry is
/// `[triangle, gap.to_bits()]`, `gap` the closest the pair may come (skin units).
pub fn candidates(skin: &Skin, thickness: f32) -> (Vec<u32>, Vec<[u32; 2]>) {
    let near = NearSkin::new(skin);
    let reach = REACH_THICKNESSES * thickness;
    let memory = MEMORY_THICKNESSES * thickness;
    let lists: Vec<Vec<[u32; 2]>> = (0..skin.vertex_count())
        .into_par_iter()
        .map(|v| {
            let x = skin.positions[v];
            let mut found: Vec<(f32, u32, f32)> = near
                .other_skin(v, &[v as u32], reach)
                .filter_map(|(t, gap)| {
                    if gap >= memory {
                        return Some((gap, t, thickness));
                    }
                    // Near at rest: the side it is on is its side.
                    let [a, b, c] = skin.triangles[t as usize].map(|k| skin.positions[k as usize]);
                    let n = (b - a).cross(c - a).normalize_or_zero();
                    (n.dot(x - a) >= 0.0).then_some((gap, t, thickness.min(gap)))
                })
                .collect();
            found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            found.truncate(MAX_CANDIDATES);
            let mut list: Vec<[u32; 2]> = found
                .into_iter()
                .map(|(_, t, g)| [t, g.to_bits()])
                .collect();
            list.sort_unstable_by_key(|e| e[0]);
            list
        })
        .collect();
    super::csr(lists)
}

/// The rest skin's triangle grid and vertex normals, for finding the other skin near a vertex.
struct NearSkin<'a> {
    skin: &'a Skin,
    grid: TriangleGrid,
    /// Unit area-weighted vertex normals of the rest skin.
    normals: Vec<glam::Vec3>,
}

impl<'a> NearSkin<'a> {
    fn new(skin: &'a Skin) -> NearSkin<'a> {
        let p: Vec<DVec3> = skin.positions.iter().map(|v| v.as_dvec3()).collect();
        let mut normals = vec![glam::Vec3::ZERO; skin.vertex_count()];
        for t in &skin.triangles {
            let [a, b, c] = t.map(|k| skin.positions[k as usize]);
            let n = (b - a).cross(c - a);
            for &k in t {
                normals[k as usize] += n;
            }
        }
        NearSkin {
            skin,
            grid: TriangleGrid::new(&p, &skin.triangles),
            normals: normals.iter().map(|n| n.normalize_or_zero()).collect(),
        }
    }

    /// The triangles within `reach` of vertex `v` at rest, with their distances, that are not
    /// its own skin: none of their corners in `own`, and not facing `v`'s way
    /// (`SAME_FACING_COS`).
    fn other_skin<'s>(
        &'s self,
        v: usize,
        own: &'s [u32],
        reach: f32,
    ) -> impl Iterator<Item = (u32, f32)> + 's {
        let skin = self.skin;
        let x = skin.positions[v];
        let r = DVec3::splat(f64::from(reach));
        let at = x.as_dvec3();
        self.grid
            .candidates(at - r, at + r)
            .into_iter()
            .filter_map(move |t| {
                let tri = skin.triangles[t as usize];
                if tri.iter().any(|k| own.contains(k)) {
                    return None;
                }
                let [a, b, c] = tri.map(|k| skin.positions[k as usize]);
                if self.normals[v].dot((b - a).cross(c - a).normalize_or_zero()) > SAME_FACING_COS {
                    return None;
                }
                let d = crate::math::point_triangle_distance(
                    x.to_array(),
                    a.to_array(),
                    b.to_array(),
                    c.to_array(),
                );
                (d < reach).then_some((t, d))
            })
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
            near.other_skin(v, &own, reach)
                .map(|(_, d)| d)
                .fold(f32::INFINITY, f32::min)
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
