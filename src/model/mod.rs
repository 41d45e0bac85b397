//! Everything static that a frame needs, packed once into the flat arrays of `layout`: the
//! muscles and their slices, the virtual anchors, the springs and the triangle lists. The CPU
//! reference reads these slices directly; the GPU engine uploads them once.
//!
//! Per frame only the pose changes: `Model::frame_input` runs FK on the CPU and gives the segment
//! world transforms (for the muscles' attachment points) and, per rigid component, the map from
//! its parameters to world space.

use glam::{Affine3A, Vec3};

use crate::body::{Body, MuscleRest, Pose};
use crate::layout::{
    Affine34, ContactParams, MuscleGpu, RelaxParams, SkinInfluence, SliceFrame, SliceGpu, Spring,
    VertexAnchor, VolumeParams,
};
use crate::math::v4;
use crate::skin::{EdgeWeights, Skin};

mod validate;

/// The skin's mechanical parameters and the relaxation schedule: the rig file's `skin_params`
/// as read and written (every field optional there, defaulting to [`SkinParams::default`];
/// unknown fields refused; `rig::validate` checks the ranges). The fields past `check_every`
/// are extensions of the paper, each off at its default, so a rig without them behaves as the
/// paper's method.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkinParams {
    pub anchor_stiffness: f32,
    pub edge_stiffness: f32,
    pub compress_ratio: f32,
    pub prestretch: f32,
    pub edge_weights: EdgeWeights,
    pub iterations: u32,
    pub tolerance: f32,
    pub check_every: u32,
    /// Anchors within this distance (skin units) of a seam between two components are softened,
    /// down to `seam_stiffness` x `anchor_stiffness` at the seam (`seams`); 0 turns it off.
    pub seam_band: f32,
    pub seam_stiffness: f32,
    /// Skin whose second-nearest component (one that moves differently) is less than this
    /// much farther than its nearest follows a blend of both (`anchor`); 0 turns it off.
    pub blend_band: f32,
    /// Projections of the skin onto its rest volume after the relaxation (`cpu::volume`);
    /// 0 turns the volume term off.
    pub volume_projections: u32,
    /// The fraction of the volume error each projection removes, in (0, 1].
    pub volume_stiffness: f32,
    /// Skin this far (skin units) or farther from its virtual anchor takes the full volume
    /// correction, nearer skin less, skin on its anchor none (`cpu::volume`); 0: all alike.
    pub volume_locality: f32,
    /// Skin nearer than half this distance (skin units) to other, non-adjacent skin takes no
    /// volume correction, skin farther than 1.5 times it the full one (`cpu::volume`): the
    /// volume comes back where the skin has room, not pushed into the folds; 0: off. Skins
    /// above `skin::clearance::MAX_VERTICES` (20,000) vertices get none.
    pub volume_clearance: f32,
    /// Anchors pulled toward the skin's own linear blend skinning by
    /// `min(1, lbs_blend (1 − w_max))`, `w_max` the vertex's largest weight
    /// (`Model::set_lbs_blend`, `cpu::forward_map`; glTF skins only, from their weights); 0: off.
    pub lbs_blend: f32,
    /// Skin nearer than this (skin units) at rest to other skin — not its own triangles' or
    /// its neighbours', nor skin facing its way (`skin::contact::rest_gaps`) — goes toward the
    /// glTF's LBS by at least `1 − gap / lbs_blend_gap` (with `lbs_blend` > 0; glTF skins of
    /// at most `skin::contact::REST_GAPS_MAX_VERTICES` vertices); 0: off.
    pub lbs_blend_gap: f32,
    /// Steps of skin–skin contact after the volume projections (`cpu::contact`): each pushes
    /// skin out of the skin it is entering (any skin size: the pairs are found each step by a
    /// hash of the triangles); 0 turns contact off.
    pub contact_steps: u32,
    /// How close (skin units) two sheets of skin that were farther apart at rest may come;
    /// sheets nearer at rest may close to their rest gap (`skin::contact`).
    pub contact_thickness: f32,
    /// The fraction of a penetration one contact step removes, in (0, 1].
    pub contact_stiffness: f32,
}

