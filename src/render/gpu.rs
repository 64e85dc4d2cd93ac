//! The wgpu render pipeline: particles as instanced discs into an offscreen RGBA8 texture,
//! read back row by row. Three draws share one instance buffer: the base group opaque
//! (marking the stencil), then the overlay group translucent where the base was drawn and
//! opaque elsewhere, each pixel blended at most once (stencil increment) so overlapping
//! discs of one group never darken each other.

use crate::gpu::{ContextOptions, GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// One disc: centre (m) and colour (RGBA8).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Instance {
    pub pos: [f32; 2],
    pub color: [u8; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ViewUniform {
    scale: [f32; 2],
    offset: [f32; 2],
    radius: f32,
    _pad: [f32; 3],
}

/// World rectangle (m) shown by a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

const STENCIL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

struct Target {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    stencil: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The GPU side of the renderer. Holds its own device (the solver's device, if any, is not
/// shared: rendering is infrequent and this keeps the solver untouched).
pub struct GpuRenderer {
    pub ctx: GpuContext,
    base: wgpu::RenderPipeline,
    over_blend: wgpu::RenderPipeline,
    over_opaque: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    target: Option<Target>,
}

fn stencil(compare: wgpu::CompareFunction, pass: wgpu::StencilOperation) -> wgpu::StencilState {
    let face = wgpu::StencilFaceState {
        compare,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op: pass,
    };
    wgpu::StencilState {
        front: face,
        back: face,
        read_mask: 0xff,
        write_mask: 0xff,
    }
}

impl GpuRenderer {
    pub fn new(opts: &ContextOptions) -> Result<GpuRenderer, GpuError> {
        let mut opts = opts.clone();
        // The renderer binds no storage buffer; keep the solver's requirements small.
        opts.requirements = crate::gpu::Requirements {
            particles: 1 << 16,
            cells: 1 << 16,
        };
        let ctx = GpuContext::new(&opts)?;
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/render.wgsl").into()),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<ViewUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Unorm8x4];
        let make = |label: &str, st: wgpu::StencilState, blend: Option<wgpu::BlendState>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Instance>() as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: &attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: STENCIL_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: st,
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::{CompareFunction as C, StencilOperation as S};
        let base = make("render base", stencil(C::Always, S::Replace), None);
        let over_blend = make(
            "render overlay blended",
            stencil(C::Equal, S::IncrementClamp),
            Some(wgpu::BlendState::ALPHA_BLENDING),
        );
        let over_opaque = make(
            "render overlay opaque",
            stencil(C::Equal, S::IncrementClamp),
            None,
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render view"),
            size: std::mem::size_of::<ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("render view"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        Ok(GpuRenderer {
            ctx,
            base,
            over_blend,
            over_opaque,
            uniform,
            bind_group,
            target: None,
        })
    }

    pub fn max_width(&self) -> u32 {
        self.ctx.limits.max_texture_dimension_2d
    }

    fn target(&mut self, width: u32, height: u32) -> &Target {
        let ok = matches!(&self.target, Some(t) if t.width == width && t.height == height);
        if !ok {
            let device = &self.ctx.device;
            let size = wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            };
            let tex = |label: &str, format| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                    view_formats: &[],
                })
            };
            let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            self.target = Some(Target {
                width,
                height,
                color: tex("frame colour", COLOR_FORMAT),
                stencil: tex("frame stencil", STENCIL_FORMAT),
                readback: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("frame readback"),
                    size: padded_row as u64 * height as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                padded_row,
            });
        }
        self.target.as_ref().unwrap()
    }

    /// Draw `instances` (the first `n_base` the base group, the rest the overlay) showing
    /// `rect` into a `width` x `height` image on `background`; discs of `radius` m.
    /// Returns tightly packed RGBA8 rows, top row first, alpha forced to 255.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        instances: &[Instance],
        n_base: usize,
        rect: Rect,
        radius: f64,
        width: u32,
        height: u32,
        background: [u8; 4],
    ) -> Vec<u8> {
        let sx = 2.0 / (rect.x1 - rect.x0);
        let sy = 2.0 / (rect.y1 - rect.y0);
        let u = ViewUniform {
            scale: [sx as f32, sy as f32],
            offset: [(-1.0 - rect.x0 * sx) as f32, (-1.0 - rect.y0 * sy) as f32],
            radius: radius as f32,
            _pad: [0.0; 3],
        };
        self.ctx
            .queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        self.target(width, height);
        let t = self.target.as_ref().unwrap();
        let device = &self.ctx.device;
        let buf = (!instances.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("render instances"),
                contents: bytemuck::cast_slice(instances),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let cview = t.color.create_view(&Default::default());
        let sview = t.stencil.create_view(&Default::default());
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let bg = |c: u8| c as f64 / 255.0;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("particles"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &cview,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg(background[0]),
                            g: bg(background[1]),
                            b: bg(background[2]),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &sview,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0),
                        store: wgpu::StoreOp::Discard,
                    }),
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some(buf) = &buf {
                let n = instances.len() as u32;
                let nb = n_base.min(instances.len()) as u32;
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, buf.slice(..));
                if nb > 0 {
                    pass.set_pipeline(&self.base);
                    pass.set_stencil_reference(1);
                    pass.draw(0..6, 0..nb);
                }
                if n > nb {
                    // Translucent over the base (stencil 1 -> 2), then opaque on the empty
                    // background (stencil 0 -> 1); each pixel at most once per draw.
                    pass.set_pipeline(&self.over_blend);
                    pass.set_stencil_reference(1);
                    pass.draw(0..6, nb..n);
                    pass.set_pipeline(&self.over_opaque);
                    pass.set_stencil_reference(0);
                    pass.draw(0..6, nb..n);
                }
            }
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &t.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &t.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(t.padded_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.ctx.queue.submit([enc.finish()]);
        let slice = t.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("device poll");
        rx.recv()
            .expect("map callback")
            .expect("mapping the frame read-back");
        let row = (width * 4) as usize;
        let mut out = vec![0u8; row * height as usize];
        {
            let view = slice.get_mapped_range().expect("mapped range");
            for y in 0..height as usize {
                let src = &view[y * t.padded_row as usize..][..row];
                out[y * row..][..row].copy_from_slice(src);
            }
        }
        t.readback.unmap();
        for px in out.chunks_exact_mut(4) {
            px[3] = 255;
        }
        out
    }
}
