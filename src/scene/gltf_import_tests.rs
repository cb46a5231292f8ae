//! Tests of the glTF importer on small documents built in code.

use super::*;
use serde_json::{Value, json};

#[path = "gltf_untrusted_tests.rs"]
mod untrusted;

#[path = "gltf_texture_tests.rs"]
mod textures;

const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];
const QUAD_N: [[f32; 3]; 4] = [[0.0, 0.0, 1.0]; 4];
const QUAD_I: [u16; 6] = [0, 1, 2, 0, 2, 3];

fn b64(data: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Accumulates binary data, buffer views and accessors for one buffer.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn push(&mut self, bytes: &[u8], accessor: Value) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let view = json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()});
        self.data.extend_from_slice(bytes);
        let mut acc = accessor;
        acc["bufferView"] = json!(self.views.len());
        self.views.push(view);
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let acc = json!({"componentType": 5126, "count": v.len(), "type": "VEC3",
                         "min": [-1e9, -1e9, -1e9], "max": [1e9, 1e9, 1e9]});
        self.push(&bytes, acc)
    }

    fn idx16(&mut self, i: &[u16]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(
            &bytes,
            json!({"componentType": 5123, "count": i.len(), "type": "SCALAR"}),
        )
    }

    /// A complete document: `rest` supplies meshes, nodes, materials, ... The buffer is a
    /// base64 data: URI unless `uri` is given (Some("") = no uri, for GLB).
    fn doc_with_uri(&self, rest: Value, uri: Option<&str>) -> Value {
        let mut buffer = json!({"byteLength": self.data.len()});
        match uri {
            None => {
                buffer["uri"] = json!(format!(
                    "data:application/octet-stream;base64,{}",
                    b64(&self.data)
                ))
            }
            Some("") => {}
            Some(u) => buffer["uri"] = json!(u),
        }
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [buffer],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        for (k, v) in rest.as_object().unwrap() {
            doc[k] = v.clone();
        }
        doc
    }

    fn doc(&self, rest: Value) -> Value {
        self.doc_with_uri(rest, None)
    }
}

/// One quad mesh 'floor' (accessors 0 POSITION, 1 NORMAL, 2 indices) and a Lambert material.
fn quad_bin() -> (Bin, Value) {
    let mut bin = Bin::default();
    let p = bin.vec3(&QUAD);
    let n = bin.vec3(&QUAD_N);
    let i = bin.idx16(&QUAD_I);
    let mesh = json!({"name": "floor", "primitives": [
        {"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": 0}]});
    (bin, mesh)
}