impl Default for SkinParams {
    fn default() -> Self {
        SkinParams {
            anchor_stiffness: 1.0,
            edge_stiffness: 1.0,
            compress_ratio: 0.5,
            prestretch: 0.0,
            edge_weights: EdgeWeights::Uniform,
            iterations: 64,
            tolerance: 1e-5,
            check_every: 8,
            seam_band: 0.0,
            seam_stiffness: 0.1,
            blend_band: 0.0,
            volume_projections: 0,
            volume_stiffness: 1.0,
            volume_locality: 0.0,
            volume_clearance: 0.0,
            lbs_blend: 0.0,
            lbs_blend_gap: 0.0,
            contact_steps: 0,
            contact_thickness: 0.0,
            contact_stiffness: 1.0,
        }
    }
}

/// The muscles of a body packed for `slice_frames`, with their rest profiles.
#[derive(Clone, Debug, PartialEq)]
pub struct PackedMuscles {
    pub muscles: Vec<MuscleGpu>,
    pub slices: Vec<SliceGpu>,
    pub rest: Vec<MuscleRest>,
}

impl PackedMuscles {
    /// Packs every muscle, computing rest radii and rest length at the rest pose.
    pub fn new(body: &Body) -> PackedMuscles {
        let rest_world = body.skeleton.rest_world();
        let mut muscles = Vec::with_capacity(body.muscles.len());
        let mut slices = Vec::new();
        let mut rests = Vec::with_capacity(body.muscles.len());
        for (mi, m) in body.muscles.iter().enumerate() {
            let world =
                |a: &crate::body::Attachment| rest_world[a.segment].transform_point3(a.local);
            let [o1, o2] = [world(&m.origins[0]), world(&m.origins[1])];
            let [i1, i2] = [world(&m.insertions[0]), world(&m.insertions[1])];
            let rest = MuscleRest::compute(m, o1, o2, i1, i2);
            let slice_base = slices.len() as u32;
            for k in 0..m.slices {
                let off = m.offset.get(k).copied().unwrap_or(Vec3::ZERO);
                let twist = m.twist.get(k).copied().unwrap_or(0.0);
                let end = if k == 0 || k + 1 == m.slices {
                    1.0
                } else {
                    0.0
                };
                slices.push(SliceGpu {
                    offset_u: v4(off, m.u(k)),
                    rest_twist_end: [rest.a0[k], rest.b0[k], twist, end],
                    muscle: mi as u32,
                    _pad: [0; 3],
                });
            }
            muscles.push(MuscleGpu {
                origin1: v4(m.origins[0].local, 1.0),
                origin2: v4(m.origins[1].local, 1.0),
                insertion1: v4(m.insertions[0].local, 1.0),
                insertion2: v4(m.insertions[1].local, 1.0),
                segments: [
                    m.origins[0].segment,
                    m.origins[1].segment,
                    m.insertions[0].segment,
                    m.insertions[1].segment,
                ]
                .map(|s| s as u32),
                slice_base,
                slice_count: m.slices as u32,
                fallback_segment: m.origins[0].segment as u32,
                _pad0: 0,
                rest_length: rest.rest_length,
                volume_exponent: m.volume_exponent,
                _pad1: [0.0; 2],
            });
            rests.push(rest);
        }
        PackedMuscles {
            muscles,
            slices,
            rest: rests,
        }
    }

    /// The slice frames of muscle `m` out of the global array.
    pub fn frames_of<'a>(&self, m: usize, frames: &'a [SliceFrame]) -> &'a [SliceFrame] {
        let g = &self.muscles[m];
        &frames[g.slice_base as usize..(g.slice_base + g.slice_count) as usize]
    }
}

