//! glTF materials onto the renderer's BSDFs (DESIGN.md, "Materials"), and the warning for
//! the textures that are not supported yet.

use super::*;

impl Importer<'_> {
    /// Converts every glTF material, in order, so glTF material i is Scene::materials[i].
    pub(super) fn convert_materials(&mut self) -> Res<()> {
        let mut textures = BTreeMap::new();
        for m in self.doc.materials() {
            let what = quoted(m.name(), "material", m.index().unwrap_or(0));
            let json = &self.doc.as_json().materials[m.index().unwrap_or(0)];
            for kind in texture_keys(&serde_json::to_value(json).unwrap_or_default()) {
                textures.entry(kind).or_insert_with(|| what.clone());
            }
            let material = convert_material(&m, &what, self.label)?;
            self.s.materials.push(material);
        }
        for (kind, material) in textures {
            log::warn!(
                "{}: {kind} (first used by {material}) is ignored: textures are not supported yet",
                self.label
            );
        }
        Ok(())
    }

    /// The glTF default material (metallic 1, roughness 1, white), added once when first used.
    pub(super) fn default_material(&mut self) -> u32 {
        *self.default_material.get_or_insert_with(|| {
            self.s.materials.push(Material {
                name: "glTF default".into(),
                kind: BsdfKind::RoughConductor,
                base_color: Vec3::ONE,
                roughness: 1.0,
                ior: 1.5,
                specular: 1.0,
                emission: Vec3::ZERO,
                double_sided: false,
            });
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
    if factors.iter().any(|f| !f.is_finite()) || !emission.is_finite() {
        return Err(format!("{what}: a factor is not finite"));
    }
    if ior < 1.0 {
        log::warn!("{label}: {what}: ior {ior} is below 1, using 1.5");
        ior = 1.5;
    }
    let fractional = |v: f32| v > 0.0 && v < 1.0;
    let mut rounded = Vec::new();
    if fractional(metallic) {
        rounded.push(format!(
            "metallic {metallic} to {}",
            u8::from(metallic >= 0.5)
        ));
    }
    if fractional(transmission) {
        let to = u8::from(transmission >= 0.5);
        rounded.push(format!("transmission {transmission} to {to}"));
    }
    if !rounded.is_empty() {
        let rounded = rounded.join(" and ");
        log::warn!("{label}: {what}: rounded {rounded} (only 0 or 1 are supported)");
    }
    let roughness = roughness.clamp(0.0, 1.0);
    let kind = match () {
        _ if metallic >= 0.5 && roughness < 1e-3 => BsdfKind::SmoothConductor,
        _ if metallic >= 0.5 => BsdfKind::RoughConductor,
        _ if transmission >= 0.5 && m.volume().is_some() => BsdfKind::SmoothDielectric,
        _ if transmission >= 0.5 => BsdfKind::ThinDielectric,
        _ if specular == 0.0 => BsdfKind::Lambert,
        _ => BsdfKind::Plastic,
    };
    Ok(Material {
        name: m.name().map_or_else(|| what.to_string(), str::to_string),
        kind,
        base_color: Vec3::new(bc[0], bc[1], bc[2]).clamp(Vec3::ZERO, Vec3::ONE),
        roughness,
        ior,
        specular: specular.max(0.0),
        emission: emission.max(Vec3::ZERO),
        double_sided: m.double_sided(),
    })
}