fn lambert() -> Value {
    json!({"name": "white", "pbrMetallicRoughness": {"metallicFactor": 0.0},
           "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}})
}

fn quad_doc() -> Value {
    let (bin, mesh) = quad_bin();
    bin.doc(json!({
        "meshes": [mesh], "materials": [lambert()],
        "nodes": [{"name": "quad", "mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
    }))
}

fn load_json(name: &str, doc: &Value) -> anyhow::Result<Scene> {
    load_json_opts(name, doc, &LoadOptions::default())
}

fn load_json_opts(name: &str, doc: &Value, opts: &LoadOptions) -> anyhow::Result<Scene> {
    load_gltf_from_memory(name, doc.to_string().as_bytes(), &|_| None, opts)
}

fn expect_err(name: &str, doc: &Value, words: &[&str]) -> String {
    let msg = format!("{:#}", load_json(name, doc).expect_err("load should fail"));
    assert!(msg.contains(name), "message does not name the file: {msg}");
    for w in words {
        assert!(msg.contains(w), "message lacks '{w}': {msg}");
    }
    msg
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-5
}

/// The geometric normal of triangle `i` from its winding.
fn winding_normal(s: &Scene, i: usize) -> Vec3 {
    let [a, b, c] = s.triangle_positions(i);
    (b - a).cross(c - a).normalize()
}

#[test]
fn quad_with_transforms_and_mirrored_node() {
    let (bin, mesh) = quad_bin();
    let doc = bin.doc(json!({
        "meshes": [mesh], "materials": [lambert()],
        "nodes": [
            {"name": "parent", "translation": [10.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0],
             "children": [1]},
            {"name": "child", "translation": [0.0, 1.0, 0.0], "mesh": 0},
            {"name": "mirror", "mesh": 0,
             "matrix": [-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                        0.0, 0.0, -5.0, 1.0]},
        ],
        "scenes": [{"nodes": [0, 2]}],
    }));
    let s = load_json("quad.gltf", &doc).unwrap();
    assert_eq!(s.name, "quad.gltf");
    assert_eq!(s.triangles.len(), 4);
    assert_eq!(s.positions.len(), 8);
    // parent * child: T(10,0,0) S(2) T(0,1,0).
    assert!(close(s.positions[0], Vec3::new(10.0, 2.0, 0.0)));
    assert!(close(s.positions[2], Vec3::new(12.0, 4.0, 0.0)));
    assert!(close(s.positions[5], Vec3::new(-1.0, 0.0, -5.0)));
    assert_eq!(s.triangles[0].indices, [0, 1, 2]);
    // The mirrored node flips the winding so the front face stays counter-clockwise.
    assert_eq!(s.triangles[2].indices, [4, 6, 5]);
    for t in 0..4 {
        let n = s.normals[s.triangles[t].indices[0] as usize];
        assert!(close(n, Vec3::Z), "normal {n}");
        assert!(winding_normal(&s, t).dot(n) > 0.99, "triangle {t}");
    }
    assert!(close(s.bounds.min, Vec3::new(-1.0, 0.0, -5.0)));
    assert!(close(s.bounds.max, Vec3::new(12.0, 4.0, 0.0)));
}

#[test]
fn missing_normals_generate_flat_normals() {
    let mut bin = Bin::default();
    let p = bin.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ]);
    let i = bin.idx16(&[0, 1, 2, 0, 3, 1]);
    let doc = bin.doc(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "indices": i, "material": 0}]}],
        "materials": [lambert()], "nodes": [{"mesh": 0}],
    }));
    let s = load_json("flat.gltf", &doc).unwrap();
    assert_eq!(s.positions.len(), 6, "vertices are duplicated per triangle");
    assert!(close(s.normals[0], Vec3::Z));
    assert!(close(s.normals[1], Vec3::Z));
    assert!(close(s.normals[3], Vec3::Y));
    assert!(close(s.normals[5], Vec3::Y));
}

#[test]
fn zero_normals_are_replaced_by_the_face_normal() {
    let mut bin = Bin::default();
    let p = bin.vec3(&QUAD);
    let n = bin.vec3(&[
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ]);
    let doc = bin.doc(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}}]}],
        "nodes": [{"mesh": 0, "scale": [1.0, 1.0, 3.0]}],
    }));
    let s = load_json("zero_n.gltf", &doc).unwrap();
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.normals.len(), 4);
    for n in &s.normals {
        assert!(close(*n, Vec3::Z), "{n}");
    }
}

#[test]
fn non_triangle_mode_is_an_error() {
    let mut doc = quad_doc();
    doc["meshes"][0]["primitives"][0]["mode"] = json!(1);
    expect_err(
        "lines.gltf",
        &doc,
        &["mesh 'floor' primitive 0", "mode", "Lines"],
    );
}

#[test]
fn malformed_json_is_an_error() {
    let r = load_gltf_from_memory(
        "broken.gltf",
        b"{ \"asset\": ",
        &|_| None,
        &LoadOptions::default(),
    );
    let msg = format!("{:#}", r.unwrap_err());
    assert!(
        msg.contains("broken.gltf") && msg.contains("parse"),
        "{msg}"
    );
    let r = load_gltf_from_memory(
        "empty.glb",
        b"glTF\x02\0\0\0",
        &|_| None,
        &LoadOptions::default(),
    );
    let msg = format!("{:#}", r.unwrap_err());
    assert!(msg.contains("empty.glb") && msg.contains("GLB"), "{msg}");
}

