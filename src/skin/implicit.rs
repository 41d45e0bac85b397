//! Skins from implicit surfaces: polygonizing `f(p) = 0` (negative inside) by marching
//! tetrahedra, and the signed-distance pieces the generated creatures are built from.
//!
//! The box is cut into cubes of side `cell`, and every cube into six tetrahedra around its main
//! diagonal (the Kuhn triangulation: the tetrahedron of the axis order `(a, b, c)` has the
//! corners `0, e_a, e_a+e_b, e_a+e_b+e_c`). Every cube is cut the same way, so neighbouring cubes
//! split their shared face along the same diagonal and the tetrahedra fit together. Within one
//! tetrahedron the surface crosses three or four of its edges and is one triangle or a quad
//! (two triangles). Because the surface is then the zero set of a function that is linear on
//! each tetrahedron, it is a closed 2-manifold wherever `f > 0` on the box boundary.
//!
//! Every tetrahedron edge joins two grid points, the lower one dominated coordinate-wise by the
//! upper, so an edge is named by its lower grid point and a 3-bit direction (one of seven). A
//! mesh vertex is made once per crossed edge and found again by that name: the mesh comes out
//! welded. The vertex is placed by a few steps of the Illinois method on `f` along the edge (not
//! just linear interpolation), so it lies on the surface to float precision. Triangle winding
//! comes from a table built on the tetrahedron's own corners, so it is consistent everywhere and
//! faces outward (toward increasing `f`).
//!
//! Work runs in parallel over z-slabs of `BLOCK` cubes, each in blocks of `BLOCK^3` cubes whose
//! grid values are sampled one block at a time (memory stays small for any grid). Slabs are
//! merged in order, so the output is the same for any number of threads. When `f` is Lipschitz
//! with a known constant (signed distances are 1-Lipschitz), blocks the surface cannot reach are
//! skipped after one sample at their center, so the cost follows the surface area rather than
//! the box volume.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::OnceLock;

use glam::{Quat, Vec3};
use rayon::prelude::*;

use crate::error::{Error, Result};

/// Cubes per block edge (and per slab in z).
const BLOCK: usize = 8;

/// Edge roots are kept at least this fraction of the edge away from its ends, so that two edges
/// meeting at a grid point that happens to lie on the surface never give the same vertex.
const END_MARGIN: f32 = 1e-3;

/// Largest number of cubes along one axis.
const MAX_CELLS_PER_AXIS: usize = 1 << 16;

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

