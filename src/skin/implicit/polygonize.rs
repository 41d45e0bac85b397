//! Polygonizing `f(p) = 0` (negative inside) over a box: the entry points, and the merge of the
//! slabs `grid` polygonizes in parallel.
//!
//! Slabs are merged in order, each vertex on the plane between two slabs kept once (the lower
//! slab's), so the output is the same for any number of threads. The vertices the edge search
//! could not put on the surface are then projected onto it (`surface`), and a cell for a wanted
//! vertex count is found from the count's growth as area / cell².

use glam::Vec3;
use rayon::prelude::*;

use super::grid::{Grid, KeyMap, Slab, BLOCK};
use super::surface::project_onto_surface;
use crate::error::{Error, Result};

/// How `polygonize_with` works.
#[derive(Clone, Debug, PartialEq)]
pub struct PolygonizeOptions {
    /// A bound `L` with `|f(p) - f(q)| <= L |p - q|`, if one is known. Blocks whose center value
    /// is larger than `L` times their half diagonal are skipped. A wrong bound leaves holes.
    pub lipschitz: Option<f32>,
    /// Newton steps `x -= f(x) ∇f / |∇f|²` for the vertices the edge search could not place on
    /// the surface (roots that had to be held off an edge's end). A step that would fold or
    /// flatten a triangle is undone.
    pub projection_passes: u32,
}

impl Default for PolygonizeOptions {
    fn default() -> Self {
        PolygonizeOptions {
            lipschitz: None,
            projection_passes: 2,
        }
    }
}

/// Polygonizes `f = 0` over the box `[lo, hi]` with cubes of side `cell` (default options).
/// See [`polygonize_with`].
pub fn polygonize(
    f: impl Fn(Vec3) -> f32 + Sync,
    lo: Vec3,
    hi: Vec3,
    cell: f32,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    polygonize_with(f, lo, hi, cell, &PolygonizeOptions::default())
}

/// Polygonizes `f = 0` (`f < 0` inside) over the box `[lo, hi]` with cubes of side `cell`.
///
/// Returns welded vertices and outward-wound triangles. The mesh is closed when `f > 0` on the
/// box boundary; a surface that leaves the box is cut open there. The output depends only on
/// the arguments, never on the number of threads.
pub fn polygonize_with(
    f: impl Fn(Vec3) -> f32 + Sync,
    lo: Vec3,
    hi: Vec3,
    cell: f32,
    opts: &PolygonizeOptions,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let grid = Grid::new(lo, hi, cell)?;
    if let Some(l) = opts.lipschitz {
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::input(
                "polygonize: lipschitz",
                format!("must be finite and positive, got {l}"),
            ));
        }
    }

    let slabs = grid.cells[2].div_ceil(BLOCK);
    let parts: Vec<Slab> = (0..slabs)
        .into_par_iter()
        .map(|s| grid.slab(&f, s, opts.lipschitz))
        .collect();

    // Merge in slab order. Only vertices on the plane between two slabs are made twice; the
    // lower slab's copy wins.
    let total_vertices: usize = parts.iter().map(|p| p.keys.len()).sum();
    let total_triangles: usize = parts.iter().map(|p| p.triangles.len()).sum();
    if total_vertices > u32::MAX as usize {
        return Err(Error::input(
            "polygonize: cell",
            format!("{cell} makes over {total_vertices} vertices, more than 32-bit indices hold; use a larger cell"),
        ));
    }
    let mut vertices = Vec::with_capacity(total_vertices);
    let mut needs_projection = Vec::with_capacity(total_vertices);
    let mut triangles = Vec::with_capacity(total_triangles);
    let mut below: KeyMap = KeyMap::default();
    for (s, part) in parts.into_iter().enumerate() {
        let z_bottom = s * BLOCK;
        let z_top = ((s + 1) * BLOCK).min(grid.cells[2]);
        let mut above: KeyMap = KeyMap::default();
        let mut remap = Vec::with_capacity(part.keys.len());
        for (i, &key) in part.keys.iter().enumerate() {
            let (z, dz) = grid.key_plane(key);
            let made_below = if s > 0 && z == z_bottom && !dz {
                below.get(&key)
            } else {
                None
            };
            let global = match made_below {
                Some(&g) => g,
                None => {
                    vertices.push(part.positions[i]);
                    needs_projection.push(part.off_surface[i]);
                    (vertices.len() - 1) as u32
                }
            };
            if z == z_top && !dz {
                above.insert(key, global);
            }
            remap.push(global);
        }
        triangles.extend(part.triangles.iter().map(|t| t.map(|i| remap[i as usize])));
        below = above;
    }

    if opts.projection_passes > 0 && needs_projection.iter().any(|&b| b) {
        project_onto_surface(
            &f,
            cell,
            opts.projection_passes,
            &mut vertices,
            &needs_projection,
            &triangles,
        );
    }

    // Roots are held off the edge ends and bad projections undone, so no triangle should be
    // flat; one that still is would be dropped by `Skin::new` anyway (leaving a hole there).
    triangles.retain(|t| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        (b - a).cross(c - a).length_squared() > 0.0
    });
    Ok((vertices, triangles))
}

