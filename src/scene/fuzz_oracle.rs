//! The checks the glTF fuzzers apply to one input (`fuzz/` for cargo-fuzz, `tests/fuzz` for
//! the proptest fuzzer and the corpus replay). Malformed input must come back as an error that
//! names the file; a scene that loads must pass scene validation. Anything else panics, which
//! is what a fuzzer reports.

use super::bvh::Bvh;
use super::lights::LightSet;
use super::limits::{SizeLimits, SizeNeed, check_scene_size};
use super::{LoadOptions, Scene, load_gltf_from_memory};

/// Scenes up to this many triangles also get a BVH built in the check (larger ones would make
/// a fuzz case slow, and the BVH has its own tests).
const MAX_BVH_TRIANGLES: usize = 20_000;

/// What one input did.
#[derive(Debug)]
pub enum Outcome {
    /// The loader refused it with this message (starts with the file name).
    Refused(String),
    /// It loaded, with this many triangles, and passed validation.
    Loaded(usize),
}

/// Loads `bytes` as the file `name` (external URIs from `resolve`) and checks the result.
///
/// Panics when the loader panicked inside (it reports that as an "internal error"), when an
/// error does not start with the file's name, or when a loaded scene fails [`validate_scene`].
pub fn check_input(name: &str, bytes: &[u8], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Outcome {
    match load_gltf_from_memory(name, bytes, resolve, &LoadOptions::default()) {
        Err(e) => {
            let msg = format!("{e:#}");
            assert!(
                !msg.contains("internal error"),
                "the loader panicked inside: {msg}"
            );
            assert!(
                msg.starts_with(&format!("{name}: ")),
                "the error does not name the file: {msg}"
            );
            Outcome::Refused(msg)
        }
        Ok(scene) => {
            if let Err(e) = validate_scene(&scene) {
                panic!("{name} loaded but is invalid: {e}");
            }
            Outcome::Loaded(scene.triangles.len())
        }
    }
}

/// Scene validation: the invariants every loaded [`Scene`] keeps, then the light distribution,
/// the BVH (for small scenes) and the GPU size check run on it without panicking.
pub fn validate_scene(s: &Scene) -> Result<(), String> {
    if s.triangles.is_empty() {
        return Err("no triangles".into());
    }
    if s.normals.len() != s.positions.len() {
        return Err(format!(
            "{} normals for {} positions",
            s.normals.len(),
            s.positions.len()
        ));
    }
    if let Some(p) = s.positions.iter().find(|p| !p.is_finite()) {
        return Err(format!("a position is not finite: {p}"));
    }
    if let Some(n) = s
        .normals
        .iter()
        .find(|n| !n.is_finite() || (n.length() - 1.0).abs() > 1e-3)
    {
        return Err(format!("a normal is not unit length: {n}"));
    }
    for (i, t) in s.triangles.iter().enumerate() {
        if t.indices.iter().any(|&v| v as usize >= s.positions.len()) {
            return Err(format!("triangle {i} indexes past the vertices: {t:?}"));
        }
        if t.material as usize >= s.materials.len() {
            return Err(format!("triangle {i} has no material {}", t.material));
        }
    }
    for m in &s.materials {
        let factors = [m.roughness, m.ior, m.specular];
        if !m.base_color.is_finite()
            || !m.emission.is_finite()
            || factors.iter().any(|f| !f.is_finite())
        {
            return Err(format!("material '{}' has a non-finite factor", m.name));
        }
        if m.base_color.min_element() < 0.0 || m.emission.min_element() < 0.0 || m.ior < 1.0 {
            return Err(format!("material '{}' is out of range: {m:?}", m.name));
        }
    }
    let c = &s.camera;
    if !(c.camera_to_world.is_finite() && c.yfov > 0.0 && c.yfov < std::f32::consts::PI) {
        return Err(format!("the camera is invalid: {c:?}"));
    }
    let b = &s.bounds;
    if s.positions
        .iter()
        .any(|&p| p.cmplt(b.min).any() || p.cmpgt(b.max).any())
    {
        return Err("a position lies outside the scene bounds".into());
    }
    let set = LightSet::build(s);
    let sum: f64 = set
        .lights
        .iter()
        .map(|l| f64::from(l.pick_probability))
        .sum();
    if !set.lights.is_empty() && (sum - 1.0).abs() > 1e-4 {
        return Err(format!("light pick probabilities sum to {sum}"));
    }
    let picked = set.alias_table().probabilities();
    if picked
        .iter()
        .zip(&set.lights)
        .any(|(q, l)| (q - f64::from(l.pick_probability)).abs() > 1e-5 || q.is_nan())
    {
        return Err(format!(
            "the light alias table does not pick by probability: {picked:?}"
        ));
    }
    if s.triangles.len() <= MAX_BVH_TRIANGLES {
        let tris = s.triangle_list();
        let bvh = Bvh::build(&tris);
        if bvh.triangle_order.len() != tris.len() {
            return Err("the BVH lost triangles".into());
        }
    }
    let needs = [SizeNeed::new("tri_geometry", s.triangles.len() as u64, 48)];
    // Lavapipe's limits: the answer may be either, but it must be an answer.
    let _ = check_scene_size(&needs, &SizeLimits::gpu(128 << 20, 1 << 31));
    Ok(())
}