/// The connected component (through shared vertices) with the most triangles, ties to the one
/// seen first; vertices keep their relative order. Polygonizing a shape near the grid's
/// resolution can leave specks apart from the main surface; this keeps the main surface.
pub fn largest_component(vertices: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut parent: Vec<u32> = (0..vertices.len() as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    }
    for t in triangles {
        let r0 = find(&mut parent, t[0]);
        for &v in &t[1..] {
            let r = find(&mut parent, v);
            if r != r0 {
                // Union toward the smaller index, so the result does not depend on hashing.
                let (lo, hi) = (r.min(r0), r.max(r0));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut count = vec![0usize; vertices.len()];
    let mut first_seen = vec![usize::MAX; vertices.len()];
    for (ti, t) in triangles.iter().enumerate() {
        let r = find(&mut parent, t[0]) as usize;
        count[r] += 1;
        first_seen[r] = first_seen[r].min(ti);
    }
    let Some(best) = (0..vertices.len())
        .filter(|&r| count[r] > 0)
        .max_by_key(|&r| (count[r], std::cmp::Reverse(first_seen[r])))
    else {
        return (Vec::new(), Vec::new());
    };
    let mut remap = vec![u32::MAX; vertices.len()];
    let mut kept = Vec::new();
    for i in 0..vertices.len() {
        if find(&mut parent, i as u32) as usize == best {
            remap[i] = kept.len() as u32;
            kept.push(vertices[i]);
        }
    }
    let tris = triangles
        .iter()
        .filter(|t| remap[t[0] as usize] != u32::MAX)
        .map(|t| t.map(|i| remap[i as usize]))
        .collect();
    (kept, tris)
}

/// The sampling grid: `cells[i]` cubes of side `cell` from `lo`.
struct Grid {
    lo: Vec3,
    cell: f32,
    cells: [usize; 3],
}

/// One slab's output: vertices named by edge key, triangles over slab-local indices.
struct Slab {
    keys: Vec<u64>,
    positions: Vec<Vec3>,
    off_surface: Vec<bool>,
    triangles: Vec<[u32; 3]>,
}

impl Grid {
    fn new(lo: Vec3, hi: Vec3, cell: f32) -> Result<Grid> {
        if !(cell.is_finite() && cell > 0.0) {
            return Err(Error::input(
                "polygonize: cell",
                format!("must be finite and positive, got {cell}"),
            ));
        }
        if !(lo.is_finite() && hi.is_finite()) || lo.cmpge(hi).any() {
            return Err(Error::input(
                "polygonize: box",
                format!("needs finite lo < hi on every axis, got lo {lo}, hi {hi}"),
            ));
        }
        let mut cells = [0usize; 3];
        for a in 0..3 {
            let n = ((hi[a] - lo[a]) / cell).ceil();
            if n > MAX_CELLS_PER_AXIS as f32 {
                return Err(Error::input(
                    "polygonize: cell",
                    format!("{cell} makes {n} cubes along axis {a}; at most {MAX_CELLS_PER_AXIS} are allowed, use a larger cell"),
                ));
            }
            cells[a] = (n as usize).max(1);
        }
        Ok(Grid { lo, cell, cells })
    }

    /// The position of grid point `(x, y, z)`, computed the same way wherever it is needed so
    /// that blocks and slabs sharing a point see the same value of `f`.
    #[inline]
    fn point(&self, x: usize, y: usize, z: usize) -> Vec3 {
        Vec3::new(
            self.lo.x + x as f32 * self.cell,
            self.lo.y + y as f32 * self.cell,
            self.lo.z + z as f32 * self.cell,
        )
    }

    /// The name of the edge from grid point `(x, y, z)` in direction `dir` (bit 0 = +x, bit 1 = +y,
    /// bit 2 = +z).
    #[inline]
    fn key(&self, x: usize, y: usize, z: usize, dir: u8) -> u64 {
        let (px, py) = (self.cells[0] as u64 + 1, self.cells[1] as u64 + 1);
        (((z as u64 * py + y as u64) * px + x as u64) << 3) | dir as u64
    }

    /// The z of an edge's lower point, and whether the edge climbs in z.
    #[inline]
    fn key_plane(&self, key: u64) -> (usize, bool) {
        let per_plane = (self.cells[0] as u64 + 1) * (self.cells[1] as u64 + 1);
        (((key >> 3) / per_plane) as usize, key & 4 != 0)
    }

    /// Polygonizes slab `s`: the cubes with z in `[s BLOCK, (s+1) BLOCK)`, block by block.
    fn slab(&self, f: &(impl Fn(Vec3) -> f32 + Sync), s: usize, lipschitz: Option<f32>) -> Slab {
        let mut w = SlabWork {
            grid: self,
            f,
            lipschitz,
            table: case_table(),
            origin: [0, 0, s * BLOCK],
            values: vec![0.0; (BLOCK + 1).pow(3)],
            stamps: vec![0; (BLOCK + 1).pow(3)],
            stamp: 0,
            active: vec![false; BLOCK.pow(3)],
            index: KeyMap::default(),
            out: Slab {
                keys: Vec::new(),
                positions: Vec::new(),
                off_surface: Vec::new(),
                triangles: Vec::new(),
            },
        };
        let nz = BLOCK.min(self.cells[2] - s * BLOCK);
        for y0 in (0..self.cells[1]).step_by(BLOCK) {
            for x0 in (0..self.cells[0]).step_by(BLOCK) {
                w.origin[0] = x0;
                w.origin[1] = y0;
                // A new block: every cached grid value is stale.
                w.stamp += 1;
                let n = [
                    BLOCK.min(self.cells[0] - x0),
                    BLOCK.min(self.cells[1] - y0),
                    nz,
                ];
                w.active.fill(lipschitz.is_none());
                if lipschitz.is_some() {
                    w.mark([0, 0, 0], n);
                }
                // Cubes in raster order, whichever were skipped: the output is the same with or
                // without a bound.
                for z in 0..n[2] {
                    for y in 0..n[1] {
                        for x in 0..n[0] {
                            if w.active[(z * BLOCK + y) * BLOCK + x] {
                                w.cube([x, y, z]);
                            }
                        }
                    }
                }
            }
        }
        w.out
    }
}

/// The state of one slab's work: the block being polygonized, its grid values (sampled when
/// first needed), and the slab's vertices so far by edge key.
struct SlabWork<'a, F> {
    grid: &'a Grid,
    f: &'a F,
    lipschitz: Option<f32>,
    table: &'static [[Case; 16]; 6],
    /// The current block's first grid point.
    origin: [usize; 3],
    /// Grid values of the block's points, valid where `stamps` equals `stamp`.
    values: Vec<f32>,
    stamps: Vec<u32>,
    stamp: u32,
    /// The block's cubes that may hold a crossing, `(z BLOCK + y) BLOCK + x`.
    active: Vec<bool>,
    index: KeyMap,
    out: Slab,
}

impl<F: Fn(Vec3) -> f32 + Sync> SlabWork<'_, F> {
    /// Marks the cubes of the box of `n` cubes at block-local cube `at` that may hold a
    /// crossing. A box whose center value exceeds the Lipschitz bound times its half diagonal
    /// keeps one sign throughout and is left out; a box that may hold a crossing is split in
    /// eight down to boxes of two cubes, so only a thin shell around the surface is sampled.
    fn mark(&mut self, at: [usize; 3], n: [usize; 3]) {
        let Some(l) = self.lipschitz else { return };
        let g = self.grid;
        let half = Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32) * (0.5 * g.cell);
        let o = &self.origin;
        let c = g.point(o[0] + at[0], o[1] + at[1], o[2] + at[2]) + half;
        // 1% over the bound covers rounding in the center and the half diagonal.
        if (self.f)(c).abs() > l * half.length() * 1.01 {
            return;
        }
        if n.iter().any(|&k| k > 2) {
            let lo = n.map(|k| k.div_ceil(2));
            for oct in 0..8 {
                let pick = |a: usize| {
                    if oct >> a & 1 == 0 {
                        (at[a], lo[a])
                    } else {
                        (at[a] + lo[a], n[a] - lo[a])
                    }
                };
                let (px, py, pz) = (pick(0), pick(1), pick(2));
                if px.1 > 0 && py.1 > 0 && pz.1 > 0 {
                    self.mark([px.0, py.0, pz.0], [px.1, py.1, pz.1]);
                }
            }
            return;
        }
        for z in at[2]..at[2] + n[2] {
            for y in at[1]..at[1] + n[1] {
                for x in at[0]..at[0] + n[0] {
                    self.active[(z * BLOCK + y) * BLOCK + x] = true;
                }
            }
        }
    }

    /// The grid value at block-local point `p`, sampled on first use.
    #[inline]
    fn value(&mut self, p: [usize; 3]) -> f32 {
        let i = (p[2] * (BLOCK + 1) + p[1]) * (BLOCK + 1) + p[0];
        if self.stamps[i] != self.stamp {
            let o = &self.origin;
            self.values[i] = (self.f)(self.grid.point(o[0] + p[0], o[1] + p[1], o[2] + p[2]));
            self.stamps[i] = self.stamp;
        }
        self.values[i]
    }

    /// Block-local point of corner `c` (bit 0 = x, bit 1 = y, bit 2 = z) of cube `q`.
    #[inline]
    fn corner(q: [usize; 3], c: u8) -> [usize; 3] {
        [
            q[0] + (c & 1) as usize,
            q[1] + ((c >> 1) & 1) as usize,
            q[2] + ((c >> 2) & 1) as usize,
        ]
    }

    /// Emits the surface pieces of the six tetrahedra of block-local cube `q`.
    fn cube(&mut self, q: [usize; 3]) {
        let mut corner_values = [0.0f32; 8];
        let mut inside = 0u8;
        for c in 0..8u8 {
            corner_values[c as usize] = self.value(Self::corner(q, c));
            inside |= ((corner_values[c as usize] < 0.0) as u8) << c;
        }
        if inside == 0 || inside == 0xFF {
            return;
        }
        for (t, tet) in TETS.iter().enumerate() {
            let mask = tet.iter().enumerate().fold(0usize, |m, (i, &c)| {
                m | ((((inside >> c) & 1) as usize) << i)
            });
            match self.table[t][mask] {
                Case::Empty => {}
                Case::Tri(e) => {
                    let v = e.map(|e| self.vertex(q, e, &corner_values));
                    self.out.triangles.push(v);
                }
                Case::Quad(e) => {
                    let v = e.map(|e| self.vertex(q, e, &corner_values));
                    // Split along the shorter diagonal; the diagonal is inside this tetrahedron,
                    // so the choice is free.
                    let p = v.map(|i| self.out.positions[i as usize]);
                    if (p[2] - p[0]).length_squared() <= (p[3] - p[1]).length_squared() {
                        self.out.triangles.push([v[0], v[1], v[2]]);
                        self.out.triangles.push([v[0], v[2], v[3]]);
                    } else {
                        self.out.triangles.push([v[0], v[1], v[3]]);
                        self.out.triangles.push([v[1], v[2], v[3]]);
                    }
                }
            }
        }
    }

    /// The slab-local vertex on edge `e` of cube `q`, made on first use.
    fn vertex(&mut self, q: [usize; 3], e: Edge, corner_values: &[f32; 8]) -> u32 {
        let o = self.origin;
        let g = self.grid;
        let (a, b) = (Self::corner(q, e.0), Self::corner(q, e.1));
        let key = g.key(o[0] + a[0], o[1] + a[1], o[2] + a[2], e.0 ^ e.1);
        let out = &mut self.out;
        let f = self.f;
        *self.index.entry(key).or_insert_with(|| {
            let point = |p: [usize; 3]| g.point(o[0] + p[0], o[1] + p[1], o[2] + p[2]);
            let (fa, fb) = (corner_values[e.0 as usize], corner_values[e.1 as usize]);
            let (pin, fin, pout, fout) = if fa < 0.0 {
                (point(a), fa, point(b), fb)
            } else {
                (point(b), fb, point(a), fa)
            };
            let (p, on_surface) = edge_root(f, pin, fin, pout, fout);
            out.keys.push(key);
            out.positions.push(p);
            out.off_surface.push(!on_surface);
            (out.keys.len() - 1) as u32
        })
    }
}

