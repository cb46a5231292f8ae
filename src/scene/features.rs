//! The feature set of a scene: which BSDF, light, texture and alpha features it contains
//! (it lives with the scene, below the GPU layer that compiles for it). The passes are
//! compiled for exactly that set: every case of a BSDF or light switch is guarded by a WGSL
//! `override` constant (`HAS_*` in common.wgsl), so the driver folds the cases a scene lacks
//! out of the kernel. `FeatureSet::full()` keeps everything, for comparison (`--features full`).

use crate::scene::lights::{LightKind, LightSet};
use crate::scene::{BsdfKind, PunctualLight, Scene};

/// The override constants, in the order of the bits of `FeatureSet::bsdfs` and `::lights`.
const BSDF_CONSTANTS: [(&str, BsdfKind); 8] = [
    ("HAS_LAMBERT", BsdfKind::Lambert),
    ("HAS_SMOOTH_CONDUCTOR", BsdfKind::SmoothConductor),
    ("HAS_ROUGH_CONDUCTOR", BsdfKind::RoughConductor),
    ("HAS_SMOOTH_DIELECTRIC", BsdfKind::SmoothDielectric),
    ("HAS_THIN_DIELECTRIC", BsdfKind::ThinDielectric),
    ("HAS_PLASTIC", BsdfKind::Plastic),
    ("HAS_METALLIC_ROUGHNESS", BsdfKind::MetallicRoughness),
    ("HAS_ROUGH_DIELECTRIC", BsdfKind::RoughDielectric),
];
const LIGHT_CONSTANTS: [&str; 5] = [
    "HAS_AREA_LIGHTS",
    "HAS_POINT_LIGHTS",
    "HAS_SPOT_LIGHTS",
    "HAS_DIRECTIONAL_LIGHTS",
    "HAS_BACKGROUND",
];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FeatureSet {
    /// Bit i: `BSDF_CONSTANTS[i]` occurs on some triangle. A metallic-roughness material
    /// that transmits sets the rough dielectric's bit too: it uses that code.
    pub bsdfs: u16,
    /// Bit i: `LIGHT_CONSTANTS[i]` is among the lights with positive power.
    pub lights: u8,
    /// Some surface reflects or transmits light (a non-black base colour, or a dielectric).
    /// Without one, no path has a second segment.
    pub scatters: bool,
    /// Some material has a texture, or some vertex a colour (HAS_TEXTURES).
    pub textures: bool,
    /// Some material has a normal map (HAS_NORMAL_MAPS).
    pub normal_maps: bool,
    /// Some material has a KHR_materials_specular texture (HAS_SPECULAR_TEXTURES).
    pub specular_textures: bool,
    /// Some material is alphaMode MASK or BLEND (HAS_ALPHA: coverage tests in traversal).
    pub alpha: bool,
    /// The background is an environment map (`HAS_ENVIRONMENT_MAP`).
    pub environment: bool,
}

/// Which kernels to build: for the scene, or the unspecialised ones.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum KernelFeatures {
    /// Only the BSDF and light code the scene uses.
    #[default]
    Scene,
    /// Every BSDF and light kind.
    Full,
}

fn bsdf_bit(kind: BsdfKind) -> u16 {
    let i = BSDF_CONSTANTS
        .iter()
        .position(|(_, k)| *k == kind)
        .expect("every BSDF kind has a constant");
    1 << i
}

fn light_bit(kind: &LightKind) -> u8 {
    1 << match kind {
        LightKind::Area { .. } => 0,
        LightKind::Punctual(PunctualLight::Point { .. }) => 1,
        LightKind::Punctual(PunctualLight::Spot { .. }) => 2,
        LightKind::Punctual(PunctualLight::Directional { .. }) => 3,
        LightKind::Background { .. } => 4,
    }
}

impl FeatureSet {
    /// Everything: the unspecialised kernels.
    pub fn full() -> FeatureSet {
        FeatureSet {
            bsdfs: (1 << BSDF_CONSTANTS.len()) - 1,
            lights: (1 << LIGHT_CONSTANTS.len()) - 1,
            scatters: true,
            textures: true,
            normal_maps: true,
            specular_textures: true,
            alpha: true,
            environment: true,
        }
    }

