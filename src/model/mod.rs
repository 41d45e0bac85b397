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
use crate::skin::order::{locality_order, permute_skin};
use crate::skin::{EdgeWeights, Skin};

mod validate;
pub(crate) use validate::{check_anchor, check_transform_counts};

/// The skin's mechanical parameters and the relaxation schedule: the rig file's `skin_params`
/// as read and written (every field optional there, defaulting to [`SkinParams::default`];
/// unknown fields refused; `rig::validate` checks the ranges). The fields past `check_every`
/// are extensions of the paper, each off at its default, so a rig without them behaves as the
/// paper's method.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkinParams {
    /// `k_a` (SPEC §5): the pull of each vertex toward its forward-mapped anchor `A_i`; > 0 and
    /// at most 1e15. Only its ratio to `edge_stiffness` matters.
    pub anchor_stiffness: f32,
    /// `k_e`: the stiffness of the springs along the skin's edges, in `[0, 1e15]`; 0: every
    /// vertex sits on its anchor.
    pub edge_stiffness: f32,
    /// A compressed spring's stiffness relative to a stretched one's, in `[0, 1]`; below 1 the
    /// skin resists stretching more than compression (the paper's compress ratio).
    pub compress_ratio: f32,
    /// Springs rest at `(1 - prestretch)` times their rest-skin length, in `[0, 1)`: above 0
    /// the skin is taut; at 0 the rest skin is a fixed point at the rest pose.
    pub prestretch: f32,
    /// `c_ij` of each spring: `"uniform"` (1) or `"area"` (by its triangles' area over its rest
    /// length squared, mean 1).
    pub edge_weights: EdgeWeights,
    /// Jacobi relaxation iterations per frame, at least 1; fewer run when `tolerance` is met.
    pub iterations: u32,
    /// Relaxation stops once its largest step is below this times the skin's mean rest edge
    /// length, a fraction `>= 0`; 0: always run all `iterations`.
    pub tolerance: f32,
    /// How often (in iterations, at least 1) the `tolerance` stop is checked, and after the
    /// last; each check is a reduction pass on the GPU.
    pub check_every: u32,
    /// Anchors within this distance (skin units, >= 0) of a seam between two components are
    /// softened, down to `seam_stiffness` x `anchor_stiffness` at the seam (`seams`); 0: off.
    pub seam_band: f32,
    /// The anchor stiffness right at a seam relative to elsewhere, in `(0, 1]`; read only when
    /// `seam_band` > 0.
    pub seam_stiffness: f32,
    /// Skin whose second-nearest component (one that moves differently) is less than this
    /// much (skin units, >= 0) farther than its nearest follows a blend of both (`anchor`);
    /// 0 turns it off.
    pub blend_band: f32,
    /// Projections of the skin onto its rest volume after the relaxation (`cpu::volume`),
    /// 0 to `cpu::volume::MAX_PROJECTIONS` (16); 0 turns the volume term off.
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
    /// `min(1, lbs_blend (1 − w_max))`, `w_max` the vertex's largest weight, `lbs_blend >= 0`
    /// (`Model::set_lbs_blend`, `cpu::forward_map`; glTF skins only, from their weights); 0: off.
    pub lbs_blend: f32,
    /// Skin nearer than this (skin units) at rest to other skin — not its own triangles' or
    /// its neighbours', nor skin facing its way (`skin::contact::rest_gaps`) — goes toward the
    /// glTF's LBS by at least `1 − gap / lbs_blend_gap` (with `lbs_blend` > 0; glTF skins of
    /// at most `skin::contact::REST_GAPS_MAX_VERTICES` vertices); 0: off.
    pub lbs_blend_gap: f32,
    /// Steps of skin–skin contact after the volume projections (`cpu::contact`): each pushes
    /// skin out of the skin it is entering (any skin size: the pairs are found each step by a
    /// hash of the triangles), at most `cpu::contact::MAX_STEPS` (16); 0 turns contact off.
    pub contact_steps: u32,
    /// How close (skin units, >= 0) two sheets of skin that were farther apart at rest may
    /// come; sheets nearer at rest may close to their rest gap (`skin::contact`); 0: no contact.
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
    /// One per muscle, in `Body::muscles` order; its slices are
    /// `slices[slice_base..slice_base + slice_count]`.
    pub muscles: Vec<MuscleGpu>,
    /// Every muscle's slices, muscle after muscle: the global slice numbering that muscle
    /// anchors and `SliceFrame` arrays use.
    pub slices: Vec<SliceGpu>,
    /// Per muscle, its rest length and rest slice radii (skin units), at the rest pose.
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
    /// Per welded vertex, the blend partner's virtual anchor (the vertex's own where none).
    pub anchors: Vec<VertexAnchor>,
    /// Per welded vertex, the weight `β` of `anchors`, in `[0, 0.5]`; 0: no blend.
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
    /// The anatomy; its component order (bones, stuffing, muscles) is what anchors index.
    pub body: Body,
    /// The welded skin, renumbered for locality when large (`skin.source_to_vertex` maps the
    /// file's vertices to it).
    pub skin: Skin,
    /// The rig's `skin_params`; the passes read the schedule (`iterations`, `check_every`,
    /// pass counts) here and the constants from the packed `*_params` below.
    pub params: SkinParams,
    /// The body's muscles packed for `slice_frames` (`PackedMuscles::new(&body)`).
    pub packed: PackedMuscles,
    /// One per welded skin vertex.
    pub anchors: Vec<VertexAnchor>,
    /// Per welded vertex, its anchor-stiffness multiplier (1, or less near seams: `seams`).
    pub anchor_weights: Vec<f32>,
    /// Per welded vertex, the virtual anchor it blends toward across a seam and the weight of
    /// that one (0, the entry repeating `anchors`, where it does not blend: `anchor`).
    pub blend_anchors: Vec<VertexAnchor>,
    /// Per welded vertex, the blend weight `β` of `blend_anchors`, in `[0, 0.5]`; 0: none.
    pub blend_weights: Vec<f32>,
    /// Every vertex's 1-ring springs (neighbour, rest length `r_ij`, stiffness `k_e c_ij`), in
    /// the skin's fixed neighbour order: one per entry of `skin.neighbours`, so vertex i's are
    /// `springs[spring_offsets()[i]..spring_offsets()[i + 1]]`.
    pub springs: Vec<Spring>,
    /// The relaxation's uniforms: `k_a`, compress ratio and the step threshold in skin units
    /// (`tolerance` x mean rest edge length).
    pub relax_params: RelaxParams,
    /// The volume projection's constants (used when `params.volume_projections > 0`).
    pub volume_params: VolumeParams,
    /// Rest positions as `vec4` (w = 1), the layout the passes use.
    pub rest_positions: Vec<[f32; 4]>,
    /// The skin's own LBS that the anchors are pulled toward (`skin_params.lbs_blend`,
    /// `Model::set_lbs_blend`): per welded vertex, its segments and blend-scaled weights;
    /// empty when off.
    pub lbs_influences: Vec<SkinInfluence>,
    /// Per welded vertex, four points: its rest position in the rest frame of each of its
    /// `lbs_influences` segments (`w` = 1; zero for an unused slot). Empty when off.
    pub lbs_local: Vec<[f32; 4]>,
    /// Per welded vertex, the triangles of other skin its volume clearance is measured
    /// against (CSR, `skin::clearance`); empty when `params.volume_clearance` is 0.
    pub clearance_offsets: Vec<u32>,
    /// The candidate triangles (indices into the skin's triangle list) that
    /// `clearance_offsets` indexes.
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
    /// Packs a body and skin whose vertices are already anchored (`anchors[i]` and the blend
    /// `blends` for welded vertex i): the one constructor, called by `anchor::build_model`,
    /// which then sets `volume_params.rest_volume` (0 here) from the CPU reference's own
    /// volume passes (`cpu::volume::enclosed_volume`; `cpu` sits above `model`).
    ///
    /// Skins of [`REORDER_MIN_VERTICES`] or more are renumbered for memory locality first,
    /// breadth-first from a far end ([`locality_order`]): `model.skin` and `model.anchors`
    /// then use the new welded numbering, and `skin.source_to_vertex` maps the input's
    /// vertices to it, so outputs in input order are unchanged.
    pub(crate) fn with_blends(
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
            Model::volume_setup(&skin, &params);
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
    fn volume_setup(skin: &Skin, params: &SkinParams) -> (VolumeParams, Vec<u32>, Vec<u32>) {
        let mut volume_params = VolumeParams {
            // Set by `anchor::build_model` (see `Model::with_blends`).
            rest_volume: 0.0,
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
            chunk_count: crate::layout::chunk_count(
                buckets as usize * crate::layout::NORMAL_CLASSES as usize,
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
    pub(crate) fn set_lbs_blend(&mut self, influences: &[Vec<(u32, f32)>], blend: f32) {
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

    /// The springs' CSR offsets: vertex i's springs are
    /// `springs[spring_offsets()[i]..spring_offsets()[i + 1]]`. One spring per 1-ring entry,
    /// so these are the skin's `neighbour_offsets`, kept once.
    pub fn spring_offsets(&self) -> &[u32] {
        &self.skin.neighbour_offsets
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

/// Skins with at least this many welded vertices are renumbered for locality when a model is
/// built ([`crate::skin::order::locality_order`]). Below it the positions (16 bytes a vertex)
/// fit a core's cache whatever the order, and small skins keep the numbering `Skin::new` gave
/// them.
pub const REORDER_MIN_VERTICES: usize = 32_768;