/// The root of `f` on the segment from `pin` (`f < 0`) to `pout` (`f >= 0`) by the Illinois
/// method (regula falsi that halves the stale end's value so both ends converge), held at least
/// `END_MARGIN` away from both ends. Returns the point and whether it is on the surface (false
/// when the margin moved it or the search did not converge).
///
/// It stops when `|f|` is below a millionth of its change along the edge, or below what f32
/// can resolve at this position (a few ulps of the coordinates, in units of `f`): then the point
/// is within about a millionth of the edge, or an ulp, of the root.
fn edge_root(f: &impl Fn(Vec3) -> f32, pin: Vec3, fin: f32, pout: Vec3, fout: f32) -> (Vec3, bool) {
    let d = pout - pin;
    let ulps = 4.0 * f32::EPSILON * pin.abs().max_element() / d.length();
    let tolerance = (fout - fin) * (1e-6 + ulps);
    let (mut a, mut fa, mut b, mut fb) = (0.0f32, fin, 1.0f32, fout);
    let mut side = 0i8;
    // Outside [0, 1], so the first step never looks like a step of zero.
    let mut s = -1.0f32;
    let mut converged = false;
    for _ in 0..16 {
        let prev = s;
        s = if fb - fa > 0.0 {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        if !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        let fs = f(pin + d * s);
        if fs.abs() <= tolerance || (s - prev).abs() < 1e-7 || b - a < 1e-6 {
            converged = true;
            break;
        }
        if fs < 0.0 {
            a = s;
            fa = fs;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = s;
            fb = fs;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    let held = s.clamp(END_MARGIN, 1.0 - END_MARGIN);
    (pin + d * held, converged && held == s)
}

/// Newton steps onto `f = 0` for the flagged vertices, undoing any step that folds or flattens
/// one of the triangles around it.
fn project_onto_surface(
    f: &(impl Fn(Vec3) -> f32 + Sync),
    cell: f32,
    passes: u32,
    vertices: &mut [Vec3],
    flagged: &[bool],
    triangles: &[[u32; 3]],
) {
    let h = 0.05 * cell;
    let before = vertices.to_vec();
    vertices
        .par_iter_mut()
        .zip(flagged.par_iter())
        .for_each(|(x, &flag)| {
            if !flag {
                return;
            }
            let mut p = *x;
            for _ in 0..passes {
                let v = f(p);
                let g = Vec3::new(
                    f(p + Vec3::X * h) - f(p - Vec3::X * h),
                    f(p + Vec3::Y * h) - f(p - Vec3::Y * h),
                    f(p + Vec3::Z * h) - f(p - Vec3::Z * h),
                ) / (2.0 * h);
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
            *x = p;
        });
    // Undo moves that fold or flatten a triangle, until none does; with every vertex back where
    // the edge search put it no triangle is folded, so this ends.
    undo_folds(vertices, &before, triangles);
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

/// A tetrahedron edge as two cube corners (bit 0 = x, bit 1 = y, bit 2 = z), lower corner first.
type Edge = (u8, u8);

#[derive(Clone, Copy, Debug)]
enum Case {
    Empty,
    /// One triangle, outward winding.
    Tri([Edge; 3]),
    /// A quad in outward cyclic order.
    Quad([Edge; 4]),
}

/// The six Kuhn tetrahedra of the unit cube, one per axis order: `0, e_a, e_a+e_b, 7`.
const TETS: [[u8; 4]; 6] = [
    [0, 1, 3, 7], // x, y, z
    [0, 1, 5, 7], // x, z, y
    [0, 2, 3, 7], // y, x, z
    [0, 2, 6, 7], // y, z, x
    [0, 4, 5, 7], // z, x, y
    [0, 4, 6, 7], // z, y, x
];

/// For every tetrahedron and every inside-mask of its four corners, the surface piece.
///
/// The winding is fixed on a template: the piece through the *midpoints* of the crossed edges,
/// which is the zero set of the function that is -1 on inside corners, +1 on outside ones and
/// linear in between. That surface is consistently oriented by its gradient, so the winding
/// that faces it from inside to outside is consistent across all tetrahedra, whatever the real
/// roots on the edges.
fn case_table() -> &'static [[Case; 16]; 6] {
    static TABLE: OnceLock<[[Case; 16]; 6]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let pos = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32);
        let edge = |a: u8, b: u8| if a < b { (a, b) } else { (b, a) };
        let mid = |e: Edge| (pos(e.0) + pos(e.1)) * 0.5;
        let mut table = [[Case::Empty; 16]; 6];
        for (t, tet) in TETS.iter().enumerate() {
            for (mask, case) in table[t].iter_mut().enumerate() {
                let ins: Vec<u8> = (0..4)
                    .filter(|i| mask >> i & 1 == 1)
                    .map(|i| tet[i])
                    .collect();
                let outs: Vec<u8> = (0..4)
                    .filter(|i| mask >> i & 1 == 0)
                    .map(|i| tet[i])
                    .collect();
                if ins.is_empty() || outs.is_empty() {
                    continue;
                }
                let centroid = |v: &[u8]| v.iter().map(|&c| pos(c)).sum::<Vec3>() / v.len() as f32;
                let outward = centroid(&outs) - centroid(&ins);
                *case = if ins.len() == 2 {
                    let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
                    // Consecutive edges share a corner, so this is the quad's boundary.
                    let mut q = [edge(a, c), edge(a, d), edge(b, d), edge(b, c)];
                    let n = (mid(q[2]) - mid(q[0])).cross(mid(q[3]) - mid(q[1]));
                    if n.dot(outward) < 0.0 {
                        q.reverse();
                    }
                    Case::Quad(q)
                } else {
                    let (apex, base) = if ins.len() == 1 {
                        (ins[0], &outs)
                    } else {
                        (outs[0], &ins)
                    };
                    let mut e = [
                        edge(apex, base[0]),
                        edge(apex, base[1]),
                        edge(apex, base[2]),
                    ];
                    let n = (mid(e[1]) - mid(e[0])).cross(mid(e[2]) - mid(e[0]));
                    if n.dot(outward) < 0.0 {
                        e.swap(1, 2);
                    }
                    Case::Tri(e)
                };
            }
        }
        table
    })
}

/// A fast hash for edge keys (already well spread in their low bits after one multiply).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x51_7C_C1_B7_27_22_0A_95);
        }
    }
    fn write_u64(&mut self, k: u64) {
        let x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = x ^ (x >> 29);
    }
}

