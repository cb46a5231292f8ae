//! Packs a CPU scene into the read-only GPU buffers of bindings.wgsl group 0: BVH nodes,
//! triangles in BVH order, their normals, the small tables in one buffer (materials, lights,
//! the lights' alias table and the environment map: `scene_tables.rs`, and
//! `environment_buffer.rs` for the map's layout), and the textures with the vertex attributes
//! in one (`texture_buffers.rs`). The arrays that grow with the scene are cut over several
//! bindings where one binding cannot hold them (`binding_parts.rs`).

use super::binding_parts::{BindingParts, SplitArray};
use super::layout::{GpuLight, GpuMaterial};
use super::pass_bindings::busiest_pass_storage_buffers;
use super::scene_tables;
use super::texture_buffers;
use crate::scene::bvh::Bvh;
use crate::scene::bvh_quantized::{self, QuantizedNode};
use crate::scene::bvh_wide::WideBvh;
use crate::scene::light_alias::AliasEntry;
use crate::scene::lights::{LightKind, LightSet, scene_sphere};
use crate::scene::limits::{SizeLimits, SizeNeed, check_scene_size};
use crate::scene::ray_offset::offset_scale_bits;
use crate::scene::{AlphaMode, BsdfKind, PunctualLight, Scene};
use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

pub struct SceneBuffers {
    /// The parts of the arrays that may be split, in [`SplitArray::ALL`] order: BVH nodes,
    /// triangles, normals, texture words with vertex attributes.
    pub split: [Vec<wgpu::Buffer>; SplitArray::ALL.len()],
    /// How `split` is cut; the kernels are compiled for it.
    pub parts: BindingParts,
    /// The traversal stack the kernels need for this BVH (`WideBvh::traversal_stack`).
    pub traversal_stack: u32,
    /// Binding 4: materials, lights, their alias table, the environment map
    /// (`scene_tables.rs`).
    pub tables: wgpu::Buffer,
    /// Where the tables after the materials start, and where the attributes start in
    /// `surface_data`, in vec4s (frame parameters of the same names).
    pub lights_base: u32,
    pub alias_base: u32,
    pub environment_base: u32,
    pub attributes_base: u32,
    pub light_count: u32,
    pub background_light: Option<u32>,
    pub bytes: u64,
}

/// The GPU code of a BSDF kind (common.wgsl BSDF_*).
pub fn bsdf_code(kind: BsdfKind) -> u32 {
    match kind {
        BsdfKind::Lambert => 0,
        BsdfKind::SmoothConductor => 1,
        BsdfKind::RoughConductor => 2,
        BsdfKind::SmoothDielectric => 3,
        BsdfKind::ThinDielectric => 4,
        BsdfKind::Plastic => 5,
        BsdfKind::MetallicRoughness => 6,
        BsdfKind::RoughDielectric => 7,
    }
}

/// Two values in [0, 1] as WGSL's pack2x16unorm packs them: `a` in the low half.
pub fn pack_unorm16(a: f32, b: f32) -> u32 {
    let h = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u32;
    h(a) | (h(b) << 16)
}

pub fn gpu_material(m: &crate::scene::Material) -> GpuMaterial {
    // KHR_materials_specular: F0 = min(F0(ior) · specularColor, 1) · specular, F90 = specular.
    let f0_ior = ((m.ior - 1.0) / (m.ior + 1.0)).powi(2);
    let f0 = ((f0_ior * m.specular_color).min(glam::Vec3::ONE) * m.specular)
        .clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
    let f90 = m.specular.clamp(0.0, 1.0);
    let glossy_floor = matches!(
        m.kind,
        BsdfKind::RoughConductor | BsdfKind::MetallicRoughness | BsdfKind::RoughDielectric
    );
    let (alpha_mode, alpha_cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0, 0.0),
        AlphaMode::Mask(cutoff) => (1, cutoff),
        AlphaMode::Blend => (2, 0.0),
    };
    let normal_scale = m.textures.normal.map_or(1.0, |(_, s)| s);
    GpuMaterial {
        base_color: m.base_color.extend(m.alpha).to_array(),
        emission: m.emission.extend(normal_scale).to_array(),
        alpha: (m.roughness * m.roughness).max(if glossy_floor { 1e-3 } else { 0.0 }),
        ior: m.ior,
        coat: [pack_unorm16(f0.x, f0.y), pack_unorm16(f0.z, f90)],
        flags: bsdf_code(m.kind)
            | (m.double_sided as u32) << 8
            | alpha_mode << 9
            | (m.thin_walled as u32) << 11,
        metallic: m.metallic,
        transmission: match m.kind {
            BsdfKind::MetallicRoughness => m.transmission.clamp(0.0, 1.0),
            _ => 0.0,
        },
        alpha_cutoff,
    }
}