/// What changes per frame: uploaded to the GPU, read by the CPU reference.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameInput {
    /// World transform of every segment.
    pub segment_world: Vec<Affine34>,
    /// Per rigid component: parameters -> world (`segment world * component local`).
    pub component_world: Vec<Affine34>,
    /// Joint angles that were clamped to their limits for this pose.
    pub clamps: Vec<crate::body::Clamp>,
}

impl FrameInput {
    /// Runs forward kinematics for `pose` and packs the resulting transforms.
    pub fn new(body: &Body, pose: &Pose) -> FrameInput {
        let (world, clamps) = body.skeleton.forward_kinematics(pose);
        FrameInput::from_segment_world(body, &world, clamps)
    }

    /// Packs given segment world transforms and the component transforms they imply.
    pub fn from_segment_world(
        body: &Body,
        world: &[Affine3A],
        clamps: Vec<crate::body::Clamp>,
    ) -> FrameInput {
        FrameInput {
            segment_world: world.iter().map(Affine34::from_affine).collect(),
            component_world: body
                .rigid_world(world)
                .iter()
                .map(Affine34::from_affine)
                .collect(),
            clamps,
        }
    }
}

/// Per welded vertex, a second virtual anchor and its blend weight (`anchor`'s blending across
/// seams).
#[derive(Clone, Debug, PartialEq)]
pub struct Blends {
    pub anchors: Vec<VertexAnchor>,
    pub weights: Vec<f32>,
}

impl Blends {
    /// No blending: each vertex's blend anchor is its anchor, with weight 0.
    pub fn none(anchors: &[VertexAnchor]) -> Blends {
        Blends {
            anchors: anchors.to_vec(),
            weights: vec![0.0; anchors.len()],
        }
    }
}

/// A body, its skin and the skin's anchors, packed for deformation.
#[derive(Clone, Debug)]
pub struct Model {
    pub body: Body,
    pub skin: Skin,
    pub params: SkinParams,
    pub packed: PackedMuscles,
    /// One per welded skin vertex.
    pub anchors: Vec<VertexAnchor>,
    /// Per welded vertex, its anchor-stiffness multiplier (1, or less near seams: `seams`).
    pub anchor_weights: Vec<f32>,
    /// Per welded vertex, the virtual anchor it blends toward across a seam and the weight of
    /// that one (0, the entry repeating `anchors`, where it does not blend: `anchor`).
    pub blend_anchors: Vec<VertexAnchor>,
    pub blend_weights: Vec<f32>,
    /// CSR springs: vertex i's are `springs[spring_offsets[i]..spring_offsets[i+1]]`.
    pub spring_offsets: Vec<u32>,
    pub springs: Vec<Spring>,
    pub relax_params: RelaxParams,
    /// The volume projection's constants (used when `params.volume_projections > 0`).
    pub volume_params: VolumeParams,
    /// Rest positions as `vec4` (w = 1), the layout the passes use.
    pub rest_positions: Vec<[f32; 4]>,
    /// The skin's own LBS that the anchors are pulled toward (`skin_params.lbs_blend`,
    /// [`Model::set_lbs_blend`]): per welded vertex, its segments and blend-scaled weights;
    /// empty when off.
    pub lbs_influences: Vec<SkinInfluence>,
    /// Per welded vertex, four points: its rest position in the rest frame of each of its
    /// `lbs_influences` segments (`w` = 1; zero for an unused slot). Empty when off.
    pub lbs_local: Vec<[f32; 4]>,
    /// Per welded vertex, the triangles of other skin its volume clearance is measured
    /// against (CSR, `skin::clearance`); empty when `params.volume_clearance` is 0.
    pub clearance_offsets: Vec<u32>,
    pub clearance_triangles: Vec<u32>,
    /// The contact's per-frame constants (used when `params.contact_steps > 0`).
    pub contact_params: ContactParams,
    /// Per welded vertex, its rest position and in `w` how deep behind a triangle it is still
    /// pushed out (`skin::contact::ContactRest`); empty when contact is off.
    pub contact_rest: Vec<[f32; 4]>,
    /// Per welded vertex, its rest normal and in `w` the most one contact step moves it
    /// (`skin::contact::rest_normals`); empty when contact is off.
    pub contact_rest_normals: Vec<[f32; 4]>,
}

