//! The light list and its power distribution: emissive triangles, punctual lights and the
//! constant background, each with the power used to pick it (DESIGN.md, "Lights").
//! Zero-area and zero-power emitters are left out of the distribution.

use super::light_alias::AliasTable;
use super::{PunctualLight, Scene};
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// An emissive triangle (index into `Scene::triangles`).
    Area {
        triangle: u32,
        area: f32,
        radiance: Vec3,
        double_sided: bool,
    },
    Punctual(PunctualLight),
    /// A constant environment of this radiance, or an environment map (`Scene::environment`)
    /// whose mean radiance this is (for its power; the GPU reads the map itself).
    Background {
        radiance: Vec3,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightEntry {
    pub kind: LightKind,
    /// Luminance of the emitted power in watts (for infinite lights, through the scene's
    /// bounding disk), which sets the pick probability.
    pub power: f32,
    pub pick_probability: f32,
}

#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<LightEntry>,
    /// Index of the background in `lights`, if there is one.
    pub background: Option<usize>,
    /// Emissive triangles left out because their area is zero (or not finite).
    pub skipped_degenerate: usize,
}

/// The share of light picks spread uniformly over the lights (the rest go by power).
pub const UNIFORM_PICK_SHARE: f64 = 0.05;

fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// Integral of the glTF spot falloff over the sphere (see sampling.wgsl).
pub fn spot_falloff_integral(cos_inner: f32, cos_outer: f32) -> f32 {
    2.0 * std::f32::consts::PI * ((1.0 - cos_inner) + (cos_inner - cos_outer) / 3.0)
}

/// Centre and radius of the sphere bounding the scene (for infinite lights).
pub fn scene_sphere(scene: &Scene) -> (Vec3, f32) {
    let c = scene.bounds.center();
    (c, (0.5 * scene.bounds.extent().length()).max(1e-6))
}

/// The mean emitted radiance over triangle `i`: the material's emission, times the mean of its
/// emissive texture over the triangle where it has one (a stratified grid of barycentric
/// points, about one per covered texel, 4 to 4096 of them). Computed once at load, it sets
/// the triangle's share of the light picks; a triangle whose texels are all black has no
/// power and is left out of the distribution.
pub fn mean_emission(scene: &Scene, i: usize) -> Vec3 {
    let m = &scene.materials[scene.triangles[i].material as usize];
    let Some(r) = m.textures.emissive else {
        return m.emission;
    };
    let tex = &scene.textures[r.texture as usize];
    let uv_of = |k: usize| {
        let v = scene.triangles[i].indices[k] as usize;
        let uv = scene
            .attributes
            .get(v)
            .map_or(glam::Vec2::ZERO, |a| a.uv[r.texcoord as usize]);
        r.apply(uv)
    };
    let (a, b, c) = (uv_of(0), uv_of(1), uv_of(2));
    let size = glam::Vec2::new(tex.width as f32, tex.height as f32);
    let texels = 0.5 * ((b - a) * size).perp_dot((c - a) * size).abs();
    // n × n cells of the unit square folded onto the triangle (square_to_triangle's map).
    let n = (texels.sqrt().ceil() as usize).clamp(2, 64);
    let mut sum = glam::Vec4::ZERO;
    for y in 0..n {
        for x in 0..n {
            let (u0, u1) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
            let su = u0.sqrt();
            let (b1, b2) = (1.0 - su, u1 * su);
            let uv = (1.0 - b1 - b2) * a + b1 * b + b2 * c;
            sum += tex.sample(uv, true);
        }
    }
    m.emission * (sum.truncate() / (n * n) as f32)
}

impl LightSet {
    pub fn build(scene: &Scene) -> LightSet {
        let set = LightSet::collect(scene);
        if set.skipped_degenerate > 0 {
            log::warn!(
                "{}: {} emissive triangle(s) have zero area and are left out of the lights",
                scene.name,
                set.skipped_degenerate
            );
        }
        set
    }

