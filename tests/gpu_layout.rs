//! The WGSL side against the Rust side, without a GPU: every assembled shader string (exactly
//! what the engine hands to the device) parses and validates with naga; every struct that
//! crosses to the GPU has the size and member offsets naga reflects for its WGSL twin; every
//! storage array's stride is the Rust element size; and the pipeline table's bindings are the
//! shaders' bindings, in order and kind.

use std::mem::{offset_of, size_of};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use sinew::gpu::pipelines::{BindingKind, PIPELINES};
use sinew::gpu::schedule::ControlGpu;
use sinew::layout::{
    Affine34, ContactParams, MuscleGpu, PatchParams, RelaxChunk, RelaxParams, SkinInfluence,
    SliceFrame, SliceGpu, Spring, VertexAnchor, VolumeParams,
};

fn parse(name: &str, source: &str) -> naga::Module {
    naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(source)))
}

#[test]
fn every_assembled_shader_validates() {
    assert_eq!(PIPELINES.len(), 19);
    for decl in &PIPELINES {
        let module = parse(decl.name, decl.source);
        // No optional capabilities: the shaders must run on any adapter wgpu offers.
        Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}.wgsl: {}", decl.name, e.emit_to_string(decl.source)));
        assert!(
            decl.source.starts_with(sinew::gpu::pipelines::COMMON_WGSL),
            "{} does not start with common.wgsl",
            decl.name
        );
        let entry: Vec<&str> = module
            .entry_points
            .iter()
            .map(|e| e.name.as_str())
            .collect();
        assert_eq!(entry, ["main"], "{}: entry points", decl.name);
        assert_eq!(module.entry_points[0].stage, naga::ShaderStage::Compute);
    }
}

/// A WGSL struct, its Rust twin's size, and [(WGSL member, Rust offset)].
type Mirror = (&'static str, usize, Vec<(&'static str, usize)>);