impl Model {
    /// Packs a body and skin whose vertices are already anchored (`anchors[i]` for welded vertex i).
    ///
    /// Skins of [`REORDER_MIN_VERTICES`] or more are renumbered for memory locality first,
    /// breadth-first from a far end ([`locality_order`]): `model.skin` and `model.anchors` then use the new welded
    /// numbering, and `skin.source_to_vertex` maps the input's vertices to it, so outputs in
    /// input order are unchanged.
    pub fn new(
        body: Body,
        skin: Skin,
        params: SkinParams,
        packed: PackedMuscles,
        anchors: Vec<VertexAnchor>,
    ) -> Model {
        let blends = Blends::none(&anchors);
        Model::with_blends(body, skin, params, packed, anchors, blends)
    }

    /// [`Model::new`] with blend anchors (one per welded vertex, like `anchors`).
    pub fn with_blends(
        body: Body,
        skin: Skin,
        params: SkinParams,
        packed: PackedMuscles,
        anchors: Vec<VertexAnchor>,
        blends: Blends,
    ) -> Model {
        assert_eq!(
            anchors.len(),
            skin.vertex_count(),
            "one anchor per welded vertex"
        );
        assert!(
            blends.anchors.len() == anchors.len() && blends.weights.len() == anchors.len(),
            "one blend anchor and weight per welded vertex"
        );
        let (skin, anchors, blends) = Model::reordered(skin, anchors, blends);
        let springs = Model::springs(&skin, &params);
        let relax_params = RelaxParams {
            vertex_count: skin.vertex_count() as u32,
            anchor_stiffness: params.anchor_stiffness,
            compress_ratio: params.compress_ratio,
            step_threshold: params.tolerance * skin.mean_edge_length(),
        };
        let rest_positions: Vec<[f32; 4]> = skin.positions.iter().map(|p| v4(*p, 1.0)).collect();
        let (volume_params, clearance_offsets, clearance_triangles) =
            Model::volume_setup(&skin, &params, &rest_positions);
        let (contact_rest, contact_params) = Model::contact_setup(&skin, &params);
        let anchor_weights = crate::seams::seam_weights(
            &skin,
            &anchors,
            &packed.slices,
            body.rigids.len(),
            params.seam_band,
            params.seam_stiffness,
        );
        Model {
            spring_offsets: skin.neighbour_offsets.clone(),
            springs,
            relax_params,
            volume_params,
            rest_positions,
            anchor_weights,
            blend_anchors: blends.anchors,
            blend_weights: blends.weights,
            body,
            skin,
            params,
            packed,
            anchors,
            lbs_influences: Vec::new(),
            lbs_local: Vec::new(),
            clearance_offsets,
            clearance_triangles,
            contact_params,
            contact_rest: contact_rest.points,
            contact_rest_normals: contact_rest.normals,
        }
    }

    /// Renumbers the skin, anchors and blends for memory locality when the skin is large.
    fn reordered(
        skin: Skin,
        anchors: Vec<VertexAnchor>,
        blends: Blends,
    ) -> (Skin, Vec<VertexAnchor>, Blends) {
        if skin.vertex_count() >= REORDER_MIN_VERTICES {
            let order = locality_order(&skin);
            let pick = |v: &[VertexAnchor]| order.iter().map(|&o| v[o as usize]).collect();
            let blends = Blends {
                anchors: pick(&blends.anchors),
                weights: order.iter().map(|&o| blends.weights[o as usize]).collect(),
            };
            (permute_skin(&skin, &order), pick(&anchors), blends)
        } else {
            (skin, anchors, blends)
        }
    }