    /// As [`LightSet::build`], without the warning.
    pub fn collect(scene: &Scene) -> LightSet {
        use std::f32::consts::PI;
        let mut set = LightSet::default();
        let (_, radius) = scene_sphere(scene);
        for (i, tri) in scene.triangles.iter().enumerate() {
            let m = &scene.materials[tri.material as usize];
            if !m.is_emissive() {
                continue;
            }
            let [a, b, c] = scene.triangle_positions(i);
            let area = 0.5 * (b - a).cross(c - a).length();
            if !(area > 0.0 && area.is_finite()) {
                set.skipped_degenerate += 1;
                continue;
            }
            let sides = if m.double_sided { 2.0 } else { 1.0 };
            let mean = mean_emission(scene, i);
            set.push(
                LightKind::Area {
                    triangle: i as u32,
                    area,
                    radiance: m.emission,
                    double_sided: m.double_sided,
                },
                luminance(mean) * area * PI * sides,
            );
        }
        for light in &scene.lights {
            let power = match *light {
                PunctualLight::Point { intensity, .. } => 4.0 * PI * luminance(intensity),
                PunctualLight::Spot {
                    intensity,
                    cos_inner,
                    cos_outer,
                    ..
                } => luminance(intensity) * spot_falloff_integral(cos_inner, cos_outer),
                PunctualLight::Directional { irradiance, .. } => {
                    luminance(irradiance) * PI * radius * radius
                }
            };
            set.push(LightKind::Punctual(*light), power);
        }
        let sky = match &scene.environment {
            Some(env) => Some(env.mean_radiance()),
            None => scene.background,
        };
        if let Some(radiance) = sky {
            let power = luminance(radiance) * 4.0 * PI * PI * radius * radius;
            if set.push(LightKind::Background { radiance }, power) {
                set.background = Some(set.lights.len() - 1);
            }
        }
        // By power, with a small uniform share, so that a light far dimmer than the others
        // (a 1e-3 glow beside a 1e5 sun) is still picked often enough to be seen by light
        // tracing and next-event estimation. Every pdf uses the same pick probability.
        let total: f64 = set.lights.iter().map(|l| l.power as f64).sum();
        let n = set.lights.len() as f64;
        for l in &mut set.lights {
            let by_power = l.power as f64 / total;
            l.pick_probability =
                ((1.0 - UNIFORM_PICK_SHARE) * by_power + UNIFORM_PICK_SHARE / n) as f32;
        }
        set
    }

    fn push(&mut self, kind: LightKind, power: f32) -> bool {
        if power > 0.0 && power.is_finite() {
            self.lights.push(LightEntry {
                kind,
                power,
                pick_probability: 0.0,
            });
            true
        } else {
            false
        }
    }

    /// The alias table that picks light i with its `pick_probability` in O(1).
    pub fn alias_table(&self) -> AliasTable {
        let p: Vec<f32> = self.lights.iter().map(|l| l.pick_probability).collect();
        AliasTable::build(&p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::default_scene;
    use crate::scene::{LoadOptions, PunctualLight};

    #[test]
    fn picks_follow_power_but_keep_a_floor_for_dim_lights() {
        let mut scene = default_scene(&LoadOptions::default()).unwrap();
        scene.lights.push(PunctualLight::Point {
            position: Vec3::ZERO,
            intensity: Vec3::splat(1e5),
        });
        let set = LightSet::build(&scene);
        let n = set.lights.len() as f64;
        let sum: f64 = set.lights.iter().map(|l| l.pick_probability as f64).sum();
        assert!((sum - 1.0).abs() < 1e-5, "pick probabilities sum to {sum}");
        for l in &set.lights {
            assert!(l.pick_probability as f64 >= UNIFORM_PICK_SHARE / n * 0.999);
        }
        let brightest = set
            .lights
            .iter()
            .map(|l| l.pick_probability)
            .fold(0.0, f32::max);
        assert!(
            brightest > 0.9,
            "the bright point light should take most picks: {brightest}"
        );
        let picked = set.alias_table().probabilities();
        for (l, q) in set.lights.iter().zip(&picked) {
            assert!((f64::from(l.pick_probability) - q).abs() < 1e-6);
        }
    }
}