    /// What `scene` uses: the kinds of the materials its triangles reference, and of the
    /// lights that made it into the light distribution.
    pub fn of(scene: &Scene, lights: &LightSet) -> FeatureSet {
        let mut used = vec![false; scene.materials.len()];
        for t in &scene.triangles {
            used[t.material as usize] = true;
        }
        let bsdfs = scene
            .materials
            .iter()
            .zip(&used)
            .filter(|(_, u)| **u)
            .fold(0, |b, (m, _)| {
                let transmits = m.kind == BsdfKind::MetallicRoughness
                    && (m.transmission > 0.0 || m.textures.transmission.is_some());
                b | bsdf_bit(m.kind)
                    | if transmits {
                        bsdf_bit(BsdfKind::RoughDielectric)
                    } else {
                        0
                    }
            });
        let environment = scene.environment.is_some() && lights.background.is_some();
        let lights = lights.lights.iter().fold(0, |b, l| b | light_bit(&l.kind));
        let scatters = scene.materials.iter().zip(&used).any(|(m, u)| {
            *u && (m.base_color.max_element() > 0.0
                || matches!(
                    m.kind,
                    BsdfKind::SmoothDielectric
                        | BsdfKind::ThinDielectric
                        | BsdfKind::Plastic
                        | BsdfKind::RoughDielectric
                )
                || m.textures.base_color.is_some())
        });
        let textured = |m: &crate::scene::Material| m.textures.any();
        let textures = !scene.attributes.is_empty()
            || scene
                .materials
                .iter()
                .zip(&used)
                .any(|(m, u)| *u && textured(m));
        let normal_maps = scene
            .materials
            .iter()
            .zip(&used)
            .any(|(m, u)| *u && m.textures.normal.is_some());
        let specular_textures = scene.materials.iter().zip(&used).any(|(m, u)| {
            *u && (m.textures.specular.is_some() || m.textures.specular_color.is_some())
        });
        let alpha = scene
            .materials
            .iter()
            .zip(&used)
            .any(|(m, u)| *u && m.alpha_mode != crate::scene::AlphaMode::Opaque);
        FeatureSet {
            bsdfs,
            lights,
            scatters,
            textures,
            normal_maps,
            specular_textures,
            alpha,
            environment,
        }
    }

    /// The set the kernels are compiled for: this one, or with `Full` everything.
    pub fn for_kernels(self, kernels: KernelFeatures) -> FeatureSet {
        match kernels {
            KernelFeatures::Scene => self,
            KernelFeatures::Full => FeatureSet::full(),
        }
    }

    pub fn has_bsdf(&self, kind: BsdfKind) -> bool {
        self.bsdfs & bsdf_bit(kind) != 0
    }

    /// Whether a path can have a delta (specular) vertex.
    pub fn has_delta_vertices(&self) -> bool {
        [
            BsdfKind::SmoothConductor,
            BsdfKind::SmoothDielectric,
            BsdfKind::ThinDielectric,
            BsdfKind::Plastic,
        ]
        .iter()
        .any(|&k| self.has_bsdf(k))
    }

    /// Whether some light is a delta light (point, spot or directional), one that no eye
    /// subpath can hit.
    pub fn has_delta_lights(&self) -> bool {
        self.lights & 0b1110 != 0
    }

    /// Whether a delta light can shine through a delta vertex onto a surface the camera sees
    /// (a caustic of a point, spot or sun): only light tracing (t = 1) samples such a path.
    pub fn has_delta_light_caustics(&self) -> bool {
        self.has_delta_lights() && self.has_delta_vertices()
    }

    /// Whether a light-tracing splat can land anywhere: t = 1 needs a connectable light vertex,
    /// an area light's own point or a surface with a non-delta BSDF.
    pub fn splats_possible(&self) -> bool {
        let connectable = [
            BsdfKind::Lambert,
            BsdfKind::RoughConductor,
            BsdfKind::Plastic,
            BsdfKind::MetallicRoughness,
            BsdfKind::RoughDielectric,
        ]
        .iter()
        .any(|&k| self.has_bsdf(k));
        connectable || self.lights & 1 != 0
    }

    /// The path depth worth tracing for a `requested` maximum: 1 when nothing scatters
    /// (only emitters seen directly can contribute), else the request.
    pub fn max_depth_needed(&self, requested: u32) -> u32 {
        if self.scatters {
            requested
        } else {
            requested.min(1)
        }
    }