#[test]
fn external_buffer_from_disk_and_missing_bin() {
    let (bin, mesh) = quad_bin();
    let rest = json!({"meshes": [mesh], "materials": [lambert()], "nodes": [{"mesh": 0}]});
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("scene.gltf");
    std::fs::write(
        &good,
        bin.doc_with_uri(rest.clone(), Some("my%20data.bin"))
            .to_string(),
    )
    .unwrap();
    std::fs::write(dir.path().join("my data.bin"), &bin.data).unwrap();
    let s = load_gltf(&good, &LoadOptions::default()).unwrap();
    let folder = dir.path().canonicalize().unwrap();
    assert_eq!(s.name, folder.file_name().unwrap().to_string_lossy());
    assert_eq!(s.triangles.len(), 2);

    let bad = dir.path().join("nobin.gltf");
    std::fs::write(
        &bad,
        bin.doc_with_uri(rest, Some("missing.bin")).to_string(),
    )
    .unwrap();
    let msg = format!(
        "{:#}",
        load_gltf(&bad, &LoadOptions::default()).unwrap_err()
    );
    assert!(
        msg.contains("nobin.gltf") && msg.contains("missing.bin"),
        "{msg}"
    );

    let msg = format!(
        "{:#}",
        load_gltf(&dir.path().join("nope.gltf"), &LoadOptions::default()).unwrap_err()
    );
    assert!(
        msg.contains("nope.gltf") && msg.contains("cannot read"),
        "{msg}"
    );
}

#[test]
fn memory_resolver_is_used_and_missing_uri_named() {
    let (bin, mesh) = quad_bin();
    let rest = json!({"meshes": [mesh], "materials": [lambert()], "nodes": [{"mesh": 0}]});
    let doc = bin.doc_with_uri(rest, Some("quad.bin")).to_string();
    let data = bin.data.clone();
    let resolve = move |uri: &str| (uri == "quad.bin").then(|| data.clone());
    let s = load_gltf_from_memory(
        "mem.gltf",
        doc.as_bytes(),
        &resolve,
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(s.triangles.len(), 2);
    let r = load_gltf_from_memory(
        "mem.gltf",
        doc.as_bytes(),
        &|_| None,
        &LoadOptions::default(),
    );
    let msg = format!("{:#}", r.unwrap_err());
    assert!(
        msg.contains("mem.gltf") && msg.contains("quad.bin"),
        "{msg}"
    );
}

#[test]
fn truncated_buffer_is_an_error() {
    let mut doc = quad_doc();
    let len = doc["buffers"][0]["byteLength"].as_u64().unwrap();
    doc["buffers"][0]["byteLength"] = json!(len + 100);
    expect_err("short.gltf", &doc, &["buffer 0", "byteLength", "truncated"]);
}

#[test]
fn out_of_bounds_views_and_accessors_are_errors() {
    let mut doc = quad_doc();
    doc["bufferViews"][1]["byteLength"] = json!(4000);
    expect_err(
        "view.gltf",
        &doc,
        &["bufferView 1", "NORMAL of mesh 'floor' primitive 0"],
    );
    let mut doc = quad_doc();
    doc["accessors"][0]["count"] = json!(5);
    expect_err("acc.gltf", &doc, &["accessor 0", "POSITION", "only 48"]);
    let mut doc = quad_doc();
    doc["accessors"][2]["byteOffset"] = json!(u32::MAX);
    expect_err("offset.gltf", &doc, &["accessor 2", "indices"]);
}

/// A triangle whose vertex 2 is replaced through a sparse accessor.
fn sparse_doc() -> Value {
    let mut bin = Bin::default();
    let p = bin.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let si = bin.idx16(&[2]);
    let sv = bin.vec3(&[[0.0, 5.0, 0.0]]);
    let mut accessors = bin.accessors.clone();
    accessors[p]["sparse"] = json!({"count": 1,
        "indices": {"bufferView": si, "componentType": 5123},
        "values": {"bufferView": sv}});
    let mut doc = bin.doc(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}}]}],
        "nodes": [{"mesh": 0}],
    }));
    doc["accessors"] = json!(accessors);
    doc
}

