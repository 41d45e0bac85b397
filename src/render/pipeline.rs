//! The GPU side of the renderer: the render target and its read-back, the two pipelines (opaque
//! and translucent) built from `shaders/render/shaded.wgsl`, the per-draw uniforms, and vertex
//! and index buffers that are reused from picture to picture.

use bytemuck::{Pod, Zeroable};

use crate::error::{Error, Result};

/// The WGSL source of both pipelines.
pub const SHADED_WGSL: &str = include_str!("../../shaders/render/shaded.wgsl");

/// The colour target: 8-bit sRGB, so shading and blending happen in linear colour and the
/// bytes read back are ready for a PNG.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The colour formats a renderer draws into and reads back: 8 bits per channel, RGBA or BGRA
/// order (a window surface is often BGRA), sRGB-encoded or not. The shader writes linear
/// colour; only the sRGB formats encode it as the pictures expect.
pub const READABLE_FORMATS: [wgpu::TextureFormat; 4] = [
    wgpu::TextureFormat::Rgba8UnormSrgb,
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::Bgra8UnormSrgb,
    wgpu::TextureFormat::Bgra8Unorm,
];
/// The depth attachment's format: cleared to 1 (far) for every pass and discarded after it.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One draw's uniforms. WGSL twin: `struct DrawUniform` in `shaders/render/shaded.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct DrawUniform {
    /// Column-major world -> clip.
    pub view_proj: [[f32; 4]; 4],
    /// xyz: the eye; w unused.
    pub eye: [f32; 4],
    /// xyz: unit vector toward the light; w: ambient fraction.
    pub light: [f32; 4],
    /// Linear rgb and opacity.
    pub color: [f32; 4],
    /// x: 1 = two-sided lighting; y: 1 = heat colours from the position's w; zw unused.
    pub flags: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<DrawUniform>() == 128);

/// Uniform slots, one per colour a picture uses, at this stride (the largest
/// `min_uniform_buffer_offset_alignment` wgpu allows, so it suits every adapter).
pub const SLOT_STRIDE: u64 = 256;
/// How many slots: skin opaque, skin translucent, bone, stuffing, muscle (`draw`'s slots).
pub const SLOTS: usize = 5;

/// Vertex layout shared with the engine's output: two `vec4<f32>` streams, stride 16.
const POSITION_ATTR: [wgpu::VertexAttribute; 1] = [wgpu::VertexAttribute {
    format: wgpu::VertexFormat::Float32x4,
    offset: 0,
    shader_location: 0,
}];
const NORMAL_ATTR: [wgpu::VertexAttribute; 1] = [wgpu::VertexAttribute {
    format: wgpu::VertexFormat::Float32x4,
    offset: 0,
    shader_location: 1,
}];

/// How a pipeline treats depth, faces and blending.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// Writes depth, draws both faces (imported meshes are not always consistently wound).
    Opaque,
    /// Over the opaque parts: depth test on, depth write off, back faces culled, alpha blended.
    Translucent,
}

/// The renderer's two render pipelines and the uniform slots they both read.
pub struct Pipelines {
    /// For [`Pass::Opaque`]: writes depth, culls no faces, replaces the colour (no blending).
    pub opaque: wgpu::RenderPipeline,
    /// For [`Pass::Translucent`]: depth test without writes, front faces only, alpha-blended.
    pub translucent: wgpu::RenderPipeline,
    /// [`SLOTS`] [`DrawUniform`]s, [`SLOT_STRIDE`] bytes apart, rewritten for every picture.
    pub uniforms: wgpu::Buffer,
    /// Binds one slot of `uniforms`; a draw picks it with the dynamic offset `slot * SLOT_STRIDE`.
    pub bind_group: wgpu::BindGroup,
}

