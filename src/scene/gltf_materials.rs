//! glTF materials onto the renderer's BSDFs (DESIGN.md, "Materials"), with their textures,
//! and the warnings for what is still ignored.

use super::*;
use crate::scene::textures::{AlphaMode, MaterialTextures, TextureRef};

/// Material texture slots that the renderer does not read. occlusionTexture is left out on
/// purpose: a path tracer computes occlusion, so it is not needed and not warned about.
const IGNORED_TEXTURES: &[&str] = &["thicknessTexture"];

impl Importer<'_> {
    /// Converts every glTF material, in order, so glTF material i is Scene::materials[i].
    pub(super) fn convert_materials(&mut self) -> Res<()> {
        let mut ignored = BTreeMap::new();
        let materials: Vec<gltf::Material> = self.doc.materials().collect();
        for m in materials {
            let what = quoted(m.name(), "material", m.index().unwrap_or(0));
            let json = &self.doc.as_json().materials[m.index().unwrap_or(0)];
            for kind in texture_keys(&serde_json::to_value(json).unwrap_or_default()) {
                if IGNORED_TEXTURES.contains(&kind.as_str()) {
                    ignored.entry(kind).or_insert_with(|| what.clone());
                }
            }
            let mut material = convert_material(&m, &what, self.label)?;
            material.textures = self.material_textures(&m, &what)?;
            if material.textures.transmission.is_some()
                && matches!(
                    material.kind,
                    BsdfKind::SmoothDielectric
                        | BsdfKind::ThinDielectric
                        | BsdfKind::RoughDielectric
                )
            {
                // Transmission varies per texel: only the mixed BSDF covers every value.
                material.kind = BsdfKind::MetallicRoughness;
            }
            if material.textures.metallic_roughness.is_some()
                && material.metallic > 0.0
                && !matches!(
                    material.kind,
                    BsdfKind::SmoothDielectric | BsdfKind::ThinDielectric
                )
            {
                // Metallic varies per texel: only the full BRDF covers every value.
                material.kind = BsdfKind::MetallicRoughness;
            }
            self.s.materials.push(material);
        }
        for (kind, material) in ignored {
            log::warn!(
                "{}: {kind} (first used by {material}) is ignored: not supported yet",
                self.label
            );
        }
        Ok(())
    }

    /// The texture reference of slot `slot` (its JSON name, for errors) of material `what`.
    fn info_ref(&mut self, i: gltf::texture::Info, what: &str, slot: &str) -> Res<TextureRef> {
        let w = format!("{what}: {slot}");
        let t = i.extension_value("KHR_texture_transform");
        self.texture_ref(&i.texture(), i.tex_coord(), t, &w)
    }

    /// The textures of material `m`, loaded on first use.
    fn material_textures(&mut self, m: &gltf::Material, what: &str) -> Res<MaterialTextures> {
        let pbr = m.pbr_metallic_roughness();
        let spec = m.specular();
        let mut out = MaterialTextures::default();
        let mut slot = |i: Option<gltf::texture::Info>, name: &str| -> Res<Option<TextureRef>> {
            i.map(|i| self.info_ref(i, what, name)).transpose()
        };
        out.base_color = slot(pbr.base_color_texture(), "baseColorTexture")?;
        out.metallic_roughness =
            slot(pbr.metallic_roughness_texture(), "metallicRoughnessTexture")?;
        out.emissive = slot(m.emissive_texture(), "emissiveTexture")?;
        out.specular = slot(
            spec.as_ref().and_then(|s| s.specular_texture()),
            "specularTexture",
        )?;
        out.specular_color = slot(
            spec.as_ref().and_then(|s| s.specular_color_texture()),
            "specularColorTexture",
        )?;
        out.transmission = slot(
            m.transmission().and_then(|t| t.transmission_texture()),
            "transmissionTexture",
        )?;
        if let Some(i) = m.normal_texture() {
            let w = format!("{what}: normalTexture");
            let t = i.extension_value("KHR_texture_transform");
            let scale = i.scale();
            if !scale.is_finite() {
                return Err(format!("{w}: scale is not finite"));
            }
            out.normal = Some((self.texture_ref(&i.texture(), i.tex_coord(), t, &w)?, scale));
        }
        Ok(out)
    }

    /// The glTF default material (metallic 1, roughness 1, white), added once when first used.
    pub(super) fn default_material(&mut self) -> u32 {
        *self.default_material.get_or_insert_with(|| {
            self.s.materials.push(Material::new(
                "glTF default",
                BsdfKind::RoughConductor,
                Vec3::ONE,
            ));
            self.s.materials.len() as u32 - 1
        })
    }
}

