//! Bind group layouts and compute pipelines for the passes (bindings.wgsl is the other side).

use super::binding_parts::BindingParts;
use super::pass_bindings::PassBindings;
use super::shaders::{Pass, SplatMode, pass_source};
use crate::scene::features::FeatureSet;
use web_time::Instant;

/// One pass: its pipeline, over a layout of just the bindings it uses (pass_bindings.rs).
pub struct PassPipeline {
    pub pass: Pass,
    pub pipeline: wgpu::ComputePipeline,
    pub bindings: PassBindings,
    pub scene_layout: wgpu::BindGroupLayout,
    pub state_layout: wgpu::BindGroupLayout,
}

/// The passes' pipelines. Group 0: the per-wave parameters (dynamic offset) and the scene;
/// group 1: the path state. Each pass's layout holds only the bindings it uses; `full` holds
/// all of them, for kernels outside the passes (bench-rays, the shader tests), and exists
/// where the adapter allows that many storage buffers per shader stage.
pub struct PassPipelines {
    pub pipelines: Vec<PassPipeline>,
    pub full: Option<[wgpu::BindGroupLayout; 2]>,
    /// Wall time spent creating the shader modules and pipelines (the driver compiles here).
    pub compile_seconds: f64,
}

/// What the kernels are compiled for: the splat arithmetic, the scene's features (override
/// constants), whether the strategy-image bookkeeping exists at all, and how the scene's big
/// arrays are cut over bindings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelConfig {
    pub splat: SplatMode,
    pub features: FeatureSet,
    pub strategies: bool,
    pub parts: BindingParts,
    /// The traversal stack's entries (`WideBvh::traversal_stack`).
    pub traversal_stack: u32,
}

/// Storage buffers in group 0 (the scene, besides binding 0's parameters) and group 1 (the
/// path state, bindings.wgsl), not counting the parts of split scene arrays (binding_parts.rs).
pub const SCENE_BINDINGS: u32 = 5;
pub const STATE_BINDINGS: u32 = 11;

/// A compute-visible storage buffer entry of a bind group layout.
pub fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The layout entries of group 0 (`scene`: binding 0 is the per-wave parameters) and group 1
/// (`state`) for these bindings.
fn layout_entries(
    params_size: u64,
    scene: &[u32],
    state: &[u32],
) -> [Vec<wgpu::BindGroupLayoutEntry>; 2] {
    let params = wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: true,
            min_binding_size: wgpu::BufferSize::new(params_size),
        },
        count: None,
    };
    let scene = scene
        .iter()
        .map(|&b| {
            if b == 0 {
                params
            } else {
                storage_entry(b, true)
            }
        })
        .collect();
    let state = state.iter().map(|&b| storage_entry(b, false)).collect();
    [scene, state]
}

fn layouts(
    device: &wgpu::Device,
    entries: &[Vec<wgpu::BindGroupLayoutEntry>; 2],
    what: &str,
) -> [wgpu::BindGroupLayout; 2] {
    [("scene", &entries[0]), ("path state", &entries[1])].map(|(group, entries)| {
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(&format!("{what}: {group}")),
            entries,
        })
    })
}

impl PassPipelines {
    /// Fails, before anything is created, when a pass needs more storage buffers per shader
    /// stage than the adapter allows, naming the pass.
    pub fn new(
        device: &wgpu::Device,
        params_size: u64,
        config: &KernelConfig,
        cache: Option<&wgpu::PipelineCache>,
    ) -> anyhow::Result<PassPipelines> {
        let constants = config.features.constants();
        let start = Instant::now();
        let limit = device.limits().max_storage_buffers_per_shader_stage;
        let sources: Vec<(Pass, String, PassBindings)> = Pass::ALL
            .into_iter()
            .map(|pass| {
                let src = pass_source(
                    pass,
                    config.splat,
                    config.strategies,
                    &config.parts,
                    config.traversal_stack,
                );
                let bindings = PassBindings::of(&src, pass.entry_point())
                    .map_err(|e| anyhow::anyhow!("{}: {e}", pass.entry_point()))?;
                Ok((pass, src, bindings))
            })
            .collect::<anyhow::Result<_>>()?;
        let over: Vec<String> = sources
            .iter()
            .filter(|(_, _, b)| b.storage_buffers() > limit)
            .map(|(pass, _, b)| format!("{} {}", pass.entry_point(), b.storage_buffers()))
            .collect();
        if !over.is_empty() {
            anyhow::bail!(
                "these passes need more storage buffers per shader stage than this adapter's max_storage_buffers_per_shader_stage of {limit}: {}",
                over.join(", ")
            );
        }
        let pipelines = sources
            .into_iter()
            .map(|(pass, src, bindings)| {
                let entries = layout_entries(params_size, &bindings.scene, &bindings.state);
                let [scene_layout, state_layout] = layouts(device, &entries, pass.entry_point());
                let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(pass.entry_point()),
                    bind_group_layouts: &[Some(&scene_layout), Some(&state_layout)],
                    immediate_size: 0,
                });
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(pass.entry_point()),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                });
                let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(pass.entry_point()),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some(pass.entry_point()),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        // Off: every pass writes its workgroup memory before it reads it (the
                        // shadow-ray queue and the connection pass's round flag, see
                        // shadow_ray_queue.wgsl). Where the driver cannot zero it natively
                        // (wgpu's GL backend) naga's polyfill has invocation 0 store every word
                        // of the connection pass's 14 KiB queue: on llvmpipe's GL the pass
                        // took 740 ms per iteration with it and 126 without (BPT 2.9x, the
                        // image the same bit for bit). Browsers zero it regardless.
                        zero_initialize_workgroup_memory: false,
                    },
                    cache,
                });
                PassPipeline {
                    pass,
                    pipeline,
                    bindings,
                    scene_layout,
                    state_layout,
                }
            })
            .collect();
        let all_scene: Vec<u32> = (0..=SCENE_BINDINGS)
            .chain(config.parts.extra_binding_numbers())
            .collect();
        let all_state: Vec<u32> = (0..STATE_BINDINGS).collect();
        let full = (all_scene.len() as u32 + STATE_BINDINGS <= limit).then(|| {
            layouts(
                device,
                &layout_entries(params_size, &all_scene, &all_state),
                "all bindings",
            )
        });
        Ok(PassPipelines {
            pipelines,
            full,
            compile_seconds: start.elapsed().as_secs_f64(),
        })
    }

    pub fn pass(&self, pass: Pass) -> &PassPipeline {
        self.pipelines
            .iter()
            .find(|p| p.pass == pass)
            .expect("every pass has a pipeline")
    }

    pub fn get(&self, pass: Pass) -> &wgpu::ComputePipeline {
        &self.pass(pass).pipeline
    }
}

/// Workgroup counts for `threads` invocations of a 64-wide kernel, folded into 2-D when the
/// x dimension would exceed the adapter's limit (the shaders' flat_index undoes the fold).
/// A bind-group entry binding the whole of `buffer`.
pub fn buffer_entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

pub fn dispatch_size(threads: u32, max_per_dim: u32) -> (u32, u32) {
    let groups = threads.div_ceil(64).max(1);
    let x = groups.min(max_per_dim);
    (x, groups.div_ceil(x))
}
