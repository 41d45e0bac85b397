//! One frame through the library, step by step: load a rig, anchor its skin, deform one pose
//! on a device the caller owns, read the result back, and check it against the CPU reference.
//!
//!     WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe cargo run --release --example deform_one_frame [RIG.json] [FRAME]
//!
//! (default: the small example rig of the tests, its frame 5). The same steps are what
//! `sinew deform` does per frame; see README "How a frame is computed" for the passes.

use sinew::gpu::{Engine, GpuContext};

fn main() -> sinew::Result<()> {
    let mut args = std::env::args().skip(1);
    let rig_path = args.next().unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rig/example.json").to_string()
    });
    let frame: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(5);

    // 1. The rig: skeleton, bones, muscles, stuffing, the skin and its animation. Every error
    //    names the file, the item and what to do.
    let rig = sinew::rig::load_rig(std::path::Path::new(&rig_path))?;

    // 2. Anchoring, once, on the CPU: each skin vertex is attached to the nearest component
    //    under it (its *virtual anchor*), and everything the passes read is packed into a
    //    `Model` (flat arrays in the shaders' layouts). `build_model` is the one way to make
    //    a model; the rig's options say which bones each vertex may follow (from a glTF's
    //    skin weights) and carry the weights of `skin_params.lbs_blend`.
    let skin = rig.skin();
    let options = rig.build_options(&skin);
    let (model, anchoring) =
        sinew::anchor::build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
    println!(
        "{} skin vertices anchored to {} components",
        anchoring.vertices,
        model.body.component_count()
    );

    // 3. A device. Here we make our own, as an application with a renderer would, and hand it
    //    to sinew: the engine's output buffers then live on the renderer's device and can be
    //    bound as vertex buffers without a copy (`Engine::positions_buffer`).
    //    (`GpuContext::new()` picks an adapter the same way in one call.)
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance, None,
    ))
    .map_err(|e| sinew::Error::Gpu(format!("no adapter: {e}")))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("my app"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| sinew::Error::Gpu(format!("no device: {e}")))?;
    let ctx = GpuContext::from_device(device, queue, adapter.get_info());

    // 4. The engine uploads the model once: every static buffer and bind group is made here.
    let mut engine = Engine::new(&ctx, &model)?;

    // 5. One pose: the animation's frame, as joint angles, through forward kinematics into the
    //    segment and component transforms the passes read (`FrameInput`).
    let pose = rig.animation.sample_frame(model.body.skeleton.len(), frame);
    let input = model.frame_input(&pose);

    // 6. One submit: slice_frames, forward_map, the relaxation (with its own early stop on the
    //    device), the volume term and the contact steps when the rig asks for them, normals.
    engine.frame(&input)?;

    // 7. Read back (optional: a renderer would draw the buffers in place).
    let gpu = engine.read_back()?;
    println!(
        "frame {frame}: relaxed in {} iterations (largest last step {:.2e}, converged: {})",
        gpu.relax.iterations, gpu.relax.residual, gpu.relax.converged
    );

    // 8. The CPU reference, the GPU's twin, gives the same frame to within the conformance
    //    bounds (`sinew conformance` checks every pass). Like the engine it checks the model
    //    and the input first, with the same errors.
    let cpu = sinew::cpu::frame(&model, &input, None)?;
    let worst = sinew::conformance::max_point_error(&gpu.positions, &cpu.positions);
    println!(
        "GPU vs CPU reference: largest difference {worst:.2e} ({:.1e} of the skin's extent)",
        worst / model.skin.extent() as f64
    );

    // Positions are in welded-vertex order; `skin.source_to_vertex` maps the file's vertices.
    let first = model.skin.source_to_vertex[0] as usize;
    println!("the file's vertex 0 is at {:?}", &gpu.positions[first][..3]);
    Ok(())
}
