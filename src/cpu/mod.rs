//! The CPU reference: one module per GPU pass, with the shader's name, formulas and order of
//! operations (SPEC §5). Functions take the flat arrays of `layout` in binding order so that
//! each can be read side by side with its `.wgsl` twin. Loops run in parallel over vertices
//! where that pays; every output element depends only on the inputs, so results are the same
//! for any thread count.

pub mod contact;
pub mod forward_map;
pub mod normals;
pub mod relax;
pub mod slice_frames;
pub mod volume;

pub use forward_map::forward_map;
pub use normals::normals;
pub use relax::{relax, residual};
pub use slice_frames::slice_frames;

use crate::error::Result;
use crate::frame::Frame;
use crate::layout::SliceFrame;
use crate::model::{FrameInput, Model};

/// The first two passes of a frame: slice_frames into `frames` (one per slice) and
/// forward_map into `anchors` (the world-space virtual anchors, one per vertex).
pub fn virtual_anchors(
    model: &Model,
    input: &FrameInput,
    frames: &mut [SliceFrame],
    anchors: &mut [[f32; 4]],
) {
    let p = &model.packed;
    slice_frames(&input.segment_world, &p.muscles, &p.slices, frames);
    model_forward_map(model, input, frames, anchors);
}

/// The forward_map pass of `model` at `input` from the given slice frames, into `anchors`
/// (one per vertex): [`forward_map()`] with the model's arrays, in binding order.
pub fn model_forward_map(
    model: &Model,
    input: &FrameInput,
    frames: &[SliceFrame],
    anchors: &mut [[f32; 4]],
) {
    forward_map(
        &input.component_world,
        frames,
        &model.anchors,
        &model.anchor_weights,
        &model.blend_anchors,
        &model.blend_weights,
        &input.segment_world,
        &model.lbs_influences,
        &model.lbs_local,
        anchors,
    );
}

/// One whole frame on the CPU: slice_frames, forward_map, relax (starting from `x = A`), the
/// volume projections, the contact steps (then the projections again), normals.
/// `iterations` overrides the model's schedule when given.
///
/// The model is checked first (`Model::validate`) and so is the input (`Model::check_input`),
/// so a bad hand-built model or a frame input with the wrong number of transforms is the same
/// error here as from `gpu::Engine`, not a panic. The checks cost a few linear passes over
/// the model's arrays on every call; a caller deforming many frames of one model should use
/// `backend::Deformer`, which validates the model once when it opens and then checks only
/// each input.
pub fn frame(model: &Model, input: &FrameInput, iterations: Option<u32>) -> Result<Frame> {
    model.validate()?;
    model.check_input(input)?;
    Ok(frame_checked(model, input, iterations))
}

/// [`frame()`] without its checks: `model` must have passed `Model::validate` and `input`
/// `Model::check_input` (else it may panic). The same numbers as [`frame()`].
pub(crate) fn frame_checked(model: &Model, input: &FrameInput, iterations: Option<u32>) -> Frame {
    let mut frames = vec![SliceFrame::default(); model.packed.slices.len()];
    let mut anchors = vec![[0.0f32; 4]; model.vertex_count()];
    virtual_anchors(model, input, &mut frames, &mut anchors);

    let mut x = anchors.clone();
    let mut scratch = Vec::new();
    let outcome = relax(
        &model.relax_params,
        &anchors,
        model.spring_offsets(),
        &model.springs,
        &mut x,
        &mut scratch,
        iterations.unwrap_or(model.params.iterations),
        model.params.check_every,
    );

    volume::project_model_volume(model, &anchors, &mut x);
    if model.contact_steps() > 0 {
        contact::resolve_contact(model, &mut x);
        volume::project_model_volume(model, &anchors, &mut x);
    }

    let mut n = vec![[0.0f32; 4]; model.vertex_count()];
    normals(
        &x,
        &model.skin.triangles,
        &model.skin.triangle_offsets,
        &model.skin.vertex_triangles,
        &mut n,
    );
    Frame {
        slice_frames: frames,
        anchors,
        positions: x,
        normals: n,
        relax: outcome,
        pass_ms: None,
    }
}
