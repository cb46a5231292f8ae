//! The structs shared with WGSL, byte for byte. `shaders/common.wgsl` declares the same
//! structs; `wgsl_struct_layout` reads their member offsets with naga so a test can compare
//! them with `offset_of!` here. No `vec3` crosses the boundary (its 16-byte alignment is a
//! classic source of silent mismatches).

use bytemuck::{Pod, Zeroable};

/// `Material` in common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    pub emission: [f32; 4],
    pub alpha: f32,
    pub ior: f32,
    /// The coat's Schlick F0 (rgb) and F90 as four 16-bit unorms: (r, g), (b, F90), low half
    /// first (WGSL pack2x16unorm).
    pub coat: [u32; 2],
    /// Bits 0–7 kind, 8 double-sided, 9–10 alpha mode, 11 thin-walled.
    pub flags: u32,
    pub metallic: f32,
    pub transmission: f32,
    pub alpha_cutoff: f32,
}

/// `Light` in common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    pub kind: u32,
    pub triangle: u32,
    pub double_sided: u32,
    pub pad0: u32,
    pub position: [f32; 4],
    pub direction: [f32; 4],
    pub radiance: [f32; 4],
    pub params: [f32; 4],
}

/// `FrameParams` in common.wgsl: the camera and the per-wave counters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct FrameParams {
    pub cam_origin: [f32; 4],
    pub cam_right: [f32; 4],
    pub cam_up: [f32; 4],
    pub cam_forward: [f32; 4],
    pub width: u32,
    pub height: u32,
    pub iteration: u32,
    pub seed: u32,
    pub max_depth: u32,
    pub pixel_offset: u32,
    pub pixel_count: u32,
    pub light_count: u32,
    pub background_light: u32,
    pub rr_depth: u32,
    pub sample_index: u32,
    pub light_path_offset: u32,
    pub light_path_count: u32,
    pub light_paths: u32,
    pub algorithm: u32,
    pub mis_heuristic: u32,
    pub image_plane_dist: f32,
    pub strategies: u32,
    pub strategy_first: u32,
    pub lights_base: u32,
    pub alias_base: u32,
    pub environment_base: u32,
    pub attributes_base: u32,
    /// BPT's connections per eye vertex (0: to every light vertex).
    pub connections: u32,
    /// `Sampler::gpu_code` (rng.wgsl's SAMPLER_*).
    pub sampler: u32,
    /// To WGSL's 16-byte struct alignment.
    pub pad: [u32; 3],
}

/// `PathVertex` in common.wgsl: one stored eye or light subpath vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct PathVertex {
    pub position: [f32; 4],
    pub throughput: [f32; 4],
    pub wo: [f32; 4],
    pub normals: [u32; 4],
}

/// `QuantizedNode` in bindings.wgsl is `crate::scene::bvh_quantized::QuantizedNode`.
pub use crate::scene::bvh_quantized::QuantizedNode;

/// Member names and byte offsets of a WGSL struct, plus its size, as naga lays it out.
#[derive(Debug, PartialEq)]
pub struct StructLayout {
    pub members: Vec<(String, u32)>,
    pub size: u32,
}

