//! glTF textures for the importer: decoding the images materials reference (PNG and JPEG,
//! from files, `data:` URIs and bufferViews), with their samplers and KHR_texture_transform.
//!
//! Images are untrusted input like buffers: the header's dimensions are checked against
//! [`MAX_TEXTURE_SIDE`] and the scene's texel budget ([`MAX_TEXTURE_BYTES`]) before a texel
//! is decoded (the `image` crate's `Limits` enforce it inside the decoder too).

use super::*;
use crate::scene::textures::{Texture, TextureRef, Wrap};
use std::io::Cursor;

/// The largest width or height of one texture.
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most bytes of decoded texels (RGBA8) one scene may hold.
pub const MAX_TEXTURE_BYTES: u64 = 1 << 30;

impl Importer<'_> {
    /// The reference of a material texture slot (a glTF textureInfo, given by its texture,
    /// texCoord and raw JSON extensions), loading the texture on first use.
    pub(super) fn texture_ref(
        &mut self,
        texture: &gltf::Texture,
        tex_coord: u32,
        transform_json: Option<&serde_json::Value>,
        what: &str,
    ) -> Res<TextureRef> {
        let (mut texcoord, transform) = match transform_json {
            Some(t) => parse_texture_transform(t).map_err(|e| format!("{what}: {e}"))?,
            None => (None, TextureRef::IDENTITY),
        };
        let texcoord = texcoord.take().unwrap_or(tex_coord);
        if texcoord > 1 {
            return Err(format!(
                "{what}: texCoord {texcoord} is not supported (only TEXCOORD_0 and TEXCOORD_1)"
            ));
        }
        let next = self.texture_index.len() as u32;
        let index = *self.texture_index.entry(texture.index()).or_insert(next);
        if texture.index() >= self.doc.textures().len() {
            return Err(format!(
                "{what}: texture {} does not exist",
                texture.index()
            ));
        }
        Ok(TextureRef {
            texture: index,
            texcoord,
            transform,
        })
    }

    /// Decodes every texture the materials reference, in the order of their indices. Runs
    /// after the geometry is read and checked, so a broken mesh is reported before any
    /// image is decoded.
    pub(super) fn load_textures(&mut self) -> Res<()> {
        let mut order: Vec<(u32, usize)> =
            self.texture_index.iter().map(|(&t, &i)| (i, t)).collect();
        order.sort_unstable();
        let textures: Vec<gltf::Texture> = self.doc.textures().collect();
        for (_, t) in order {
            let texture = self.load_texture(&textures[t])?;
            self.s.textures.push(texture);
        }
        Ok(())
    }

    fn load_texture(&mut self, texture: &gltf::Texture) -> Res<Texture> {
        let json = &self.doc.as_json().textures[texture.index()];
        let what = quoted(json.name.as_deref(), "texture", texture.index());
        let image_index = json.source.value();
        let image_json = self
            .doc
            .as_json()
            .images
            .get(image_index)
            .ok_or_else(|| format!("{what}: image {image_index} does not exist"))?;
        let image_what = quoted(image_json.name.as_deref(), "image", image_index);
        let bytes: Vec<u8> = match (&image_json.uri, &image_json.buffer_view) {
            (Some(uri), _) if uri.starts_with("data:") => {
                decode_data_uri(uri).map_err(|e| format!("{image_what}: bad data: URI: {e}"))?
            }
            (Some(uri), _) => self
                .resolve
                .buffer(&percent_decode(uri), MAX_TEXTURE_BYTES)
                .map_err(|e| format!("{image_what}: {e}"))?,
            (None, Some(view)) => {
                let view = self
                    .doc
                    .views()
                    .nth(view.value())
                    .ok_or_else(|| format!("{image_what}: bufferView does not exist"))?;
                self.view_bytes(&view)
                    .map_err(|e| format!("{image_what}: {e}"))?
                    .to_vec()
            }
            (None, None) => return Err(format!("{image_what}: has neither uri nor bufferView")),
        };
        let used: u64 = self
            .s
            .textures
            .iter()
            .map(|t| t.texels.len() as u64 * 4)
            .sum();
        let (width, height, texels) = decode_image(&bytes, MAX_TEXTURE_BYTES.saturating_sub(used))
            .map_err(|e| format!("{image_what}: {e}"))?;
        let sampler = texture.sampler();
        let wrap = |m: gltf::texture::WrappingMode| match m {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        // A path tracer averages many sub-pixel samples, so minification needs no mip levels
        // to converge; magnification follows magFilter (linear when unset).
        let linear = !matches!(
            sampler.mag_filter(),
            Some(gltf::texture::MagFilter::Nearest)
        );
        Ok(Texture {
            name: image_json
                .name
                .clone()
                .or_else(|| image_json.uri.clone().filter(|u| !u.starts_with("data:")))
                .unwrap_or_else(|| what.clone()),
            width,
            height,
            texels,
            wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
            linear,
        })
    }
}

/// KHR_texture_transform's (texCoord override, 2×3 matrix) from its JSON object.
fn parse_texture_transform(v: &serde_json::Value) -> Res<(Option<u32>, [f32; 6])> {
    let num = |key: &str, i: Option<usize>, default: f32| -> Res<f32> {
        let field = match i {
            Some(i) => v.get(key).and_then(|a| a.get(i)),
            None => v.get(key),
        };
        match field {
            None => Ok(default),
            Some(x) => x
                .as_f64()
                .map(|x| x as f32)
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("KHR_texture_transform: '{key}' is not a finite number")),
        }
    };
    let offset = [num("offset", Some(0), 0.0)?, num("offset", Some(1), 0.0)?];
    let scale = [num("scale", Some(0), 1.0)?, num("scale", Some(1), 1.0)?];
    let rotation = num("rotation", None, 0.0)?;
    let texcoord = match v.get("texCoord") {
        None => None,
        Some(t) => Some(
            t.as_u64()
                .and_then(|t| u32::try_from(t).ok())
                .ok_or("KHR_texture_transform: 'texCoord' is not a non-negative integer")?,
        ),
    };
    Ok((texcoord, TextureRef::transform_of(offset, rotation, scale)))
}

/// Decodes a PNG or JPEG into RGBA8, refusing (from the header, before decoding) images
/// wider or taller than [`MAX_TEXTURE_SIDE`] or whose texels exceed `budget` bytes.
pub(crate) fn decode_image(bytes: &[u8], budget: u64) -> Res<(u32, u32, Vec<[u8; 4]>)> {
    use image::{ImageFormat, ImageReader};
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?;
    match reader.format() {
        Some(ImageFormat::Png | ImageFormat::Jpeg) => {}
        Some(f) => return Err(format!("image format {f:?} is not supported (PNG or JPEG)")),
        None => return Err("not a PNG or JPEG image".into()),
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| format!("cannot read the image header: {e}"))?;
    if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(format!(
            "{w} × {h} texels: each side must be 1 to {MAX_TEXTURE_SIDE}"
        ));
    }
    let need = w as u64 * h as u64 * 4;
    if need > budget {
        return Err(format!(
            "{w} × {h} texels need {}, over what is left of the loader's texture cap of {}",
            human_bytes(need),
            human_bytes(MAX_TEXTURE_BYTES)
        ));
    }
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read the image: {e}"))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    // The decoder may hold a 16-bit RGBA copy besides the result.
    limits.max_alloc = Some(need.saturating_mul(3));
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| format!("cannot decode the image: {e}"))?
        .into_rgba8();
    let texels = bytemuck::cast_slice::<u8, [u8; 4]>(img.as_raw()).to_vec();
    Ok((w, h, texels))
}
