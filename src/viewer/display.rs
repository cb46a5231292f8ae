//! The display pass: renderer buffers → exposure and tonemapper → sRGB rgba8 texture, on the
//! GPU (shaders/viewer_display.wgsl), registered with egui-wgpu so egui draws it without any
//! CPU readback. It also owns what is shown: the image, one (s,t) technique, or all techniques
//! of one path length side by side, weighted or not.

use crate::render::Renderer;
use crate::render::strategies::Technique;
use anyhow::{Result, bail};

const SHADER: &str = include_str!("../../shaders/viewer_display.wgsl");

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tonemapper {
    /// clamp(x · 2^EV), as `bidir render` writes PNGs.
    Clamp,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
    /// x / (1 + luminance).
    Reinhard,
}

impl Tonemapper {
    pub const ALL: [Tonemapper; 3] = [Tonemapper::Clamp, Tonemapper::Aces, Tonemapper::Reinhard];

    pub fn label(self) -> &'static str {
        match self {
            Tonemapper::Clamp => "Linear (clamp)",
            Tonemapper::Aces => "Filmic (ACES fit)",
            Tonemapper::Reinhard => "Reinhard",
        }
    }

    fn gpu_code(self) -> u32 {
        self as u32
    }

    /// The shader's curve in f64, for tests: linear RGB (already exposed) → [0, 1].
    pub fn apply(self, c: [f64; 3]) -> [f64; 3] {
        let c = c.map(|x| if x > 0.0 { x } else { 0.0 });
        let out = match self {
            Tonemapper::Clamp => c,
            Tonemapper::Aces => c.map(|x| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)),
            Tonemapper::Reinhard => {
                let l = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
                c.map(|x| x / (1.0 + l))
            }
        };
        out.map(|x| x.clamp(0.0, 1.0))
    }
}

/// The sRGB transfer function.
pub fn srgb_encode(x: f64) -> f64 {
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// What the display shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The full image.
    Image,
    /// One technique's image.
    Technique {
        technique: Technique,
        unweighted: bool,
    },
    /// Every technique of path length k, s = 0..k from left to right.
    PathLength { k: u32, unweighted: bool },
}

impl View {
    /// The path length whose strategy images the renderer must record, if any.
    pub fn strategy_k(self) -> Option<u32> {
        match self {
            View::Image => None,
            View::Technique { technique, .. } => Some(technique.k()),
            View::PathLength { k, .. } => Some(k),
        }
    }
}

/// The black columns between tiles of a path-length view.
pub fn tile_gap(width: u32) -> u32 {
    (width / 32).max(2)
}

/// Where the display's pixels come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    pub tiles: u32,
    pub gap: u32,
    /// Strategy regions (None: the image), tile 0's and the step between tiles.
    pub regions: Option<(u32, u32)>,
}

impl Layout {
    /// The layout of `view` for `renderer`, or an error when it does not record the images.
    pub fn of(view: View, renderer: &Renderer) -> Result<Layout> {
        let s = renderer.settings();
        let (width, height) = (s.width, s.height);
        let missing = || anyhow::anyhow!("the renderer does not record these strategy images");
        Ok(match view {
            View::Image => Layout {
                width,
                height,
                tiles: 1,
                gap: 0,
                regions: None,
            },
            View::Technique {
                technique,
                unweighted,
            } => Layout {
                width,
                height,
                tiles: 1,
                gap: 0,
                regions: Some((
                    renderer
                        .strategy_region(technique, unweighted)
                        .ok_or_else(missing)?,
                    0,
                )),
            },
            View::PathLength { k, unweighted } => {
                let first = Technique { s: 0, t: k + 1 };
                let region = renderer
                    .strategy_region(first, unweighted)
                    .ok_or_else(missing)?;
                if renderer
                    .strategy_region(Technique { s: k, t: 1 }, unweighted)
                    .is_none()
                {
                    bail!("the renderer does not record every technique of k = {k}");
                }
                Layout {
                    width,
                    height,
                    tiles: k + 1,
                    gap: tile_gap(width),
                    regions: Some((region, 2)),
                }
            }
        })
    }