impl Pipelines {
    /// Pipelines drawing `samples` per pixel into a `format` colour target.
    pub fn new(device: &wgpu::Device, samples: u32, format: wgpu::TextureFormat) -> Pipelines {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render shaded"),
            source: wgpu::ShaderSource::Wgsl(SHADED_WGSL.into()),
        });
        let bind_layout = Self::bind_layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let (uniforms, bind_group) = Self::uniforms(device, &bind_layout);
        let build = |pass| Self::pipeline(device, &layout, &module, pass, samples, format);
        Pipelines {
            opaque: build(Pass::Opaque),
            translucent: build(Pass::Translucent),
            uniforms,
            bind_group,
        }
    }

    /// The layout of the one binding: a [`DrawUniform`] at a dynamic offset, seen by both stages.
    fn bind_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
        let layout_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<DrawUniform>() as u64),
            },
            count: None,
        };
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render draw"),
            entries: &[layout_entry],
        })
    }

    /// The uniform buffer of [`SLOTS`] slots and the bind group that views one slot of it.
    fn uniforms(
        device: &wgpu::Device,
        bind_layout: &wgpu::BindGroupLayout,
    ) -> (wgpu::Buffer, wgpu::BindGroup) {
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render draw uniforms"),
            size: SLOT_STRIDE * SLOTS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("render draw"),
            layout: bind_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<DrawUniform>() as u64),
                }),
            }],
        });
        (uniforms, bind_group)
    }

    /// The pipeline of `pass`: its culling, depth writes and blending over the shared shader,
    /// vertex layout and depth test.
    fn pipeline(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        pass: Pass,
        samples: u32,
        format: wgpu::TextureFormat,
    ) -> wgpu::RenderPipeline {
        let (cull_mode, depth_write, blend) = match pass {
            Pass::Opaque => (None, true, wgpu::BlendState::REPLACE),
            Pass::Translucent => (
                Some(wgpu::Face::Back),
                false,
                wgpu::BlendState::ALPHA_BLENDING,
            ),
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(match pass {
                Pass::Opaque => "render opaque",
                Pass::Translucent => "render translucent",
            }),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[
                    Some(wgpu::VertexBufferLayout {
                        array_stride: 16,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &POSITION_ATTR,
                    }),
                    Some(wgpu::VertexBufferLayout {
                        array_stride: 16,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &NORMAL_ATTR,
                    }),
                ],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(depth_write),
                // LessEqual lets the translucent skin pass over coplanar opaque skin.
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(blend),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// The colour and depth attachments and the buffer they are read back through. With
/// multisampling, the pass draws into `samples`-per-pixel colour and depth and resolves into
/// `color`, the single-sample texture that is read back.
pub struct Target {
    /// In pixels: every picture, and every caller's destination texture, has this size.
    pub width: u32,
    /// In pixels, as `width`.
    pub height: u32,
    /// Samples per pixel, 1 or 4; with 4 the pass resolves into `color`.
    pub samples: u32,
    /// The colour format, one of [`READABLE_FORMATS`].
    pub format: wgpu::TextureFormat,
    /// The single-sample picture: drawn or resolved into, then copied out (`COPY_SRC`).
    pub color: wgpu::Texture,
    /// View of `color`: the attachment with one sample, the resolve target with more.
    pub color_view: wgpu::TextureView,
    /// The multisampled colour attachment (`None` with one sample: draw into `color`).
    pub msaa_view: Option<wgpu::TextureView>,
    /// The depth attachment, [`DEPTH_FORMAT`], at `samples` per pixel.
    pub depth_view: wgpu::TextureView,
    /// Where [`Target::copy_out`] copies `color` for [`Target::read`].
    pub readback: Readback,
}

impl Target {
    /// `format` is one of [`READABLE_FORMATS`] (the caller checks).
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        samples: u32,
        format: wgpu::TextureFormat,
    ) -> Target {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage, sample_count| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let color = texture(
            "render color",
            format,
            attachment | wgpu::TextureUsages::COPY_SRC,
            1,
        );
        let msaa = (samples > 1)
            .then(|| texture("render color (multisampled)", format, attachment, samples));
        let depth = texture("render depth", DEPTH_FORMAT, attachment, samples);
        Target {
            width,
            height,
            samples,
            format,
            readback: Readback::new(device, width, height, format),
            color_view: color.create_view(&Default::default()),
            msaa_view: msaa.map(|t| t.create_view(&Default::default())),
            depth_view: depth.create_view(&Default::default()),
            color,
        }
    }

    /// The colour attachment of the pass: (view drawn into, resolve target).
    pub fn attachment(&self) -> (&wgpu::TextureView, Option<&wgpu::TextureView>) {
        match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.color_view)),
            None => (&self.color_view, None),
        }
    }

    /// Records the copy of the colour attachment into `readback`.
    pub fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        self.readback.copy_from(encoder, &self.color);
    }

    /// Maps `readback` (after the submit that filled it) as a picture.
    pub fn read(&self, device: &wgpu::Device) -> Result<image::RgbaImage> {
        self.readback.read(device)
    }
}

/// A mappable buffer that a `width` x `height` texture of one of [`READABLE_FORMATS`] is
/// copied into and read back from as an RGBA picture (BGRA swizzled).
pub struct Readback {
    /// `MAP_READ | COPY_DST`, `padded_row * height` bytes.
    pub buffer: wgpu::Buffer,
    /// The copied texture's width, pixels.
    pub width: u32,
    /// The copied texture's height, pixels: rows in `buffer`.
    pub height: u32,
    /// The copied texture's format; BGRA ones are swizzled to RGBA on read.
    pub format: wgpu::TextureFormat,
    /// Bytes per row in `buffer`: `4 * width` rounded up to 256, as copies require.
    pub padded_row: u32,
}