#[test]
fn sparse_accessor_substitutes_values() {
    let s = load_json("sparse.gltf", &sparse_doc()).unwrap();
    assert!(close(s.positions[2], Vec3::new(0.0, 5.0, 0.0)));
    assert!(close(s.normals[0], Vec3::Z));
    let mut doc = sparse_doc();
    doc["accessors"][0]["sparse"]["count"] = json!(3);
    expect_err("sparse_bad.gltf", &doc, &["accessor 0", "sparse"]);
}

#[test]
fn interleaved_attributes_with_byte_stride() {
    let mut data = Vec::new();
    for (p, n) in QUAD.iter().zip(&QUAD_N) {
        data.extend(p.iter().chain(n).flat_map(|f| f.to_le_bytes()));
    }
    let mut bin = Bin::default();
    let acc = json!({"componentType": 5126, "count": 4, "type": "VEC3",
                     "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]});
    let p = bin.push(&data, acc.clone());
    bin.views[0]["byteStride"] = json!(24);
    let mut normal = acc;
    normal["bufferView"] = json!(0);
    normal["byteOffset"] = json!(12);
    bin.accessors.push(normal);
    let doc = bin.doc(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": 1}}]}],
        "nodes": [{"mesh": 0, "rotation": [1.0, 0.0, 0.0, 0.0]}],
    }));
    let s = load_json("stride.gltf", &doc).unwrap();
    // A half turn about X: (x, y, z) -> (x, -y, -z).
    assert!(close(s.positions[2], Vec3::new(1.0, -1.0, 0.0)));
    assert!(close(s.normals[1], Vec3::NEG_Z));
    assert!(winding_normal(&s, 0).dot(Vec3::NEG_Z) > 0.99);
    let mut doc = doc;
    doc["bufferViews"][0]["byteStride"] = json!(8);
    expect_err("stride8.gltf", &doc, &["byteStride 8", "element size 12"]);
}

#[test]
fn texture_references_are_found() {
    let m = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                   "normalTexture": {"index": 1},
                   "extensions": {"KHR_materials_transmission":
                                      {"transmissionTexture": {"index": 0}}}});
    let mut keys = materials::texture_keys(&m);
    keys.sort();
    assert_eq!(
        keys,
        ["baseColorTexture", "normalTexture", "transmissionTexture"]
    );
}

#[test]
fn out_of_range_index_is_an_error() {
    let mut bin = Bin::default();
    let p = bin.vec3(&QUAD);
    let i = bin.idx16(&[0, 1, 17]);
    let doc = bin.doc(json!({
        "meshes": [{"name": "floor", "primitives": [{"attributes": {"POSITION": p}, "indices": i}]}],
        "nodes": [{"mesh": 0}],
    }));
    expect_err(
        "index.gltf",
        &doc,
        &["accessor 1 (indices of mesh 'floor' primitive 0): index 17 out of range (4 vertices)"],
    );
}

#[test]
fn nan_position_is_an_error() {
    let mut bin = Bin::default();
    let p = bin.vec3(&[[0.0, 0.0, 0.0], [1.0, f32::NAN, 0.0], [0.0, 1.0, 0.0]]);
    let doc = bin.doc(json!({
        "meshes": [{"name": "bad", "primitives": [{"attributes": {"POSITION": p}}]}],
        "nodes": [{"mesh": 0}],
    }));
    expect_err(
        "nan.gltf",
        &doc,
        &[
            "POSITION of mesh 'bad' primitive 0",
            "vertex 1",
            "not finite",
        ],
    );
}

#[test]
fn unsupported_required_extension_is_an_error() {
    let mut doc = quad_doc();
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression", "KHR_texture_transform"]);
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    expect_err(
        "draco.gltf",
        &doc,
        &["KHR_draco_mesh_compression", "not supported"],
    );
    // Merely used (not required) unsupported extensions only warn.
    doc["extensionsRequired"] = json!(["KHR_materials_volume", "KHR_materials_specular"]);
    load_json("used.gltf", &doc).unwrap();
}

