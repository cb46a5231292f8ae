//! Small valid glTF and GLB files to mutate: each exercises a different part of the loader.

use serde_json::{Value, json};

/// Binary data with its buffer views and accessors, for one buffer.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn push(&mut self, bytes: &[u8], mut accessor: Value) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.data.len(),
                               "byteLength": bytes.len()}));
        self.data.extend_from_slice(bytes);
        accessor["bufferView"] = json!(self.views.len() - 1);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        self.push(
            &bytes,
            json!({"componentType": 5126, "count": v.len(), "type": "VEC3",
                   "min": [-10, -10, -10], "max": [10, 10, 10]}),
        )
    }

    fn indices(&mut self, i: &[u16]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(
            &bytes,
            json!({"componentType": 5123, "count": i.len(), "type": "SCALAR"}),
        )
    }

    /// The document around this buffer: a data: URI, or none (for GLB).
    fn doc(&self, rest: Value, embed: bool) -> Value {
        let mut buffer = json!({"byteLength": self.data.len()});
        if embed {
            buffer["uri"] = json!(format!(
                "data:application/octet-stream;base64,{}",
                base64(&self.data)
            ));
        }
        let mut doc = json!({"asset": {"version": "2.0"}, "buffers": [buffer],
                             "bufferViews": self.views, "accessors": self.accessors});
        for (k, v) in rest.as_object().unwrap() {
            doc[k] = v.clone();
        }
        doc
    }
}

