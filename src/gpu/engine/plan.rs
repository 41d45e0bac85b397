//! Buffer planning: every buffer an engine binds is sized and checked against the device's
//! limits before anything is created, so a skin too large fails with the buffer's name and
//! what to do instead of a validation error. The springs are not among them: they are split
//! into as many buffers as the limits need (`super::chunks`).

use super::{RelaxRun, SliceFrame, VertexAnchor, ARGS_SLOT_BYTES};
use crate::cpu::relax::LANES;
use crate::error::{Error, Result};
use crate::model::Model;

/// The buffer limits the engine checks before it creates anything.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferLimits {
    /// The largest storage buffer binding, in bytes (128 MiB on lavapipe).
    pub max_storage_buffer_binding_size: u64,
    /// The largest buffer the device creates, in bytes; a binding also fits under it.
    pub max_buffer_size: u64,
}

impl BufferLimits {
    /// The buffer limits of a device's `limits`.
    pub fn of(limits: &wgpu::Limits) -> BufferLimits {
        BufferLimits {
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
            max_buffer_size: limits.max_buffer_size,
        }
    }

    /// The tighter of two sets of limits.
    pub fn min(self, other: BufferLimits) -> BufferLimits {
        BufferLimits {
            max_storage_buffer_binding_size: self
                .max_storage_buffer_binding_size
                .min(other.max_storage_buffer_binding_size),
            max_buffer_size: self.max_buffer_size.min(other.max_buffer_size),
        }
    }
}

/// The size of every buffer an engine binds, checked before any is created.
pub(super) struct BufferPlan {
    items: Vec<(String, u64, String)>,
    pub(super) frames: u64,
}

impl BufferPlan {
    pub(super) fn new(model: &Model, schedule: &RelaxRun) -> BufferPlan {
        let v = model.vertex_count() as u64;
        let per_vertex_advice = |bytes_per: u64| {
            format!("decimate or split the skin (each vertex needs {bytes_per} bytes here), use an adapter with larger storage bindings (`sinew info`), or --backend cpu")
        };
        let frames =
            model.packed.slices.len().max(1) as u64 * std::mem::size_of::<SliceFrame>() as u64;
        let mut items = vec![
            (format!("skin positions ({v} vertices x 16 bytes)"), 16 * v, per_vertex_advice(16)),
            (format!("virtual anchors ({v} vertices x 16 bytes)"), v * std::mem::size_of::<VertexAnchor>() as u64, per_vertex_advice(16)),
            (format!("spring blocks ({} blocks of {} vertices)", v.div_ceil(LANES as u64), LANES), 8 * v.div_ceil(LANES as u64).max(1), per_vertex_advice(1)),
            (format!("anchor weights ({v} vertices x 4 bytes)"), 4 * v.max(1), per_vertex_advice(4)),
            (format!("blend anchors ({v} vertices x 16 bytes)"), v * std::mem::size_of::<VertexAnchor>() as u64, per_vertex_advice(16)),
            (format!("blend weights ({v} vertices x 4 bytes)"), 4 * v.max(1), per_vertex_advice(4)),
            (
                format!("triangles ({} x 12 bytes)", model.skin.triangles.len()),
                12 * model.skin.triangles.len().max(1) as u64,
                "decimate or split the skin, use an adapter with larger storage bindings, or --backend cpu".into(),
            ),
            (format!("vertex triangles ({} entries)", model.skin.vertex_triangles.len()), 4 * model.skin.vertex_triangles.len().max(1) as u64, per_vertex_advice(12)),
            (format!("slice frames ({} slices)", model.packed.slices.len()), frames, "use fewer muscle slices".into()),
            (format!("muscles ({})", model.packed.muscles.len()), 112 * model.packed.muscles.len().max(1) as u64, "use fewer muscles".into()),
            (format!("segment transforms ({})", model.body.skeleton.len()), 48 * model.body.skeleton.len().max(1) as u64, "use fewer segments".into()),
            (format!("component transforms ({})", model.body.rigids.len()), 48 * model.body.rigids.len().max(1) as u64, "use fewer components".into()),
            (
                format!("indirect dispatch arguments ({} iterations)", schedule.iterations),
                schedule.slot_count() * ARGS_SLOT_BYTES,
                "ask for fewer relax iterations per frame".into(),
            ),
        ];
        if !model.clearance_triangles.is_empty() {
            items.push((format!("clearance triangles ({} entries)", model.clearance_triangles.len()), 4 * model.clearance_triangles.len() as u64, "lower skin_params.volume_clearance (fewer candidates), set it to 0, or use --backend cpu".into()));
        }
        if model.contact_steps() > 0 {
            let t = model.skin.triangles.len() as u64;
            let advice = "set skin_params.contact_steps to 0 for a skin this large, decimate it, or use --backend cpu";
            items.push((
                format!("contact cell corners ({t} triangles x 16 bytes)"),
                16 * t.max(1),
                advice.into(),
            ));
            items.push((
                format!("contact cell planes ({t} triangles x 16 bytes)"),
                16 * t.max(1),
                advice.into(),
            ));
            let entries = crate::layout::table_entries(&model.contact_params) as u64;
            items.push((
                format!("contact hash table ({entries} entries x 4 bytes)"),
                4 * (entries + 1),
                advice.into(),
            ));
        }
        if !model.lbs_influences.is_empty() {
            items.push((
                format!("LBS influences ({v} vertices x 32 bytes)"),
                32 * v,
                per_vertex_advice(32),
            ));
            items.push((format!("LBS local points ({v} vertices x 64 bytes)"), 64 * v, "set skin_params.lbs_blend to 0 for a skin this large, decimate or split it, or use --backend cpu".into()));
        }
        items.sort_by_key(|i| std::cmp::Reverse(i.1));
        BufferPlan { items, frames }
    }

    pub(super) fn check(&self, limits: &BufferLimits) -> Result<()> {
        for (what, size, advice) in &self.items {
            check_binding(limits, what, *size, advice)?;
        }
        Ok(())
    }
}

/// A buffer bound whole must fit both the binding limit and the buffer limit.
pub(super) fn check_binding(
    limits: &BufferLimits,
    what: &str,
    size: u64,
    advice: &str,
) -> Result<()> {
    let (limit, available) = if limits.max_storage_buffer_binding_size <= limits.max_buffer_size {
        (
            "max_storage_buffer_binding_size",
            limits.max_storage_buffer_binding_size,
        )
    } else {
        ("max_buffer_size", limits.max_buffer_size)
    };
    if size > available {
        return Err(Error::Limit {
            what: what.to_string(),
            needed: size,
            limit,
            available,
            advice: advice.to_string(),
        });
    }
    Ok(())
}