    /// One spring per skin edge, with its prestretched rest length and weighted stiffness.
    fn springs(skin: &Skin, params: &SkinParams) -> Vec<Spring> {
        let weights = skin.edge_weights(params.edge_weights);
        skin.neighbours
            .iter()
            .zip(&skin.rest_lengths)
            .zip(&weights)
            .map(|((&j, &r), &c)| Spring {
                neighbour: j,
                rest_length: (1.0 - params.prestretch) * r,
                stiffness: params.edge_stiffness * c,
            })
            .collect()
    }

    /// The volume projection's constants and the clearance candidates (CSR; empty when off).
    fn volume_setup(
        skin: &Skin,
        params: &SkinParams,
        rest_positions: &[[f32; 4]],
    ) -> (VolumeParams, Vec<u32>, Vec<u32>) {
        let mut volume_params = VolumeParams {
            rest_volume: crate::cpu::volume::enclosed_volume(
                rest_positions,
                &skin.triangles,
                &skin.triangle_offsets,
                &skin.vertex_triangles,
            ),
            stiffness: params.volume_stiffness,
            // The GPU engine sets it from its dispatch grid; the CPU twin sums all its blocks.
            partial_count: 0,
            vertex_count: skin.vertex_count() as u32,
            locality: params.volume_locality,
            clearance: params.volume_clearance,
            _pad1: 0.0,
            _pad2: 0.0,
        };
        let (clearance_offsets, clearance_triangles) = if params.volume_clearance > 0.0
            && params.volume_projections > 0
            && skin.vertex_count() <= crate::skin::clearance::MAX_VERTICES
        {
            crate::skin::clearance::candidates(skin, params.volume_clearance)
        } else {
            (Vec::new(), Vec::new())
        };
        if clearance_offsets.is_empty() {
            volume_params.clearance = 0.0;
        }
        (volume_params, clearance_offsets, clearance_triangles)
    }

    /// The contact's rest data (empty when off) and its per-frame constants.
    fn contact_setup(
        skin: &Skin,
        params: &SkinParams,
    ) -> (crate::skin::contact::ContactRest, ContactParams) {
        let contact_on = params.contact_steps > 0 && params.contact_thickness > 0.0;
        let contact_rest = if contact_on {
            crate::skin::contact::ContactRest::new(
                skin,
                params.contact_thickness,
                params.contact_steps,
            )
        } else {
            Default::default()
        };
        let buckets = crate::skin::contact::table_buckets(skin.triangles.len());
        let contact_params = ContactParams {
            vertex_count: skin.vertex_count() as u32,
            triangle_count: skin.triangles.len() as u32,
            buckets,
            chunk_count: crate::cpu::contact::chunk_count(
                buckets as usize * crate::cpu::contact::NORMAL_CLASSES as usize,
            ),
            thickness: params.contact_thickness,
            memory: crate::skin::contact::MEMORY_THICKNESSES * params.contact_thickness,
            reach: contact_rest.reach,
            stiffness: params.contact_stiffness,
        };
        (contact_rest, contact_params)
    }