#[test]
fn no_triangles_is_an_error() {
    let doc = json!({"asset": {"version": "2.0"}, "nodes": [{"name": "empty"}]});
    expect_err("empty.gltf", &doc, &["no triangles"]);
}

#[test]
fn node_cycle_is_an_error() {
    let mut doc = quad_doc();
    doc["nodes"] =
        json!([{"name": "a", "children": [1]}, {"name": "b", "children": [0], "mesh": 0}]);
    doc["scenes"] = json!([{"nodes": [0]}]);
    expect_err("cycle.gltf", &doc, &["cycle"]);
}

#[test]
fn material_mapping() {
    let (bin, mesh) = quad_bin();
    let mut mesh2 = mesh.clone();
    mesh2["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("material");
    let mat = |pbr: Value, ext: Value| json!({"pbrMetallicRoughness": pbr, "extensions": ext});
    let doc = bin.doc(json!({
        "meshes": [mesh, mesh2],
        "materials": [
            lambert(),
            mat(json!({"metallicFactor": 1.0, "roughnessFactor": 0.0, "baseColorFactor": [0.9, 0.8, 0.7, 1.0]}), json!({})),
            mat(json!({"metallicFactor": 0.7, "roughnessFactor": 0.5}), json!({})),
            mat(json!({"metallicFactor": 0.0, "roughnessFactor": 0.0}), json!({
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_volume": {"thicknessFactor": 0.0},
                "KHR_materials_ior": {"ior": 1.33}})),
            mat(json!({"metallicFactor": 0.0}), json!({"KHR_materials_transmission": {"transmissionFactor": 0.6}})),
            mat(json!({"metallicFactor": 0.2, "roughnessFactor": 0.3}), json!({})),
            json!({"name": "lamp", "emissiveFactor": [1.0, 0.5, 0.25], "doubleSided": true,
                   "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}),
        ],
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"mesh": 1}],
    }));
    let s = load_json("mat.gltf", &doc).unwrap();
    let kinds: Vec<BsdfKind> = s.materials.iter().map(|m| m.kind).collect();
    use BsdfKind::*;
    assert_eq!(
        kinds,
        [
            Lambert,
            SmoothConductor,
            MetallicRoughness,
            SmoothDielectric,
            MetallicRoughness,
            MetallicRoughness,
            RoughConductor,
            RoughConductor
        ]
    );
    // Fractional metallic is kept, not rounded.
    assert_eq!(
        (s.materials[2].metallic, s.materials[5].metallic),
        (0.7, 0.2)
    );
    assert!(close(s.materials[1].base_color, Vec3::new(0.9, 0.8, 0.7)));
    assert_eq!(s.materials[3].ior, 1.33);
    // Fractional transmission is kept too, as the transmitting share of the dielectric.
    assert_eq!(
        (s.materials[4].transmission, s.materials[4].thin_walled),
        (0.6, true)
    );
    assert!(!s.materials[3].thin_walled);
    assert_eq!(s.materials[4].ior, 1.5);
    assert_eq!(s.materials[0].specular, 0.0);
    assert_eq!(s.materials[5].specular, 1.0);
    assert_eq!(s.materials[5].roughness, 0.3);
    // The glTF default material is added once, at the end, only because it is used.
    assert_eq!(s.materials.len(), 8);
    let default = &s.materials[7];
    assert_eq!((default.base_color, default.roughness), (Vec3::ONE, 1.0));
    assert_eq!(s.triangles[0].material, 0);
    assert_eq!(s.triangles[2].material, 7);
    assert_eq!(s.triangles[5].material, 7);
    // Emission = emissiveFactor * emissiveStrength.
    let lamp = &s.materials[6];
    assert_eq!(lamp.name, "lamp");
    assert!(close(lamp.emission, Vec3::new(4.0, 2.0, 1.0)));
    assert!(lamp.double_sided && lamp.is_emissive());
    assert_eq!(s.materials.iter().filter(|m| m.is_emissive()).count(), 1);
}

fn lights_doc() -> Value {
    let (bin, mesh) = quad_bin();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    bin.doc(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 8.0, "range": 10.0},
            {"type": "spot", "intensity": 2.0, "spot": {}},
            {"type": "directional", "color": [0.5, 0.5, 0.5], "intensity": 3.0},
            {"type": "spot", "intensity": 1.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
        ]}},
        "meshes": [mesh], "materials": [lambert()],
        "nodes": [
            {"mesh": 0, "children": [1, 2, 3]},
            {"translation": [1.0, 2.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"translation": [0.0, 5.0, 0.0], "rotation": [-h, 0.0, 0.0, h],
             "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"rotation": [-h, 0.0, 0.0, h], "scale": [3.0, 3.0, 3.0], "children": [4],
             "extensions": {"KHR_lights_punctual": {"light": 2}}},
            {"translation": [0.0, 0.0, 1.0], "extensions": {"KHR_lights_punctual": {"light": 3}}},
        ],
    }))
}

