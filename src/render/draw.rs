//! Recording one picture: the geometry goes into the renderer's reusable buffers, the camera,
//! light and colours into one uniform slot per colour, and a single render pass records the
//! opaque draws first (the skin, or the anatomy grouped by part kind: one draw per kind), then
//! the translucent skin, into the renderer's own target or a caller's [`Destination`].

use super::pipeline::{DrawUniform, Pass, SLOT_STRIDE};
use super::{
    srgb_to_linear, vertex_normals, AnatomyMeshes, PartKind, Renderer, SkinMesh, SkinVertices,
};
use crate::error::{Error, Result};

/// Index ranges of one picture's draws in their index buffers, with their uniform slots.
struct DrawList {
    opaque: Vec<(Geometry, std::ops::Range<u32>, u32)>,
    translucent: Option<(std::ops::Range<u32>, u32)>,
}

/// Where a drawing goes: a texture of the caller's ([`Renderer::draw_skin_into`]), or a
/// rectangle of it, in pixels, top-left origin.
#[derive(Clone, Copy, Debug)]
pub struct Destination<'a> {
    /// The size of the renderer ([`Renderer::resize`]), in its format or one whose view
    /// format it is (a non-sRGB surface viewed as sRGB), with `RENDER_ATTACHMENT` usage.
    pub texture: &'a wgpu::Texture,
    /// `[x, y, width, height]`; `None` = the whole texture. The camera takes its aspect ratio.
    pub viewport: Option<[u32; 4]>,
    /// Clear the whole texture to the background first; `false` keeps what earlier drawings
    /// left (panels side by side: clear with the first only).
    pub clear: bool,
}

/// What a pass draws into: the renderer's own target, or a caller's texture.
pub(super) enum Dest<'a> {
    Own,
    Caller(Destination<'a>),
}

#[derive(Clone, Copy, PartialEq)]
enum Geometry {
    Skin,
    Anatomy,
}

/// Uniform slots: the skin opaque, the skin translucent, then one per anatomy part kind
/// (attachments are drawn with the opaque skin's).
const SLOT_SKIN: u32 = 0;
const SLOT_SKIN_TRANSLUCENT: u32 = 1;
const PART_KINDS: [PartKind; 4] = [
    PartKind::Bone,
    PartKind::Stuffing,
    PartKind::Muscle,
    PartKind::Attachment,
];

fn kind_index(kind: PartKind) -> usize {
    match kind {
        PartKind::Bone => 0,
        PartKind::Stuffing => 1,
        PartKind::Muscle => 2,
        PartKind::Attachment => 3,
    }
}

fn slot_of(kind: PartKind) -> u32 {
    match kind {
        PartKind::Attachment => SLOT_SKIN,
        _ => 2 + kind_index(kind) as u32,
    }
}