pub fn base64(data: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            s.push(if k <= c.len() {
                A[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_string().into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    for w in [2, total as u32, j.len() as u32] {
        out.extend_from_slice(&w.to_le_bytes());
    }
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

const QUAD: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];

fn materials() -> Value {
    json!([
        {"name": "white", "pbrMetallicRoughness": {"metallicFactor": 0.0},
         "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}},
        {"name": "light", "emissiveFactor": [1, 1, 1], "doubleSided": true,
         "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}},
        {"name": "glass", "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
         "KHR_materials_volume": {}, "KHR_materials_ior": {"ior": 1.33}}},
        {"name": "mirror", "pbrMetallicRoughness": {"metallicFactor": 1, "roughnessFactor": 0,
         "baseColorTexture": {"index": 0}}},
        {"name": "textured", "alphaMode": "MASK", "alphaCutoff": 0.3,
         "pbrMetallicRoughness": {"metallicFactor": 0.4, "roughnessFactor": 0.6,
            "baseColorTexture": {"index": 0, "texCoord": 0, "extensions": {"KHR_texture_transform":
                {"offset": [0.1, 0.2], "rotation": 0.3, "scale": [2, 2]}}},
            "metallicRoughnessTexture": {"index": 0}},
         "normalTexture": {"index": 0, "scale": 0.7},
         "emissiveTexture": {"index": 0}, "emissiveFactor": [0.5, 0.5, 0.5]},
        {"name": "rough transmission", "pbrMetallicRoughness": {"metallicFactor": 0.1, "roughnessFactor": 0.4},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.7, "transmissionTexture": {"index": 0}},
            "KHR_materials_specular": {"specularFactor": 0.8, "specularColorFactor": [1, 0.5, 0.2],
                "specularTexture": {"index": 0}, "specularColorTexture": {"index": 0}}}}
    ])
}

/// A 2 × 2 RGBA PNG (red, green, blue, half-transparent white) as a data: URI.
fn png_data_uri() -> String {
    let texels: [[u8; 4]; 4] = [
        [255, 0, 0, 255],
        [0, 255, 0, 255],
        [0, 0, 255, 255],
        [255, 255, 255, 128],
    ];
    let img = image::RgbaImage::from_raw(2, 2, texels.concat()).unwrap();
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    format!("data:image/png;base64,{}", base64(&png))
}

/// Named seeds: (file name, bytes). GLB seeds carry their buffer in the BIN chunk; the others
/// in data: URIs.
pub fn seeds() -> Vec<(String, Vec<u8>)> {
    let mut bin = Bin::default();
    let p = bin.vec3(&QUAD);
    let n = bin.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let i = bin.indices(&[0, 1, 2, 0, 2, 3]);
    let tri = bin.vec3(&QUAD[..3]);
    // Sparse: positions 1 and 3 replaced.
    let sparse_i = bin.data.len();
    bin.data.extend_from_slice(&[1, 0, 3, 0]);
    let sparse_v = bin.data.len();
    bin.data.extend(
        [[5.0f32, 0.0, 0.0], [0.0, 5.0, 0.0]]
            .iter()
            .flatten()
            .flat_map(|f| f.to_le_bytes()),
    );
    let views = bin.views.len();
    bin.views
        .push(json!({"buffer": 0, "byteOffset": sparse_i, "byteLength": 4}));
    bin.views
        .push(json!({"buffer": 0, "byteOffset": sparse_v, "byteLength": 24}));
    let mut sparse = bin.accessors[p].clone();
    sparse["sparse"] = json!({"count": 2,
        "indices": {"bufferView": views, "componentType": 5123},
        "values": {"bufferView": views + 1}});
    bin.accessors.push(sparse);
    let sparse = bin.accessors.len() - 1;

    let prim = |pos: usize, mat: usize| json!({"attributes": {"POSITION": pos, "NORMAL": n}, "indices": i, "material": mat});
    let meshes = json!([
        {"name": "floor", "primitives": [prim(p, 0)]},
        {"name": "lamp", "primitives": [prim(p, 1)]},
        {"name": "flat", "primitives": [{"attributes": {"POSITION": tri}, "material": 2}]},
        {"name": "sparse", "primitives": [prim(sparse, 3)]}
    ]);
    let nodes = json!([
        {"name": "root", "children": [1, 2, 5], "scale": [2, 2, 2]},
        {"name": "floor", "mesh": 0, "rotation": [0.6, 0, 0, 0.8]},
        {"name": "lamp", "mesh": 1, "translation": [0, 3, 0],
         "children": [3]},
        {"name": "mirrored", "mesh": 2, "scale": [-1, 1, 1]},
        {"name": "cam", "camera": 0, "translation": [0, 1, 5]},
        {"name": "sparse", "mesh": 3, "children": [6]},
        {"name": "spot", "extensions": {"KHR_lights_punctual": {"light": 0}},
         "translation": [0, 2, 0]}
    ]);
    let lights = json!({"lights": [
        {"type": "spot", "intensity": 10, "color": [1, 0.5, 0.2],
         "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}},
        {"type": "point", "intensity": 3, "range": 10},
        {"type": "directional", "intensity": 1}]});
    let rich = json!({
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength",
            "KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_ior",
            "KHR_materials_specular"],
        "extensions": {"KHR_lights_punctual": lights},
        "meshes": meshes, "materials": materials(), "nodes": nodes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}},
                    {"type": "orthographic", "orthographic":
                        {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}],
        "images": [{"uri": png_data_uri()}],
        "textures": [{"source": 0}],
        "scenes": [{"nodes": [0, 4]}], "scene": 0,
    });
    let uv = bin.data.len();
    bin.data.extend(
        [0.0f32, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0]
            .iter()
            .flat_map(|f| f.to_le_bytes()),
    );
    bin.views
        .push(json!({"buffer": 0, "byteOffset": uv, "byteLength": 32}));
    bin.accessors.push(json!({"bufferView": bin.views.len() - 1, "componentType": 5126, "count": 4, "type": "VEC2"}));
    let uv = bin.accessors.len() - 1;
    let mut textured = prim(p, 4);
    textured["attributes"]["TEXCOORD_0"] = json!(uv);
    let quad = json!({"meshes": [{"primitives": [prim(p, 0), textured]}], "materials": materials(),
                      "extensionsUsed": ["KHR_texture_transform"],
                      "nodes": [{"mesh": 0}], "textures": [{"source": 0}],
                      "images": [{"uri": png_data_uri()}]});
    // Two attributes interleaved in one view with a byte stride.
    let mut inter = Bin::default();
    let data: Vec<u8> = QUAD
        .iter()
        .flat_map(|q| {
            q.iter()
                .chain(&[0.0, 0.0, 1.0])
                .flat_map(|f| f.to_le_bytes())
                .collect::<Vec<_>>()
        })
        .collect();
    inter.data = data;
    inter
        .views
        .push(json!({"buffer": 0, "byteLength": 96, "byteStride": 24}));
    inter
        .accessors
        .push(json!({"bufferView": 0, "componentType": 5126, "count": 4,
                                "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}));
    inter.accessors.push(
        json!({"bufferView": 0, "byteOffset": 12, "componentType": 5126,
                                "count": 4, "type": "VEC3"}),
    );
    let interleaved = json!({"meshes": [{"primitives": [{"attributes":
        {"POSITION": 0, "NORMAL": 1}, "mode": 4}]}], "nodes": [{"mesh": 0}]});

    vec![
        (
            "rich.gltf".into(),
            bin.doc(rich.clone(), true).to_string().into_bytes(),
        ),
        ("rich.glb".into(), glb(&bin.doc(rich, false), &bin.data)),
        (
            "quad.gltf".into(),
            bin.doc(quad.clone(), true).to_string().into_bytes(),
        ),
        ("quad.glb".into(), glb(&bin.doc(quad, false), &bin.data)),
        (
            "interleaved.gltf".into(),
            inter.doc(interleaved, true).to_string().into_bytes(),
        ),
    ]
}
