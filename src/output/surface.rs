//! The skin's vertices as an output file lays them out. The engine works on welded vertices
//! (one per position), but a textured surface has seams: one position with two texture
//! coordinates is two vertices of a glTF primitive. An [`OutputSurface`] lists the output
//! vertices, each naming the skin position it shows, with their texture coordinates and
//! colours, and the primitives (triangles over output vertices, with their materials).

use crate::import::appearance::Appearance;
use crate::import::GltfAsset;
use crate::io::obj::{ObjMesh, NO_INDEX};
use std::collections::HashMap;

/// One primitive: triangles (flattened) over output vertices, and its material.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputPart {
    /// Three indices per triangle into the output vertices (`position_of`), not welded ones.
    pub indices: Vec<u32>,
    /// Index into `OutputSurface::look`'s materials; `None`: glTF's default material (an OBJ
    /// skin, or a primitive without one).
    pub material: Option<usize>,
}

/// The output vertices of a skin (welded positions split at UV seams) and its primitives.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSurface {
    /// Per output vertex, the skin mesh position (an index into `ObjMesh::positions`, the
    /// order frames are written in) it shows.
    pub position_of: Vec<u32>,
    /// Per output vertex, its texture coordinate; `None` when the skin has none.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Per output vertex, its `COLOR_0` RGBA (glTF skins that have it); `None` otherwise.
    pub colors: Option<Vec<[f32; 4]>>,
    /// The primitives: one per glTF input primitive, one for an OBJ skin.
    pub parts: Vec<OutputPart>,
    /// The materials the parts use (empty for an OBJ skin).
    pub look: Appearance,
}

impl OutputSurface {
    /// A glTF skin as its file lays it out: the merged (unwelded) vertices of its primitives,
    /// their texture coordinates and colours, one part per primitive with its material. The
    /// asset's look moves into the surface (its images are not copied; the colours are the
    /// surface's `colors`), leaving an empty one behind.
    pub fn take_from_gltf(asset: &mut GltfAsset) -> OutputSurface {
        let mut look = std::mem::take(&mut asset.appearance);
        let colors = look.colors.take();
        let parts = asset
            .primitives
            .iter()
            .enumerate()
            .map(|(i, p)| OutputPart {
                indices: asset.source_triangles
                    [p.first_triangle..p.first_triangle + p.triangle_count]
                    .iter()
                    .flatten()
                    .copied()
                    .collect(),
                material: look.primitive_materials.get(i).copied().flatten(),
            })
            .collect();
        OutputSurface {
            position_of: asset.source_to_vertex.clone(),
            texcoords: asset.source_texcoords.clone(),
            colors,
            parts,
            look,
        }
    }

    /// An OBJ skin: one output vertex per distinct (position, texture coordinate) corner, in
    /// order of first use, so that UV seams stay seams; one part without a material.
    pub fn of_obj(mesh: &ObjMesh) -> OutputSurface {
        if !mesh.has_texcoords() {
            return OutputSurface {
                position_of: (0..mesh.positions.len() as u32).collect(),
                texcoords: None,
                colors: None,
                parts: vec![OutputPart {
                    indices: mesh.triangles.iter().flatten().copied().collect(),
                    material: None,
                }],
                look: Appearance::default(),
            };
        }
        let mut index: HashMap<(u32, u32), u32> = HashMap::new();
        let (mut position_of, mut texcoords) = (Vec::new(), Vec::new());
        let mut indices = Vec::with_capacity(3 * mesh.triangles.len());
        for (t, uv) in mesh.triangles.iter().zip(&mesh.texcoord_indices) {
            for k in 0..3 {
                let key = (t[k], uv[k]);
                let v = *index.entry(key).or_insert_with(|| {
                    position_of.push(t[k]);
                    let coordinate = match uv[k] {
                        NO_INDEX => [0.0, 0.0],
                        u => mesh.texcoords.get(u as usize).copied().unwrap_or([0.0; 2]),
                    };
                    texcoords.push(coordinate);
                    (position_of.len() - 1) as u32
                });
                indices.push(v);
            }
        }
        OutputSurface {
            position_of,
            texcoords: Some(texcoords),
            colors: None,
            parts: vec![OutputPart {
                indices,
                material: None,
            }],
            look: Appearance::default(),
        }
    }

    /// Per-position values (positions, normals) for every output vertex.
    pub fn expand(&self, per_position: &[[f32; 3]]) -> Vec<[f32; 3]> {
        self.position_of
            .iter()
            .map(|&p| per_position[p as usize])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles over four positions whose shared edge is a UV seam on one corner: that
    /// position becomes two output vertices, the others one each, and every corner keeps its
    /// own coordinate.
    #[test]
    fn obj_uv_seams_split_vertices_and_nothing_else() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n\
                    f 1/1 2/2 3/3\nf 1/5 3/3 4/4\n";
        let mesh = crate::io::obj::parse_obj(text.as_bytes(), "quad.obj").unwrap();
        let s = OutputSurface::of_obj(&mesh);
        assert_eq!(s.position_of, vec![0, 1, 2, 0, 3]);
        assert_eq!(
            s.texcoords.as_deref().unwrap(),
            &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 0.5], [0.0, 1.0]]
        );
        assert_eq!(s.parts.len(), 1);
        assert_eq!(s.parts[0].indices, vec![0, 1, 2, 3, 2, 4]);
        let p = s.expand(&[[0.0; 3], [1.0; 3], [2.0; 3], [3.0; 3]]);
        assert_eq!(p, vec![[0.0; 3], [1.0; 3], [2.0; 3], [0.0; 3], [3.0; 3]]);
        // Without texture coordinates: the positions as they are.
        let plain =
            crate::io::obj::parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "t.obj").unwrap();
        let s = OutputSurface::of_obj(&plain);
        assert_eq!(s.position_of, vec![0, 1, 2]);
        assert!(s.texcoords.is_none());
    }
}