/// The names of all texture references ("baseColorTexture", "normalTexture", ...) in a
/// material's JSON, extensions included.
pub(super) fn texture_keys(v: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(obj) = v.as_object() {
        for (k, v) in obj {
            if k.ends_with("Texture") && v.is_object() {
                out.push(k.clone());
            }
            out.extend(texture_keys(v));
        }
    }
    out
}

/// Maps one glTF material onto a BSDF (DESIGN.md, "Materials").
pub(super) fn convert_material(m: &gltf::Material, what: &str, label: &str) -> Res<Material> {
    let pbr = m.pbr_metallic_roughness();
    let bc = pbr.base_color_factor();
    let metallic = pbr.metallic_factor();
    let roughness = pbr.roughness_factor();
    let transmission = m.transmission().map_or(0.0, |t| t.transmission_factor());
    let mut ior = m.ior().unwrap_or(1.5);
    let specular = m.specular().map_or(1.0, |s| s.specular_factor());
    let specular_color = Vec3::from(m.specular().map_or([1.0; 3], |s| s.specular_color_factor()));
    let strength = m.emissive_strength().unwrap_or(1.0);
    let emission = Vec3::from(m.emissive_factor()) * strength;
    let factors = [
        bc[0],
        bc[1],
        bc[2],
        metallic,
        roughness,
        transmission,
        ior,
        specular,
    ];
    if factors.iter().any(|f| !f.is_finite())
        || !emission.is_finite()
        || !specular_color.is_finite()
    {
        return Err(format!("{what}: a factor is not finite"));
    }
    if ior < 1.0 {
        log::warn!("{label}: {what}: ior {ior} is below 1, using 1.5");
        ior = 1.5;
    }
    let fractional = |v: f32| v > 0.0 && v < 1.0;
    let roughness = roughness.clamp(0.0, 1.0);
    let metallic = metallic.clamp(0.0, 1.0);
    let transmission = transmission.clamp(0.0, 1.0);
    // glTF 2.0 Appendix B: mix(dielectric, metal, metallic), and KHR_materials_transmission
    // replaces a share of the dielectric's diffuse base: a full metal does not transmit.
    let smooth = roughness < 1e-3;
    let kind = match () {
        _ if metallic == 1.0 && smooth => BsdfKind::SmoothConductor,
        _ if metallic == 1.0 => BsdfKind::RoughConductor,
        _ if transmission == 1.0 && metallic == 0.0 && smooth && m.volume().is_some() => {
            BsdfKind::SmoothDielectric
        }
        _ if transmission == 1.0 && metallic == 0.0 && smooth => BsdfKind::ThinDielectric,
        _ if transmission == 1.0 && metallic == 0.0 => BsdfKind::RoughDielectric,
        _ if transmission > 0.0 || fractional(metallic) => BsdfKind::MetallicRoughness,
        _ if specular == 0.0 => BsdfKind::Lambert,
        _ => BsdfKind::Plastic,
    };
    let alpha_mode = match m.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
    };
    Ok(Material {
        name: m.name().map_or_else(|| what.to_string(), str::to_string),
        kind,
        base_color: Vec3::new(bc[0], bc[1], bc[2]).clamp(Vec3::ZERO, Vec3::ONE),
        roughness,
        ior,
        specular: specular.max(0.0),
        specular_color: specular_color.max(Vec3::ZERO),
        transmission,
        thin_walled: m.volume().is_none(),
        emission: emission.max(Vec3::ZERO),
        double_sided: m.double_sided(),
        metallic,
        alpha: bc[3].clamp(0.0, 1.0),
        alpha_mode,
        textures: MaterialTextures::default(),
    })
}