    /// The texture size.
    pub fn size(&self) -> (u32, u32) {
        (
            self.tiles * self.width + (self.tiles - 1) * self.gap,
            self.height,
        )
    }

    /// The tile and render pixel under texture pixel (x, y), or None over a gap.
    pub fn pixel_at(&self, x: u32, y: u32) -> Option<(u32, u32, u32)> {
        let cell = self.width + self.gap;
        let (tile, px) = (x / cell, x % cell);
        (px < self.width && tile < self.tiles && y < self.height).then_some((tile, px, y))
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DisplayParams {
    width: u32,
    height: u32,
    tiles: u32,
    gap: u32,
    source: u32,
    first_region: u32,
    region_stride: u32,
    tonemapper: u32,
    exposure: f32,
    pad: [f32; 3],
}

/// The rgba8 texture the display pass writes (already sRGB-encoded), and the view egui draws.
pub struct DisplayTarget {
    pub texture: wgpu::Texture,
    /// A plain Rgba8Unorm view. egui-wgpu expects textures that are not sRGB-aware: it takes
    /// the sampled values as display (gamma) values. An Rgba8UnormSrgb view would be decoded
    /// to linear by the sampler and shown as if linear were display values, far too dark.
    pub egui_view: wgpu::TextureView,
    storage_view: wgpu::TextureView,
    pub size: (u32, u32),
}

impl DisplayTarget {
    /// A target of `size` that egui draws as `texture` (registered with egui's renderer the
    /// first time, pointed at the new target after).
    pub fn registered(
        render_state: &egui_wgpu::RenderState,
        size: (u32, u32),
        texture: &mut Option<egui::TextureId>,
    ) -> DisplayTarget {
        let device = &render_state.device;
        let target = DisplayTarget::new(device, size);
        let mut egui_renderer = render_state.renderer.write();
        match *texture {
            Some(id) => egui_renderer.update_egui_texture_from_wgpu_texture(
                device,
                &target.egui_view,
                wgpu::FilterMode::Nearest,
                id,
            ),
            None => {
                *texture = Some(egui_renderer.register_native_texture(
                    device,
                    &target.egui_view,
                    wgpu::FilterMode::Nearest,
                ))
            }
        }
        target
    }

    /// `target`, made again (see [`DisplayTarget::registered`]) when it is missing or of
    /// another size than `size`.
    pub fn ensure<'a>(
        target: &'a mut Option<DisplayTarget>,
        render_state: &egui_wgpu::RenderState,
        size: (u32, u32),
        texture: &mut Option<egui::TextureId>,
    ) -> &'a DisplayTarget {
        if target.as_ref().map(|t| t.size) != Some(size) {
            *target = Some(DisplayTarget::registered(render_state, size, texture));
        }
        target.as_ref().expect("made above")
    }

    pub fn new(device: &wgpu::Device, size: (u32, u32)) -> DisplayTarget {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewer display"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let egui_view = texture.create_view(&wgpu::TextureViewDescriptor {
            usage: Some(wgpu::TextureUsages::TEXTURE_BINDING),
            ..Default::default()
        });
        let storage_view = texture.create_view(&wgpu::TextureViewDescriptor {
            usage: Some(wgpu::TextureUsages::STORAGE_BINDING),
            ..Default::default()
        });
        DisplayTarget {
            texture,
            egui_view,
            storage_view,
            size,
        }
    }
}

/// The compute pipeline of the display pass.
pub struct DisplayPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// The bind group of the last run and what it binds, made again only when the renderer
    /// or the target changes (not once per iteration).
    group: Option<(BoundResources, wgpu::BindGroup)>,
}

/// The resources a display bind group refers to (wgpu handles compare by identity).
#[derive(PartialEq)]
struct BoundResources {
    image: wgpu::Buffer,
    strategy_means: wgpu::Buffer,
    target: wgpu::TextureView,
}

