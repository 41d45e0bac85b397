//! The model's indices checked before any frame, on either backend: every index a pass follows
//! must be in range, so a model built by hand (or a bug upstream) is an error naming the entry
//! — the same error from the CPU reference as from the GPU engine — rather than a panic on the
//! CPU or a read of the wrong vertex on the GPU.

use crate::error::{Error, Result};
use crate::layout::{SliceGpu, VertexAnchor};
use crate::model::{FrameInput, Model};

impl Model {
    /// Checks every index the frame's passes follow (see the module doc). Both backends call
    /// it: `gpu::Engine` before uploading, `cpu::frame` before every frame (and
    /// `backend::Deformer` once when it opens the CPU reference); `anchor::build_model` calls
    /// it on every model it makes.
    pub fn validate(&self) -> Result<()> {
        validate_model(self)
    }

    /// Checks that `input` has one transform per segment and per rigid component of this
    /// model's body: the check both backends make on every frame input (`cpu::frame`,
    /// `backend::Deformer`, `gpu::Engine`), with the same error.
    pub fn check_input(&self, input: &FrameInput) -> Result<()> {
        check_transform_counts(input, self.body.skeleton.len(), self.body.rigids.len())
    }
}

/// [`Model::check_input`] against counts stored apart from the model (the GPU engine keeps
/// only its body's segment and rigid-component counts).
pub(crate) fn check_transform_counts(
    input: &FrameInput,
    segment_count: usize,
    component_count: usize,
) -> Result<()> {
    if input.segment_world.len() != segment_count {
        return Err(Error::input(
            "frame input: segment_world",
            format!(
                "{} transforms given, the body has {} segments",
                input.segment_world.len(),
                segment_count
            ),
        ));
    }
    if input.component_world.len() != component_count {
        return Err(Error::input(
            "frame input: component_world",
            format!(
                "{} transforms given, the body has {} rigid components",
                input.component_world.len(),
                component_count
            ),
        ));
    }
    Ok(())
}

fn validate_model(model: &Model) -> Result<()> {
    let v = model.vertex_count();
    if v == 0 {
        return Err(Error::input(
            "model.skin",
            "the skin has no vertices; there is nothing to deform",
        ));
    }
    if v > u32::MAX as usize / 2 {
        return Err(Error::input(
            "model.skin",
            format!("{v} vertices do not fit 32-bit indices"),
        ));
    }
    skin_indices(model)?;
    per_vertex_lengths(model)?;
    volume_and_contact(model)?;
    lbs_influences(model)?;
    anchors_and_muscles(model)
}

/// `offsets` is a CSR index of the skin's vertices over `len` entries.
fn csr(model: &Model, name: &str, offsets: &[u32], len: usize) -> Result<()> {
    let v = model.vertex_count();
    if offsets.len() != v + 1
        || offsets[0] != 0
        || offsets[v] as usize != len
        || offsets.windows(2).any(|w| w[0] > w[1])
    {
        return Err(Error::input(
            format!("model.{name}"),
            format!("not a CSR index of {v} vertices over {len} entries"),
        ));
    }
    Ok(())
}

/// The springs and the triangles: every vertex and triangle they name exists.
fn skin_indices(model: &Model) -> Result<()> {
    let v = model.vertex_count();
    csr(
        model,
        "skin.neighbour_offsets",
        model.spring_offsets(),
        model.springs.len(),
    )?;
    csr(
        model,
        "skin.triangle_offsets",
        &model.skin.triangle_offsets,
        model.skin.vertex_triangles.len(),
    )?;
    if let Some(e) = model.springs.iter().position(|s| s.neighbour as usize >= v) {
        return Err(Error::input(
            format!("model.springs[{e}].neighbour"),
            format!(
                "{} is not a vertex (the skin has {v})",
                model.springs[e].neighbour
            ),
        ));
    }
    if let Some(t) = model
        .skin
        .triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= v))
    {
        return Err(Error::input(
            format!("model.skin.triangles[{t}]"),
            format!("{:?} names a vertex past {v}", model.skin.triangles[t]),
        ));
    }
    let tri = model.skin.triangles.len();
    if let Some(e) = model
        .skin
        .vertex_triangles
        .iter()
        .position(|&t| t as usize >= tri)
    {
        return Err(Error::input(
            format!("model.skin.vertex_triangles[{e}]"),
            format!(
                "no triangle {} (there are {tri})",
                model.skin.vertex_triangles[e]
            ),
        ));
    }
    Ok(())
}

/// The per-vertex arrays of the anchoring have one entry a vertex.
fn per_vertex_lengths(model: &Model) -> Result<()> {
    let v = model.vertex_count();
    for (what, len) in [
        ("model.anchors", model.anchors.len()),
        ("model.anchor_weights", model.anchor_weights.len()),
        ("model.blend_anchors", model.blend_anchors.len()),
        ("model.blend_weights", model.blend_weights.len()),
    ] {
        if len != v {
            return Err(Error::input(
                what,
                format!("{len} entries for {v} vertices"),
            ));
        }
    }
    Ok(())
}

