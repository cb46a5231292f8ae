//! Bind group layouts and compute pipelines for the passes (bindings.wgsl is the other side).

use super::binding_parts::BindingParts;
use super::shaders::{Pass, SplatMode, pass_source};
use crate::scene::features::FeatureSet;
use std::time::Instant;

/// Group 0: the per-wave parameters (dynamic offset) and the scene; group 1: path state.
pub struct PassPipelines {
    pub scene_layout: wgpu::BindGroupLayout,
    pub state_layout: wgpu::BindGroupLayout,
    pub pipelines: Vec<(Pass, wgpu::ComputePipeline)>,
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
}

/// Storage buffers in group 0 (the scene) and group 1 (the path state, bindings.wgsl), not
/// counting the parts of split scene arrays (binding_parts.rs).
pub const SCENE_BINDINGS: u32 = 9;
pub const STATE_BINDINGS: u32 = 13;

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

impl PassPipelines {
    pub fn new(
        device: &wgpu::Device,
        params_size: u64,
        config: &KernelConfig,
        cache: Option<&wgpu::PipelineCache>,
    ) -> PassPipelines {
        let constants = config.features.constants();
        let start = Instant::now();
        let mut scene_entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(params_size),
            },
            count: None,
        }];
        scene_entries.extend(
            (1..=SCENE_BINDINGS)
                .chain(config.parts.extra_binding_numbers())
                .map(|b| storage_entry(b, true)),
        );
        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &scene_entries,
        });
        let state_entries: Vec<_> = (0..STATE_BINDINGS)
            .map(|b| storage_entry(b, false))
            .collect();
        let state_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("path state"),
            entries: &state_entries,
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("passes"),
            bind_group_layouts: &[Some(&scene_layout), Some(&state_layout)],
            immediate_size: 0,
        });
        let pipelines = Pass::ALL
            .iter()
            .map(|&pass| {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(pass.entry_point()),
                    source: wgpu::ShaderSource::Wgsl(
                        pass_source(pass, config.splat, config.strategies, &config.parts).into(),
                    ),
                });
                let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(pass.entry_point()),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some(pass.entry_point()),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        zero_initialize_workgroup_memory: true,
                    },
                    cache,
                });
                (pass, pipeline)
            })
            .collect();
        PassPipelines {
            scene_layout,
            state_layout,
            pipelines,
            compile_seconds: start.elapsed().as_secs_f64(),
        }
    }

    pub fn get(&self, pass: Pass) -> &wgpu::ComputePipeline {
        &self
            .pipelines
            .iter()
            .find(|(p, _)| *p == pass)
            .expect("every pass has a pipeline")
            .1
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
