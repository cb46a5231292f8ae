//! glTF 2.0 import (.gltf with external or `data:` buffers, and .glb) into a world-space [`Scene`].
//!
//! The file is untrusted input: every accessor and buffer view is checked against the real
//! buffer lengths before a byte is read, indices are range-checked, and a panic anywhere in the
//! parser is turned into an error. Every error message starts with the file's name.
//! Materials map onto [`BsdfKind`] as DESIGN.md ("Materials") describes. The importer's
//! accessor reading, materials, cameras and node-hierarchy walk live in `gltf_accessors.rs`,
//! `gltf_materials.rs`, `gltf_cameras.rs` and `gltf_nodes.rs`, child modules of this one.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use anyhow::anyhow;
use glam::{Mat3, Mat4, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::json::validation::Checked;
use gltf::mesh::{Mode, Semantic};

use super::gltf_data::*;
use super::gltf_uris::{MemorySource, SceneFolder, UriSource, check_image_uris, read_capped};
use super::limits::{
    MAX_DECLARED_BUFFER_BYTES, SizeLimits, SizeNeed, check_scene_size, human_bytes,
};
use super::{Aabb, BsdfKind, Camera, Material, PunctualLight, Scene, Triangle, VertexAttributes};
use glam::Vec2;

/// Extensions this importer understands (all others are ignored with a warning, or rejected
/// when required).
pub(super) const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_specular",
    "KHR_lights_punctual",
    "KHR_texture_transform",
];

/// Vertical field of view of the camera made up when the file has none.
const AUTO_YFOV: f32 = 0.69;
/// Upper bound on node instances visited, against pathological hierarchies.
const MAX_NODE_INSTANCES: usize = 1 << 22;
/// Upper bound on the element count of an accessor without a buffer view (all zeros).
const MAX_ZERO_ACCESSOR: usize = 1 << 24;

/// Options for [`load_gltf`] and [`load_gltf_from_memory`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Pick the perspective camera with this camera name or node name.
    pub camera: Option<String>,
    /// Constant environment radiance, copied to [`Scene::background`].
    pub background: Option<Vec3>,
    /// An equirectangular environment map to light the scene with (loaded with the scene).
    pub environment: Option<super::environment::EnvironmentOptions>,
    /// Read buffer and image URIs that leave the scene's folder (absolute paths, `..` above
    /// the folder, symlinks to elsewhere). Off by default: a scene from anywhere may only read
    /// files beside it.
    pub allow_outside_paths: bool,
}

/// Loads .gltf (+ external .bin, data: URIs) or .glb from disk.
pub fn load_gltf(path: &Path, opts: &LoadOptions) -> anyhow::Result<Scene> {
    let label = path.display().to_string();
    // The file itself is capped like its buffers: a GLB carries its BIN chunk inside.
    let cap = MAX_DECLARED_BUFFER_BYTES + (64 << 20);
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() && m.len() > cap => {
            let (size, cap) = (human_bytes(m.len()), human_bytes(cap));
            return Err(anyhow!(
                "{label}: the file is {size}, over the loader's cap of {cap}"
            ));
        }
        _ => {}
    }
    let bytes =
        read_capped(path, cap).map_err(|e| anyhow!("{label}: cannot read the file: {e}"))?;
    let folder = SceneFolder::of(path, opts.allow_outside_paths);
    let name = scene_name(path).unwrap_or_else(|| label.clone());
    load_guarded(&label, name, &bytes, &folder, opts)
}

/// The scene's name for logs, stats and EXR headers: the file stem, or the folder's name when
/// the stem says nothing (`cornell_box/scene.gltf` is "cornell_box").
fn scene_name(path: &Path) -> Option<String> {
    let stem = path.file_stem()?.to_string_lossy().into_owned();
    let generic = ["scene", "model", "index", "main"].contains(&stem.to_lowercase().as_str());
    let folder = path.canonicalize().ok().and_then(|p| {
        p.parent()?
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
    });
    match folder {
        Some(f) if generic => Some(f),
        _ => Some(stem),
    }
}

