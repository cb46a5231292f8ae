//! The shader unit-test harness: runs a WGSL `test_kernel(i, x)` over N input vec4s and
//! returns K output vec4s per input, optionally with a scene bound (group 0/1 of the
//! renderer). Pattern of wgpu's own tests/wgpu-gpu/shader harness.

use bidir::gpu::GpuContext;
use bidir::gpu::pipelines::{dispatch_size, storage_entry};
use bidir::gpu::readback::read_buffer;
use bidir::gpu::shaders::{pure_modules, scene_modules};
use bidir::render::{RenderSettings, Renderer};
use std::sync::OnceLock;
use wgpu::util::DeviceExt;

pub fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| match GpuContext::new(None) {
        Ok(c) => c,
        Err(e) => panic!("GPU tests need an adapter: {e:#}"),
    })
}

fn wrapper(group: u32, outputs_per_input: u32) -> String {
    format!(
        r#"
@group({group}) @binding(0) var<storage, read> t_in: array<vec4<f32>>;
@group({group}) @binding(1) var<storage, read_write> t_out: array<vec4<f32>>;
const T_STRIDE: u32 = {outputs_per_input}u;
fn t_write(i: u32, k: u32, v: vec4<f32>) {{ t_out[i * T_STRIDE + k] = v; }}
@compute @workgroup_size(64)
fn t_main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {{
    let i = gid.x + gid.y * ng.x * 64u;
    if i >= arrayLength(&t_in) {{ return; }}
    test_kernel(i, t_in[i]);
}}
"#
    )
}

/// A small renderer over `scene`, for kernels that only need its scene bindings.
pub fn scene_renderer(scene: &bidir::scene::Scene) -> Renderer {
    let settings = RenderSettings {
        width: 8,
        height: 8,
        ..Default::default()
    };
    Renderer::new(ctx(), scene, settings).expect("upload the test scene")
}

/// Runs `kernel` (WGSL defining `fn test_kernel(i: u32, x: vec4<f32>)`, which writes with
/// `t_write(i, k, v)` for k < outputs_per_input) on the pure modules.
pub fn run_pure(kernel: &str, inputs: &[[f32; 4]], outputs_per_input: u32) -> Vec<[f32; 4]> {
    run(None, kernel, inputs, outputs_per_input)
}

/// As [`run_pure`], with the renderer's scene bound, so the kernel can trace rays and sample
/// lights.
pub fn run_with_scene(
    renderer: &Renderer,
    kernel: &str,
    inputs: &[[f32; 4]],
    outputs_per_input: u32,
) -> Vec<[f32; 4]> {
    run(Some(renderer), kernel, inputs, outputs_per_input)
}

fn run(
    renderer: Option<&Renderer>,
    kernel: &str,
    inputs: &[[f32; 4]],
    outputs_per_input: u32,
) -> Vec<[f32; 4]> {
    let ctx = ctx();
    let device = &ctx.device;
    // A kernel that does not compile or validate fails its own test with wgpu's message
    // (the device's uncaptured-error handler only records errors, for the renderer to report).
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let group = if renderer.is_some() { 2 } else { 0 };
    let bindings = renderer.map(|r| r.scene_bindings().expect("the full layouts on lavapipe"));
    let prelude = match &bindings {
        Some(b) => scene_modules(&b.parts, b.traversal_stack),
        None => pure_modules(),
    };
    let source = format!("{prelude}\n{kernel}\n{}", wrapper(group, outputs_per_input));
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("test kernel"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let test_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("test io"),
        entries: &[storage_entry(0, true), storage_entry(1, false)],
    });
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> = match &bindings {
        Some(b) => vec![
            Some(b.scene_layout),
            Some(b.state_layout),
            Some(&test_layout),
        ],
        None => vec![Some(&test_layout)],
    };
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &layouts,
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("test kernel"),
        layout: Some(&layout),
        module: &module,
        entry_point: Some("t_main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("t_in"),
        contents: bytemuck::cast_slice(inputs),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out_size = (inputs.len() as u64 * outputs_per_input as u64 * 16).max(16);
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("t_out"),
        size: out_size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let io = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &test_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        if let Some(b) = &bindings {
            pass.set_bind_group(0, b.scene_group, &[0]);
            pass.set_bind_group(1, b.state_group, &[]);
        }
        pass.set_bind_group(group, &io, &[]);
        let (x, y) = dispatch_size(
            inputs.len() as u32,
            device.limits().max_compute_workgroups_per_dimension,
        );
        pass.dispatch_workgroups(x, y, 1);
    }
    ctx.queue.submit([encoder.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        panic!(
            "the test kernel failed validation: {}",
            bidir::gpu::context::describe(&e)
        );
    }
    let bytes = read_buffer(device, &ctx.queue, &output, out_size).expect("readback");
    let mut out: Vec<[f32; 4]> = bytemuck::cast_slice(&bytes).to_vec();
    out.truncate(inputs.len() * outputs_per_input as usize);
    out
}