/// Parses `source` with naga and returns the layout of the struct called `name`.
pub fn wgsl_struct_layout(source: &str, name: &str) -> anyhow::Result<StructLayout> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| anyhow::anyhow!("WGSL parse error: {}", e.emit_to_string(source)))?;
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() != Some(name) {
            continue;
        }
        if let naga::TypeInner::Struct { members, span } = &ty.inner {
            return Ok(StructLayout {
                members: members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
                size: *span,
            });
        }
    }
    anyhow::bail!("struct {name} not found in the WGSL source")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    fn check(name: &str, source: &str, rust: &[(&str, usize)], rust_size: usize) {
        let layout = wgsl_struct_layout(source, name).unwrap();
        let rust: Vec<(String, u32)> = rust
            .iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect();
        assert_eq!(
            layout.members, rust,
            "{name}: member offsets differ between WGSL and Rust"
        );
        assert_eq!(layout.size as usize, rust_size, "{name}: size differs");
    }

    #[test]
    fn cpu_and_gpu_struct_layouts_agree() {
        let src = crate::gpu::shaders::pass_source(
            crate::gpu::shaders::Pass::ConnectEyeVertices,
            crate::gpu::shaders::SplatMode::Float,
            true,
            &Default::default(),
            crate::scene::bvh_wide::TRAVERSAL_STACK,
        );
        check(
            "PackedMaterial",
            &src,
            &[
                ("base_color", offset_of!(GpuMaterial, base_color)),
                ("emission", offset_of!(GpuMaterial, emission)),
                ("alpha", offset_of!(GpuMaterial, alpha)),
                ("ior", offset_of!(GpuMaterial, ior)),
                ("coat", offset_of!(GpuMaterial, coat)),
                ("flags", offset_of!(GpuMaterial, flags)),
                ("metallic", offset_of!(GpuMaterial, metallic)),
                ("transmission", offset_of!(GpuMaterial, transmission)),
                ("alpha_cutoff", offset_of!(GpuMaterial, alpha_cutoff)),
            ],
            size_of::<GpuMaterial>(),
        );
        check(
            "Light",
            &src,
            &[
                ("kind", offset_of!(GpuLight, kind)),
                ("triangle", offset_of!(GpuLight, triangle)),
                ("double_sided", offset_of!(GpuLight, double_sided)),
                ("pad0", offset_of!(GpuLight, pad0)),
                ("position", offset_of!(GpuLight, position)),
                ("direction", offset_of!(GpuLight, direction)),
                ("radiance", offset_of!(GpuLight, radiance)),
                ("params", offset_of!(GpuLight, params)),
            ],
            size_of::<GpuLight>(),
        );
        check(
            "FrameParams",
            &src,
            &[
                ("cam_origin", offset_of!(FrameParams, cam_origin)),
                ("cam_right", offset_of!(FrameParams, cam_right)),
                ("cam_up", offset_of!(FrameParams, cam_up)),
                ("cam_forward", offset_of!(FrameParams, cam_forward)),
                ("width", offset_of!(FrameParams, width)),
                ("height", offset_of!(FrameParams, height)),
                ("iteration", offset_of!(FrameParams, iteration)),
                ("seed", offset_of!(FrameParams, seed)),
                ("max_depth", offset_of!(FrameParams, max_depth)),
                ("pixel_offset", offset_of!(FrameParams, pixel_offset)),
                ("pixel_count", offset_of!(FrameParams, pixel_count)),
                ("light_count", offset_of!(FrameParams, light_count)),
                (
                    "background_light",
                    offset_of!(FrameParams, background_light),
                ),
                ("rr_depth", offset_of!(FrameParams, rr_depth)),
                ("sample_index", offset_of!(FrameParams, sample_index)),
                (
                    "light_path_offset",
                    offset_of!(FrameParams, light_path_offset),
                ),
                (
                    "light_path_count",
                    offset_of!(FrameParams, light_path_count),
                ),
                ("light_paths", offset_of!(FrameParams, light_paths)),
                ("algorithm", offset_of!(FrameParams, algorithm)),
                ("mis_heuristic", offset_of!(FrameParams, mis_heuristic)),
                (
                    "image_plane_dist",
                    offset_of!(FrameParams, image_plane_dist),
                ),
                ("strategies", offset_of!(FrameParams, strategies)),
                ("strategy_first", offset_of!(FrameParams, strategy_first)),
                ("lights_base", offset_of!(FrameParams, lights_base)),
                ("alias_base", offset_of!(FrameParams, alias_base)),
                (
                    "environment_base",
                    offset_of!(FrameParams, environment_base),
                ),
                ("attributes_base", offset_of!(FrameParams, attributes_base)),
                ("connections", offset_of!(FrameParams, connections)),
                ("sampler", offset_of!(FrameParams, sampler)),
                ("pad0", offset_of!(FrameParams, pad)),
                ("pad1", offset_of!(FrameParams, pad) + 4),
                ("pad2", offset_of!(FrameParams, pad) + 8),
            ],
            size_of::<FrameParams>(),
        );
        check(
            "PathVertex",
            &src,
            &[
                ("position", offset_of!(PathVertex, position)),
                ("throughput", offset_of!(PathVertex, throughput)),
                ("wo", offset_of!(PathVertex, wo)),
                ("normals", offset_of!(PathVertex, normals)),
            ],
            size_of::<PathVertex>(),
        );
        check(
            "QuantizedNode",
            &src,
            &[
                ("grid", offset_of!(QuantizedNode, grid)),
                ("q_lo", offset_of!(QuantizedNode, q)),
                ("q_hi_base", offset_of!(QuantizedNode, q) + 16),
            ],
            size_of::<QuantizedNode>(),
        );
    }

    #[test]
    fn layout_reader_reports_a_missing_struct() {
        assert!(wgsl_struct_layout("struct A { x: f32 }", "B").is_err());
    }
}
