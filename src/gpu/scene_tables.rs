//! The scene's small tables — materials, lights, the lights' alias table and the environment
//! map with its CDFs — packed into one `array<vec4<u32>>` (binding 4 of group 0,
//! `scene_tables` in bindings.wgsl, which reads it back).
//!
//! One binding and not four, because a browser's WebGPU allows 8 (guaranteed) to 10
//! (Chromium's SwiftShader) storage buffers per shader stage, and the connection pass reads
//! every table. Each table starts on a vec4 of its own; where the lights, the alias table and
//! the environment start is in the frame parameters (`lights_base`, `alias_base`,
//! `environment_base`), the materials start at 0.

use super::layout::{GpuLight, GpuMaterial};
use crate::scene::light_alias::AliasEntry;
use bytemuck::Zeroable;

/// vec4s per material and per light (bindings.wgsl MATERIAL_VEC4S, LIGHT_VEC4S).
pub const MATERIAL_VEC4S: usize = size_of::<GpuMaterial>() / 16;
pub const LIGHT_VEC4S: usize = size_of::<GpuLight>() / 16;

/// The packed tables and where each starts, in vec4s.
pub struct SceneTables {
    pub data: Vec<[u32; 4]>,
    pub lights_base: u32,
    pub alias_base: u32,
    pub environment_base: u32,
}

/// vec4s the tables of `materials` materials, `lights` lights (and as many alias entries) and
/// `environment_floats` environment words take.
pub fn table_vec4s(materials: u64, lights: u64, environment_floats: u64) -> u64 {
    materials.max(1) * MATERIAL_VEC4S as u64
        + lights * LIGHT_VEC4S as u64
        + lights.div_ceil(2)
        + environment_floats.div_ceil(4)
}

/// Words as vec4s, the last one padded with zeros.
fn vec4s(words: &[u32]) -> impl Iterator<Item = [u32; 4]> + '_ {
    words.chunks(4).map(|c| {
        let mut v = [0; 4];
        v[..c.len()].copy_from_slice(c);
        v
    })
}

/// Packs the tables. A scene without materials still gets one (zero) material, so that no
/// base is past the end; `lights` and `alias` are never empty (scene_buffers.rs pads them).
pub fn pack(
    materials: &[GpuMaterial],
    lights: &[GpuLight],
    alias: &[AliasEntry],
    environment: &[f32],
) -> SceneTables {
    let mut data: Vec<[u32; 4]> = Vec::new();
    if materials.is_empty() {
        data.extend(vec4s(bytemuck::cast_slice(&[GpuMaterial::zeroed()])));
    } else {
        data.extend(vec4s(bytemuck::cast_slice(materials)));
    }
    let lights_base = data.len() as u32;
    data.extend(vec4s(bytemuck::cast_slice(lights)));
    let alias_base = data.len() as u32;
    data.extend(vec4s(bytemuck::cast_slice(alias)));
    let environment_base = data.len() as u32;
    data.extend(vec4s(bytemuck::cast_slice(environment)));
    SceneTables {
        data,
        lights_base,
        alias_base,
        environment_base,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_table_starts_where_its_base_says_and_the_size_is_as_planned() {
        let mut m = GpuMaterial::zeroed();
        m.ior = 1.5;
        m.flags = 7;
        let mut l = GpuLight::zeroed();
        l.kind = 3;
        l.params = [1.0, 2.0, 3.0, 4.0];
        let alias = [
            AliasEntry {
                threshold: 0.25,
                alias: 1,
            },
            AliasEntry {
                threshold: 1.0,
                alias: 0,
            },
            AliasEntry {
                threshold: 0.5,
                alias: 1,
            },
        ];
        let env = [2.0f32, 3.0, 5.0, 7.0, 11.0];
        let t = pack(&[m, m], &[l, l, l], &alias, &env);
        assert_eq!((MATERIAL_VEC4S, LIGHT_VEC4S), (4, 5));
        assert_eq!(t.lights_base, 8);
        assert_eq!(t.alias_base, 8 + 15);
        assert_eq!(t.environment_base, 8 + 15 + 2);
        assert_eq!(t.data.len() as u64, table_vec4s(2, 3, 5));
        // Material 1's flags word, light 2's kind and params, alias entry 2, environment [4].
        assert_eq!(t.data[MATERIAL_VEC4S + 3][0], 7);
        assert_eq!(t.data[MATERIAL_VEC4S + 2][1], 1.5f32.to_bits());
        let l2 = t.lights_base as usize + 2 * LIGHT_VEC4S;
        assert_eq!(t.data[l2][0], 3);
        assert_eq!(t.data[l2 + 4], [1.0f32, 2.0, 3.0, 4.0].map(f32::to_bits));
        let a = t.data[t.alias_base as usize + 1];
        assert_eq!((a[0], a[1]), (0.5f32.to_bits(), 1));
        assert_eq!(
            t.data[t.environment_base as usize + 1][0],
            11.0f32.to_bits()
        );
    }
}
