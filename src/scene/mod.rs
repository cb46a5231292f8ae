//! CPU scene: what a glTF file describes, in world space, ready to be packed for the GPU.
//!
//! This module knows nothing of the GPU. `gltf_import` fills a [`Scene`]; `bvh` builds the
//! acceleration structure over its triangles; `lights` builds the power distribution.

pub mod builtin;
pub mod bvh;
mod bvh_build;
mod bvh_parallel;
pub mod bvh_quantized;
pub mod bvh_wide;
pub mod environment;
pub mod environment_distribution;
pub mod features;
pub mod fuzz_oracle;
mod gltf_data;
/// A URI's `%XX` escapes decoded, as glTF's loader reads them (the web page matches dropped
/// files' names with it).
pub use gltf_data::percent_decode;
pub mod gltf_import;
mod gltf_uris;
pub mod light_alias;
pub mod lights;
pub mod limits;
pub mod ray_offset;
mod ray_triangle;
pub mod sky;
pub mod textures;

use glam::{Mat4, Vec2, Vec3, Vec4};
pub use textures::{AlphaMode, MaterialTextures, Texture, TextureRef};

pub use gltf_import::{LoadOptions, load_gltf, load_gltf_from_memory};

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Surface area (0 for an empty box).
    pub fn area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
}

/// One triangle: three indices into [`Scene::positions`] / [`Scene::normals`], and a material.
/// The winding (counter-clockwise seen from the front) is already corrected for transforms
/// with a negative determinant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Triangle {
    pub indices: [u32; 3],
    pub material: u32,
}

/// The BSDF a glTF material maps to (DESIGN.md, "Materials"). Only what the scene uses is
/// modelled: a material is exactly one of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BsdfKind {
    /// metallic 0, specularFactor 0.
    Lambert,
    /// metallic 1, roughness 0: a perfect mirror with Schlick Fresnel, F0 = base colour.
    SmoothConductor,
    /// metallic 1, roughness > 0: GGX with alpha = roughness².
    RoughConductor,
    /// transmission 1 with KHR_materials_volume: a refracting solid of index `ior`.
    SmoothDielectric,
    /// transmission 1 without volume: a thin-walled sheet (no bending, no η² scale).
    ThinDielectric,
    /// The glTF default dielectric-over-diffuse: a Fresnel-weighted specular coat (F0 from
    /// ior and specularFactor; GGX alpha = roughness², or a smooth coat at roughness 0) over
    /// a Lambertian base.
    Plastic,
    /// The full glTF metallic-roughness BRDF (glTF 2.0 Appendix B) for fractional or
    /// textured metallic: mix(plastic, GGX conductor with F0 = base colour, metallic), with
    /// a transmitting share of rough dielectric for fractional or textured transmission.
    MetallicRoughness,
    /// transmission 1 with roughness > 0: microfacet reflection and refraction (Walter et
    /// al. 2007), refracting with KHR_materials_volume and thin-walled without.
    RoughDielectric,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub kind: BsdfKind,
    /// Linear base colour (albedo, or F0 for conductors).
    pub base_color: Vec3,
    /// glTF perceptual roughness; alpha = roughness².
    pub roughness: f32,
    /// Index of refraction of the interior (dielectrics) or of the coat (plastic).
    pub ior: f32,
    /// KHR_materials_specular specularFactor: the coat's F90, and a scale of its F0.
    pub specular: f32,
    /// KHR_materials_specular specularColorFactor: tints the coat's F0 (linear).
    pub specular_color: Vec3,
    /// KHR_materials_transmission transmissionFactor: the transmitting share of the
    /// dielectric ([`BsdfKind::MetallicRoughness`]; 1 for the dielectric kinds).
    pub transmission: f32,
    /// Transmission without KHR_materials_volume: a thin wall that does not bend light.
    pub thin_walled: bool,
    /// Emitted radiance: emissiveFactor × emissive_strength.
    pub emission: Vec3,
    /// Emission and shading on both faces. Otherwise emission leaves the front face only.
    pub double_sided: bool,
    /// glTF metallic factor (fractional only for [`BsdfKind::MetallicRoughness`]).
    pub metallic: f32,
    /// The base colour factor's alpha (coverage; only used when `alpha_mode` is not opaque).
    pub alpha: f32,
    pub alpha_mode: AlphaMode,
    /// The textures that vary the factors above over the surface.
    pub textures: MaterialTextures,
}

