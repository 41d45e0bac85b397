//! Corrupted models and wrong-length frame inputs on both backends: the same named error from
//! the CPU reference, the CPU deformer and the GPU engine, never a panic.

/// A model corrupted by hand is refused with the same error naming the entry on both backends
/// (`Model::validate`, called by `cpu::frame`, the CPU deformer and `gpu::Engine`), never a
/// panic or a read of the wrong vertex.
#[test]
fn a_corrupt_model_is_the_same_named_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    use sinew::gpu::Engine;
    let (ctx, model) = gpu_and_creature();
    assert!(model.contact_steps() > 0, "the creature has contact");
    let v = model.vertex_count() as u32;
    type Corrupt = Box<dyn Fn(&mut sinew::model::Model)>;
    let cases: Vec<(&str, Corrupt)> = vec![
        (
            "model.springs[0].neighbour",
            Box::new(move |m| m.springs[0].neighbour = v),
        ),
        (
            "model.skin.triangles[3]",
            Box::new(move |m| m.skin.triangles[3][1] = v + 7),
        ),
        (
            "model.anchor_weights",
            Box::new(|m| {
                m.anchor_weights.pop();
            }),
        ),
        (
            "model.contact_rest",
            Box::new(|m| {
                m.contact_rest.pop();
            }),
        ),
        (
            "model.contact_params",
            Box::new(|m| m.contact_params.buckets = 3),
        ),
        (
            "model.packed.muscles[0]",
            Box::new(|m| m.packed.muscles[0].slice_count = 1),
        ),
    ];
    let input = model.frame_input(&sinew::body::Pose::rest(model.body.skeleton.len()));
    for (field, corrupt) in cases {
        let mut bad = model.clone();
        corrupt(&mut bad);
        let message = |choice| match Deformer::new(&bad, choice) {
            Ok(_) => panic!("{field}: {choice:?} took the corrupt model"),
            Err(e) => e.to_string(),
        };
        let cpu = message(BackendChoice::Cpu);
        let gpu = message(BackendChoice::Gpu);
        assert!(cpu.contains(field), "{field}: {cpu}");
        assert_eq!(cpu, gpu, "{field}: the two backends say different things");

        // The same through the bare entry points: `cpu::frame` validates on every call.
        let frame = match sinew::cpu::frame(&bad, &input, None) {
            Ok(_) => panic!("{field}: cpu::frame took the corrupt model"),
            Err(e) => e,
        };
        assert_eq!(frame.exit_code(), 2, "{field}: {frame:?}");
        let engine = match Engine::new(&ctx, &bad) {
            Ok(_) => panic!("{field}: Engine::new took the corrupt model"),
            Err(e) => e.to_string(),
        };
        assert_eq!(
            frame.to_string(),
            engine,
            "{field}: cpu::frame vs Engine::new"
        );
        assert_eq!(
            frame.to_string(),
            cpu,
            "{field}: cpu::frame vs the CPU deformer"
        );
    }
}

/// A frame input with the wrong number of transforms (built by hand, or for another body) is
/// the same error naming the field on both backends (`Model::check_input`), never a panic.
#[test]
fn a_wrong_length_frame_input_is_the_same_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    use sinew::gpu::Engine;
    let (ctx, model) = gpu_and_creature();
    let segments = model.body.skeleton.len();
    let rigids = model.body.rigids.len();
    assert!(
        segments > 1 && rigids > 0,
        "{segments} segments, {rigids} rigids"
    );
    let good = model.frame_input(&sinew::body::Pose::rest(segments));
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let mut deformer = Deformer::new(&model, BackendChoice::Cpu).unwrap();

    type Change = Box<dyn Fn(&mut sinew::model::FrameInput)>;
    let cases: Vec<(&str, String, Change)> = vec![
        (
            "frame input: segment_world",
            format!(
                "{} transforms given, the body has {segments} segments",
                segments - 1
            ),
            Box::new(|i| {
                i.segment_world.pop();
            }),
        ),
        (
            "frame input: segment_world",
            format!(
                "{} transforms given, the body has {segments} segments",
                segments + 1
            ),
            Box::new(|i| i.segment_world.push(i.segment_world[0])),
        ),
        (
            "frame input: component_world",
            format!(
                "{} transforms given, the body has {rigids} rigid components",
                rigids - 1
            ),
            Box::new(|i| {
                i.component_world.pop();
            }),
        ),
    ];
    for (field, what, change) in cases {
        let mut input = good.clone();
        change(&mut input);
        let cpu = match sinew::cpu::frame(&model, &input, None) {
            Ok(_) => panic!("{field}: cpu::frame took the input"),
            Err(e) => e,
        };
        assert_eq!(cpu.exit_code(), 2, "{field}: {cpu:?}");
        let cpu = cpu.to_string();
        assert_eq!(cpu, format!("{field}: {what}"));
        let gpu = match engine.frame(&input) {
            Ok(()) => panic!("{field}: the engine took the input"),
            Err(e) => e.to_string(),
        };
        assert_eq!(cpu, gpu, "{field}: cpu::frame vs Engine::frame");
        let deformed = match deformer.frame(&input) {
            Ok(_) => panic!("{field}: the CPU deformer took the input"),
            Err(e) => e.to_string(),
        };
        assert_eq!(cpu, deformed, "{field}: cpu::frame vs the CPU deformer");
    }
    // The good input still deforms, the same on the CPU entry point and the CPU deformer.
    let frame = sinew::cpu::frame(&model, &good, None).expect("CPU frame");
    assert_eq!(frame, deformer.frame(&good).expect("CPU deformer frame"));
    engine
        .frame(&good)
        .expect("GPU frame after the refused inputs");
}

/// A GPU context (the test fails without an adapter) and the small built-in creature's model,
/// the one every test here corrupts or feeds wrong inputs.
fn gpu_and_creature() -> (sinew::gpu::GpuContext, sinew::model::Model) {
    let ctx =
        sinew::gpu::GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    eprintln!("adapter: {}", ctx.summary());
    let creature = sinew::creature::Creature::new(1_000);
    let (model, _) = sinew::anchor::build_model(
        creature.body,
        creature.skin,
        creature.params,
        Default::default(),
    )
    .unwrap();
    (ctx, model)
}
