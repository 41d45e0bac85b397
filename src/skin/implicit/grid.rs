//! The sampling grid of `polygonize`: cubes of side `cell` from the box's low corner, sampled
//! and polygonized one slab at a time.
//!
//! Every tetrahedron edge joins two grid points, the lower one dominated coordinate-wise by the
//! upper, so an edge is named by its lower grid point and a 3-bit direction (one of seven). A
//! mesh vertex is made once per crossed edge and found again by that name: the mesh comes out
//! welded. The vertex is placed by a few steps of the Illinois method on `f` along the edge (not
//! just linear interpolation), so it lies on the surface to float precision.
//!
//! Work runs in parallel over z-slabs of `BLOCK` cubes, each in blocks of `BLOCK^3` cubes whose
//! grid values are sampled one block at a time (memory stays small for any grid). When `f` is
//! Lipschitz with a known constant (signed distances are 1-Lipschitz), blocks the surface cannot
//! reach are skipped after one sample at their center, so the cost follows the surface area
//! rather than the box volume.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::Vec3;

use super::tetrahedra::{case_table, Case, Edge, TETS};
use crate::error::{Error, Result};

/// Cubes per block edge (and per slab in z).
pub(super) const BLOCK: usize = 8;

/// Edge roots are kept at least this fraction of the edge away from its ends, so that two edges
/// meeting at a grid point that happens to lie on the surface never give the same vertex.
const END_MARGIN: f32 = 1e-3;

/// Largest number of cubes along one axis.
const MAX_CELLS_PER_AXIS: usize = 1 << 16;

/// The sampling grid: `cells[i]` cubes of side `cell` from `lo`.
pub(super) struct Grid {
    lo: Vec3,
    cell: f32,
    pub(super) cells: [usize; 3],
}

/// One slab's output: vertices named by edge key, triangles over slab-local indices.
pub(super) struct Slab {
    pub(super) keys: Vec<u64>,
    pub(super) positions: Vec<Vec3>,
    pub(super) off_surface: Vec<bool>,
    pub(super) triangles: Vec<[u32; 3]>,
}

impl Grid {
    pub(super) fn new(lo: Vec3, hi: Vec3, cell: f32) -> Result<Grid> {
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
    pub(super) fn key_plane(&self, key: u64) -> (usize, bool) {
        let per_plane = (self.cells[0] as u64 + 1) * (self.cells[1] as u64 + 1);
        (((key >> 3) / per_plane) as usize, key & 4 != 0)
    }

    /// Polygonizes slab `s`: the cubes with z in `[s BLOCK, (s+1) BLOCK)`, block by block.
    pub(super) fn slab(
        &self,
        f: &(impl Fn(Vec3) -> f32 + Sync),
        s: usize,
        lipschitz: Option<f32>,
    ) -> Slab {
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

/// A fast hash for edge keys (already well spread in their low bits after one multiply).
#[derive(Default)]
pub(super) struct KeyHasher(u64);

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

pub(super) type KeyMap = HashMap<u64, u32, BuildHasherDefault<KeyHasher>>;
