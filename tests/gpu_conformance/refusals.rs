//! Refusals, as clear errors and never panics: buffers past the device limits, a bad model
//! (the same error on the CPU and the GPU), bad frame inputs, and a missing adapter.

use sinew::gpu::{AdapterRequest, BufferLimits, Engine, EngineOptions, GpuContext, RelaxRun};
use sinew::layout::{Affine34, VertexAnchor};
use sinew::model::SkinParams;
use sinew::Error;

use crate::{ctx, poses, random_model};

#[test]
fn buffers_past_the_limits_are_refused() {
    let model = random_model(121, 2000, SkinParams::default());
    // A binding limit too small for the skin: refused before anything is created.
    let small = BufferLimits {
        max_storage_buffer_binding_size: 16 * 1000,
        max_buffer_size: 1 << 30,
    };
    match Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(small),
            ..EngineOptions::default()
        },
    ) {
        Err(Error::Limit {
            what,
            needed,
            limit,
            available,
            advice,
        }) => {
            assert_eq!(limit, "max_storage_buffer_binding_size");
            assert_eq!(available, 16 * 1000);
            assert!(needed > available, "{what}: {needed}");
            assert!(!advice.is_empty());
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a 2000-vertex skin fit a 16000-byte binding"),
    }
    // A buffer limit below the binding limit names the buffer limit.
    let small = BufferLimits {
        max_storage_buffer_binding_size: 1 << 30,
        max_buffer_size: 20_000,
    };
    let err = Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(small),
            ..EngineOptions::default()
        },
    )
    .err()
    .expect("refused");
    assert!(
        matches!(
            err,
            Error::Limit {
                limit: "max_buffer_size",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("max_buffer_size"), "{err}");
    // A limit that fits works, and the engine reports what it checked against.
    let fits = BufferLimits {
        max_storage_buffer_binding_size: 1 << 27,
        max_buffer_size: 1 << 28,
    };
    let engine = Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(fits),
            ..EngineOptions::default()
        },
    )
    .unwrap();
    assert!(engine.limits().max_storage_buffer_binding_size <= 1 << 27);
}

/// A bad hand-built model is the same clear error on both backends (`Model::validate`), not a
/// panic on the CPU.
#[test]
fn a_bad_model_is_the_same_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    let mut model = random_model(132, 500, SkinParams::default());
    let v = model.vertex_count() as u32;
    model.springs[5].neighbour = v + 3;
    let cpu = Deformer::new(&model, BackendChoice::Cpu)
        .err()
        .expect("refused on the CPU");
    let gpu = Deformer::new(&model, BackendChoice::Gpu)
        .err()
        .expect("refused on the GPU");
    assert_eq!(cpu.to_string(), gpu.to_string());
    assert!(
        cpu.to_string().contains("model.springs[5].neighbour"),
        "{cpu}"
    );
    let mut model = random_model(133, 500, SkinParams::default());
    model.skin.triangles[7][1] = v;
    let cpu = Deformer::new(&model, BackendChoice::Cpu)
        .err()
        .expect("refused on the CPU");
    assert!(cpu.to_string().contains("model.skin.triangles[7]"), "{cpu}");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = random_model(131, 500, SkinParams::default());
    let mut engine = Engine::new(ctx(), &model).unwrap();
    let mut input = poses(&model, 131, 1).remove(0);
    input.segment_world.pop();
    assert!(matches!(engine.frame(&input), Err(Error::Input { .. })));
    let mut input = poses(&model, 131, 1).remove(0);
    input.component_world.push(Affine34::IDENTITY);
    let err = engine.frame(&input).unwrap_err();
    assert!(err.to_string().contains("component_world"), "{err}");
    assert!(matches!(
        engine.run_relax(&[[0.0; 4]; 3], RelaxRun::exactly(4)),
        Err(Error::Input { .. })
    ));
    assert!(
        matches!(
            engine.run_forward_map(&poses(&model, 131, 1)[0], Some(&[])),
            Err(Error::Input { .. })
        ) || model.packed.slices.is_empty()
    );

    // A model whose anchor names a component that does not exist.
    let mut broken = model.clone();
    broken.anchors[7] = VertexAnchor::rigid(999, [0.0; 3]);
    let err = Engine::new(ctx(), &broken).err().expect("refused");
    assert!(err.to_string().contains("anchors[7]"), "{err}");
    let mut broken = model.clone();
    broken.springs[3].neighbour = 1 << 30;
    let err = Engine::new(ctx(), &broken).err().expect("refused");
    assert!(err.to_string().contains("springs[3]"), "{err}");
    // The engine still works after refusing.
    engine.frame(&poses(&model, 131, 1)[0]).unwrap();
}

#[test]
fn no_such_adapter_says_how_to_get_one() {
    let request = AdapterRequest {
        backends: None,
        name: Some("no-such-adapter".into()),
    };
    match GpuContext::with_request(&request) {
        Err(Error::Gpu(message)) => {
            for needle in [
                "no-such-adapter",
                "mesa-vulkan-drivers",
                "libvulkan1",
                "WGPU_BACKEND=vulkan",
                "WGPU_ADAPTER_NAME=llvmpipe",
            ] {
                assert!(
                    message.contains(needle),
                    "{needle:?} missing from: {message}"
                );
            }
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(c) => panic!("found {:?}", c.info),
    }
}