/// Loads from memory: `name` is used in error messages and Scene::name; `resolve(uri)` returns
/// the bytes of an external buffer URI (None = missing). Used to embed the default scene in the
/// binary with include_bytes!.
pub fn load_gltf_from_memory(
    name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    opts: &LoadOptions,
) -> anyhow::Result<Scene> {
    load_guarded(name, name.to_string(), bytes, &MemorySource(resolve), opts)
}

pub(super) type Res<T> = Result<T, String>;

thread_local! {
    static QUIET_PANICS: Cell<bool> = const { Cell::new(false) };
}

/// Installs (once) a panic hook that stays silent on threads that are inside an import, and
/// defers to the previous hook everywhere else.
fn install_quiet_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if QUIET_PANICS.with(Cell::get) {
                log::debug!("panic inside the glTF importer: {info}");
            } else {
                previous(info);
            }
        }));
    });
}

fn load_guarded(
    label: &str,
    name: String,
    bytes: &[u8],
    resolve: &dyn UriSource,
    opts: &LoadOptions,
) -> anyhow::Result<Scene> {
    install_quiet_panic_hook();
    let was_quiet = QUIET_PANICS.with(|q| q.replace(true));
    // The sky (an environment map, or the default for a lightless scene) is decided here, so
    // every way of loading a scene gets it; its errors name the environment file.
    let result = catch_unwind(AssertUnwindSafe(|| {
        load(label, name, bytes, resolve, opts)
            .map_err(|msg| anyhow!("{label}: {msg}"))
            .and_then(|scene| super::sky::apply(scene, opts))
    }));
    QUIET_PANICS.with(|q| q.set(was_quiet));
    match result {
        Ok(result) => result,
        Err(_) => Err(anyhow!("{label}: internal error while reading the file")),
    }
}

fn load(
    label: &str,
    name: String,
    bytes: &[u8],
    resolve: &dyn UriSource,
    opts: &LoadOptions,
) -> Res<Scene> {
    let (doc, blob) = parse_document(label, bytes)?;
    check_image_uris(&doc, resolve)?;
    let buffers = load_buffers(&doc, blob, resolve)?;
    let camera = Camera {
        name: String::new(),
        camera_to_world: Mat4::IDENTITY,
        yfov: AUTO_YFOV,
    };
    let scene = Scene {
        name,
        positions: Vec::new(),
        normals: Vec::new(),
        triangles: Vec::new(),
        attributes: Vec::new(),
        tangents: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        lights: Vec::new(),
        camera,
        background: opts.background,
        environment: None,
        bounds: Aabb::EMPTY,
    };
    let mut imp = Importer {
        label,
        doc: &doc,
        resolve,
        texture_index: BTreeMap::new(),
        buffers,
        s: scene,
        default_material: None,
        cameras: Vec::new(),
        range_warned: false,
    };
    imp.convert_materials()?;
    imp.walk_nodes()?;
    if imp.s.triangles.is_empty() {
        return Err("no triangles in the scene".into());
    }
    if !imp.s.attributes.is_empty() {
        let n = imp.s.positions.len();
        imp.s.attributes.resize(n, VertexAttributes::default());
    }
    if !imp.s.tangents.is_empty() {
        let n = imp.s.triangles.len();
        imp.s.tangents.resize(n, [Vec4::ZERO; 3]);
    }
    imp.s.bounds = imp.s.positions.iter().fold(Aabb::EMPTY, |mut b, &p| {
        b.grow(p);
        b
    });
    // Finite positions can still be too far apart for f32 (found by the fuzzer).
    let b = imp.s.bounds;
    if !b.extent().is_finite() {
        return Err(format!(
            "the scene is too large for f32: its bounds {} to {} span more than 3.4e38",
            b.min, b.max
        ));
    }
    imp.s.camera = imp.pick_camera(opts.camera.as_deref())?;
    imp.load_textures()?;
    Ok(imp.s)
}

