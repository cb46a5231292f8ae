//! Textures on the CPU: decoded images with their sampler, the references materials make to
//! them (texture coordinate set and KHR_texture_transform), and the same lookup the GPU does
//! (`shaders/textures.wgsl`), for the emitters' textured power and for tests.
//!
//! glTF's UV (0,0) is the top-left corner of the image, the first texel in memory (DESIGN.md,
//! "Real assets"). Colour textures (base colour, emissive) hold sRGB and are decoded to linear
//! per texel, before filtering; data textures (metallic-roughness, normal) are linear.

use glam::{Vec2, Vec4};

/// How texture coordinates outside [0, 1] map back into the image (glTF sampler wrapS/T).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

impl Wrap {
    /// The GPU code (textures.wgsl WRAP_*).
    pub fn code(self) -> u32 {
        match self {
            Wrap::Repeat => 0,
            Wrap::ClampToEdge => 1,
            Wrap::MirroredRepeat => 2,
        }
    }

    /// The texel index for integer texel coordinate `i` of an axis of `n` texels.
    pub fn texel(self, i: i64, n: u32) -> u32 {
        let n = n as i64;
        let i = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::ClampToEdge => i.clamp(0, n - 1),
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        };
        i as u32
    }
}

/// A decoded image and its sampler. Texels are RGBA8 as stored in the file, row 0 at the top;
/// whether they are sRGB depends on the reference that reads them, not on the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[u8; 4]>,
    pub wrap: [Wrap; 2],
    /// Bilinear (true) or nearest (false) magnification; glTF's default is bilinear.
    pub linear: bool,
}

/// sRGB transfer function to linear (IEC 61966-2-1), for 8-bit values.
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

impl Texture {
    /// One texel as floats in [0, 1], optionally sRGB-decoded (rgb only; alpha is linear).
    pub fn texel(&self, x: u32, y: u32, srgb: bool) -> Vec4 {
        let t = self.texels[(y * self.width + x) as usize];
        let f = |c: u8| c as f32 / 255.0;
        let d = |c: u8| if srgb { srgb_to_linear(f(c)) } else { f(c) };
        Vec4::new(d(t[0]), d(t[1]), d(t[2]), f(t[3]))
    }

    /// The filtered value at texture coordinate `uv`, as textures.wgsl `texture_lookup`.
    pub fn sample(&self, uv: Vec2, srgb: bool) -> Vec4 {
        let (w, h) = (self.width, self.height);
        let p = uv * Vec2::new(w as f32, h as f32);
        if !self.linear {
            let (x, y) = (p.x.floor() as i64, p.y.floor() as i64);
            return self.texel(self.wrap[0].texel(x, w), self.wrap[1].texel(y, h), srgb);
        }
        let q = p - 0.5;
        let (x0, y0) = (q.x.floor(), q.y.floor());
        let (fx, fy) = (q.x - x0, q.y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let tx = |i: i64| self.wrap[0].texel(i, w);
        let ty = |i: i64| self.wrap[1].texel(i, h);
        let a = self.texel(tx(x0), ty(y0), srgb);
        let b = self.texel(tx(x0 + 1), ty(y0), srgb);
        let c = self.texel(tx(x0), ty(y0 + 1), srgb);
        let d = self.texel(tx(x0 + 1), ty(y0 + 1), srgb);
        a.lerp(b, fx).lerp(c.lerp(d, fx), fy)
    }
}

/// A material's use of a texture: which image, which texture coordinate set, and the
/// KHR_texture_transform as a 2×3 matrix (uv' = M · (u, v, 1)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: u32,
    pub texcoord: u32,
    /// Rows of the affine transform: `uv'.x = t[0]·u + t[1]·v + t[2]`, `uv'.y = t[3]·u + t[4]·v + t[5]`.
    pub transform: [f32; 6],
}