    /// Pulls every vertex's anchor toward the skin's own linear blend skinning by
    /// `γ = min(1, blend (1 − w_max))`, `w_max` its largest skin weight: skin that the weights
    /// share between joints (the folds over hips, shoulders, the neck) follows the joints the
    /// way its author weighted it, skin owned by one joint keeps the anatomy's anchor (see
    /// `cpu::forward_map::lbs_blended`). `influences[f]` lists file vertex `f`'s segments and
    /// weights (any count; the four heaviest are kept and renormalised), in the order of
    /// `skin.source_to_vertex`. `blend` 0 turns it off.
    pub fn set_lbs_blend(&mut self, influences: &[Vec<(u32, f32)>], blend: f32) {
        self.lbs_influences.clear();
        self.lbs_local.clear();
        if blend <= 0.0 || influences.len() != self.skin.source_to_vertex.len() {
            return;
        }
        let rest = self.frame_input(&Pose::rest(self.body.skeleton.len()));
        let rest_inverse: Vec<glam::Affine3A> = rest
            .segment_world
            .iter()
            .map(|w| w.to_affine().inverse())
            .collect();
        let n = self.vertex_count();
        // Skin that nearly touches other skin at rest follows the weights too: the anatomy
        // moves it a little differently from its neighbours across the gap, and a gap that
        // small folds shut (the wolf's ear bases, the human's armpits).
        let gap = self.params.lbs_blend_gap;
        let tight: Vec<f32> = if gap > 0.0 && n <= crate::skin::contact::REST_GAPS_MAX_VERTICES {
            crate::skin::contact::rest_gaps(&self.skin, gap)
                .into_iter()
                .map(|d| (1.0 - d / gap).clamp(0.0, 1.0))
                .collect()
        } else {
            vec![0.0; n]
        };
        let mut table = vec![SkinInfluence::default(); n];
        let mut local = vec![[0.0f32; 4]; 4 * n];
        for (f, list) in influences.iter().enumerate() {
            let v = self.skin.source_to_vertex[f] as usize;
            let mut list: Vec<(u32, f32)> = list
                .iter()
                .copied()
                .filter(|&(s, w)| w > 0.0 && (s as usize) < rest_inverse.len())
                .collect();
            let total: f32 = list.iter().map(|e| e.1).sum();
            if total <= 0.0 {
                continue;
            }
            let w_max = list.iter().map(|e| e.1).fold(0.0f32, f32::max) / total;
            let gamma = (blend * (1.0 - w_max)).clamp(0.0, 1.0).max(tight[v]);
            list.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            list.truncate(4);
            let kept: f32 = list.iter().map(|e| e.1).sum();
            let mut entry = SkinInfluence::default();
            let x = self.skin.positions[v];
            for (k, &(s, w)) in list.iter().enumerate() {
                entry.segments[k] = s;
                entry.weights[k] = gamma * w / kept;
                let q = rest_inverse[s as usize].transform_point3(x);
                local[4 * v + k] = [q.x, q.y, q.z, 1.0];
            }
            table[v] = entry;
        }
        if table.iter().any(|e| e.weights.iter().any(|&w| w > 0.0)) {
            self.lbs_influences = table;
            self.lbs_local = local;
        }
    }

    /// The contact steps a frame runs: `params.contact_steps`, 0 where contact is off.
    pub fn contact_steps(&self) -> u32 {
        if self.contact_rest_normals.is_empty() {
            0
        } else {
            self.params.contact_steps
        }
    }

    /// The number of welded skin vertices.
    pub fn vertex_count(&self) -> usize {
        self.skin.vertex_count()
    }

    /// The per-frame input for `pose` ([`FrameInput::new`]).
    pub fn frame_input(&self, pose: &Pose) -> FrameInput {
        FrameInput::new(&self.body, pose)
    }

    /// The component transforms, with one identity entry when there are none (a zero-sized
    /// GPU binding is invalid; nothing reads the dummy).
    pub fn padded<T: Copy>(items: &[T], dummy: T) -> Vec<T> {
        if items.is_empty() {
            vec![dummy]
        } else {
            items.to_vec()
        }
    }
}

/// Skins with at least this many welded vertices are renumbered for locality by
/// [`Model::new`]. Below it the positions (16 bytes a vertex) fit a core's cache whatever the
/// order, and small skins keep the numbering `Skin::new` gave them.
pub const REORDER_MIN_VERTICES: usize = 32_768;

