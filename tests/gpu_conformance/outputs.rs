//! The engine's outputs: vertex buffers and per-pass timestamps, and a renderer sharing the
//! device that draws those buffers directly, with no read-back.

use sinew::gpu::{Engine, GpuContext};
use sinew::model::SkinParams;

use crate::{ctx, poses, random_model};

#[test]
fn outputs_are_vertex_buffers_and_timestamps_are_reported() {
    let model = random_model(141, 1000, SkinParams::default());
    let mut engine = Engine::new(ctx(), &model).unwrap();
    for buffer in [engine.positions_buffer(), engine.normals_buffer()] {
        let u = buffer.usage();
        assert!(
            u.contains(
                wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
            ),
            "{u:?}"
        );
        assert_eq!(buffer.size(), 16 * model.vertex_count() as u64);
    }
    engine.frame(&poses(&model, 141, 1)[0]).unwrap();
    let out = engine.read_back().unwrap();
    match out.pass_ms {
        Some(ms) => {
            assert!(ctx().has_timestamps());
            eprintln!("pass_ms: {ms:?}");
            for t in [ms.slice_frames, ms.forward_map, ms.relax, ms.normals] {
                assert!(t.is_finite() && t >= 0.0, "{ms:?}");
            }
            assert!(ms.relax > 0.0, "64 relax iterations took no time: {ms:?}");
        }
        None => assert!(!ctx().has_timestamps()),
    }
    // A single pass run is not a frame: no per-pass times for it.
    engine.run_normals(&out.positions).unwrap();
    assert!(engine.read_back().unwrap().pass_ms.is_none());
}

/// A renderer that shares the device draws the engine's output buffers directly, as vertex
/// buffers (positions and normals, `Float32x4`, stride 16), with no read-back: every skin
/// vertex lands on a lit pixel and every lit pixel holds one.
#[test]
fn a_renderer_on_the_same_device_draws_the_outputs() {
    let shared = GpuContext::from_device(
        ctx().device.clone(),
        ctx().queue.clone(),
        ctx().info.clone(),
    );
    let model = random_model(151, 600, SkinParams::default());
    let mut engine = Engine::new(&shared, &model).unwrap();
    engine.frame(&poses(&model, 151, 1)[0]).unwrap();
    let positions = engine.read_back().unwrap().positions;
    let (center, half) = square_around(&positions);
    let pipeline = point_pipeline(&shared.device, center, half);
    let lit = draw_outputs(&shared, &pipeline, &engine, model.vertex_count() as u32);
    assert_vertices_are_the_lit_pixels(&positions, &lit, center, half);
}

/// Side of the square target that the renderer test draws into, in pixels.
const RENDER_SIZE: u32 = 64;

/// The renderer's view: center and half side of a square 10% wider than the skin's xy extent.
fn square_around(positions: &[[f32; 4]]) -> ([f32; 2], f32) {
    let (lo, hi) = positions
        .iter()
        .fold(([f32::MAX; 2], [f32::MIN; 2]), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        });
    (
        [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
        0.55 * (hi[0] - lo[0]).max(hi[1] - lo[1]),
    )
}

/// A point-list pipeline reading positions and normals as two `Float32x4` buffers, stride 16.
fn point_pipeline(device: &wgpu::Device, center: [f32; 2], half: f32) -> wgpu::RenderPipeline {
    let source = format!(
        "struct Out {{ @builtin(position) clip: vec4<f32>, @location(0) n: vec3<f32> }}
         @vertex fn vs(@location(0) p: vec4<f32>, @location(1) n: vec4<f32>) -> Out {{
             return Out(vec4<f32>((p.xy - vec2<f32>({}, {})) / {}, 0.5, 1.0), n.xyz);
         }}
         @fragment fn fs(v: Out) -> @location(0) vec4<f32> {{ return vec4<f32>(abs(v.n), 1.0); }}",
        center[0], center[1], half
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let attribute = |location| {
        [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x4,
            offset: 0,
            shader_location: location,
        }]
    };
    let (a0, a1) = (attribute(0), attribute(1));
    let layout = |attributes| wgpu::VertexBufferLayout {
        array_stride: 16,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(layout(&a0)), Some(layout(&a1))],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::PointList,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Draws the engine's output buffers, bound as they are, and reads back which pixels are lit.
fn draw_outputs(
    shared: &GpuContext,
    pipeline: &wgpu::RenderPipeline,
    engine: &Engine,
    vertices: u32,
) -> Vec<bool> {
    let device = &shared.device;
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: RENDER_SIZE,
            height: RENDER_SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: None,
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, engine.positions_buffer().slice(..));
        pass.set_vertex_buffer(1, engine.normals_buffer().slice(..));
        pass.draw(0..vertices, 0..1);
    }
    read_lit(shared, &target, encoder)
}

/// Copies `target` out after `encoder`'s work and maps it: per pixel, whether alpha is 255.
fn read_lit(
    shared: &GpuContext,
    target: &wgpu::Texture,
    mut encoder: wgpu::CommandEncoder,
) -> Vec<bool> {
    let device = &shared.device;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (RENDER_SIZE * RENDER_SIZE * 4) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: target,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(RENDER_SIZE * 4),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: RENDER_SIZE,
            height: RENDER_SIZE,
            depth_or_array_layers: 1,
        },
    );
    shared.queue.submit([encoder.finish()]);
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    readback
        .slice(..)
        .get_mapped_range()
        .unwrap()
        .chunks_exact(4)
        .map(|px| px[3] == 255)
        .collect()
}

/// Every vertex lands on a lit pixel, over 50 are lit, and every lit pixel holds a vertex.
fn assert_vertices_are_the_lit_pixels(
    positions: &[[f32; 4]],
    lit: &[bool],
    center: [f32; 2],
    half: f32,
) {
    // Where each vertex should land (clip y up, texture rows down), with a pixel of slack.
    let pixel = |p: &[f32; 4]| {
        let ndc = [(p[0] - center[0]) / half, (p[1] - center[1]) / half];
        (
            ((ndc[0] * 0.5 + 0.5) * RENDER_SIZE as f32) as i32,
            ((0.5 - ndc[1] * 0.5) * RENDER_SIZE as f32) as i32,
        )
    };
    let near = |x: i32, y: i32, f: &dyn Fn(i32, i32) -> bool| {
        (-1..=1).any(|dy| (-1..=1).any(|dx| f(x + dx, y + dy)))
    };
    let is_lit = |x: i32, y: i32| {
        (0..RENDER_SIZE as i32).contains(&x)
            && (0..RENDER_SIZE as i32).contains(&y)
            && lit[(y * RENDER_SIZE as i32 + x) as usize]
    };
    let expected: Vec<(i32, i32)> = positions.iter().map(pixel).collect();
    assert!(
        expected.iter().all(|&(x, y)| near(x, y, &is_lit)),
        "a vertex drew no pixel"
    );
    let count = lit.iter().filter(|&&l| l).count();
    assert!(count > 50, "{count} pixels lit");
    for y in 0..RENDER_SIZE as i32 {
        for x in 0..RENDER_SIZE as i32 {
            if is_lit(x, y) {
                assert!(
                    near(x, y, &|a, b| expected.contains(&(a, b))),
                    "pixel ({x}, {y}) lit with no vertex there"
                );
            }
        }
    }
}
