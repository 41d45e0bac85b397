//! Skins from implicit surfaces: polygonizing `f(p) = 0` (negative inside) by marching
//! tetrahedra, and the signed-distance pieces the generated creatures are built from.
//!
//! A shape is a function `f` that is negative inside, such as the smooth union of signed
//! distances ([`sphere`], [`round_cone`], [`smooth_min`], …). Its skin is the surface `f = 0`,
//! made a triangle mesh in steps, each in its own file:
//!
//! - `polygonize`: the entry points ([`polygonize`], [`polygonize_with`],
//!   [`polygonize_to_count`]) and the in-order merge of the slabs, so the output does not
//!   depend on the thread count;
//! - `grid`: the cubes of side `cell`, sampled block by block, one vertex per crossed edge
//!   placed on the surface by the Illinois method;
//! - `tetrahedra`: the six tetrahedra of a cube and the outward-wound surface piece of each
//!   sign pattern, which make the mesh closed and welded;
//! - `surface`: Newton projection onto `f = 0` and tangential smoothing
//!   ([`smooth_onto_surface`]), never folding a triangle;
//! - `components`: keeping the main surface ([`largest_component`]);
//! - `distance`: the signed distances and their smooth union.

mod components;
mod distance;
mod grid;
mod polygonize;
mod surface;
mod tetrahedra;

pub use components::largest_component;
pub use distance::{capsule, ellipsoid, round_cone, smooth_min, sphere, torus};
pub use polygonize::{
    polygonize, polygonize_to_count, polygonize_with, PolygonizeOptions, PILOT_VERTICES,
    VERTICES_PER_AREA_CELL2,
};
pub use surface::smooth_onto_surface;