/// Octahedral encoding into 2×16-bit snorm, as common.wgsl oct_encode.
pub fn oct_encode(n: glam::Vec3) -> u32 {
    let n = n / (n.x.abs() + n.y.abs() + n.z.abs());
    let (mut x, mut y) = (n.x, n.y);
    if n.z < 0.0 {
        let sx = if x >= 0.0 { 1.0 } else { -1.0 };
        let sy = if y >= 0.0 { 1.0 } else { -1.0 };
        (x, y) = ((1.0 - n.y.abs()) * sx, (1.0 - n.x.abs()) * sy);
    }
    let q = |v: f32| ((v.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    q(x) | (q(y) << 16)
}

pub fn gpu_lights(scene: &Scene, set: &LightSet, bvh_position: &[u32]) -> Vec<GpuLight> {
    let (centre, radius) = scene_sphere(scene);
    set.lights
        .iter()
        .map(|l| {
            let mut g = GpuLight {
                kind: 0,
                triangle: u32::MAX,
                double_sided: 0,
                pad0: 0,
                position: [0.0; 4],
                direction: [0.0; 4],
                radiance: [0.0; 4],
                params: [centre.x, centre.y, centre.z, radius],
            };
            let p = l.pick_probability;
            match l.kind {
                LightKind::Area {
                    triangle,
                    area,
                    radiance,
                    double_sided,
                } => {
                    g.kind = 0;
                    g.triangle = bvh_position[triangle as usize];
                    g.double_sided = double_sided as u32;
                    g.position[3] = area;
                    g.radiance = radiance.extend(p).to_array();
                }
                LightKind::Punctual(PunctualLight::Point {
                    position,
                    intensity,
                }) => {
                    g.kind = 1;
                    g.position = position.extend(0.0).to_array();
                    g.radiance = intensity.extend(p).to_array();
                }
                LightKind::Punctual(PunctualLight::Spot {
                    position,
                    direction,
                    intensity,
                    cos_inner,
                    cos_outer,
                }) => {
                    g.kind = 2;
                    g.position = position.extend(0.0).to_array();
                    g.direction = direction.extend(cos_outer).to_array();
                    g.radiance = intensity.extend(p).to_array();
                    g.params[0] = cos_inner;
                }
                LightKind::Punctual(PunctualLight::Directional {
                    direction,
                    irradiance,
                }) => {
                    g.kind = 3;
                    g.direction = direction.extend(0.0).to_array();
                    g.radiance = irradiance.extend(p).to_array();
                }
                LightKind::Background { radiance } => {
                    g.kind = 4;
                    g.radiance = radiance.extend(p).to_array();
                }
            }
            g
        })
        .collect()
}

impl SceneBuffers {
    /// The size of every buffer [`SceneBuffers::upload`] creates, from the scene's counts.
    pub fn needs<'a>(scene: &Scene, bvh: &WideBvh, set: &LightSet) -> [SizeNeed<'a>; 5] {
        let n = scene.triangles.len() as u64;
        let lights = (set.lights.len() as u64).max(1);
        let size = |s: usize| s as u64;
        let environment = scene.environment.as_ref().map_or(1, |e| {
            super::environment_buffer::environment_floats(e) as u64
        });
        [
            texture_buffers::needs(scene),
            SizeNeed::new(
                "bvh_nodes",
                bvh.nodes.len() as u64,
                size(size_of::<QuantizedNode>()),
            ),
            SizeNeed::new("tri_geometry", n, size(3 * size_of::<[f32; 4]>())),
            SizeNeed::new("tri_normals", n, size(size_of::<[u32; 4]>())),
            SizeNeed::new(
                "scene_tables (materials, lights, environment map)",
                scene_tables::table_vec4s(scene.materials.len() as u64, lights, environment),
                16,
            ),
        ]
    }

    /// Checks every array against the adapter from its count: the arrays that cannot be split
    /// against one binding, the others against the bindings the busiest pass leaves for their
    /// parts (pass_bindings.rs: a pass that reads every split array then still fits). Returns
    /// how the latter are cut.
    pub fn plan_parts(limits: &wgpu::Limits, needs: &[SizeNeed]) -> Result<BindingParts, String> {
        let gpu = SizeLimits::gpu(
            limits.max_storage_buffer_binding_size,
            limits.max_buffer_size,
        );
        let is_split = |n: &SizeNeed| SplitArray::ALL.iter().any(|a| a.name() == n.what);
        let whole: Vec<SizeNeed> = needs.iter().filter(|n| !is_split(n)).copied().collect();
        check_scene_size(&whole, &gpu)?;
        let elements = SplitArray::ALL.map(|a| {
            needs.iter().find(|n| n.what == a.name()).map_or(1, |n| {
                n.count.saturating_mul(n.bytes_each) / a.element_bytes()
            })
        });
        let spare = limits
            .max_storage_buffers_per_shader_stage
            .saturating_sub(busiest_pass_storage_buffers());
        BindingParts::plan(elements, gpu.per_array, gpu.per_array_name, spare)
    }

    pub fn upload(
        device: &wgpu::Device,
        scene: &Scene,
        bvh: &Bvh,
        wide: &WideBvh,
        set: &LightSet,
    ) -> Result<SceneBuffers> {
        let n = scene.triangles.len();
        // Every buffer below must fit the adapter: check from the counts, before the packed
        // copies are allocated or a buffer is created.
        let parts = Self::plan_parts(&device.limits(), &Self::needs(scene, wide, set))
            .map_err(|e| anyhow::anyhow!("{}: the scene does not fit the GPU: {e}", scene.name))?;
        if parts.extra_bindings() > 0 {
            let cut: Vec<String> = SplitArray::ALL
                .into_iter()
                .filter(|&a| parts.parts(a) > 1)
                .map(|a| format!("{} in {} parts", a.name(), parts.parts(a)))
                .collect();
            log::info!(
                "{}: over one storage binding, so {}",
                scene.name,
                cut.join(", ")
            );
        }
        let mut bvh_position = vec![0u32; n];
        for (pos, &orig) in bvh.triangle_order.iter().enumerate() {
            bvh_position[orig as usize] = pos as u32;
        }
        let mut light_of_triangle = vec![u32::MAX; n];
        for (i, l) in set.lights.iter().enumerate() {
            if let LightKind::Area { triangle, .. } = l.kind {
                light_of_triangle[triangle as usize] = i as u32;
            }
        }
        let mut geometry: Vec<[f32; 4]> = Vec::with_capacity(3 * n);
        let mut normals: Vec<[u32; 4]> = Vec::with_capacity(n);
        for &orig in &bvh.triangle_order {
            let t = &scene.triangles[orig as usize];
            let [a, b, c] = scene.triangle_positions(orig as usize);
            geometry.push(a.extend(f32::from_bits(t.material)).to_array());
            geometry.push(
                b.extend(f32::from_bits(light_of_triangle[orig as usize]))
                    .to_array(),
            );
            // The word left: the triangle's ray-offset scales (scene/ray_offset.rs).
            geometry.push(
                c.extend(f32::from_bits(offset_scale_bits([a, b, c])))
                    .to_array(),
            );
            let [na, nb, nc] = t.indices.map(|i| oct_encode(scene.normals[i as usize]));
            normals.push([na, nb, nc, 0]);
        }
        let materials: Vec<GpuMaterial> = scene.materials.iter().map(gpu_material).collect();
        let mut lights = gpu_lights(scene, set, &bvh_position);
        let mut alias = set.alias_table().entries;
        let light_count = lights.len() as u32;
        // Bindings may not be empty: pad with one inert entry.
        if lights.is_empty() {
            lights.push(bytemuck::Zeroable::zeroed());
            alias = vec![AliasEntry {
                threshold: 1.0,
                alias: 0,
            }];
        }
        let limit = device.limits().max_storage_buffer_binding_size;
        let storage = wgpu::BufferUsages::STORAGE;
        let mut bytes = 0u64;
        let mut make = |label: &str, data: &[u8]| -> Result<wgpu::Buffer> {
            // Checked above from the counts; kept as a guard should the two ever drift apart.
            if data.len() as u64 > limit {
                bail!(
                    "scene buffer '{label}' needs {} MiB, over this adapter's storage binding limit of {} MiB",
                    data.len() >> 20,
                    limit >> 20
                );
            }
            bytes += data.len() as u64;
            Ok(
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: data,
                    usage: storage,
                }),
            )
        };
        let mut make_parts = |array: SplitArray, data: &[u8]| -> Result<Vec<wgpu::Buffer>> {
            parts
                .split(array, data)
                .into_iter()
                .enumerate()
                .map(|(k, part)| match k {
                    0 => make(array.name(), part),
                    _ => make(&format!("{}_{k}", array.name()), part),
                })
                .collect()
        };
        let (surface, attributes_base) = texture_buffers::surface_data(scene, &bvh.triangle_order);
        let split = [
            make_parts(
                SplitArray::BvhNodes,
                bytemuck::cast_slice(&bvh_quantized::quantise(&wide.nodes)),
            )?,
            make_parts(SplitArray::TriGeometry, bytemuck::cast_slice(&geometry))?,
            make_parts(SplitArray::TriNormals, bytemuck::cast_slice(&normals))?,
            make_parts(SplitArray::SurfaceData, bytemuck::cast_slice(&surface))?,
        ];
        let environment = super::environment_buffer::pack_environment(scene.environment.as_deref());
        let tables = scene_tables::pack(&materials, &lights, &alias, &environment);
        Ok(SceneBuffers {
            split,
            parts,
            traversal_stack: wide.traversal_stack(),
            tables: make("scene_tables", bytemuck::cast_slice(&tables.data))?,
            lights_base: tables.lights_base,
            alias_base: tables.alias_base,
            environment_base: tables.environment_base,
            attributes_base,
            light_count,
            background_light: set.background.map(|b| b as u32),
            bytes,
        })
    }
}
