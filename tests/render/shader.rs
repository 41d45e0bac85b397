//! The WGSL shader against its Rust twins: it validates, its `DrawUniform` has the Rust
//! struct's size and member offsets, and its heat ramp constants are the Rust ones bit for bit.

use sinew::render::pipeline::{DrawUniform, SHADED_WGSL};

#[test]
fn shader_validates_and_its_uniform_matches_the_rust_twin() {
    let module = naga::front::wgsl::parse_str(SHADED_WGSL)
        .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    let (span, members) = module
        .types
        .iter()
        .find_map(|(_, ty)| match (&ty.name, &ty.inner) {
            (Some(n), naga::TypeInner::Struct { members, span }) if n == "DrawUniform" => Some((
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap(), m.offset))
                    .collect::<Vec<_>>(),
            )),
            _ => None,
        })
        .expect("struct DrawUniform (the Rust twin's name)");
    use std::mem::offset_of;
    assert_eq!(span as usize, std::mem::size_of::<DrawUniform>());
    let rust = [
        ("view_proj", offset_of!(DrawUniform, view_proj)),
        ("eye", offset_of!(DrawUniform, eye)),
        ("light", offset_of!(DrawUniform, light)),
        ("color", offset_of!(DrawUniform, color)),
        ("flags", offset_of!(DrawUniform, flags)),
    ];
    assert_eq!(
        members,
        rust.iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect::<Vec<_>>()
    );
}

/// The heat ramp's colours, written in WGSL and in Rust, are the same numbers bit for bit.
#[test]
fn heat_colours_of_both_twins_agree() {
    let module = naga::front::wgsl::parse_str(SHADED_WGSL)
        .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    let literal = |h: naga::Handle<naga::Expression>| match module.global_expressions[h] {
        naga::Expression::Literal(naga::Literal::F32(v)) => v,
        ref other => panic!("shaded.wgsl: a heat colour component is not an f32: {other:?}"),
    };
    for (name, rust) in [
        ("HEAT_COLD", sinew::render::HEAT_COLD),
        ("HEAT_WARM", sinew::render::HEAT_WARM),
        ("HEAT_HOT", sinew::render::HEAT_HOT),
    ] {
        let (_, constant) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("shaded.wgsl has no constant {name}"));
        let wgsl: Vec<f32> = match &module.global_expressions[constant.init] {
            naga::Expression::Compose { components, .. } => {
                components.iter().map(|&c| literal(c)).collect()
            }
            other => panic!("shaded.wgsl: {name} is not a vec3 literal: {other:?}"),
        };
        assert_eq!(
            wgsl.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            rust.map(f32::to_bits).to_vec(),
            "{name}: WGSL {wgsl:?}, Rust {rust:?}"
        );
    }
}