type KeyMap = HashMap<u64, u32, BuildHasherDefault<KeyHasher>>;

// ---------------------------------------------------------------------------------------------
// Signed distances and their smooth union.

/// Polynomial smooth minimum (smooth union of two signed distances): equal to `min(a, b)` when
/// they differ by more than `k`, and rounds the crease within `k` of it, never above `min(a, b)`.
/// The result is as Lipschitz as its arguments (its weights on `a` and `b` sum to one).
#[inline]
pub fn smooth_min(a: f32, b: f32, k: f32) -> f32 {
    if k.is_nan() || k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// Signed distance to a sphere.
#[inline]
pub fn sphere(p: Vec3, center: Vec3, radius: f32) -> f32 {
    (p - center).length() - radius
}

/// Signed distance to a capsule: the points within `radius` of the segment `a`–`b`.
#[inline]
pub fn capsule(p: Vec3, a: Vec3, b: Vec3, radius: f32) -> f32 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length() - radius
}

/// Exact signed distance to a tapered capsule ("round cone"): the convex hull of the sphere of
/// radius `ra` at `a` and of radius `rb` at `b`. When one sphere holds the other it is the
/// larger sphere.
pub fn round_cone(p: Vec3, a: Vec3, b: Vec3, ra: f32, rb: f32) -> f32 {
    let ba = b - a;
    let l2 = ba.length_squared();
    let rr = ra - rb;
    let a2 = l2 - rr * rr;
    if a2.is_nan() || a2 <= 0.0 {
        return if ra >= rb {
            sphere(p, a, ra)
        } else {
            sphere(p, b, rb)
        };
    }
    // After Inigo Quilez: distances to the cone's side and to the two caps, one square root.
    let il2 = 1.0 / l2;
    let pa = p - a;
    let y = pa.dot(ba);
    let z = y - l2;
    let x2 = (pa * l2 - ba * y).length_squared();
    let y2 = y * y * l2;
    let z2 = z * z * l2;
    let k = rr.signum() * rr * rr * x2;
    if z.signum() * a2 * z2 > k {
        return (x2 + z2).sqrt() * il2 - rb;
    }
    if y.signum() * a2 * y2 < k {
        return (x2 + y2).sqrt() * il2 - ra;
    }
    ((x2 * a2 * il2).sqrt() + y * rr) * il2 - ra
}

