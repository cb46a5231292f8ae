//! glTF documents built in code for the texture tests: one binary buffer with accessors, PNG
//! images encoded from known texels, and a loader that serves both from memory, so the tests
//! go through the real importer (samplers, texture transforms, tangents, decoding).

use bidir::scene::{LoadOptions, Scene, load_gltf_from_memory};
use serde_json::{Value, json};
use std::collections::HashMap;

#[derive(Default)]
pub struct Gltf {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    files: HashMap<String, Vec<u8>>,
}

impl Gltf {
    fn push(&mut self, bytes: &[u8], mut accessor: Value) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()}));
        self.data.extend_from_slice(bytes);
        accessor["bufferView"] = json!(self.views.len() - 1);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A float accessor of VEC2, VEC3 or VEC4 elements.
    pub fn floats<const N: usize>(&mut self, v: &[[f32; N]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let kind = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][N];
        let mut acc = json!({"componentType": 5126, "count": v.len(), "type": kind});
        if N == 3 {
            acc["min"] = json!([-1e9, -1e9, -1e9]);
            acc["max"] = json!([1e9, 1e9, 1e9]);
        }
        self.push(&bytes, acc)
    }

    pub fn indices(&mut self, i: &[u16]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(
            &bytes,
            json!({"componentType": 5123, "count": i.len(), "type": "SCALAR"}),
        )
    }

    /// Adds a PNG file `name` with these RGBA8 texels (row 0 at the top).
    pub fn png(&mut self, name: &str, width: u32, height: u32, texels: &[[u8; 4]]) {
        let img = image::RgbaImage::from_raw(width, height, texels.concat()).unwrap();
        let mut bytes = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
        self.files.insert(name.to_string(), bytes);
    }

    /// Loads the document completed with `rest` (meshes, materials, textures, ...).
    pub fn load(&self, name: &str, rest: Value, opts: &LoadOptions) -> anyhow::Result<Scene> {
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [{"uri": "buffer.bin", "byteLength": self.data.len()}],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        for (k, v) in rest.as_object().unwrap() {
            doc[k] = v.clone();
        }
        let files = &self.files;
        let data = &self.data;
        let resolve = move |uri: &str| {
            if uri == "buffer.bin" {
                Some(data.clone())
            } else {
                files.get(uri).cloned()
            }
        };
        load_gltf_from_memory(name, doc.to_string().as_bytes(), &resolve, opts)
    }
}

/// A camera node at (0, 0, d) looking down −Z with a 90° square field of view, so the quad
/// [−d, d]² at z = 0 exactly fills the frame.
pub fn camera_node(d: f32) -> (Value, Value) {
    let camera = json!({"type": "perspective", "perspective": {"yfov": std::f32::consts::FRAC_PI_2, "aspectRatio": 1.0, "znear": 0.001}});
    let node = json!({"name": "camera", "camera": 0, "translation": [0.0, 0.0, d]});
    (camera, node)
}

/// The quad [−1, 1]² at z = 0 facing +Z, corners top-left, top-right, bottom-right,
/// bottom-left, with these texture coordinates per corner.
pub struct Quad {
    pub position: usize,
    pub normal: usize,
    pub indices: usize,
}

pub fn quad(g: &mut Gltf, normal: [f32; 3]) -> Quad {
    Quad {
        position: g.floats(&[
            [-1.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, -1.0, 0.0],
        ]),
        normal: g.floats(&[normal; 4]),
        indices: g.indices(&[0, 3, 2, 0, 2, 1]),
    }
}

/// Texture coordinates at the quad's corners for a rectangle of UV space, (u0, v0) at the
/// top-left corner and (u1, v1) at the bottom-right.
pub fn corner_uvs(g: &mut Gltf, u0: f32, v0: f32, u1: f32, v1: f32) -> usize {
    g.floats(&[[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
}