impl TextureRef {
    pub const IDENTITY: [f32; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

    /// KHR_texture_transform's matrix T · R · S for offset, rotation (radians) and scale.
    pub fn transform_of(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [f32; 6] {
        let (s, c) = rotation.sin_cos();
        // Rows (c, s) and (−s, c): "counter-clockwise" in the extension means as seen in the
        // image, whose v axis points down. The extension's GLSL reads as the transpose; the
        // Khronos TextureTransformTest (its red marker) shows that transpose is the wrong way.
        [
            c * scale[0],
            s * scale[1],
            offset[0],
            -s * scale[0],
            c * scale[1],
            offset[1],
        ]
    }

    /// The transformed texture coordinate.
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let t = &self.transform;
        Vec2::new(
            t[0] * uv.x + t[1] * uv.y + t[2],
            t[3] * uv.x + t[4] * uv.y + t[5],
        )
    }
}

/// The textures of one material; `None` where the factor alone applies.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MaterialTextures {
    /// sRGB base colour and linear alpha, times baseColorFactor.
    pub base_color: Option<TextureRef>,
    /// G = roughness, B = metallic, times their factors.
    pub metallic_roughness: Option<TextureRef>,
    /// Tangent-space normal (linear, `[0, 1]` → `[−1, 1]`) and its `scale` for x and y.
    pub normal: Option<(TextureRef, f32)>,
    /// sRGB emission, times emissiveFactor × emissive strength.
    pub emissive: Option<TextureRef>,
    /// KHR_materials_specular specularTexture: A scales specularFactor.
    pub specular: Option<TextureRef>,
    /// KHR_materials_specular specularColorTexture: sRGB, tints the coat's F0.
    pub specular_color: Option<TextureRef>,
    /// KHR_materials_transmission transmissionTexture: R scales transmissionFactor.
    pub transmission: Option<TextureRef>,
}

impl MaterialTextures {
    pub fn any(&self) -> bool {
        self.base_color.is_some()
            || self.metallic_roughness.is_some()
            || self.normal.is_some()
            || self.emissive.is_some()
            || self.specular.is_some()
            || self.specular_color.is_some()
            || self.transmission.is_some()
    }
}

/// glTF alphaMode: how the base colour's alpha covers the surface.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum AlphaMode {
    #[default]
    Opaque,
    /// Covered where alpha ≥ cutoff.
    Mask(f32),
    /// Stochastic transparency: a ray passes with probability 1 − alpha.
    Blend,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        Texture {
            name: "t".into(),
            width: 2,
            height: 2,
            texels: vec![
                [0, 0, 0, 255],
                [255, 0, 0, 255],
                [0, 255, 0, 255],
                [0, 0, 255, 255],
            ],
            wrap: [Wrap::Repeat; 2],
            linear: false,
        }
    }

    #[test]
    fn wrap_modes_fold_texel_indices() {
        assert_eq!(Wrap::Repeat.texel(-1, 4), 3);
        assert_eq!(Wrap::Repeat.texel(5, 4), 1);
        assert_eq!(Wrap::ClampToEdge.texel(-3, 4), 0);
        assert_eq!(Wrap::ClampToEdge.texel(9, 4), 3);
        assert_eq!(Wrap::MirroredRepeat.texel(4, 4), 3);
        assert_eq!(Wrap::MirroredRepeat.texel(-1, 4), 0);
        assert_eq!(Wrap::MirroredRepeat.texel(8, 4), 0);
    }

    #[test]
    fn uv_origin_is_the_top_left_texel() {
        let t = checker();
        assert_eq!(
            t.sample(Vec2::new(0.25, 0.25), false),
            Vec4::new(0.0, 0.0, 0.0, 1.0)
        );
        assert_eq!(
            t.sample(Vec2::new(0.75, 0.25), false),
            Vec4::new(1.0, 0.0, 0.0, 1.0)
        );
        assert_eq!(
            t.sample(Vec2::new(0.25, 0.75), false),
            Vec4::new(0.0, 1.0, 0.0, 1.0)
        );
    }

    #[test]
    fn bilinear_blends_neighbours_after_decoding() {
        let mut t = checker();
        t.linear = true;
        // Halfway between the top two texels' centres.
        let v = t.sample(Vec2::new(0.5, 0.25), true);
        assert!((v.x - 0.5).abs() < 1e-6, "{v}");
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-6);
    }

    #[test]
    fn texture_transform_rotates_scales_and_offsets() {
        let r = TextureRef {
            texture: 0,
            texcoord: 0,
            transform: TextureRef::transform_of(
                [0.5, 0.0],
                std::f32::consts::FRAC_PI_2,
                [2.0, 1.0],
            ),
        };
        // S: (1, 0) → (2, 0); R (90°): (2, 0) → (0, −2); T: → (0.5, −2).
        let uv = r.apply(Vec2::new(1.0, 0.0));
        assert!((uv - Vec2::new(0.5, -2.0)).length() < 1e-6, "{uv}");
    }
}