/// The mirror of Rust struct `T`: the WGSL struct has `T`'s name (its last path segment), so a
/// struct renamed on one side only fails `mirror_structs_match_naga_layout`.
fn mirror<T>(members: Vec<(&'static str, usize)>) -> Mirror {
    let name = std::any::type_name::<T>().rsplit("::").next().unwrap();
    (name, size_of::<T>(), members)
}

/// Every mirror struct.
fn mirrors() -> Vec<Mirror> {
    vec![
        mirror::<Affine34>(vec![
            ("r0", offset_of!(Affine34, rows)),
            ("r1", offset_of!(Affine34, rows) + 16),
            ("r2", offset_of!(Affine34, rows) + 32),
        ]),
        mirror::<SkinInfluence>(vec![
            ("segments", offset_of!(SkinInfluence, segments)),
            ("weights", offset_of!(SkinInfluence, weights)),
        ]),
        mirror::<MuscleGpu>(vec![
            ("origin1", offset_of!(MuscleGpu, origin1)),
            ("origin2", offset_of!(MuscleGpu, origin2)),
            ("insertion1", offset_of!(MuscleGpu, insertion1)),
            ("insertion2", offset_of!(MuscleGpu, insertion2)),
            ("segments", offset_of!(MuscleGpu, segments)),
            ("slice_base", offset_of!(MuscleGpu, slice_base)),
            ("slice_count", offset_of!(MuscleGpu, slice_count)),
            ("fallback_segment", offset_of!(MuscleGpu, fallback_segment)),
            ("_pad0", offset_of!(MuscleGpu, _pad0)),
            ("rest_length", offset_of!(MuscleGpu, rest_length)),
            ("volume_exponent", offset_of!(MuscleGpu, volume_exponent)),
            ("_pad1", offset_of!(MuscleGpu, _pad1)),
        ]),
        mirror::<SliceGpu>(vec![
            ("offset_u", offset_of!(SliceGpu, offset_u)),
            ("rest_twist_end", offset_of!(SliceGpu, rest_twist_end)),
            ("muscle", offset_of!(SliceGpu, muscle)),
            ("_pad", offset_of!(SliceGpu, _pad)),
        ]),
        mirror::<SliceFrame>(vec![
            ("center", offset_of!(SliceFrame, center)),
            ("x_axis", offset_of!(SliceFrame, x_axis)),
            ("y_axis", offset_of!(SliceFrame, y_axis)),
            ("corners", offset_of!(SliceFrame, corners)),
        ]),
        mirror::<VertexAnchor>(vec![
            ("q", offset_of!(VertexAnchor, q)),
            ("code", offset_of!(VertexAnchor, code)),
        ]),
        mirror::<Spring>(vec![
            ("neighbour", offset_of!(Spring, neighbour)),
            ("rest_length", offset_of!(Spring, rest_length)),
            ("stiffness", offset_of!(Spring, stiffness)),
        ]),
        mirror::<RelaxParams>(vec![
            ("vertex_count", offset_of!(RelaxParams, vertex_count)),
            (
                "anchor_stiffness",
                offset_of!(RelaxParams, anchor_stiffness),
            ),
            ("compress_ratio", offset_of!(RelaxParams, compress_ratio)),
            ("step_threshold", offset_of!(RelaxParams, step_threshold)),
        ]),
        mirror::<PatchParams>(vec![
            ("iterations", offset_of!(PatchParams, iterations)),
            ("rings", offset_of!(PatchParams, rings)),
            ("stride", offset_of!(PatchParams, stride)),
            ("patch_count", offset_of!(PatchParams, patch_count)),
            ("writes_step", offset_of!(PatchParams, writes_step)),
            ("_pad0", offset_of!(PatchParams, _pad)),
            ("_pad1", offset_of!(PatchParams, _pad) + 4),
            ("_pad2", offset_of!(PatchParams, _pad) + 8),
        ]),
        mirror::<RelaxChunk>(vec![
            ("first_vertex", offset_of!(RelaxChunk, first_vertex)),
            ("vertex_end", offset_of!(RelaxChunk, vertex_end)),
            ("spring_base", offset_of!(RelaxChunk, spring_base)),
            ("_pad", offset_of!(RelaxChunk, _pad)),
        ]),
        mirror::<VolumeParams>(vec![
            ("rest_volume", offset_of!(VolumeParams, rest_volume)),
            ("stiffness", offset_of!(VolumeParams, stiffness)),
            ("partial_count", offset_of!(VolumeParams, partial_count)),
            ("vertex_count", offset_of!(VolumeParams, vertex_count)),
            ("locality", offset_of!(VolumeParams, locality)),
            ("clearance", offset_of!(VolumeParams, clearance)),
            ("_pad1", offset_of!(VolumeParams, _pad1)),
            ("_pad2", offset_of!(VolumeParams, _pad2)),
        ]),
        mirror::<ContactParams>(vec![
            ("vertex_count", offset_of!(ContactParams, vertex_count)),
            ("triangle_count", offset_of!(ContactParams, triangle_count)),
            ("buckets", offset_of!(ContactParams, buckets)),
            ("chunk_count", offset_of!(ContactParams, chunk_count)),
            ("thickness", offset_of!(ContactParams, thickness)),
            ("memory", offset_of!(ContactParams, memory)),
            ("reach", offset_of!(ContactParams, reach)),
            ("stiffness", offset_of!(ContactParams, stiffness)),
        ]),
        mirror::<ControlGpu>(vec![
            ("residual_bits", offset_of!(ControlGpu, residual_bits)),
            ("iterations", offset_of!(ControlGpu, iterations)),
            ("residual", offset_of!(ControlGpu, residual)),
            ("converged", offset_of!(ControlGpu, converged)),
            ("checks", offset_of!(ControlGpu, checks)),
            ("total_iterations", offset_of!(ControlGpu, total_iterations)),
            ("check_every", offset_of!(ControlGpu, check_every)),
            ("early_stop", offset_of!(ControlGpu, early_stop)),
            ("check_count", offset_of!(ControlGpu, check_count)),
            ("workgroups_x", offset_of!(ControlGpu, workgroups_x)),
            ("workgroups_y", offset_of!(ControlGpu, workgroups_y)),
            ("_pad", offset_of!(ControlGpu, _pad)),
        ]),
    ]
}

/// The struct named `name` in `module`: (span, [(member, offset)]).
fn reflect(module: &naga::Module, name: &str) -> Option<(u32, Vec<(String, u32)>)> {
    module
        .types
        .iter()
        .find_map(|(_, ty)| match (&ty.name, &ty.inner) {
            (Some(n), naga::TypeInner::Struct { members, span }) if n == name => Some((
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
            )),
            _ => None,
        })
}

#[test]
fn mirror_structs_match_naga_layout() {
    let module = parse("common", sinew::gpu::pipelines::COMMON_WGSL);
    for (name, size, members) in mirrors() {
        let (span, reflected) =
            reflect(&module, name).unwrap_or_else(|| panic!("common.wgsl has no struct {name}"));
        assert_eq!(
            span as usize, size,
            "{name}: WGSL size {span}, Rust size {size}"
        );
        let expected: Vec<(String, u32)> = members
            .iter()
            .map(|(m, o)| (m.to_string(), *o as u32))
            .collect();
        assert_eq!(
            reflected, expected,
            "{name}: members (name, offset) differ between WGSL and Rust"
        );
    }
    // Every struct common.wgsl declares is one of them: none without a Rust twin.
    let mirrored: Vec<&str> = mirrors().iter().map(|m| m.0).collect();
    for (_, ty) in module.types.iter() {
        if let (Some(n), naga::TypeInner::Struct { .. }) = (&ty.name, &ty.inner) {
            assert!(
                mirrored.contains(&n.as_str()),
                "common.wgsl's struct {n} has no Rust mirror here"
            );
        }
    }
    // Every shader sees the same layout (common.wgsl is their prefix, but check what they compile).
    for decl in &PIPELINES {
        let module = parse(decl.name, decl.source);
        for (name, size, _) in mirrors() {
            if let Some((span, _)) = reflect(&module, name) {
                assert_eq!(span as usize, size, "{}: {name}", decl.name);
            }
        }
    }
}

/// Rust byte size of the element of a bound runtime array, by the WGSL element type.
fn rust_element_size(module: &naga::Module, base: naga::Handle<naga::Type>) -> usize {
    let ty = &module.types[base];
    match (&ty.name, &ty.inner) {
        (Some(n), naga::TypeInner::Struct { .. }) => mirrors()
            .iter()
            .find(|m| m.0 == n)
            .map(|m| m.1)
            .unwrap_or_else(|| panic!("no mirror for {n}")),
        (
            _,
            naga::TypeInner::Vector {
                size: naga::VectorSize::Quad,
                scalar,
            },
        ) if scalar.width == 4 => 16,
        (
            _,
            naga::TypeInner::Vector {
                size: naga::VectorSize::Bi,
                scalar,
            },
        ) if scalar.width == 4 => 8,
        (_, naga::TypeInner::Scalar(s)) if s.width == 4 => 4,
        // The contact hash's counters: u32 counted by integer atomics.
        (_, naga::TypeInner::Atomic(s)) if s.width == 4 => 4,
        other => panic!("unexpected array element {other:?}"),
    }
}

#[test]
fn bindings_match_the_pipeline_table() {
    let mut arrays = 0;
    for decl in &PIPELINES {
        let module = parse(decl.name, decl.source);
        let mut bound: Vec<(u32, BindingKind)> = Vec::new();
        for (_, var) in module.global_variables.iter() {
            let Some(binding) = &var.binding else {
                continue;
            };
            assert_eq!(
                binding.group, 0,
                "{}: {:?} not in group 0",
                decl.name, var.name
            );
            let kind = match var.space {
                naga::AddressSpace::Uniform => BindingKind::Uniform,
                naga::AddressSpace::Storage { access }
                    if access.contains(naga::StorageAccess::STORE) =>
                {
                    BindingKind::ReadWrite
                }
                naga::AddressSpace::Storage { .. } => BindingKind::ReadOnly,
                other => panic!("{}: unexpected address space {other:?}", decl.name),
            };
            bound.push((binding.binding, kind));
            // A runtime-sized array must stride like the Rust slice uploaded into it.
            if let naga::TypeInner::Array { base, stride, .. } = module.types[var.ty].inner {
                assert_eq!(
                    stride as usize,
                    rust_element_size(&module, base),
                    "{}: stride of {:?}",
                    decl.name,
                    var.name
                );
                arrays += 1;
            }
        }
        bound.sort_by_key(|b| b.0);
        let expected: Vec<(u32, BindingKind)> = decl
            .bindings
            .iter()
            .enumerate()
            .map(|(i, k)| (i as u32, *k))
            .collect();
        assert_eq!(
            bound, expected,
            "{}: shader bindings vs the pipeline table",
            decl.name
        );
    }
    // slice_frames 4, forward_map 10, relax 5, residual 2, control 1, finalize 2, normals 5,
    // volume_gradient 8, volume_lambda 1, volume_apply 2, volume_clearance 5, contact_bounds
    // 3, contact_count 5, contact_scan_sums 2, contact_scan_chunks 3, contact_scan_starts 3,
    // contact_scatter 7, contact 9, relax_patch 7.
    assert_eq!(arrays, 84, "bound arrays whose stride was checked");
}

/// The workgroup size is one Rust constant, handed to every per-element shader as the
/// override `WORKGROUP_SIZE`; naga must see the override (not a literal) in their attributes.
/// (The one-thread passes and the per-patch relax_patch have their own sizes.)
#[test]
fn workgroup_size_is_the_override() {
    for decl in &PIPELINES {
        let module = parse(decl.name, decl.source);
        let ep = &module.entry_points[0];
        // The one-thread passes: control, and the volume projection's λ.
        if ["control", "volume_lambda", "contact_scan_chunks"].contains(&decl.name) {
            assert_eq!(ep.workgroup_size, [1, 1, 1]);
            continue;
        }
        // One workgroup per patch, of its own fixed size (cpu::relax::patches::PATCH_THREADS).
        if decl.name == "relax_patch" {
            let threads = sinew::cpu::relax::patches::PATCH_THREADS as u32;
            assert_eq!(ep.workgroup_size, [threads, 1, 1]);
            continue;
        }
        let overrides = ep
            .workgroup_size_overrides
            .unwrap_or_else(|| panic!("{}: workgroup size is not the override", decl.name));
        assert!(
            overrides[0].is_some() && overrides[1].is_none() && overrides[2].is_none(),
            "{}",
            decl.name
        );
        let o = module
            .overrides
            .iter()
            .find(|(_, o)| o.name.as_deref() == Some("WORKGROUP_SIZE"))
            .expect("override WORKGROUP_SIZE");
        assert!(o.1.init.is_some(), "WORKGROUP_SIZE has a default");
    }
    assert!(sinew::layout::WORKGROUP_SIZE.is_power_of_two());
}

/// The constants both twins write out (WGSL cannot import Rust's) are the same values: each
/// named constant of the assembled shader, read from naga's module, against the Rust one, bit
/// for bit.
#[test]
fn constants_of_both_twins_agree() {
    use naga::Literal;
    use sinew::cpu::contact as c;
    let cases: [(&str, &str, Literal); 20] = [
        ("contact", "CELL_HASH_X", Literal::U32(c::CELL_HASH[0])),
        ("contact", "CELL_HASH_Y", Literal::U32(c::CELL_HASH[1])),
        ("contact", "CELL_HASH_Z", Literal::U32(c::CELL_HASH[2])),
        (
            "contact",
            "MAX_CLASS_RUNS",
            Literal::U32(c::MAX_CLASS_RUNS as u32),
        ),
        ("volume_clearance", "F32_MAX", Literal::F32(f32::MAX)),
        (
            "contact",
            "NORMAL_CLASSES",
            Literal::U32(sinew::layout::NORMAL_CLASSES),
        ),
        (
            "contact",
            "SCAN_CHUNK",
            Literal::U32(sinew::layout::SCAN_CHUNK),
        ),
        ("contact", "CLASS_SKIP_DOT", Literal::F32(c::CLASS_SKIP_DOT)),
        (
            "contact",
            "CELL_SIZE_FACTOR",
            Literal::F32(c::CELL_SIZE_FACTOR),
        ),
        ("contact", "CELL_LIMIT", Literal::F32(c::CELL_LIMIT)),
        ("contact", "RADIUS_LIMIT", Literal::F32(c::RADIUS_LIMIT)),
        (
            "contact",
            "SAME_FACING_COS",
            Literal::F32(sinew::skin::contact::SAME_FACING_COS),
        ),
        (
            "relax",
            "SPRING_LANES",
            Literal::U32(sinew::cpu::relax::LANES as u32),
        ),
        (
            "forward_map",
            "ANCHOR_MUSCLE_BIT",
            Literal::U32(sinew::layout::ANCHOR_MUSCLE_BIT),
        ),
        (
            "relax",
            "COINCIDENT_EPS2",
            Literal::F32(sinew::cpu::relax::COINCIDENT_EPS2),
        ),
        (
            "relax",
            "SWITCH_BAND",
            Literal::F32(sinew::cpu::relax::SWITCH_BAND),
        ),
        (
            "relax_patch",
            "PATCH_THREADS",
            Literal::U32(sinew::cpu::relax::patches::PATCH_THREADS as u32),
        ),
        (
            "relax_patch",
            "PER_THREAD",
            Literal::U32(sinew::cpu::relax::patches::PER_THREAD as u32),
        ),
        (
            "slice_frames",
            "ACROSS_EPS",
            Literal::F32(sinew::cpu::slice_frames::ACROSS_EPS),
        ),
        (
            "slice_frames",
            "ACROSS_FALLBACK_EPS",
            Literal::F32(sinew::cpu::slice_frames::ACROSS_FALLBACK_EPS),
        ),
    ];
    for (shader, name, want) in cases {
        let decl = PIPELINES
            .iter()
            .find(|d| d.name == shader)
            .unwrap_or_else(|| panic!("no pipeline {shader}"));
        let module = parse(decl.name, decl.source);
        let (_, constant) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{shader}.wgsl has no constant {name}"));
        let got = match module.global_expressions[constant.init] {
            naga::Expression::Literal(l) => l,
            ref other => panic!("{shader}.wgsl: {name} is not a literal: {other:?}"),
        };
        let same = match (got, want) {
            (Literal::F32(a), Literal::F32(b)) => a.to_bits() == b.to_bits(),
            (a, b) => a == b,
        };
        assert!(same, "{shader}.wgsl: {name} = {got:?}, Rust has {want:?}");
    }
}