impl DisplayPass {
    pub fn new(device: &wgpu::Device) -> DisplayPass {
        let storage = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("viewer display"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1),
                storage(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Unorm,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("viewer_display.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewer display"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("viewer display"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("display"),
            compilation_options: Default::default(),
            cache: None,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewer display params"),
            size: std::mem::size_of::<DisplayParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        DisplayPass {
            pipeline,
            layout,
            params,
            group: None,
        }
    }

    /// [`DisplayPass::run`] on `renderer`'s image and strategy means, on the front end's
    /// device: what the viewer window and the web page show.
    pub fn show(
        &mut self,
        render_state: &egui_wgpu::RenderState,
        renderer: &Renderer,
        layout: &Layout,
        tonemapper: Tonemapper,
        exposure_ev: f32,
        target: &DisplayTarget,
    ) {
        self.run(
            &render_state.device,
            &render_state.queue,
            renderer.accumulation_buffer(),
            renderer.strategy_means_buffer(),
            layout,
            tonemapper,
            exposure_ev,
            target,
        );
    }

    /// Writes `layout`'s view of `image` / `strategy_means` into `target` (whose size must
    /// be `layout.size()`), exposed by `exposure_ev` stops, and submits it.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &wgpu::Buffer,
        strategy_means: &wgpu::Buffer,
        layout: &Layout,
        tonemapper: Tonemapper,
        exposure_ev: f32,
        target: &DisplayTarget,
    ) {
        let (first_region, region_stride) = layout.regions.unwrap_or((0, 0));
        let params = DisplayParams {
            width: layout.width,
            height: layout.height,
            tiles: layout.tiles,
            gap: layout.gap,
            source: layout.regions.is_some() as u32,
            first_region,
            region_stride,
            tonemapper: tonemapper.gpu_code(),
            exposure: exposure_ev.exp2(),
            pad: [0.0; 3],
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let bound = BoundResources {
            image: image.clone(),
            strategy_means: strategy_means.clone(),
            target: target.storage_view.clone(),
        };
        if self.group.as_ref().is_none_or(|(b, _)| *b != bound) {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("viewer display"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: image.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: strategy_means.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&target.storage_view),
                    },
                ],
            });
            self.group = Some((bound, group));
        }
        let group = &self.group.as_ref().expect("made above").1;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("viewer display"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("viewer display"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(target.size.0.div_ceil(8), target.size.1.div_ceil(8), 1);
        }
        queue.submit([encoder.finish()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shader_validates() {
        let module = naga::front::wgsl::parse_str(SHADER).expect("viewer_display.wgsl parses");
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .expect("viewer_display.wgsl validates");
    }

    #[test]
    fn tonemappers_are_monotone_and_bounded() {
        for op in Tonemapper::ALL {
            let mut last = -1.0;
            for i in 0..200 {
                let x = i as f64 * 0.05;
                let y = op.apply([x; 3])[0];
                assert!((0.0..=1.0).contains(&y));
                assert!(y >= last, "{op:?} falls at {x}");
                last = y;
            }
            assert_eq!(op.apply([-1.0, f64::NAN, 0.0]), [0.0; 3]);
        }
        // Filmic compresses highlights instead of clipping them.
        assert!(Tonemapper::Aces.apply([2.0; 3])[0] < Tonemapper::Aces.apply([4.0; 3])[0]);
    }

    #[test]
    fn path_length_layout_maps_texture_pixels_to_tiles() {
        let l = Layout {
            width: 10,
            height: 4,
            tiles: 3,
            gap: 2,
            regions: Some((1, 2)),
        };
        assert_eq!(l.size(), (34, 4));
        assert_eq!(l.pixel_at(0, 0), Some((0, 0, 0)));
        assert_eq!(l.pixel_at(10, 0), None);
        assert_eq!(l.pixel_at(12, 3), Some((1, 0, 3)));
        assert_eq!(l.pixel_at(33, 1), Some((2, 9, 1)));
        assert_eq!(l.pixel_at(34, 1), None);
        assert_eq!(l.pixel_at(0, 4), None);
    }
}