/// splitmix64: a small deterministic generator for test inputs.
pub struct TestRng(pub u64);

impl TestRng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 24 bits, as the GPU's.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / 16777216.0
    }

    pub fn unit4(&mut self) -> [f32; 4] {
        [self.unit(), self.unit(), self.unit(), self.unit()]
    }
}

/// A WGSL `Material` constructor expression.
pub fn wgsl_material(kind: u32, base: [f32; 3], alpha: f32, ior: f32, coat_f0: f32) -> String {
    wgsl_material_with(kind, base, alpha, ior, coat_f0, 0.0)
}

/// A WGSL `Material` with a metal share (the metallic-roughness kind), IOR 1.5.
pub fn wgsl_metallic_material(
    kind: u32,
    base: [f32; 3],
    alpha: f32,
    coat_f0: f32,
    metallic: f32,
) -> String {
    wgsl_material_with(kind, base, alpha, 1.5, coat_f0, metallic)
}

fn wgsl_material_with(
    kind: u32,
    base: [f32; 3],
    alpha: f32,
    ior: f32,
    coat_f0: f32,
    metallic: f32,
) -> String {
    WgslMaterial {
        kind,
        base,
        alpha,
        ior,
        coat: [coat_f0, coat_f0, coat_f0, 1.0],
        metallic,
        ..WgslMaterial::default()
    }
    .wgsl()
}

/// Every field of a WGSL `Material` that the BSDF tests set.
#[derive(Clone, Copy)]
pub struct WgslMaterial {
    pub kind: u32,
    pub base: [f32; 3],
    pub alpha: f32,
    pub ior: f32,
    /// The coat's F0 (rgb) and F90.
    pub coat: [f32; 4],
    pub metallic: f32,
    pub transmission: f32,
    pub thin_walled: bool,
}

impl Default for WgslMaterial {
    fn default() -> Self {
        WgslMaterial {
            kind: 0,
            base: [1.0; 3],
            alpha: 0.0,
            ior: 1.5,
            coat: [0.04, 0.04, 0.04, 1.0],
            metallic: 0.0,
            transmission: 0.0,
            thin_walled: false,
        }
    }
}

impl WgslMaterial {
    pub fn wgsl(&self) -> String {
        let [r, g, b] = self.base;
        let [c0, c1, c2, c3] = self.coat;
        format!(
            "Material(vec4<f32>({r:?}, {g:?}, {b:?}, 1.0), vec4<f32>(0.0), vec4<f32>({c0:?}, {c1:?}, {c2:?}, {c3:?}), {:?}, {:?}, {:?}, {:?}, {}u, 0u, {}u, 0u, 0.0)",
            self.alpha,
            self.ior,
            self.metallic,
            self.transmission,
            self.kind,
            self.thin_walled as u32
        )
    }
}

/// A WGSL plastic `Material` with a coloured coat (KHR_materials_specular): F0 per channel
/// and F90.
pub fn wgsl_coloured_plastic(base: [f32; 3], alpha: f32, f0: [f32; 3], f90: f32) -> String {
    WgslMaterial {
        kind: 5,
        base,
        alpha,
        coat: [f0[0], f0[1], f0[2], f90],
        ..WgslMaterial::default()
    }
    .wgsl()
}

/// A WGSL rough dielectric (kind 7): refracting, or thin-walled.
pub fn wgsl_rough_dielectric(base: [f32; 3], alpha: f32, ior: f32, thin_walled: bool) -> String {
    WgslMaterial {
        kind: 7,
        base,
        alpha,
        ior,
        thin_walled,
        ..WgslMaterial::default()
    }
    .wgsl()
}

/// A WGSL metallic-roughness material (kind 6) with a transmitting share.
pub fn wgsl_transmissive_metallic(
    base: [f32; 3],
    alpha: f32,
    metallic: f32,
    transmission: f32,
    thin_walled: bool,
) -> String {
    WgslMaterial {
        kind: 6,
        base,
        alpha,
        metallic,
        transmission,
        thin_walled,
        ..WgslMaterial::default()
    }
    .wgsl()
}