/// A vertex order with locality: breadth-first (Cuthill–McKee) over the spring network,
/// from a far end of each connected piece, neighbours visited in ascending index.
///
/// The relaxation reads every neighbour's `x_j` for every vertex. In the order a mesh arrives
/// in (a subdivided mesh numbers its new vertices far from their neighbours; a polygonizer
/// sweeps slabs), those reads jump across the whole array and miss the caches once the skin
/// outgrows them. In breadth-first order every neighbour of a vertex of level `L` lies in
/// level `L - 1`, `L` or `L + 1`, so the `x_j` a thread reads stay within about three levels
/// (cross-sections of the skin: a few thousand vertices at a million) of where it is, which
/// fits the per-core cache. Starting from a far end (the last vertex a first search reaches)
/// keeps the levels narrow. Returns `order`: new vertex `k` is old vertex `order[k]`.
pub fn locality_order(skin: &Skin) -> Vec<u32> {
    let n = skin.vertex_count();
    let mut order: Vec<u32> = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    // Scratch for the first (probing) search of each piece.
    let mut probe_seen = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    let bfs = |start: usize,
               seen: &mut [bool],
               out: &mut Vec<u32>,
               queue: &mut std::collections::VecDeque<u32>| {
        seen[start] = true;
        queue.push_back(start as u32);
        while let Some(v) = queue.pop_front() {
            out.push(v);
            for e in skin.ring(v as usize) {
                let j = skin.neighbours[e] as usize;
                if !seen[j] {
                    seen[j] = true;
                    queue.push_back(j as u32);
                }
            }
        }
    };
    let mut probe = Vec::new();
    for root in 0..n {
        if seen[root] {
            continue;
        }
        probe.clear();
        bfs(root, &mut probe_seen, &mut probe, &mut queue);
        let far = *probe.last().expect("the root itself") as usize;
        bfs(far, &mut seen, &mut order, &mut queue);
    }
    order
}

/// The same skin with its welded vertices renumbered: new vertex `k` is old vertex `order[k]`
/// (a permutation). Rings stay in ascending (new) neighbour order, triangles are renumbered and
/// sorted by their first new corner (so that `normals` reads nearby triangles too), and the
/// per-vertex triangle lists stay ascending. Warnings describe the input and are kept.
pub fn permute_skin(skin: &Skin, order: &[u32]) -> Skin {
    let n = skin.vertex_count();
    assert_eq!(order.len(), n, "a permutation of the welded vertices");
    let mut new_of_old = vec![u32::MAX; n];
    for (k, &o) in order.iter().enumerate() {
        new_of_old[o as usize] = k as u32;
    }
    assert!(
        new_of_old.iter().all(|&k| k != u32::MAX),
        "order must name every vertex once"
    );

    let positions = order.iter().map(|&o| skin.positions[o as usize]).collect();
    let source_to_vertex = skin
        .source_to_vertex
        .iter()
        .map(|&v| new_of_old[v as usize])
        .collect();

    let mut neighbour_offsets = Vec::with_capacity(n + 1);
    let mut neighbours = Vec::with_capacity(skin.neighbours.len());
    let mut rest_lengths = Vec::with_capacity(skin.rest_lengths.len());
    neighbour_offsets.push(0u32);
    let mut ring: Vec<(u32, f32)> = Vec::new();
    for &o in order {
        ring.clear();
        ring.extend(skin.ring(o as usize).map(|e| {
            (
                new_of_old[skin.neighbours[e] as usize],
                skin.rest_lengths[e],
            )
        }));
        ring.sort_unstable_by_key(|r| r.0);
        for &(j, r) in &ring {
            neighbours.push(j);
            rest_lengths.push(r);
        }
        neighbour_offsets.push(neighbours.len() as u32);
    }

    let mut triangles: Vec<[u32; 3]> = skin
        .triangles
        .iter()
        .map(|t| t.map(|v| new_of_old[v as usize]))
        .collect();
    triangles.sort_by_key(|t| t[0].min(t[1]).min(t[2]));
    let (triangle_offsets, vertex_triangles) = crate::skin::vertex_triangle_lists(n, &triangles);
    Skin {
        positions,
        triangles,
        source_to_vertex,
        neighbour_offsets,
        neighbours,
        rest_lengths,
        triangle_offsets,
        vertex_triangles,
        warnings: skin.warnings.clone(),
    }
}