#[test]
fn punctual_lights() {
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let doc = lights_doc();
    let s = load_json("lights.gltf", &doc).unwrap();
    assert_eq!(s.lights.len(), 4);
    match s.lights[0] {
        PunctualLight::Point {
            position,
            intensity,
        } => {
            assert!(close(position, Vec3::new(1.0, 2.0, 3.0)));
            assert!(close(intensity, Vec3::new(8.0, 4.0, 2.0)));
        }
        l => panic!("{l:?}"),
    }
    match s.lights[1] {
        PunctualLight::Spot {
            position,
            direction,
            intensity,
            cos_inner,
            cos_outer,
        } => {
            assert!(close(position, Vec3::new(0.0, 5.0, 0.0)));
            assert!(close(direction, Vec3::NEG_Y), "{direction}");
            assert!(close(intensity, Vec3::splat(2.0)));
            assert!((cos_inner - 1.0).abs() < 1e-6);
            assert!((cos_outer - h).abs() < 1e-6);
        }
        l => panic!("{l:?}"),
    }
    match s.lights[2] {
        PunctualLight::Directional {
            direction,
            irradiance,
        } => {
            assert!(close(direction, Vec3::NEG_Y), "{direction}");
            assert!(close(irradiance, Vec3::splat(1.5)));
        }
        l => panic!("{l:?}"),
    }
    match s.lights[3] {
        PunctualLight::Spot {
            position,
            cos_inner,
            cos_outer,
            ..
        } => {
            // The parent's rotation and scale: local +Z becomes world +Y, times 3.
            assert!(close(position, Vec3::new(0.0, 3.0, 0.0)), "{position}");
            assert!((cos_inner - 0.2f32.cos()).abs() < 1e-6);
            assert!((cos_outer - 0.5f32.cos()).abs() < 1e-6);
        }
        l => panic!("{l:?}"),
    }
}

fn two_camera_doc() -> Value {
    let (bin, mesh) = quad_bin();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    bin.doc(json!({
        "meshes": [mesh], "materials": [lambert()],
        "cameras": [
            {"name": "ortho", "type": "orthographic",
             "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}},
            {"name": "cam_a", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}},
            {"name": "cam_b", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}},
        ],
        "nodes": [
            {"mesh": 0},
            {"name": "node_o", "camera": 0},
            {"name": "node_a", "camera": 1, "translation": [0.0, 0.0, 4.0], "scale": [2.0, 2.0, 2.0]},
            {"name": "node_b", "camera": 2, "translation": [1.0, 2.0, 3.0],
             "rotation": [0.0, h, 0.0, h]},
        ],
    }))
}

