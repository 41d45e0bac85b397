//! The one way to build a [`Model`]: validate the body, pack its muscles, anchor the skin at
//! the rest pose (or take the caller's anchors), pack everything into the flat arrays of
//! `layout`, and check the result with [`Model::validate`] — so a bad body, skin or given
//! anchor is an error naming it, never a panic, on either backend.
//!
//! What differs between callers is in [`BuildOptions`]: a rig with glTF skin weights passes
//! the bones each vertex may follow and the weights of `skin_params.lbs_blend`
//! ([`crate::rig::Rig::build_options`]); tests and benchmarks of the passes after anchoring
//! may pass the anchors themselves.

use crate::body::Body;
use crate::error::{Error, Result};
use crate::layout::VertexAnchor;
use crate::model::{check_anchor, Blends, Model, PackedMuscles, SkinParams};
use crate::skin::Skin;

use super::components::Components;
use super::{
    anchor_skin_with, rest_slice_frames, validate_anchor_inputs, validate_body, AnchorOptions,
    AnchorReport, BoneRestriction, FarReport,
};

/// How [`build_model`] attaches the skin. `BuildOptions::default()` anchors every vertex to
/// its nearest component, as the paper does, with no LBS blend.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildOptions {
    /// Per welded vertex, the bones it may follow (a rig's `skin.bones_by_weights`);
    /// `None`: any component.
    pub bones: Option<BoneRestriction>,
    /// Per skin file vertex, a glTF skin's weights as `(segment, weight)`, for
    /// `SkinParams::lbs_blend` (`Model::set_lbs_blend`); `None`: no LBS blend.
    pub lbs_weights: Option<Vec<Vec<(u32, f32)>>>,
    /// The virtual anchors given instead of found, one per welded vertex (in the skin's own
    /// numbering), without blends: for tests and benchmarks of the passes after anchoring.
    /// Nothing is searched (so not together with `bones`), and the report then holds only the
    /// vertex count; the body and skin are checked as for anchoring.
    pub anchors: Option<Vec<VertexAnchor>>,
}

/// Builds the model of `skin` over `body` (module docs): anchoring, packing, validation.
///
/// Errors, the same whether anchors are found or given: a body with bad indices, no
/// components or degenerate shapes; a skin with non-finite positions; options whose lists do
/// not have one entry per vertex; given anchors together with bones, or naming no component
/// or muscle section.
pub fn build_model(
    body: Body,
    skin: Skin,
    params: SkinParams,
    options: BuildOptions,
) -> Result<(Model, AnchorReport)> {
    validate_body(&body)?;
    check_options(&options, &skin)?;
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let anchor_options = AnchorOptions {
        bones: options.bones.as_ref(),
        blend_band: params.blend_band,
    };
    let (anchors, blends, report) = match options.anchors {
        Some(anchors) => {
            // Nothing is searched, but the body and skin are the same inputs as anchoring's.
            validate_anchor_inputs(&body, &packed, &frames, &skin.positions, anchor_options)?;
            Components::new(&body, &packed, &frames)?;
            given_anchors(anchors, &body, &packed)?
        }
        None => {
            let anchoring =
                anchor_skin_with(&body, &packed, &frames, &skin.positions, anchor_options)?;
            let blends = Blends {
                anchors: anchoring.blend_anchors,
                weights: anchoring.blend_weights,
            };
            (anchoring.anchors, blends, anchoring.report)
        }
    };
    let lbs_blend = params.lbs_blend;
    let mut model = Model::with_blends(body, skin, params, packed, anchors, blends);
    // The volume the projections aim at, exactly as the passes compute it at rest.
    model.volume_params.rest_volume = crate::cpu::volume::enclosed_volume(
        &model.rest_positions,
        &model.skin.triangles,
        &model.skin.triangle_offsets,
        &model.skin.vertex_triangles,
    );
    if let Some(weights) = &options.lbs_weights {
        model.set_lbs_blend(weights, lbs_blend);
    }
    model.validate()?;
    Ok((model, report))
}

/// The options' lists have one entry per vertex, and given anchors come without bones
/// (a restriction only steers a search there is then none of).
fn check_options(options: &BuildOptions, skin: &Skin) -> Result<()> {
    if let Some(weights) = &options.lbs_weights {
        let files = skin.source_to_vertex.len();
        if weights.len() != files {
            return Err(Error::input(
                "options.lbs_weights",
                format!(
                    "{} weight lists for a skin of {files} file vertices; give one per vertex",
                    weights.len()
                ),
            ));
        }
    }
    if let Some(anchors) = &options.anchors {
        if options.bones.is_some() {
            return Err(Error::input(
                "options",
                "both anchors and bones given; bones restrict the anchoring search, which \
                 given anchors skip: give one of them",
            ));
        }
        if anchors.len() != skin.vertex_count() {
            return Err(Error::input(
                "options.anchors",
                format!(
                    "{} anchors for a skin of {} welded vertices; give one per vertex",
                    anchors.len(),
                    skin.vertex_count()
                ),
            ));
        }
    }
    Ok(())
}

/// The caller's anchors (counted by [`check_options`]), each checked to name a component or
/// muscle section of the body, with no blends and a report of the count.
fn given_anchors(
    anchors: Vec<VertexAnchor>,
    body: &Body,
    packed: &PackedMuscles,
) -> Result<(Vec<VertexAnchor>, Blends, AnchorReport)> {
    for (i, a) in anchors.iter().enumerate() {
        check_anchor("options.anchors", i, a, body.rigids.len(), &packed.slices)?;
    }
    let blends = Blends::none(&anchors);
    let report = AnchorReport {
        vertices: anchors.len(),
        components: Vec::new(),
        failures: Vec::new(),
        reanchored: Vec::new(),
        far: FarReport {
            threshold: 0.0,
            count: 0,
            worst_distance: 0.0,
            worst_vertex: None,
        },
        blended: 0,
    };
    Ok((anchors, blends, report))
}