#[cfg(test)]
mod reorder_tests {
    use super::*;

    /// A grid skin renumbered is the same surface: every input vertex lands where it was,
    /// every ring holds the same neighbours (by position) with the same rest lengths, and
    /// `Skin::new` of the renumbered mesh rebuilds exactly the permuted skin.
    #[test]
    fn permuted_skin_is_the_same_network() {
        let w = 23usize;
        let mut p = Vec::new();
        let mut t = Vec::new();
        for y in 0..w {
            for x in 0..w {
                p.push(Vec3::new(x as f32, y as f32, ((x * y) % 5) as f32 * 0.1));
            }
        }
        for y in 0..w - 1 {
            for x in 0..w - 1 {
                let i = (y * w + x) as u32;
                t.push([i, i + 1, i + w as u32]);
                t.push([i + 1, i + w as u32 + 1, i + w as u32]);
            }
        }
        // Scramble the input order so that the curve has work to do.
        let mut rng = crate::math::SplitMix64(7);
        let mut scramble: Vec<usize> = (0..p.len()).collect();
        for i in (1..scramble.len()).rev() {
            scramble.swap(i, rng.below(i + 1));
        }
        let mut pos = vec![Vec3::ZERO; p.len()];
        for (new, &old) in scramble.iter().enumerate() {
            pos[new] = p[old];
        }
        let mut inv = vec![0u32; p.len()];
        for (new, &old) in scramble.iter().enumerate() {
            inv[old] = new as u32;
        }
        let tris: Vec<[u32; 3]> = t.iter().map(|t| t.map(|v| inv[v as usize])).collect();
        let skin = Skin::new(&pos, &tris);

        let order = locality_order(&skin);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..skin.vertex_count() as u32).collect::<Vec<_>>());
        let q = permute_skin(&skin, &order);
        for (s, &v) in q.source_to_vertex.iter().enumerate() {
            assert_eq!(q.positions[v as usize], pos[s]);
        }
        for (k, &o) in order.iter().enumerate() {
            let o = o as usize;
            let mut a: Vec<([u32; 3], u32)> = q
                .ring(k)
                .map(|e| {
                    (
                        q.positions[q.neighbours[e] as usize]
                            .to_array()
                            .map(f32::to_bits),
                        q.rest_lengths[e].to_bits(),
                    )
                })
                .collect();
            let mut b: Vec<([u32; 3], u32)> = skin
                .ring(o)
                .map(|e| {
                    (
                        skin.positions[skin.neighbours[e] as usize]
                            .to_array()
                            .map(f32::to_bits),
                        skin.rest_lengths[e].to_bits(),
                    )
                })
                .collect();
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b, "ring of old vertex {o}");
            assert!(
                q.neighbours[q.ring(k)].windows(2).all(|w| w[0] < w[1]),
                "ascending ring"
            );
        }
        let rebuilt = Skin::new(&q.positions, &q.triangles);
        assert_eq!(rebuilt.neighbour_offsets, q.neighbour_offsets);
        assert_eq!(rebuilt.neighbours, q.neighbours);
        assert_eq!(rebuilt.rest_lengths, q.rest_lengths);
        assert_eq!(rebuilt.triangle_offsets, q.triangle_offsets);
        assert_eq!(rebuilt.vertex_triangles, q.vertex_triangles);
        // Locality: the mean |i - j| over springs drops well below the scrambled order's.
        let spread = |s: &Skin| {
            (0..s.vertex_count())
                .flat_map(|i| s.ring(i).map(move |e| (i, e)))
                .map(|(i, e)| (i as f64 - s.neighbours[e] as f64).abs())
                .sum::<f64>()
                / s.neighbours.len() as f64
        };
        assert!(
            spread(&q) < 0.25 * spread(&skin),
            "{} vs {}",
            spread(&q),
            spread(&skin)
        );
    }
}
