//! The skin as the renderer takes it: a [`SkinMesh`] is its triangles plus vertices that live
//! either in the GPU engine's output buffers (bound as vertex buffers and drawn in place) or on
//! the host (uploaded for each picture); `SkinMesh::vertex_count` checks they can be indexed.

use crate::error::{Error, Result};

/// Where a skin's vertices are.
#[derive(Clone, Copy, Debug)]
pub enum SkinVertices<'a> {
    /// On the renderer's device, `vec4<f32>` per vertex, with `VERTEX` usage (the engine's
    /// `positions_buffer()` and `normals_buffer()`). Drawn in place.
    Gpu {
        /// One `vec4<f32>` position per vertex, skin units (w = 1 in the engine's buffers).
        positions: &'a wgpu::Buffer,
        /// One `vec4<f32>` normal per vertex, xyz used (need not be unit length).
        normals: &'a wgpu::Buffer,
    },
    /// On the host, `[x, y, z, w]` per vertex (w ignored). Uploaded for each picture.
    Cpu {
        /// One position per vertex, skin units; as many as `normals`, or the draw is refused.
        positions: &'a [[f32; 4]],
        /// One normal per vertex; xyz used, zero falls back to the facet's normal in the shader.
        normals: &'a [[f32; 4]],
    },
}

/// A skin to draw: its vertices and its triangles (welded vertex order, `model.skin.triangles`),
/// wound counter-clockwise seen from outside.
#[derive(Clone, Copy, Debug)]
pub struct SkinMesh<'a> {
    /// Where the positions and normals are read from: device buffers or host slices.
    pub vertices: SkinVertices<'a>,
    /// Vertex indices, three per triangle; each must be below the vertex count (checked).
    pub triangles: &'a [[u32; 3]],
    /// Colour each vertex by its position's w, a value in [0, 1]
    /// ([`heat_color`](super::heat_color): blue, yellow, red), instead of the palette's skin
    /// colour. Meant for host positions ([`SkinMesh::heat`]); the engine's buffers hold w = 1.
    pub heat: bool,
}

impl<'a> SkinMesh<'a> {
    /// Device buffers of the renderer's device, with `VERTEX` usage, drawn in place (no copy).
    pub fn gpu(
        positions: &'a wgpu::Buffer,
        normals: &'a wgpu::Buffer,
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            vertices: SkinVertices::Gpu { positions, normals },
            triangles,
            heat: false,
        }
    }

    /// The GPU engine's output of its last frame, drawn in place.
    pub fn engine(engine: &'a crate::gpu::Engine, triangles: &'a [[u32; 3]]) -> SkinMesh<'a> {
        SkinMesh::gpu(
            engine.positions_buffer(),
            engine.normals_buffer(),
            triangles,
        )
    }

    /// Host positions and normals, in the palette's skin colour; uploaded for each picture.
    pub fn cpu(
        positions: &'a [[f32; 4]],
        normals: &'a [[f32; 4]],
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            vertices: SkinVertices::Cpu { positions, normals },
            triangles,
            heat: false,
        }
    }

    /// Host positions drawn in heat colours: each position's w in [0, 1] picks its colour
    /// ([`heat_color`](super::heat_color)), e.g. the size of a correction divided by the largest.
    pub fn heat(
        positions: &'a [[f32; 4]],
        normals: &'a [[f32; 4]],
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            heat: true,
            ..SkinMesh::cpu(positions, normals, triangles)
        }
    }

    /// Vertices available to index: the shorter of the two streams.
    pub(super) fn vertex_count(&self) -> Result<u64> {
        match self.vertices {
            SkinVertices::Cpu { positions, normals } => {
                if positions.len() != normals.len() {
                    return Err(Error::input(
                        "render: skin",
                        format!(
                            "{} positions but {} normals",
                            positions.len(),
                            normals.len()
                        ),
                    ));
                }
                Ok(positions.len() as u64)
            }
            SkinVertices::Gpu { positions, normals } => {
                for (name, b) in [("positions", positions), ("normals", normals)] {
                    if !b.usage().contains(wgpu::BufferUsages::VERTEX) {
                        return Err(Error::input(
                            format!("render: skin {name} buffer"),
                            "lacks VERTEX usage; create it with BufferUsages::VERTEX",
                        ));
                    }
                }
                Ok(positions.size().min(normals.size()) / 16)
            }
        }
    }
}