impl Renderer {
    /// Uploads the geometry and uniforms, records the pass (and, into the own target, the copy
    /// out), and submits.
    pub(super) fn upload_and_draw(
        &mut self,
        dest: Dest,
        skin: Option<(&SkinMesh, Pass)>,
        anatomy: Option<&AnatomyMeshes>,
    ) -> Result<()> {
        let caller_view = self.caller_view(&dest)?;
        let (viewport, clear) = match &dest {
            Dest::Own => (None, true),
            Dest::Caller(d) => (d.viewport, d.clear),
        };
        let mut list = DrawList {
            opaque: Vec::new(),
            translucent: None,
        };
        let heat = skin.is_some_and(|(mesh, _)| mesh.heat);
        let skin_source = match skin {
            Some((mesh, pass)) => self.upload_skin(mesh, pass, &mut list)?,
            None => None,
        };
        if let Some(anatomy) = anatomy {
            self.upload_anatomy(anatomy, &mut list)?;
        }
        let aspect = match viewport {
            Some([_, _, w, h]) => w as f32 / h as f32,
            None => self.aspect(),
        };
        self.write_uniforms(aspect, heat);

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render"),
            });
        {
            let mut pass = self.begin_pass(&mut encoder, caller_view.as_ref(), viewport, clear);
            self.record_draws(&mut pass, skin_source, &list);
        }
        if caller_view.is_none() {
            self.target.copy_out(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
        Ok(())
    }

    /// Checks a caller's destination against the renderer's size and views it in the
    /// renderer's format; `None` for the own target.
    fn caller_view(&self, dest: &Dest) -> Result<Option<wgpu::TextureView>> {
        let (width, height) = (self.target.width, self.target.height);
        match dest {
            Dest::Own => Ok(None),
            Dest::Caller(d) => {
                let size = d.texture.size();
                if (size.width, size.height) != (width, height) {
                    return Err(Error::input(
                        "render: destination",
                        format!(
                            "{} x {} texture for a {width} x {height} renderer; resize it first",
                            size.width, size.height
                        ),
                    ));
                }
                if let Some([x, y, w, h]) = d.viewport {
                    if w == 0 || h == 0 || x + w > width || y + h > height {
                        return Err(Error::input(
                            "render: viewport",
                            format!("{w} x {h} at ({x}, {y}) is not inside {width} x {height}"),
                        ));
                    }
                }
                Ok(Some(d.texture.create_view(&wgpu::TextureViewDescriptor {
                    format: Some(self.target.format),
                    ..Default::default()
                })))
            }
        }
    }

    /// Checks the skin's indices, uploads its indices (and host vertices) and lists its draw
    /// for `pass`; returns where its vertices are, `None` when it has no triangles.
    fn upload_skin<'m>(
        &mut self,
        mesh: &SkinMesh<'m>,
        pass: Pass,
        list: &mut DrawList,
    ) -> Result<Option<SkinVertices<'m>>> {
        let count = mesh.vertex_count()?;
        if let Some((k, t)) = mesh
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as u64 >= count))
        {
            return Err(Error::input(
                format!("render: skin triangle {k}"),
                format!("{t:?} indexes past the {count} vertices"),
            ));
        }
        if mesh.triangles.is_empty() {
            return Ok(None);
        }
        let n = u32::try_from(3 * mesh.triangles.len())
            .map_err(|_| Error::input("render: skin", "more than 2^32 indices"))?;
        self.skin_indices.write(
            &self.device,
            &self.queue,
            bytemuck::cast_slice(mesh.triangles),
        )?;
        if let SkinVertices::Cpu { positions, normals } = mesh.vertices {
            self.skin_positions.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(positions),
            )?;
            self.skin_normals
                .write(&self.device, &self.queue, bytemuck::cast_slice(normals))?;
        }
        match pass {
            Pass::Opaque => list.opaque.push((Geometry::Skin, 0..n, SLOT_SKIN)),
            Pass::Translucent => list.translucent = Some((0..n, SLOT_SKIN_TRANSLUCENT)),
        }
        Ok(Some(mesh.vertices))
    }

    /// Begins the render pass into the own target or `caller_view`: colour cleared to the
    /// background (or loaded, unless `clear`), depth cleared, within `viewport` if given.
    fn begin_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        caller_view: Option<&wgpu::TextureView>,
        viewport: Option<[u32; 4]>,
        clear: bool,
    ) -> wgpu::RenderPass<'e> {
        let bg = self.palette.background.map(|c| srgb_to_linear(c) as f64);
        let (color_view, resolve_target) = match (caller_view, &self.target.msaa_view) {
            (None, _) => self.target.attachment(),
            (Some(view), Some(msaa)) => (msaa, Some(view)),
            (Some(view), None) => (view, None),
        };
        // Multisampled, only the resolved picture is kept, unless a later panel loads it
        // again (the resolve writes the whole texture from it).
        let store = match (resolve_target, caller_view) {
            (Some(_), None) => wgpu::StoreOp::Discard,
            _ => wgpu::StoreOp::Store,
        };
        let load = if clear {
            wgpu::LoadOp::Clear(wgpu::Color {
                r: bg[0],
                g: bg[1],
                b: bg[2],
                a: 1.0,
            })
        } else {
            wgpu::LoadOp::Load
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("render"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations { load, store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some([x, y, w, h]) = viewport {
            pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        }
        pass
    }

    /// Records `list`'s draws: the opaque ones first (rebinding buffers only when the geometry
    /// changes), then the translucent skin with its own pipeline.
    fn record_draws(
        &self,
        pass: &mut wgpu::RenderPass,
        skin_source: Option<SkinVertices>,
        list: &DrawList,
    ) {
        let skin_buffers = match skin_source {
            Some(SkinVertices::Gpu { positions, normals }) => Some((positions, normals)),
            Some(SkinVertices::Cpu { .. }) => {
                self.skin_positions.get().zip(self.skin_normals.get())
            }
            None => None,
        };
        let bind = |pass: &mut wgpu::RenderPass, geometry: Geometry| {
            let (p, n, i) = match geometry {
                Geometry::Skin => (
                    skin_buffers.map(|b| b.0),
                    skin_buffers.map(|b| b.1),
                    self.skin_indices.get(),
                ),
                Geometry::Anatomy => (
                    self.anatomy_positions.get(),
                    self.anatomy_normals.get(),
                    self.anatomy_indices.get(),
                ),
            };
            if let (Some(p), Some(n), Some(i)) = (p, n, i) {
                pass.set_vertex_buffer(0, p.slice(..));
                pass.set_vertex_buffer(1, n.slice(..));
                pass.set_index_buffer(i.slice(..), wgpu::IndexFormat::Uint32);
            }
        };
        pass.set_pipeline(&self.pipelines.opaque);
        let mut bound = None;
        for (geometry, range, slot) in &list.opaque {
            if bound != Some(*geometry) {
                bind(pass, *geometry);
                bound = Some(*geometry);
            }
            pass.set_bind_group(0, &self.pipelines.bind_group, &[*slot * SLOT_STRIDE as u32]);
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
        if let Some((range, slot)) = &list.translucent {
            pass.set_pipeline(&self.pipelines.translucent);
            bind(pass, Geometry::Skin);
            pass.set_bind_group(0, &self.pipelines.bind_group, &[*slot * SLOT_STRIDE as u32]);
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
    }

    /// All parts in one vertex and one index buffer, their triangles grouped by kind so that
    /// each kind is one draw.
    fn upload_anatomy(&mut self, anatomy: &AnatomyMeshes, list: &mut DrawList) -> Result<()> {
        let vertices: usize = anatomy.parts.iter().map(|p| p.0.len()).sum();
        if vertices > u32::MAX as usize {
            return Err(Error::input("render: anatomy", "more than 2^32 vertices"));
        }
        let mut positions = Vec::with_capacity(vertices);
        let mut normals = Vec::with_capacity(vertices);
        let mut by_kind: [Vec<u32>; 4] = Default::default();
        for (k, (points, triangles, kind)) in anatomy.parts.iter().enumerate() {
            if let Some(t) = triangles
                .iter()
                .find(|t| t.iter().any(|&i| i as usize >= points.len()))
            {
                return Err(Error::input(
                    format!("render: anatomy part {k}"),
                    format!("triangle {t:?} indexes past its {} vertices", points.len()),
                ));
            }
            let base = positions.len() as u32;
            positions.extend(points.iter().map(|p| [p[0], p[1], p[2], 1.0]));
            normals.extend(vertex_normals(points, triangles));
            by_kind[kind_index(*kind)].extend(triangles.iter().flatten().map(|&i| base + i));
        }
        let mut indices = Vec::with_capacity(by_kind.iter().map(Vec::len).sum());
        for (k, kind) in PART_KINDS.into_iter().enumerate() {
            if by_kind[k].is_empty() {
                continue;
            }
            let start = u32::try_from(indices.len())
                .map_err(|_| Error::input("render: anatomy", "more than 2^32 indices"))?;
            indices.extend_from_slice(&by_kind[k]);
            let end = u32::try_from(indices.len())
                .map_err(|_| Error::input("render: anatomy", "more than 2^32 indices"))?;
            list.opaque
                .push((Geometry::Anatomy, start..end, slot_of(kind)));
        }
        if !indices.is_empty() {
            self.anatomy_positions.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&positions),
            )?;
            self.anatomy_normals.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&normals),
            )?;
            self.anatomy_indices.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&indices),
            )?;
        }
        Ok(())
    }

    /// The uniforms (camera, light and colour) of every slot; `heat`: the skin's are drawn in
    /// heat colours.
    fn write_uniforms(&self, aspect: f32, heat: bool) {
        let view_proj = self.camera.view_projection(aspect).to_cols_array_2d();
        let light = self.shading.light_world(&self.camera);
        let linear = |c: [u8; 3], a: f32| {
            [
                srgb_to_linear(c[0]),
                srgb_to_linear(c[1]),
                srgb_to_linear(c[2]),
                a,
            ]
        };
        let p = &self.palette;
        let slots = [
            (SLOT_SKIN, linear(p.skin, 1.0), true),
            (
                SLOT_SKIN_TRANSLUCENT,
                linear(p.skin, p.skin_alpha.clamp(0.0, 1.0)),
                false,
            ),
            (slot_of(PartKind::Bone), linear(p.bone, 1.0), true),
            (slot_of(PartKind::Stuffing), linear(p.stuffing, 1.0), true),
            (slot_of(PartKind::Muscle), linear(p.muscle, 1.0), true),
        ];
        for (slot, color, two_sided) in slots {
            let skin = slot == SLOT_SKIN || slot == SLOT_SKIN_TRANSLUCENT;
            let u = DrawUniform {
                view_proj,
                eye: self.camera.eye.extend(1.0).to_array(),
                light: light
                    .extend(self.shading.ambient.clamp(0.0, 1.0))
                    .to_array(),
                color,
                flags: [
                    if two_sided { 1.0 } else { 0.0 },
                    if heat && skin { 1.0 } else { 0.0 },
                    0.0,
                    0.0,
                ],
            };
            self.queue.write_buffer(
                &self.pipelines.uniforms,
                slot as u64 * SLOT_STRIDE,
                bytemuck::bytes_of(&u),
            );
        }
    }
}