struct Importer<'a> {
    label: &'a str,
    doc: &'a gltf::Document,
    /// Where external image files are read from.
    resolve: &'a dyn UriSource,
    /// glTF texture index → index into Scene::textures, for the textures referenced so far
    /// (decoded by `load_textures` once the geometry is in).
    texture_index: BTreeMap<usize, u32>,
    buffers: Vec<Vec<u8>>,
    /// The scene being filled (camera and bounds are set last).
    s: Scene,
    default_material: Option<u32>,
    cameras: Vec<cameras::CameraCandidate>,
    range_warned: bool,
}

impl Importer<'_> {
    /// Checks, from the accessor counts alone, that all mesh instances together keep the
    /// scene under the loader's memory cap, before any accessor is read: a small file can
    /// instance a large mesh many times.
    fn check_instanced_size(&self, instances: &[u64]) -> Res<()> {
        let (mut tris, mut verts) = (0u64, 0u64);
        let mut largest = (0u64, String::new());
        for mesh in self.doc.meshes() {
            let k = instances[mesh.index()];
            let mut mesh_tris = 0u64;
            for prim in mesh.primitives() {
                let nverts = prim
                    .get(&Semantic::Positions)
                    .map_or(0, |a| a.count() as u64);
                let nindices = prim.indices().map_or(nverts, |a| a.count() as u64);
                // Without normals every triangle corner becomes its own vertex.
                let new_verts = match prim.get(&Semantic::Normals) {
                    Some(_) => nverts,
                    None => nindices,
                };
                mesh_tris = mesh_tris.saturating_add(nindices / 3);
                verts = verts.saturating_add(k.saturating_mul(new_verts));
            }
            let share = k.saturating_mul(mesh_tris);
            tris = tris.saturating_add(share);
            if share > largest.0 {
                let name = quoted(mesh.name(), "mesh", mesh.index());
                largest = (share, format!("{name} × {k}"));
            }
        }
        let tri = size_of::<Triangle>() as u64;
        let vert = (2 * size_of::<Vec3>() + size_of::<VertexAttributes>()) as u64;
        let needs = [
            SizeNeed::new("the scene's triangles", tris, tri),
            SizeNeed::new("the scene's vertices (position and normal)", verts, vert),
        ];
        check_scene_size(&needs, &SizeLimits::cpu())
            .map_err(|e| format!("{e} (largest: {})", largest.1))?;
        Ok(())
    }

    /// Walks the scene's node trees (pre-order) with world transforms parent * child.
    fn walk_nodes(&mut self) -> Res<()> {
        let nodes: Vec<gltf::Node> = self.doc.nodes().collect();
        let mut parents = vec![0u32; nodes.len()];
        for n in &nodes {
            for c in n.children() {
                parents[c.index()] += 1;
                if parents[c.index()] > 1 {
                    let what = quoted(c.name(), "node", c.index());
                    return Err(format!("{what} has more than one parent"));
                }
            }
        }
        let roots: Vec<usize> = match self
            .doc
            .default_scene()
            .or_else(|| self.doc.scenes().next())
        {
            Some(s) => s.nodes().map(|n| n.index()).collect(),
            None => (0..nodes.len()).filter(|&i| parents[i] == 0).collect(),
        };
        // First count the mesh instances and check what they add up to; then build.
        let mut instances = vec![0u64; self.doc.meshes().len()];
        nodes::traverse(&nodes, &roots, &mut |node, _, _| {
            if let Some(mesh) = node.mesh() {
                instances[mesh.index()] += 1;
            }
            Ok(())
        })?;
        self.check_instanced_size(&instances)?;
        nodes::traverse(&nodes, &roots, &mut |node, world, what| {
            if let Some(mesh) = node.mesh() {
                self.add_mesh(&mesh, world, what)?;
            }
            if let Some(light) = node.light() {
                self.add_light(&light, world, what)?;
            }
            if let Some(cam) = node.camera() {
                self.add_camera(&cam, node, world, what)?;
            }
            Ok(())
        })
    }

    fn add_mesh(&mut self, mesh: &gltf::Mesh, world: Mat4, node: &str) -> Res<()> {
        let mesh_name = quoted(mesh.name(), "mesh", mesh.index());
        let linear = Mat3::from_mat4(world);
        let flip = linear.determinant() < 0.0;
        let normal_matrix = linear.inverse().transpose();
        for (pi, prim) in mesh.primitives().enumerate() {
            let here = format!("{mesh_name} primitive {pi}");
            if prim.mode() != Mode::Triangles {
                return Err(format!(
                    "{here} (in {node}): mode {:?} is not supported (only Triangles)",
                    prim.mode()
                ));
            }
            let pos_acc = prim
                .get(&Semantic::Positions)
                .ok_or_else(|| format!("{here}: no POSITION attribute"))?;
            let local = self.read_vec3s(&pos_acc, &format!("POSITION of {here}"))?;
            if let Some((v, p)) = local.iter().enumerate().find(|(_, p)| !p.is_finite()) {
                return Err(format!(
                    "accessor {} (POSITION of {here}): vertex {v} is not finite ({p})",
                    pos_acc.index()
                ));
            }
            let nverts = local.len();
            let normals = match prim.get(&Semantic::Normals) {
                Some(acc) => {
                    let n = self.read_vec3s(&acc, &format!("NORMAL of {here}"))?;
                    if n.len() != nverts {
                        return Err(format!(
                            "accessor {} (NORMAL of {here}): {} normals for {nverts} positions",
                            acc.index(),
                            n.len()
                        ));
                    }
                    Some(n)
                }
                None => None,
            };
            let mut attributes = self.read_vertex_attributes(&prim, &here, nverts)?;
            let given_tangents = self.read_tangents(&prim, &here, nverts)?;
            let mut indices = match prim.indices() {
                Some(acc) => {
                    let what = format!("indices of {here}");
                    let idx = self.read_indices(&acc, &what)?;
                    if let Some(&bad) = idx.iter().find(|&&i| i as usize >= nverts) {
                        return Err(format!(
                            "accessor {} ({what}): index {bad} out of range ({nverts} vertices)",
                            acc.index()
                        ));
                    }
                    idx
                }
                None => (0..nverts as u32).collect(),
            };
            if !indices.len().is_multiple_of(3) {
                log::warn!(
                    "{}: {here}: {} indices is not a multiple of 3; the last ones are ignored",
                    self.label,
                    indices.len()
                );
                indices.truncate(indices.len() / 3 * 3);
            }
            if flip {
                indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
            }
            let material = match prim.material().index() {
                Some(m) => m as u32,
                None => self.default_material(),
            };
            let mut pos: Vec<Vec3> = local.iter().map(|&p| world.transform_point3(p)).collect();
            if let Some(v) = pos.iter().position(|p| !p.is_finite()) {
                return Err(format!(
                    "{here} (in {node}): vertex {v} is not finite in world space"
                ));
            }
            let flat = normals.is_none();
            // World normals; None where missing, zero or not finite (fixed from the faces below).
            let nrm: Vec<Option<Vec3>> = match normals {
                Some(n) => n.iter().map(|&n| unit(normal_matrix * n)).collect(),
                None => {
                    // Flat normals: one vertex per triangle corner.
                    pos = indices.iter().map(|&i| pos[i as usize]).collect();
                    if let Some(a) = &mut attributes {
                        *a = indices.iter().map(|&i| a[i as usize]).collect();
                    }
                    indices = (0..pos.len() as u32).collect();
                    vec![None; pos.len()]
                }
            };
            let base = self.s.positions.len();
            if base + pos.len() > u32::MAX as usize {
                return Err(format!("{here}: more than 2^32 vertices in the scene"));
            }
            let mut face_sum = vec![Vec3::ZERO; pos.len()];
            let any_missing = nrm.iter().any(Option::is_none);
            for t in indices.chunks_exact(3) {
                let t = [t[0], t[1], t[2]];
                if any_missing {
                    let [a, b, c] = t.map(|i| pos[i as usize]);
                    let face = (b - a).cross(c - a);
                    t.iter().for_each(|&i| face_sum[i as usize] += face);
                }
                let indices = t.map(|i| base as u32 + i);
                self.s.triangles.push(Triangle { indices, material });
            }
            let fixed =
                |(n, f): (Option<Vec3>, &Vec3)| n.unwrap_or_else(|| unit(*f).unwrap_or(Vec3::Z));
            let first_triangle = self.s.triangles.len() - indices.len() / 3;
            self.s
                .normals
                .extend(nrm.into_iter().zip(&face_sum).map(fixed));
            self.s.positions.extend_from_slice(&pos);
            if let Some(a) = attributes {
                self.s.attributes.resize(base, VertexAttributes::default());
                self.s.attributes.extend(a);
            }
            let normal_map = self.s.materials[material as usize].textures.normal;
            if let Some((map, _)) = normal_map {
                let given = given_tangents.map(|t| (t, world, flip));
                let given = given.as_ref().filter(|_| !flat);
                self.add_tangents(first_triangle, base, map.texcoord as usize, given);
            }
        }
        Ok(())
    }

    fn add_light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light,
        world: Mat4,
        node: &str,
    ) -> Res<()> {
        use gltf::khr_lights_punctual::Kind;
        let what = format!(
            "{} (on {node})",
            quoted(light.name(), "light", light.index())
        );
        let color = Vec3::from(light.color());
        let power = color * light.intensity();
        if !power.is_finite() || color.min_element() < 0.0 || light.intensity() < 0.0 {
            return Err(format!(
                "{what}: color and intensity must be finite and non-negative"
            ));
        }
        if light.range().is_some() && !self.range_warned {
            self.range_warned = true;
            log::warn!(
                "{}: {what}: the light range is ignored (lights have no cutoff)",
                self.label
            );
        }
        let position = world.w_axis.truncate();
        let direction = world
            .transform_vector3(Vec3::NEG_Z)
            .try_normalize()
            .ok_or_else(|| format!("{what}: degenerate node transform"))?;
        self.s.lights.push(match light.kind() {
            Kind::Point => PunctualLight::Point {
                position,
                intensity: power,
            },
            Kind::Directional => PunctualLight::Directional {
                direction,
                irradiance: power,
            },
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let outer = outer_cone_angle;
                if !(outer.is_finite() && inner_cone_angle.is_finite() && outer > 0.0) {
                    return Err(format!("{what}: invalid spot cone angles"));
                }
                let outer = outer.min(std::f32::consts::FRAC_PI_2);
                let mut inner = inner_cone_angle.max(0.0);
                if inner > outer {
                    log::warn!(
                        "{}: {what}: innerConeAngle {inner} > outerConeAngle {outer}; clamped",
                        self.label
                    );
                    inner = outer;
                }
                PunctualLight::Spot {
                    position,
                    direction,
                    intensity: power,
                    cos_inner: inner.cos(),
                    cos_outer: outer.cos(),
                }
            }
        });
        Ok(())
    }
}

/// `v` scaled to unit length, or None when it is zero or not finite. Scaled by its largest
/// component first: `try_normalize` squares the components, so a vector near 1e-20 (found by
/// the fuzzer) comes back far from unit length through subnormals, and one near 1e20 as None.
fn unit(v: Vec3) -> Option<Vec3> {
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        (v / m).try_normalize()
    } else {
        None
    }
}

#[path = "gltf_accessors.rs"]
mod accessors;
#[path = "gltf_cameras.rs"]
mod cameras;
#[path = "gltf_materials.rs"]
mod materials;
#[path = "gltf_nodes.rs"]
mod nodes;
#[path = "gltf_tangents.rs"]
mod tangents;
#[cfg(test)]
#[path = "gltf_import_tests.rs"]
mod tests;
#[path = "gltf_textures.rs"]
pub(crate) mod textures;
