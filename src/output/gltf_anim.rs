//! The whole animation as one binary glTF 2.0 file (`.glb`) that standard viewers play: the rest
//! skin as the base mesh, one morph target per frame (position and normal deltas), and an
//! animation whose `weights` channel switches exactly one target on per frame (STEP sampling).
//! Further meshes (the attachments carried by the joints) are further nodes animated the same
//! way, in step with the skin.
//!
//! A skin read from a glTF keeps its look ([`crate::import::appearance`]): one primitive per
//! input primitive with its material, all sharing the vertex attributes (`POSITION`,
//! `NORMAL`, `TEXCOORD_0`, `COLOR_0`) and the morph targets, and the input's materials,
//! textures, samplers and images (embedded in the binary chunk) with their indices unchanged.

use serde_json::json;

use crate::import::appearance::{Appearance, ImageData};

/// One deformed frame in the output (input-skin) vertex order.
#[derive(Clone, Copy)]
pub struct MorphFrame<'a> {
    /// Deformed positions, one per base vertex; written as deltas from the base's.
    pub positions: &'a [[f32; 3]],
    /// Deformed normals, one per base vertex; written as deltas from the base's.
    pub normals: &'a [[f32; 3]],
}

/// Base mesh in output vertex order.
#[derive(Clone, Copy)]
pub struct BaseMesh<'a> {
    /// Rest positions: the `POSITION` attribute (with its min/max bounds).
    pub positions: &'a [[f32; 3]],
    /// Rest normals: the `NORMAL` attribute.
    pub normals: &'a [[f32; 3]],
    /// The triangles of a mesh with one primitive (used when `parts` is empty).
    pub indices: &'a [u32],
    /// Per-vertex UVs written as `TEXCOORD_0`; `None` writes no texture coordinates.
    pub texcoords: Option<&'a [[f32; 2]]>,
    /// Per-vertex RGBA written as `COLOR_0`; `None` writes no vertex colours.
    pub colors: Option<&'a [[f32; 4]]>,
    /// One primitive each, with its material (an index into the file's [`Appearance`]).
    pub parts: &'a [Part<'a>],
}

impl<'a> BaseMesh<'a> {
    /// A plain mesh: one primitive, no texture coordinates, colours or material.
    pub fn plain(
        positions: &'a [[f32; 3]],
        normals: &'a [[f32; 3]],
        indices: &'a [u32],
    ) -> BaseMesh<'a> {
        BaseMesh {
            positions,
            normals,
            indices,
            texcoords: None,
            colors: None,
            parts: &[],
        }
    }
}

/// One primitive of a [`BaseMesh`]: its triangles and its material.
#[derive(Clone, Copy, Debug)]
pub struct Part<'a> {
    /// The primitive's triangles, flattened: three indices into the base mesh's vertices each.
    pub indices: &'a [u32],
    /// Index into the `Appearance`'s materials; `None` for glTF's default material.
    pub material: Option<usize>,
}

struct Bin {
    data: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
}

impl Bin {
    fn push(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.views.push(view);
        self.views.len() - 1
    }

    /// A vertex attribute accessor of `width` floats per element (`VEC2`, `VEC4`).
    fn floats(&mut self, v: &[f32], width: usize) -> usize {
        let view = self.push(bytemuck::cast_slice(v), Some(34962));
        let kind = if width == 2 { "VEC2" } else { "VEC4" };
        self.accessors.push(json!({ "bufferView": view, "componentType": 5126, "count": v.len() / width, "type": kind }));
        self.accessors.len() - 1
    }

