//! Where the drawn vertices come from: caller's GPU buffers, the engine's output buffers and
//! CPU slices draw the same pictures (skin and anatomy), and bad meshes are errors.

use glam::Vec3;
use sinew::render::{self, AnatomyMeshes, Camera, Renderer, SkinMesh};

use crate::common::pixels::{count, is_bone};
use crate::support::{camera_looking_down_z, coverage, ctx, keep, sphere, H, W};

#[test]
fn gpu_buffers_draw_what_cpu_slices_draw() {
    let g = ctx();
    let mut r = Renderer::new(g, W, H).unwrap();
    assert_eq!(r.samples(), render::DEFAULT_SAMPLES);
    r.camera = camera_looking_down_z();
    let (p, n, t) = sphere(Vec3::new(0.2, -0.1, 0.3), 1.0);
    use wgpu::util::DeviceExt;
    let usage = wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE;
    let make = |label, data: &[[f32; 4]], usage| {
        g.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage,
            })
    };
    let (pb, nb) = (make("positions", &p, usage), make("normals", &n, usage));
    let from_gpu = r.render_skin(&SkinMesh::gpu(&pb, &nb, &t)).unwrap();
    let from_cpu = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
    assert!(coverage(&from_gpu, r.palette.background).0 > 10_000.0);
    assert!(
        from_gpu == from_cpu,
        "the GPU-buffer and CPU-slice paths drew different pictures"
    );

    // Bad input is an error that names the problem, and the renderer keeps working after it.
    let storage_only = make("storage only", &p, wgpu::BufferUsages::STORAGE);
    let e = r
        .render_skin(&SkinMesh::gpu(&storage_only, &nb, &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("VERTEX"), "{e}");
    let e = r
        .render_skin(&SkinMesh::cpu(&p[..10], &n, &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("positions"), "{e}");
    let e = r
        .render_skin(&SkinMesh::cpu(&p[..10], &n[..10], &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("triangle"), "{e}");
    assert!(r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap() == from_cpu);
    // Nothing to draw: the background alone.
    let empty = r.render_skin(&SkinMesh::cpu(&[], &[], &[])).unwrap();
    assert_eq!(coverage(&empty, r.palette.background).0, 0.0);
    assert!(Renderer::new(g, 0, 10).is_err() && Renderer::new(g, 10, 1 << 20).is_err());
    assert!(Renderer::with_samples(g, 10, 10, 3)
        .unwrap_err()
        .to_string()
        .contains("samples"));
}

#[test]
fn engine_output_buffers_render_like_the_cpu_frame() {
    use sinew::testgen::{random_body, random_pose, RandomBodyOptions};
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 11,
        target_vertices: 3000,
        ..RandomBodyOptions::default()
    });
    let (model, _) = sinew::anchor::build_model(
        body,
        skin,
        sinew::model::SkinParams::default(),
        Default::default(),
    )
    .unwrap();
    let input = model.frame_input(&random_pose(&model.body, 5, 0.6));
    let mut engine = sinew::gpu::Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let cpu = sinew::cpu::frame(&model, &input, None).expect("CPU frame");

    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.frame_points(&model.skin.positions, Camera::THREE_QUARTER);
    let triangles = &model.skin.triangles;
    // The engine's buffers drawn in place, against the CPU reference's slices uploaded.
    let from_engine = r
        .render_skin(&SkinMesh::engine(&engine, triangles))
        .unwrap();
    let from_cpu = r
        .render_skin(&SkinMesh::cpu(&cpu.positions, &cpu.normals, triangles))
        .unwrap();
    let differing = from_engine
        .pixels()
        .zip(from_cpu.pixels())
        .filter(|(a, b)| (0..3).any(|k| (a[k] as i32 - b[k] as i32).abs() > 2))
        .count();
    let covered = coverage(&from_engine, r.palette.background).0;
    eprintln!(
        "engine vs CPU frame: {differing} of {covered} covered pixels differ by more than 2/255"
    );
    assert!(covered > 0.05 * (W * H) as f64);
    // The two frames agree to ~1e-5 of the extent: a rare silhouette pixel may flip, no more.
    assert!(
        (differing as f64) < 0.002 * covered,
        "{differing} pixels differ"
    );

    // The anatomy of the same frame, from the engine's slice frames and from the CPU's.
    let gpu_anatomy =
        AnatomyMeshes::from_frame(&model, &input, &engine.read_slice_frames().unwrap()).unwrap();
    let cpu_anatomy = AnatomyMeshes::from_frame(&model, &input, &cpu.slice_frames).unwrap();
    assert_eq!(gpu_anatomy.parts.len(), model.body.component_count());
    let a = r
        .render_anatomy(Some(&SkinMesh::engine(&engine, triangles)), &gpu_anatomy)
        .unwrap();
    let b = r
        .render_anatomy(
            Some(&SkinMesh::cpu(&cpu.positions, &cpu.normals, triangles)),
            &cpu_anatomy,
        )
        .unwrap();
    keep("engine_anatomy", &a);
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|k| (p[k] as i32 - q[k] as i32).abs() > 2))
        .count();
    assert!(
        (differing as f64) < 0.002 * covered,
        "{differing} anatomy pixels differ"
    );
    assert!(count(&a, is_bone) > 0, "no bone visible through the skin");
}