#[test]
fn camera_selection() {
    let doc = two_camera_doc();
    let s = load_json("cams.gltf", &doc).unwrap();
    assert_eq!(s.camera.name, "cam_a");
    assert_eq!(s.camera.yfov, 0.5);
    // Scale removed, translation kept.
    let m = s.camera.camera_to_world;
    assert!(
        m.abs_diff_eq(Mat4::from_translation(Vec3::new(0.0, 0.0, 4.0)), 1e-6),
        "{m}"
    );

    let by_name = |n: &str| LoadOptions {
        camera: Some(n.into()),
        background: Some(Vec3::ONE),
        ..Default::default()
    };
    let s = load_json_opts("cams.gltf", &doc, &by_name("cam_b")).unwrap();
    assert_eq!(s.camera.name, "cam_b");
    assert_eq!(s.background, Some(Vec3::ONE));
    let fwd = s.camera.camera_to_world.transform_vector3(Vec3::NEG_Z);
    assert!(close(fwd, Vec3::NEG_X), "{fwd}");
    assert!(close(
        s.camera.camera_to_world.w_axis.truncate(),
        Vec3::new(1.0, 2.0, 3.0)
    ));
    let s = load_json_opts("cams.gltf", &doc, &by_name("node_a")).unwrap();
    assert_eq!(s.camera.name, "cam_a");

    let msg = format!(
        "{:#}",
        load_json_opts("cams.gltf", &doc, &by_name("nope")).unwrap_err()
    );
    for w in ["cams.gltf", "'nope' not found", "cam_a", "node_b"] {
        assert!(msg.contains(w), "lacks {w}: {msg}");
    }
}

#[test]
fn no_camera_frames_the_bounds() {
    let s = load_json("nocam.gltf", &quad_doc()).unwrap();
    // The quad has no light, so it gets the default white sky (scene/sky.rs).
    assert_eq!(s.background, Some(crate::scene::sky::DEFAULT_SKY));
    assert_eq!(s.camera.yfov, 0.69);
    let eye = s.camera.camera_to_world.w_axis.truncate();
    let c = s.bounds.center();
    assert!(close(eye.truncate().extend(0.0), c.truncate().extend(0.0)));
    let radius = 0.5 * s.bounds.extent().length();
    let d = eye.z - c.z;
    assert!(
        d > radius && d * (0.5 * s.camera.yfov).sin() >= radius * 0.999,
        "d {d}"
    );
    let fwd = s.camera.camera_to_world.transform_vector3(Vec3::NEG_Z);
    assert!(close(fwd, Vec3::NEG_Z));
}

fn make_glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_string().into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

#[test]
fn glb_loading() {
    let (bin, mesh) = quad_bin();
    let doc = bin.doc_with_uri(
        json!({"meshes": [mesh], "materials": [lambert()], "nodes": [{"mesh": 0}]}),
        Some(""),
    );
    let glb = make_glb(&doc, &bin.data);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.glb");
    std::fs::write(&path, &glb).unwrap();
    let s = load_gltf(&path, &LoadOptions::default()).unwrap();
    assert_eq!(s.name, "tiny");
    assert_eq!(s.triangles.len(), 2);
    assert!(close(s.positions[2], Vec3::new(1.0, 1.0, 0.0)));

    // Every truncation of the file fails cleanly, naming the file, without a panic.
    for len in (0..glb.len()).step_by(7) {
        let r = load_gltf_from_memory("cut.glb", &glb[..len], &|_| None, &LoadOptions::default());
        let msg = format!("{:#}", r.expect_err("a truncated GLB must not load"));
        assert!(msg.starts_with("cut.glb: "), "{msg}");
        assert!(!msg.contains("internal error"), "{msg}");
    }
}

fn xorshift(seed: &mut u64) -> u64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    *seed
}