    fn vec3(&mut self, v: &[[f32; 3]], with_bounds: bool) -> usize {
        let view = self.push(bytemuck::cast_slice(v), Some(34962));
        let mut acc =
            json!({ "bufferView": view, "componentType": 5126, "count": v.len(), "type": "VEC3" });
        if with_bounds {
            let mut lo = [f32::MAX; 3];
            let mut hi = [f32::MIN; 3];
            for p in v {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            if v.is_empty() {
                lo = [0.0; 3];
                hi = [0.0; 3];
            }
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }
}

/// Builds the `.glb` bytes for `frames` played at `fps`: one mesh, `skin`.
pub fn animation_glb(base: &BaseMesh, frames: &[MorphFrame], fps: f32) -> Vec<u8> {
    animated_meshes_glb(
        &[AnimatedMesh {
            name: "skin",
            base: *base,
            frames: frames.to_vec(),
        }],
        fps,
        None,
    )
}

/// One mesh of the file and its frames (every mesh of a file has the same number).
pub struct AnimatedMesh<'a> {
    /// The glTF node's `name` (`skin` for the skin).
    pub name: &'a str,
    /// The rest mesh the morph targets are relative to.
    pub base: BaseMesh<'a>,
    /// One morph target per frame; fewer than the file's frame count repeat the last one.
    pub frames: Vec<MorphFrame<'a>>,
}

/// Builds the `.glb` bytes of several meshes played together at `fps`: mesh `i` is node `i`
/// (the skin first, then e.g. the attachments), each with one morph target per frame and its
/// own `weights` channel, all channels sharing one key time and weight accessor. `look`: the
/// materials the meshes' parts refer to (their textures' images embedded).
pub fn animated_meshes_glb(
    meshes: &[AnimatedMesh],
    fps: f32,
    look: Option<&Appearance>,
) -> Vec<u8> {
    let mut bin = Bin {
        data: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let frame_count = meshes.iter().map(|m| m.frames.len()).max().unwrap_or(0);
    let meshes_json: Vec<serde_json::Value> = meshes
        .iter()
        .map(|m| mesh_json(&mut bin, m, frame_count))
        .collect();
    let mut animations = json!([]);
    if frame_count > 0 {
        let (ta, wa) = step_keys(&mut bin, frame_count, fps);
        let samplers: Vec<_> = meshes
            .iter()
            .map(|_| json!({ "input": ta, "output": wa, "interpolation": "STEP" }))
            .collect();
        let channels: Vec<_> = (0..meshes.len())
            .map(|i| json!({ "sampler": i, "target": { "node": i, "path": "weights" } }))
            .collect();
        animations = json!([{ "name": "deform", "samplers": samplers, "channels": channels }]);
    }
    let images: Vec<serde_json::Value> = look
        .map(|l| l.images.iter().map(|i| image_json(&mut bin, i)).collect())
        .unwrap_or_default();
    while !bin.data.len().is_multiple_of(4) {
        bin.data.push(0);
    }
    let nodes: Vec<_> = meshes
        .iter()
        .enumerate()
        .map(|(i, m)| json!({ "name": m.name, "mesh": i }))
        .collect();
    let mut doc = json!({
        "asset": { "version": "2.0", "generator": "sinew" },
        "scene": 0,
        "scenes": [{ "nodes": (0..meshes.len()).collect::<Vec<_>>() }],
        "nodes": nodes,
        "meshes": meshes_json,
        "animations": animations,
        "buffers": [{ "byteLength": bin.data.len() }],
        "bufferViews": bin.views,
        "accessors": bin.accessors,
    });
    if let Some(l) = look {
        for (key, list) in [
            ("materials", &l.materials),
            ("textures", &l.textures),
            ("samplers", &l.samplers),
            ("images", &images),
        ] {
            if !list.is_empty() {
                doc[key] = json!(list);
            }
        }
        if !l.extensions_used.is_empty() {
            doc["extensionsUsed"] = json!(l.extensions_used);
        }
    }
    glb_bytes(&doc, &bin.data)
}

/// An image: its bytes as a buffer view of the binary chunk (or its URI, when unread).
fn image_json(bin: &mut Bin, image: &ImageData) -> serde_json::Value {
    let (mut j, name) = match image {
        ImageData::Bytes {
            name,
            mime_type,
            bytes,
        } => (
            json!({ "bufferView": bin.push(bytes, None), "mimeType": mime_type }),
            name,
        ),
        ImageData::Unread { name, uri } => (json!({ "uri": uri }), name),
    };
    if let Some(n) = name {
        j["name"] = json!(n);
    }
    j
}

/// A mesh's base attributes, indices and morph targets in `bin`, and its JSON. A mesh with
/// fewer frames than the file (none, for a static one) repeats its last shape (its base).
fn mesh_json(bin: &mut Bin, m: &AnimatedMesh, frame_count: usize) -> serde_json::Value {
    let base = &m.base;
    let pos = bin.vec3(base.positions, true);
    let nrm = bin.vec3(base.normals, false);
    let delta = |v: &[[f32; 3]], b: &[[f32; 3]]| -> Vec<[f32; 3]> {
        v.iter()
            .zip(b)
            .map(|(p, b)| [p[0] - b[0], p[1] - b[1], p[2] - b[2]])
            .collect()
    };
    let mut targets = Vec::new();
    for k in 0..frame_count {
        let (dp, dn) = match m.frames.get(k).or(m.frames.last()) {
            Some(f) => (
                delta(f.positions, base.positions),
                delta(f.normals, base.normals),
            ),
            None => (
                vec![[0.0; 3]; base.positions.len()],
                vec![[0.0; 3]; base.normals.len()],
            ),
        };
        let p = bin.vec3(&dp, true); // morph target POSITION accessors must carry min/max
        let n = bin.vec3(&dn, false);
        targets.push(json!({ "POSITION": p, "NORMAL": n }));
    }
    let mut attributes = json!({ "POSITION": pos, "NORMAL": nrm });
    if let Some(uv) = base.texcoords {
        attributes["TEXCOORD_0"] = json!(bin.floats(bytemuck::cast_slice(uv), 2));
    }
    if let Some(c) = base.colors {
        attributes["COLOR_0"] = json!(bin.floats(bytemuck::cast_slice(c), 4));
    }
    let one = [Part {
        indices: base.indices,
        material: None,
    }];
    let parts = if base.parts.is_empty() {
        &one[..]
    } else {
        base.parts
    };
    let primitives: Vec<serde_json::Value> = parts
        .iter()
        .map(|part| {
            let view = bin.push(bytemuck::cast_slice(part.indices), Some(34963));
            bin.accessors.push(json!({ "bufferView": view, "componentType": 5125, "count": part.indices.len(), "type": "SCALAR" }));
            let mut primitive = json!({ "attributes": attributes, "indices": bin.accessors.len() - 1, "mode": 4 });
            if let Some(m) = part.material {
                primitive["material"] = json!(m);
            }
            if frame_count > 0 {
                primitive["targets"] = json!(targets);
            }
            primitive
        })
        .collect();
    let mut mesh = json!({ "name": m.name });
    if frame_count > 0 {
        mesh["weights"] = json!(vec![0.0f32; frame_count]);
    }
    mesh["primitives"] = json!(primitives);
    mesh
}

/// The key times `k / fps` and the weights that switch target `k` on at key `k`: the two
/// accessors of a STEP sampler.
fn step_keys(bin: &mut Bin, frames: usize, fps: f32) -> (usize, usize) {
    let times: Vec<f32> = (0..frames).map(|k| k as f32 / fps).collect();
    let mut weights = vec![0.0f32; frames * frames];
    for k in 0..frames {
        weights[k * frames + k] = 1.0;
    }
    let tv = bin.push(bytemuck::cast_slice(&times), None);
    bin.accessors.push(
        json!({ "bufferView": tv, "componentType": 5126, "count": times.len(), "type": "SCALAR",
        "min": [times[0]], "max": [times[times.len() - 1]] }),
    );
    let ta = bin.accessors.len() - 1;
    let wv = bin.push(bytemuck::cast_slice(&weights), None);
    bin.accessors.push(json!({ "bufferView": wv, "componentType": 5126, "count": weights.len(), "type": "SCALAR" }));
    (ta, bin.accessors.len() - 1)
}

/// The GLB container: header, JSON chunk (space-padded), binary chunk.
fn glb_bytes(doc: &serde_json::Value, data: &[u8]) -> Vec<u8> {
    let mut json_bytes = serde_json::to_vec(doc).expect("JSON of plain values");
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + data.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file parses with the `gltf` crate, and frame k's morph target reproduces frame k.
    #[test]
    fn glb_round_trips_through_the_gltf_crate() {
        let base_p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let base_n = [[0.0, 0.0, 1.0]; 3];
        let f1 = [[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]];
        let f2 = [[0.1, 0.0, 0.0], [1.2, 0.0, 0.0], [0.0, 1.3, 0.0]];
        let frames = [
            MorphFrame {
                positions: &f1,
                normals: &base_n,
            },
            MorphFrame {
                positions: &f2,
                normals: &base_n,
            },
        ];
        let bytes = animation_glb(
            &BaseMesh::plain(&base_p, &base_n, &[0, 1, 2]),
            &frames,
            24.0,
        );
        let (doc, buffers, _) = gltf::import_slice(&bytes).expect("valid glb");
        let mesh = doc.meshes().next().unwrap();
        let prim = mesh.primitives().next().unwrap();
        let reader = prim.reader(|b| Some(&buffers[b.index()]));
        let base: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(base, base_p);
        let targets: Vec<Vec<[f32; 3]>> = reader
            .read_morph_targets()
            .map(|(p, _, _)| p.unwrap().collect())
            .collect();
        assert_eq!(targets.len(), 2);
        for (t, f) in targets.iter().zip([f1, f2]) {
            for i in 0..3 {
                for k in 0..3 {
                    assert!((base[i][k] + t[i][k] - f[i][k]).abs() < 1e-6);
                }
            }
        }
        let anim = doc.animations().next().unwrap();
        let ch = anim.channels().next().unwrap();
        assert_eq!(
            ch.target().property(),
            gltf::animation::Property::MorphTargetWeights
        );
        let r = ch.reader(|b| Some(&buffers[b.index()]));
        let times: Vec<f32> = match r.read_inputs().unwrap() {
            gltf::accessor::Iter::Standard(it) => it.collect(),
            _ => unreachable!(),
        };
        assert_eq!(times, vec![0.0, 1.0 / 24.0]);
    }
}