impl Readback {
    /// A read-back buffer for `width` x `height` textures in `format`, rows padded to 256 bytes.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
    ) -> Readback {
        let padded_row = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render read-back"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Readback {
            buffer,
            width,
            height,
            format,
            padded_row,
        }
    }

    /// Records the copy of `texture` (this size and format, `COPY_SRC` usage) into the buffer.
    pub fn copy_from(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Maps the buffer (after the submit that filled it), strips the row padding and puts the
    /// channels in RGBA order.
    pub fn read(&self, device: &wgpu::Device) -> Result<image::RgbaImage> {
        let slice = self.buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("render: waiting for the device: {e}")))?;
        rx.recv()
            .map_err(|_| Error::Gpu("render: the read-back mapping was dropped".into()))?
            .map_err(|e| Error::Gpu(format!("render: mapping the read-back buffer: {e}")))?;
        let row = 4 * self.width as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("render: reading the mapped buffer: {e}")))?;
            for r in view
                .chunks(self.padded_row as usize)
                .take(self.height as usize)
            {
                pixels.extend_from_slice(&r[..row]);
            }
        }
        self.buffer.unmap();
        if matches!(
            self.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        ) {
            for p in pixels.chunks_exact_mut(4) {
                p.swap(0, 2);
            }
        }
        image::RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| Error::Runtime("render: read-back size mismatch".into()))
    }
}

/// A GPU buffer rewritten for each picture and replaced by a larger one when it must grow.
pub struct Reusable {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: Option<wgpu::Buffer>,
}

impl Reusable {
    /// Nothing allocated until the first write; `usage` (plus `COPY_DST`); `label` names errors.
    pub fn new(label: &'static str, usage: wgpu::BufferUsages) -> Reusable {
        Reusable {
            label,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            buffer: None,
        }
    }

    /// Writes `bytes` (non-empty, a multiple of 4) at the start of the buffer.
    pub fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        bytes: &[u8],
    ) -> Result<()> {
        let needed = bytes.len() as u64;
        let max = device.limits().max_buffer_size;
        if needed > max {
            return Err(Error::Limit {
                what: format!("render {}", self.label),
                needed,
                limit: "max_buffer_size",
                available: max,
                advice: "render a coarser mesh".into(),
            });
        }
        if self.buffer.as_ref().is_none_or(|b| b.size() < needed) {
            // Grow geometrically so a slowly growing mesh does not reallocate every picture.
            let size = needed.next_power_of_two().min(max).max(needed);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size,
                usage: self.usage,
                mapped_at_creation: false,
            }));
        }
        let buffer = self.buffer.as_ref().expect("allocated above");
        queue.write_buffer(buffer, 0, bytes);
        Ok(())
    }

    /// The buffer of the last write, if any.
    pub fn get(&self) -> Option<&wgpu::Buffer> {
        self.buffer.as_ref()
    }
}

/// Validation and out-of-memory errors of a block of device calls, as `Error::Gpu` instead of
/// wgpu's default uncaptured-error panic.
pub struct ErrorScope {
    validation: wgpu::ErrorScopeGuard,
    memory: wgpu::ErrorScopeGuard,
}

impl ErrorScope {
    /// Pushes an out-of-memory and a validation scope on `device`; [`ErrorScope::pop`] both.
    pub fn push(device: &wgpu::Device) -> ErrorScope {
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        ErrorScope { validation, memory }
    }

    /// Pops both scopes (innermost first) and reports the first error.
    pub fn pop(self, what: &str) -> Result<()> {
        let validation = pollster::block_on(self.validation.pop());
        let memory = pollster::block_on(self.memory.pop());
        match validation.or(memory) {
            Some(e) => Err(Error::Gpu(format!("render: {what}: {e}"))),
            None => Ok(()),
        }
    }
}

/// A picture size up to `max` (`max_texture_dimension_2d`): at least 1 pixel each way.
pub fn check_size_limit(max: u32, width: u32, height: u32) -> Result<()> {
    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 {
            return Err(Error::input(
                format!("render: {name}"),
                "must be at least 1 pixel",
            ));
        }
        if v > max {
            return Err(Error::Limit {
                what: format!("render target {name}"),
                needed: v as u64,
                limit: "max_texture_dimension_2d",
                available: max as u64,
                advice: "render a smaller picture".into(),
            });
        }
    }
    Ok(())
}
