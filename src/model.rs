//! Everything static that a frame needs, packed once into the flat arrays of `layout`: the
//! muscles and their slices, the virtual anchors, the springs and the triangle lists. The CPU
//! reference reads these slices directly; the GPU engine uploads them once.
//!
//! Per frame only the pose changes: `Model::frame_input` runs FK on the CPU and gives the segment
//! world transforms (for the muscles' attachment points) and, per rigid component, the map from
//! its parameters to world space.

use glam::{Affine3A, Vec3};

use crate::body::{Body, MuscleRest, Pose};
use crate::layout::{Affine34, MuscleGpu, RelaxParams, SliceFrame, SliceGpu, Spring, VertexAnchor};
use crate::math::v4;
use crate::skin::{EdgeWeights, Skin};

/// The skin's mechanical parameters and the relaxation schedule (rig file `skin_params`).
#[derive(Clone, Debug, PartialEq)]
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
            let world = |a: &crate::body::Attachment| rest_world[a.segment].transform_point3(a.local);
            let [o1, o2] = [world(&m.origins[0]), world(&m.origins[1])];
            let [i1, i2] = [world(&m.insertions[0]), world(&m.insertions[1])];
            let rest = MuscleRest::compute(m, o1, o2, i1, i2);
            let slice_base = slices.len() as u32;
            for k in 0..m.slices {
                let off = m.offset.get(k).copied().unwrap_or(Vec3::ZERO);
                let twist = m.twist.get(k).copied().unwrap_or(0.0);
                let end = if k == 0 || k + 1 == m.slices { 1.0 } else { 0.0 };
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
                segments: [m.origins[0].segment, m.origins[1].segment, m.insertions[0].segment, m.insertions[1].segment]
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
        PackedMuscles { muscles, slices, rest: rests }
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
    pub fn new(body: &Body, pose: &Pose) -> FrameInput {
        let (world, clamps) = body.skeleton.forward_kinematics(pose);
        FrameInput::from_segment_world(body, &world, clamps)
    }

    pub fn from_segment_world(body: &Body, world: &[Affine3A], clamps: Vec<crate::body::Clamp>) -> FrameInput {
        FrameInput {
            segment_world: world.iter().map(Affine34::from_affine).collect(),
            component_world: body.rigid_world(world).iter().map(Affine34::from_affine).collect(),
            clamps,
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
    /// CSR springs: vertex i's are `springs[spring_offsets[i]..spring_offsets[i+1]]`.
    pub spring_offsets: Vec<u32>,
    pub springs: Vec<Spring>,
    pub relax_params: RelaxParams,
    /// Rest positions as `vec4` (w = 1), the layout the passes use.
    pub rest_positions: Vec<[f32; 4]>,
}

impl Model {
    /// Packs a body and skin whose vertices are already anchored (`anchors[i]` for welded vertex i).
    pub fn new(body: Body, skin: Skin, params: SkinParams, packed: PackedMuscles, anchors: Vec<VertexAnchor>) -> Model {
        assert_eq!(anchors.len(), skin.vertex_count(), "one anchor per welded vertex");
        let weights = skin.edge_weights(params.edge_weights);
        let springs = skin
            .neighbours
            .iter()
            .zip(&skin.rest_lengths)
            .zip(&weights)
            .map(|((&j, &r), &c)| Spring {
                neighbour: j,
                rest_length: (1.0 - params.prestretch) * r,
                stiffness: params.edge_stiffness * c,
            })
            .collect();
        let relax_params = RelaxParams {
            vertex_count: skin.vertex_count() as u32,
            anchor_stiffness: params.anchor_stiffness,
            compress_ratio: params.compress_ratio,
            step_threshold: params.tolerance * skin.mean_edge_length(),
        };
        let rest_positions = skin.positions.iter().map(|p| v4(*p, 1.0)).collect();
        let anchor_weights = crate::seams::seam_weights(&skin, &anchors, &packed, body.rigids.len(), params.seam_band, params.seam_stiffness);
        Model {
            spring_offsets: skin.neighbour_offsets.clone(),
            springs,
            relax_params,
            rest_positions,
            anchor_weights,
            body,
            skin,
            params,
            packed,
            anchors,
        }
    }

    pub fn vertex_count(&self) -> usize {
        self.skin.vertex_count()
    }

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
