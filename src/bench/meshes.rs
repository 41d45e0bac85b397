//! The skins the benchmarks run on, and where each came from.
//!
//! Two sources, as SPEC §9 asks: a real skin (the horse of `data/horse/`) made finer by
//! repeated midpoint subdivision, and the built-in creature polygonized at a higher
//! resolution. Midpoint subdivision splits every triangle into four through its edge
//! midpoints, so each level multiplies the vertex count by about four while keeping the
//! valence (about 6) and the surface of the original; new vertices are numbered in the order
//! the triangles first reach their edges, which is deterministic but scatters a vertex's
//! neighbours across the index range at every level — the "as loaded" order a real
//! high-resolution asset may well have.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::error::{Error, Result};

/// Where the horse is looked for, in order: `$SINEW_HORSE`, `data/horse/horse.obj`, the
/// shared data folder beside the working directory, and the assets directory
/// (`crate::assets`: `$SINEW_ASSETS`, default the shared data folder beside the project).
pub fn horse_path() -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = std::env::var_os("SINEW_HORSE") {
        candidates.push(PathBuf::from(p));
    }
    candidates.push(PathBuf::from("data/horse/horse.obj"));
    candidates.push(PathBuf::from("../shared/data/horse/horse.obj"));
    candidates.push(crate::assets::path("horse/horse.obj"));
    candidates.into_iter().find(|p| p.is_file())
}

/// The horse's triangles, welded by exact position (so that its UV seams do not split the
/// subdivided surface), as positions and triangles.
pub fn load_horse(path: &Path) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let mesh = crate::io::obj::load_obj(path)?;
    let skin = crate::skin::Skin::new(&mesh.positions, &mesh.triangles);
    if skin.triangles.is_empty() {
        return Err(Error::input(
            path.display().to_string(),
            "no triangles to subdivide",
        ));
    }
    Ok((skin.positions, skin.triangles))
}

/// The horse subdivided to about `target` vertices (see [`levels_for`]), welded, with the
/// number of levels; `None` when the horse file is not there.
pub fn horse_skin(target: usize) -> Result<Option<(crate::skin::Skin, u32)>> {
    let Some(path) = horse_path() else {
        return Ok(None);
    };
    let (mut p, mut t) = load_horse(&path)?;
    let levels = levels_for(p.len(), target);
    for _ in 0..levels {
        (p, t) = subdivide_midpoint(&p, &t);
    }
    Ok(Some((crate::skin::Skin::new(&p, &t), levels)))
}

/// One level of midpoint subdivision: every triangle becomes four, every edge gets one new
/// vertex at its midpoint (shared by the two triangles of the edge). Orientation is kept.
pub fn subdivide_midpoint(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut out = positions.to_vec();
    out.reserve(triangles.len() * 3 / 2);
    let mut midpoint: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3 / 2);
    let mut tris = Vec::with_capacity(triangles.len() * 4);
    for t in triangles {
        let mut m = [0u32; 3];
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            m[e] = *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                out.push(0.5 * (positions[a as usize] + positions[b as usize]));
                (out.len() - 1) as u32
            });
        }
        // Corners a, b, c with midpoints m0 (ab), m1 (bc), m2 (ca).
        tris.push([t[0], m[0], m[2]]);
        tris.push([m[0], t[1], m[1]]);
        tris.push([m[2], m[1], t[2]]);
        tris.push([m[0], m[1], m[2]]);
    }
    (out, tris)
}

/// The fewest subdivision levels that bring `base` vertices to at least `target`.
pub fn levels_for(base: usize, target: usize) -> u32 {
    let mut n = base.max(1);
    let mut levels = 0;
    // Each level multiplies the count by about four; stop at the first level that reaches the
    // target, or below it when the next would overshoot by more than the last undershoots.
    while n < target {
        let next = 4 * n;
        if next > target && next - target > target - n {
            break;
        }
        n = next;
        levels += 1;
    }
    levels
}

/// A smooth displacement of the rest skin to relax toward: three sine waves across the
/// extent, amplitude 2 % of it, so that springs stretch in some places and compress in
/// others and every iteration does real work. `w` = 1 (full anchor stiffness).
pub fn displaced_anchors(positions: &[Vec3]) -> Vec<[f32; 4]> {
    let (lo, hi) = crate::skin::bounding_box(positions).unwrap_or((Vec3::ZERO, Vec3::ONE));
    let extent = (hi - lo).length().max(f32::MIN_POSITIVE);
    let k = std::f32::consts::TAU * 3.0 / extent;
    let amp = 0.02 * extent;
    positions
        .iter()
        .map(|p| {
            let d = Vec3::new(
                (k * p.y).sin(),
                (k * p.z + 1.0).sin(),
                (k * p.x + 2.0).sin(),
            );
            let q = *p + amp * d;
            [q.x, q.y, q.z, 1.0]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron: V=4, E=6, F=4. One level gives V+E = 10 vertices, 16 triangles, every
    /// new vertex the midpoint of its edge, and a closed surface (Euler characteristic 2).
    #[test]
    fn midpoint_subdivision_counts_and_positions() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let t = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let (p1, t1) = subdivide_midpoint(&p, &t);
        assert_eq!((p1.len(), t1.len()), (10, 16));
        let skin = crate::skin::Skin::new(&p1, &t1);
        assert_eq!(
            skin.warnings.boundary_edges + skin.warnings.non_manifold_edges,
            0
        );
        let edges = skin.neighbours.len() / 2;
        assert_eq!(p1.len() as i64 - edges as i64 + t1.len() as i64, 2);
        // The first new vertex is the midpoint of triangle 0's first edge (0, 2).
        assert_eq!(p1[4], Vec3::new(0.0, 0.5, 0.0));
        // Area is preserved exactly for a planar split.
        let area = |p: &[Vec3], t: &[[u32; 3]]| -> f32 {
            t.iter()
                .map(|t| {
                    0.5 * (p[t[1] as usize] - p[t[0] as usize])
                        .cross(p[t[2] as usize] - p[t[0] as usize])
                        .length()
                })
                .sum()
        };
        assert!((area(&p, &t) - area(&p1, &t1)).abs() < 1e-5);
    }

    #[test]
    fn levels_reach_the_nearest_power_of_four() {
        assert_eq!(levels_for(1093, 64_000), 3); // 69,952
        assert_eq!(levels_for(1093, 256_000), 4); // 279,808
        assert_eq!(levels_for(1093, 1_000_000), 5); // ~1.12M
        assert_eq!(levels_for(1093, 1000), 0);
    }
}