impl Material {
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// A plain material of `kind` and `base_color` with the glTF defaults otherwise.
    pub fn new(name: &str, kind: BsdfKind, base_color: Vec3) -> Material {
        Material {
            name: name.into(),
            kind,
            base_color,
            roughness: 1.0,
            ior: 1.5,
            specular: 1.0,
            specular_color: Vec3::ONE,
            transmission: match kind {
                BsdfKind::SmoothDielectric
                | BsdfKind::ThinDielectric
                | BsdfKind::RoughDielectric => 1.0,
                _ => 0.0,
            },
            thin_walled: kind == BsdfKind::ThinDielectric,
            emission: Vec3::ZERO,
            double_sided: false,
            metallic: match kind {
                BsdfKind::SmoothConductor | BsdfKind::RoughConductor => 1.0,
                _ => 0.0,
            },
            alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            textures: MaterialTextures::default(),
        }
    }
}

/// The per-vertex attributes that only textured or vertex-coloured scenes need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexAttributes {
    /// TEXCOORD_0 and TEXCOORD_1 (zero where missing).
    pub uv: [Vec2; 2],
    /// COLOR_0, linear RGBA (white where missing).
    pub color: Vec4,
}

impl Default for VertexAttributes {
    fn default() -> Self {
        VertexAttributes {
            uv: [Vec2::ZERO; 2],
            color: Vec4::ONE,
        }
    }
}

/// A KHR_lights_punctual light, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualLight {
    /// `intensity` × `color`: radiant intensity in W/sr.
    Point { position: Vec3, intensity: Vec3 },
    /// A spot light with the glTF smooth falloff between the outer and inner cone.
    Spot {
        position: Vec3,
        /// Unit direction the spot points to (the node's −Z).
        direction: Vec3,
        intensity: Vec3,
        cos_inner: f32,
        cos_outer: f32,
    },
    /// `intensity` × `color`: irradiance on a surface facing the light.
    Directional {
        /// Unit direction the light travels in (the node's −Z).
        direction: Vec3,
        irradiance: Vec3,
    },
}

/// A pinhole camera. It looks down local −Z with +Y up.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    /// Rigid camera-to-world transform (scale removed).
    pub camera_to_world: Mat4,
    /// Vertical field of view in radians.
    pub yfov: f32,
}

/// A loaded scene in world space.
#[derive(Clone, Debug)]
pub struct Scene {
    /// A short name for logs and metadata (the file stem).
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Unit shading normals, one per position (flat normals were generated where missing).
    pub normals: Vec<Vec3>,
    pub triangles: Vec<Triangle>,
    /// Texture coordinates and vertex colours, one per position.
    pub attributes: Vec<VertexAttributes>,
    /// Per triangle corner: the unit tangent (xyz) and bitangent sign (w) for normal maps,
    /// from TANGENT or generated (MikkTSpace). Empty when no material has a normal map.
    pub tangents: Vec<[Vec4; 3]>,
    pub materials: Vec<Material>,
    /// The images the materials' [`TextureRef`]s point to, decoded.
    pub textures: Vec<Texture>,
    pub lights: Vec<PunctualLight>,
    pub camera: Camera,
    /// Constant environment radiance (an infinite light), if any.
    pub background: Option<Vec3>,
    /// An equirectangular environment map (an infinite light), if any; replaces `background`.
    pub environment: Option<std::sync::Arc<environment::EnvironmentMap>>,
    pub bounds: Aabb,
}

impl Scene {
    /// The three world-space corners of triangle `i`.
    pub fn triangle_positions(&self, i: usize) -> [Vec3; 3] {
        let t = &self.triangles[i];
        t.indices.map(|v| self.positions[v as usize])
    }

    /// Every triangle's corners, in the scene's order: what the BVH builders take.
    pub fn triangle_list(&self) -> Vec<[Vec3; 3]> {
        (0..self.triangles.len())
            .map(|i| self.triangle_positions(i))
            .collect()
    }
}