#[test]
fn corrupted_documents_never_panic() {
    let check = |bytes: &[u8]| {
        if let Err(e) =
            load_gltf_from_memory("fuzz.gltf", bytes, &|_| None, &LoadOptions::default())
        {
            let msg = format!("{e:#}");
            assert!(
                msg.starts_with("fuzz.gltf: ") && !msg.contains("internal error"),
                "{msg}"
            );
        }
    };
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    // Random bytes of the JSON text replaced by JSON punctuation and digits.
    let text = quad_doc().to_string().into_bytes();
    for it in 0..3000 {
        let mut t = text.clone();
        for _ in 0..(1 + it % 6) {
            let r = xorshift(&mut seed);
            let at = (r as usize) % t.len();
            t[at] = b"0123456789-[]{}\",:e"[(r >> 40) as usize % 19];
        }
        check(&t);
    }
    // Numbers of richer documents replaced by troublesome values.
    fn mutate(v: &mut Value, seed: &mut u64) {
        match v {
            Value::Number(_) if xorshift(seed).is_multiple_of(6) => {
                let evil = [
                    json!(0),
                    json!(1),
                    json!(2),
                    json!(3),
                    json!(5),
                    json!(7),
                    json!(12),
                    json!(255),
                    json!(65535),
                    json!(4294967295u64),
                    json!(1u64 << 40),
                    json!(-1),
                    json!(0.5),
                    json!(1e39),
                    json!(-1e30),
                ];
                *v = evil[(xorshift(seed) >> 33) as usize % evil.len()].clone();
            }
            Value::Array(a) => a.iter_mut().for_each(|x| mutate(x, seed)),
            Value::Object(o) => o.values_mut().for_each(|x| mutate(x, seed)),
            _ => {}
        }
    }
    let docs = [quad_doc(), two_camera_doc(), lights_doc(), sparse_doc()];
    for it in 0..4000 {
        let mut d = docs[it % docs.len()].clone();
        mutate(&mut d, &mut seed);
        check(d.to_string().as_bytes());
    }
}

#[test]
fn data_uri_decoding() {
    assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
    assert_eq!(base64_decode("aGVsbG8").unwrap(), b"hello");
    assert_eq!(
        base64_decode(&b64(&[0, 1, 2, 250, 251])).unwrap(),
        [0, 1, 2, 250, 251]
    );
    assert!(base64_decode("a*b").is_err());
    assert_eq!(decode_data_uri("data:,a%20b").unwrap(), b"a b");
    assert!(decode_data_uri("data:nocomma").is_err());
}

#[test]
fn cornell_spheres_default_scene() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cornell_spheres/scene.gltf");
    let s = load_gltf(&path, &LoadOptions::default()).unwrap();
    assert_eq!(
        s.name, "cornell_spheres",
        "a scene.gltf is named after its folder"
    );
    assert!(
        s.triangles.len() > 150_000,
        "{} triangles",
        s.triangles.len()
    );
    assert_eq!(s.normals.len(), s.positions.len());
    assert_eq!(s.materials.iter().filter(|m| m.is_emissive()).count(), 1);
    assert!(
        s.materials
            .iter()
            .any(|m| m.kind == BsdfKind::SmoothConductor)
    );
    assert!(
        s.materials
            .iter()
            .any(|m| m.kind == BsdfKind::SmoothDielectric && m.ior == 1.5)
    );
    assert!(s.materials.iter().any(|m| m.kind == BsdfKind::Lambert));
    assert!((s.camera.camera_to_world.w_axis.z - 3.9).abs() < 1e-6);
    assert!(s.lights.is_empty());
    assert!(s.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    assert!(
        s.bounds.min.cmpge(Vec3::splat(-1.0001)).all()
            && s.bounds.max.cmple(Vec3::splat(1.0001)).all()
    );
}

#[test]
fn scene_names_come_from_the_folder_when_the_stem_is_generic() {
    let dir = tempfile::tempdir().unwrap();
    let box_dir = dir.path().join("cornell_box");
    std::fs::create_dir(&box_dir).unwrap();
    for f in ["scene.gltf", "teapot.glb"] {
        std::fs::write(box_dir.join(f), "").unwrap();
    }
    assert_eq!(
        scene_name(&box_dir.join("scene.gltf")).as_deref(),
        Some("cornell_box")
    );
    assert_eq!(
        scene_name(&box_dir.join("teapot.glb")).as_deref(),
        Some("teapot")
    );
}