    /// The pipeline-overridable constants for these features.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let bsdfs = BSDF_CONSTANTS
            .iter()
            .enumerate()
            .map(|(i, (name, _))| (*name, f64::from(self.bsdfs >> i & 1)));
        let lights = LIGHT_CONSTANTS
            .iter()
            .enumerate()
            .map(|(i, name)| (*name, f64::from(self.lights >> i & 1)));
        let surfaces = [
            ("HAS_TEXTURES", f64::from(u8::from(self.textures))),
            ("HAS_NORMAL_MAPS", f64::from(u8::from(self.normal_maps))),
            (
                "HAS_SPECULAR_TEXTURES",
                f64::from(u8::from(self.specular_textures)),
            ),
            ("HAS_ALPHA", f64::from(u8::from(self.alpha))),
            ("HAS_ENVIRONMENT_MAP", f64::from(u8::from(self.environment))),
        ];
        bsdfs.chain(lights).chain(surfaces).collect()
    }

    /// For logs and stats, e.g. "lambert+smooth_conductor / area".
    pub fn label(&self) -> String {
        let on = |names: Vec<&str>| {
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join("+")
            }
        };
        let bsdfs = BSDF_CONSTANTS
            .iter()
            .enumerate()
            .filter(|(i, _)| self.bsdfs >> i & 1 == 1)
            .map(|(_, (n, _))| n.trim_start_matches("HAS_"))
            .collect();
        let lights = LIGHT_CONSTANTS
            .iter()
            .enumerate()
            .filter(|(i, _)| self.lights >> i & 1 == 1)
            .map(|(_, n)| n.trim_start_matches("HAS_"))
            .collect();
        let env = if self.environment { " (map)" } else { "" };
        let mut label = format!("{} / {}{env}", on(bsdfs), on(lights)).to_lowercase();
        if self.textures {
            label += " / textures";
        }
        if self.normal_maps {
            label += "+normal_maps";
        }
        if self.alpha {
            label += " / alpha";
        }
        label
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LoadOptions;
    use crate::scene::builtin::default_scene;

    #[test]
    fn the_cornell_box_needs_lambert_mirror_glass_and_area_lights() {
        let scene = default_scene(&LoadOptions::default()).unwrap();
        let f = FeatureSet::of(&scene, &LightSet::build(&scene));
        assert!(f.has_bsdf(BsdfKind::Lambert));
        assert!(f.has_bsdf(BsdfKind::SmoothConductor));
        assert!(f.has_bsdf(BsdfKind::SmoothDielectric));
        assert!(!f.has_bsdf(BsdfKind::RoughConductor));
        assert!(!f.has_bsdf(BsdfKind::Plastic));
        assert_eq!(f.lights, 1, "area lights only");
        assert!(f.has_delta_vertices() && !f.has_delta_lights());
        assert_eq!(
            f.label(),
            "lambert+smooth_conductor+smooth_dielectric / area_lights"
        );
        let c = f.constants();
        assert_eq!(c.len(), 18);
        assert!(c.contains(&("HAS_TEXTURES", 0.0)) && c.contains(&("HAS_NORMAL_MAPS", 0.0)));
        assert!(c.contains(&("HAS_PLASTIC", 0.0)) && c.contains(&("HAS_LAMBERT", 1.0)));
        assert!(
            FeatureSet::full()
                .constants()
                .iter()
                .all(|(_, v)| *v == 1.0)
        );
        assert!(f.scatters && f.splats_possible());
        assert_eq!(f.max_depth_needed(8), 8);
    }

    #[test]
    fn point_spot_and_directional_lights_are_delta_lights_area_and_background_are_not() {
        for (bit, delta) in [(0, false), (1, true), (2, true), (3, true), (4, false)] {
            let f = FeatureSet {
                lights: 1 << bit,
                ..FeatureSet::full()
            };
            assert_eq!(f.has_delta_lights(), delta, "{}", LIGHT_CONSTANTS[bit]);
            // The full BSDF set has delta vertices, so each delta light makes caustics.
            assert_eq!(f.has_delta_light_caustics(), delta);
            let lambert = FeatureSet { bsdfs: 1, ..f };
            assert!(!lambert.has_delta_light_caustics());
        }
    }

    #[test]
    fn transmitting_and_specular_textured_materials_compile_their_code_in() {
        let mut scene = default_scene(&LoadOptions::default()).unwrap();
        let lights = LightSet::build(&scene);
        let f = FeatureSet::of(&scene, &lights);
        assert!(!f.has_bsdf(BsdfKind::RoughDielectric) && !f.specular_textures);
        // A metallic-roughness material that transmits uses the rough dielectric's code.
        let white = scene.triangles[0].material as usize;
        scene.materials[white].kind = BsdfKind::MetallicRoughness;
        scene.materials[white].transmission = 0.3;
        let f = FeatureSet::of(&scene, &lights);
        assert!(f.has_bsdf(BsdfKind::MetallicRoughness) && f.has_bsdf(BsdfKind::RoughDielectric));
        scene.materials[white].transmission = 0.0;
        let f = FeatureSet::of(&scene, &lights);
        assert!(!f.has_bsdf(BsdfKind::RoughDielectric));
        scene.materials[white].textures.specular = Some(crate::scene::textures::TextureRef {
            texture: 0,
            texcoord: 0,
            transform: crate::scene::textures::TextureRef::IDENTITY,
        });
        let f = FeatureSet::of(&scene, &lights);
        assert!(f.specular_textures && f.textures);
        assert!(f.constants().contains(&("HAS_SPECULAR_TEXTURES", 1.0)));
    }

    #[test]
    fn black_scenes_need_one_segment_and_mirror_only_scenes_cannot_splat() {
        let mut scene = default_scene(&LoadOptions::default()).unwrap();
        for m in &mut scene.materials {
            if !m.is_emissive() {
                m.kind = BsdfKind::SmoothConductor;
            }
        }
        let lights = LightSet::build(&scene);
        let f = FeatureSet::of(&scene, &lights);
        assert!(
            f.splats_possible(),
            "the area light's own points still splat"
        );
        for m in &mut scene.materials {
            m.base_color = glam::Vec3::ZERO;
        }
        let f = FeatureSet::of(&scene, &lights);
        assert!(!f.scatters);
        assert_eq!(f.max_depth_needed(8), 1);
        // Mirrors only (bit 1) under a point light (bit 1): no vertex to splat from.
        let no_area = FeatureSet {
            bsdfs: 1 << 1,
            lights: 1 << 1,
            ..f
        };
        assert!(
            !no_area.splats_possible(),
            "mirrors under a point light splat nothing"
        );
    }
}