/// Approximate signed distance to an ellipsoid (`center`, `rotation`, semi-axes `radii`): exact
/// on the surface and of the right sign everywhere; off the surface it errs by a factor up to
/// about the ratio of the largest to the smallest radius (after Inigo Quilez).
pub fn ellipsoid(p: Vec3, center: Vec3, rotation: Quat, radii: Vec3) -> f32 {
    let q = rotation.inverse() * (p - center);
    let k0 = (q / radii).length();
    let k1 = (q / (radii * radii)).length();
    if k1 > 0.0 {
        k0 * (k0 - 1.0) / k1
    } else {
        -radii.min_element()
    }
}

/// Signed distance to a torus around the axis `axis` (unit) through `center`: `major` from the
/// center to the tube's middle, `minor` the tube's radius.
pub fn torus(p: Vec3, center: Vec3, axis: Vec3, major: f32, minor: f32) -> f32 {
    let q = p - center;
    let h = q.dot(axis);
    let radial = (q - axis * h).length() - major;
    (radial * radial + h * h).sqrt() - minor
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The six tetrahedra fill the cube (their volumes are 1/6 each and they do not overlap: the
    /// axis order of a point's coordinates names its one tetrahedron).
    #[test]
    fn kuhn_tetrahedra_tile_the_cube() {
        let pos = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32);
        let mut total = 0.0;
        for t in TETS {
            let [a, b, c, d] = t.map(pos);
            let v = (b - a).cross(c - a).dot(d - a).abs() / 6.0;
            assert!((v - 1.0 / 6.0).abs() < 1e-6);
            total += v;
            // Every edge is between coordinate-wise comparable corners.
            for i in 0..4 {
                for j in i + 1..4 {
                    assert_eq!(t[i] & t[j], t[i], "{t:?}");
                }
            }
        }
        assert!((total - 1.0).abs() < 1e-6);
    }

    #[test]
    fn smooth_min_is_min_far_apart_and_below_min_near() {
        assert_eq!(smooth_min(1.0, 3.0, 0.5), 1.0);
        assert_eq!(smooth_min(3.0, -1.0, 0.5), -1.0);
        // Equal arguments: min - k/4.
        assert!((smooth_min(2.0, 2.0, 0.4) - 1.9).abs() < 1e-6);
        assert_eq!(smooth_min(2.0, 2.0, 0.0), 2.0);
    }

    /// The round cone against brute force: the distance to the hull of the two spheres is the
    /// smallest, over points c(u) on the axis, of |p - c(u)| - r(u) (minimised densely).
    #[test]
    fn round_cone_matches_brute_force() {
        let (a, b, ra, rb) = (
            Vec3::new(0.1, -0.2, 0.3),
            Vec3::new(1.2, 0.5, -0.1),
            0.3f32,
            0.12f32,
        );
        let mut rng = crate::math::SplitMix64(7);
        for _ in 0..200 {
            let p = Vec3::new(
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 1.5),
                rng.range(-1.0, 1.0),
            );
            let brute = (0..=20000)
                .map(|i| {
                    let u = i as f32 / 20000.0;
                    (p - a.lerp(b, u)).length() - (ra + (rb - ra) * u)
                })
                .fold(f32::MAX, f32::min);
            let d = round_cone(p, a, b, ra, rb);
            // The minimum over spheres is the true distance outside; inside it is also the signed
            // distance to the hull boundary for a convex hull of spheres.
            assert!((d - brute).abs() < 2e-4, "p {p}: {d} vs {brute}");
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
    let h = 0.05 * cell;
    let gradient = |p: Vec3| {
        Vec3::new(
            f(p + Vec3::X * h) - f(p - Vec3::X * h),
            f(p + Vec3::Y * h) - f(p - Vec3::Y * h),
            f(p + Vec3::Z * h) - f(p - Vec3::Z * h),
        ) / (2.0 * h)
    };
    for _ in 0..passes {
        let before = vertices.to_vec();
        vertices.par_iter_mut().enumerate().for_each(|(i, x)| {
            let r = &ring[i];
            if r.is_empty() {
                return;
            }
            let c = r.iter().fold(Vec3::ZERO, |s, &j| s + before[j as usize]) / r.len() as f32;
            let g = gradient(*x);
            let g2 = g.length_squared();
            if !(g2.is_finite() && g2 > 0.0) {
                return;
            }
            let d = c - *x;
            let mut p = *x + (d - g * (d.dot(g) / g2)) * 0.5;
            for _ in 0..2 {
                let v = f(p);
                let g = gradient(p);
                let g2 = g.length_squared();
                if !(g2.is_finite() && g2 > 0.0 && v.is_finite()) {
                    break;
                }
                let step = g * (v / g2);
                if step.length().is_nan() || step.length() >= 0.5 * cell {
                    break;
                }
                p -= step;
            }
            if p.is_finite() {
                *x = p;
            }
        });
        // Undo the moves around folded or flattened triangles until none is.
        undo_folds(vertices, &before, triangles);
    }
}

#[cfg(test)]
mod smoothing_tests {
    use super::*;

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