/// The volume clearance's candidates and the contact's rest data fit the skin.
fn volume_and_contact(model: &Model) -> Result<()> {
    let v = model.vertex_count();
    let tri = model.skin.triangles.len();
    if model.volume_params.clearance > 0.0 {
        csr(
            model,
            "clearance_offsets",
            &model.clearance_offsets,
            model.clearance_triangles.len(),
        )?;
        if let Some(e) = model
            .clearance_triangles
            .iter()
            .position(|&t| t as usize >= tri)
        {
            return Err(Error::input(
                format!("model.clearance_triangles[{e}]"),
                format!(
                    "no triangle {} (there are {tri})",
                    model.clearance_triangles[e]
                ),
            ));
        }
    }
    let contact_on = !model.contact_rest_normals.is_empty();
    for (name, list) in [
        ("model.contact_rest", &model.contact_rest),
        ("model.contact_rest_normals", &model.contact_rest_normals),
    ] {
        if contact_on && list.len() != v {
            return Err(Error::input(
                name,
                format!("{} entries for {v} vertices", list.len()),
            ));
        }
    }
    let p = &model.contact_params;
    if contact_on
        && (p.vertex_count as usize != v
            || p.triangle_count as usize != tri
            || !p.buckets.is_power_of_two()
            || p.chunk_count != crate::layout::chunk_count(crate::layout::table_entries(p)))
    {
        return Err(Error::input(
            "model.contact_params",
            format!(
                "{p:?} does not describe this skin ({v} vertices, {tri} triangles); build the \
                 model again"
            ),
        ));
    }
    Ok(())
}

/// The skin's own LBS: one influence and four local points a vertex, segments that exist.
fn lbs_influences(model: &Model) -> Result<()> {
    let v = model.vertex_count();
    let segments = model.body.skeleton.len();
    if !model.lbs_influences.is_empty() {
        if model.lbs_influences.len() != v || model.lbs_local.len() != 4 * v {
            return Err(Error::input(
                "model.lbs_influences",
                format!(
                    "{} influences and {} local points for {v} vertices (one and four each)",
                    model.lbs_influences.len(),
                    model.lbs_local.len()
                ),
            ));
        }
        if let Some(i) = model
            .lbs_influences
            .iter()
            .position(|e| (0..4).any(|k| e.weights[k] > 0.0 && e.segments[k] as usize >= segments))
        {
            return Err(Error::input(
                format!("model.lbs_influences[{i}]"),
                format!("names a segment past the body's {segments}"),
            ));
        }
    }
    Ok(())
}

/// Every anchor names a component or a muscle section; muscles and slices name each other.
fn anchors_and_muscles(model: &Model) -> Result<()> {
    let segments = model.body.skeleton.len();
    let slices = &model.packed.slices;
    let muscles = &model.packed.muscles;
    let all_anchors = [
        ("model.anchors", &model.anchors),
        ("model.blend_anchors", &model.blend_anchors),
    ]
    .into_iter()
    .flat_map(|(name, list)| list.iter().enumerate().map(move |(i, a)| (name, i, a)));
    for (name, i, a) in all_anchors {
        check_anchor(name, i, a, model.body.rigids.len(), slices)?;
    }
    for (i, m) in muscles.iter().enumerate() {
        let bad_segment = m
            .segments
            .iter()
            .chain([&m.fallback_segment])
            .any(|&s| s as usize >= segments);
        let bad_slices =
            (m.slice_base + m.slice_count) as usize > slices.len() || m.slice_count < 2;
        if bad_segment || bad_slices {
            return Err(Error::input(
                format!("model.packed.muscles[{i}]"),
                "segment or slice range out of bounds",
            ));
        }
    }
    if let Some(s) = slices
        .iter()
        .position(|s| s.muscle as usize >= muscles.len())
    {
        return Err(Error::input(
            format!("model.packed.slices[{s}].muscle"),
            "no such muscle",
        ));
    }
    Ok(())
}

/// Anchor `i` of the list `name` names a rigid component below `rigids` or a muscle section
/// (slices k and k+1 of one muscle) of `slices`; otherwise an error naming the entry. Also
/// checked on given anchors before a model is packed (`anchor::build_model`).
pub(crate) fn check_anchor(
    name: &str,
    i: usize,
    a: &VertexAnchor,
    rigids: usize,
    slices: &[SliceGpu],
) -> Result<()> {
    let k = a.index() as usize;
    let ok = if a.is_muscle() {
        // A section is slices k and k+1 of one muscle.
        k + 1 < slices.len() && slices[k].muscle == slices[k + 1].muscle
    } else {
        k < rigids
    };
    if ok {
        return Ok(());
    }
    let what = if a.is_muscle() {
        "muscle section"
    } else {
        "rigid component"
    };
    Err(Error::input(
        format!("{name}[{i}]"),
        format!("no {what} {k}"),
    ))
}