/// Vertices per unit of area times cell², measured on spheres: a surface of area `A`
/// polygonized with cubes of side `h` has about `VERTICES_PER_AREA_CELL2 * A / h²` vertices.
pub const VERTICES_PER_AREA_CELL2: f32 = 4.5;

/// The size of the first run of `polygonize_to_count` for larger targets.
pub const PILOT_VERTICES: usize = 20_000;

/// Polygonizes `f = 0` over `[lo, hi]` with the cell chosen so that the mesh has about
/// `target_vertices` vertices (within ~15%, when the shape is resolved at that count).
///
/// The count of a polygonized surface grows as area / cell², so a run at one cell predicts the
/// cell for the target. A large target starts with a pilot of about `PILOT_VERTICES`, so that
/// the full-size run is normally made once; each later step asks for at most 64 times more
/// vertices than the last, so that a pilot that misses thin parts does not send the next run far
/// past the target; at most five runs in all. `first_cell` is a guess of the cell for the target
/// (a caller that knows the area `A` can give `sqrt(VERTICES_PER_AREA_CELL2 * A / target)`);
/// without it the search starts at about 32 cubes along the box's mean side. Returns the mesh
/// and the cell used.
pub fn polygonize_to_count(
    f: impl Fn(Vec3) -> f32 + Sync,
    lo: Vec3,
    hi: Vec3,
    target_vertices: usize,
    first_cell: Option<f32>,
    opts: &PolygonizeOptions,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>, f32)> {
    if target_vertices == 0 {
        return Err(Error::input(
            "polygonize: target_vertices",
            "must be at least 1",
        ));
    }
    let e = hi - lo;
    let target = target_vertices as f64;
    let mut cell = match first_cell.filter(|c| c.is_finite() && *c > 0.0) {
        // Start with a pilot of about PILOT_VERTICES: its count calibrates the cell.
        Some(c) => c * (target / PILOT_VERTICES as f64).max(1.0).sqrt() as f32,
        None => (e.x * e.y * e.z).abs().cbrt() / 32.0,
    };
    let mut passes = 0;
    loop {
        let (vertices, triangles) = polygonize_with(&f, lo, hi, cell, opts)?;
        passes += 1;
        let ratio = vertices.len() as f64 / target;
        if (0.85..=1.15).contains(&ratio) || passes == 5 {
            return Ok((vertices, triangles, cell));
        }
        let scale = if vertices.is_empty() {
            0.25
        } else {
            ratio.sqrt().clamp(1.0 / 8.0, 8.0)
        };
        cell *= scale as f32;
    }
}
