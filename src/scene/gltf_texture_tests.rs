//! Importer tests for textures and vertex attributes: images from data: URIs, bufferViews and
//! files (PNG and JPEG), samplers, KHR_texture_transform, TEXCOORD_0/1, COLOR_0, TANGENT and
//! generated tangents, and the errors for images that are missing, too large or unsupported.

use super::*;
use crate::scene::textures::Wrap;

fn png(w: u32, h: u32, texels: &[[u8; 4]]) -> Vec<u8> {
    let img = image::RgbaImage::from_raw(w, h, texels.concat()).unwrap();
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

fn jpeg(w: u32, h: u32, rgb: [u8; 3]) -> Vec<u8> {
    let img = image::RgbImage::from_pixel(w, h, image::Rgb(rgb));
    let mut out = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut out),
        image::ImageFormat::Jpeg,
    )
    .unwrap();
    out
}

/// The quad with TEXCOORD_0 (and COLOR_0, TEXCOORD_1 and TANGENT where asked), a material
/// whose slots are `material`, and the given images, samplers and textures.
fn textured_doc(bin: &mut Bin, material: Value, rest: Value, extra: &[(&str, usize)]) -> Value {
    let p = bin.vec3(&QUAD);
    let n = bin.vec3(&QUAD_N);
    let i = bin.idx16(&QUAD_I);
    let uv: Vec<u8> = [[0.0f32, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .iter()
        .flatten()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let t0 = bin.push(
        &uv,
        json!({"componentType": 5126, "count": 4, "type": "VEC2"}),
    );
    let mut attributes = json!({"POSITION": p, "NORMAL": n, "TEXCOORD_0": t0});
    for (k, a) in extra {
        attributes[*k] = json!(a);
    }
    let mut doc = json!({
        "meshes": [{"primitives": [{"attributes": attributes, "indices": i, "material": 0}]}],
        "materials": [material],
        "nodes": [{"mesh": 0}],
    });
    for (k, v) in rest.as_object().unwrap() {
        doc[k] = v.clone();
    }
    doc
}

#[test]
fn images_load_from_data_uris_buffer_views_and_files() {
    let mut bin = Bin::default();
    let a = png(2, 1, &[[255, 0, 0, 255], [0, 0, 255, 128]]);
    let b = png(1, 1, &[[10, 20, 30, 255]]);
    let b_view = {
        bin.push(
            &b,
            json!({"componentType": 5121, "count": 1, "type": "SCALAR"}),
        );
        bin.views.len() - 1
    };
    let material = json!({"pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0], "scale": [2.0, 2.0]}}},
            "metallicRoughnessTexture": {"index": 1}},
        "emissiveTexture": {"index": 2, "texCoord": 0},
        "emissiveFactor": [1.0, 1.0, 1.0],
        "normalTexture": {"index": 1, "scale": 0.5},
        "occlusionTexture": {"index": 1}});
    let rest = json!({
        "images": [
            {"uri": format!("data:image/png;base64,{}", b64(&a))},
            {"bufferView": b_view, "mimeType": "image/png"},
            {"uri": "glow.jpg"},
        ],
        "samplers": [{"magFilter": 9728, "wrapS": 33071, "wrapT": 33648}],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}, {"source": 2}],
    });
    let doc = textured_doc(&mut bin, material, rest, &[]);
    let doc = bin.doc_with_uri(doc, Some("quad.bin"));
    let data = bin.data.clone();
    let glow = jpeg(8, 8, [200, 100, 50]);
    let resolve = move |uri: &str| match uri {
        "quad.bin" => Some(data.clone()),
        "glow.jpg" => Some(glow.clone()),
        _ => None,
    };
    let s = load_gltf_from_memory(
        "tex.gltf",
        doc.to_string().as_bytes(),
        &resolve,
        &LoadOptions::default(),
    )
    .unwrap();
    // Each glTF texture is loaded once, however many slots use it.
    assert_eq!(s.textures.len(), 3);
    let t = &s.materials[0].textures;
    let base = &s.textures[t.base_color.unwrap().texture as usize];
    assert_eq!((base.width, base.height), (2, 1));
    assert_eq!(base.texels, [[255, 0, 0, 255], [0, 0, 255, 128]]);
    assert_eq!(base.wrap, [Wrap::ClampToEdge, Wrap::MirroredRepeat]);
    assert!(!base.linear);
    assert_eq!(
        t.base_color.unwrap().transform,
        [2.0, -0.0, 0.5, 0.0, 2.0, 0.0]
    );
    let mr = &s.textures[t.metallic_roughness.unwrap().texture as usize];
    assert_eq!(mr.texels, [[10, 20, 30, 255]]);
    assert_eq!(mr.wrap, [Wrap::Repeat; 2]);
    assert!(mr.linear, "glTF's default filter is linear");
    assert_eq!(t.normal.unwrap().1, 0.5);
    assert_eq!(
        t.normal.unwrap().0.texture,
        t.metallic_roughness.unwrap().texture
    );
    let glow = &s.textures[t.emissive.unwrap().texture as usize];
    assert_eq!((glow.width, glow.height), (8, 8));
    let c = glow.texels[27];
    assert!(
        (c[0] as i32 - 200).abs() < 8 && (c[2] as i32 - 50).abs() < 8,
        "{c:?}"
    );
    // UVs are per vertex; tangents were generated for the normal map.
    assert_eq!(s.attributes.len(), s.positions.len());
    assert_eq!(s.attributes[2].uv[0], Vec2::new(1.0, 1.0));
    assert_eq!(s.tangents.len(), s.triangles.len());
    for t in s.tangents.iter().flatten() {
        // u grows along +X and v along +Y, so "up the image" (−v) is −Y: T = +X, and the
        // bitangent cross(N, T)·w = +Y·w must be −Y, so w = −1.
        assert!(
            (t.truncate() - Vec3::X).length() < 1e-5 && t.w == -1.0,
            "{t}"
        );
    }
}

#[test]
fn a_missing_image_file_is_an_error_that_names_it() {
    let mut bin = Bin::default();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
    let rest = json!({"images": [{"uri": "nowhere/albedo.png"}], "textures": [{"source": 0}]});
    let doc = textured_doc(&mut bin, material, rest, &[]);
    let doc = bin.doc(doc);
    expect_err("missing.gltf", &doc, &["nowhere/albedo.png"]);
}

#[test]
fn oversized_and_unsupported_images_are_refused_before_decoding() {
    // A PNG signature and an IHDR declaring 60000 × 60000 texels, and nothing else.
    let mut huge = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    let ihdr: Vec<u8> = [60000u32.to_be_bytes(), 60000u32.to_be_bytes()].concat();
    let mut chunk = b"IHDR".to_vec();
    chunk.extend(&ihdr);
    chunk.extend([8, 6, 0, 0, 0]);
    huge.extend(13u32.to_be_bytes());
    huge.extend(&chunk);
    huge.extend(crc32(&chunk).to_be_bytes());
    // An empty IDAT, so the decoder reaches the end of the header.
    huge.extend(0u32.to_be_bytes());
    huge.extend(b"IDAT");
    huge.extend(crc32(b"IDAT").to_be_bytes());
    let gif = b"GIF89a\x01\x00\x01\x00\x00\x00\x00;".to_vec();
    for (name, bytes, words) in [
        ("huge.gltf", huge, vec!["60000 × 60000", "16384"]),
        ("gif.gltf", gif, vec!["Gif", "not supported"]),
    ] {
        let mut bin = Bin::default();
        let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
        let rest = json!({"images": [{"uri": format!("data:image/png;base64,{}", b64(&bytes))}],
                          "textures": [{"source": 0}]});
        let doc = textured_doc(&mut bin, material, rest, &[]);
        let doc = bin.doc(doc);
        let msg = expect_err(name, &doc, &words);
        assert!(msg.contains("image 0"), "{msg}");
    }
}

/// CRC-32 of a PNG chunk's type and data (the PNG specification's polynomial).
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn texcoord_sets_beyond_one_are_an_error() {
    let mut bin = Bin::default();
    let material =
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 2}}});
    let rest = json!({"images": [{"uri": format!("data:image/png;base64,{}", b64(&png(1, 1, &[[1, 2, 3, 4]])))}],
                      "textures": [{"source": 0}]});
    let doc = textured_doc(&mut bin, material, rest, &[]);
    let doc = bin.doc(doc);
    expect_err(
        "uv2.gltf",
        &doc,
        &["texCoord 2", "TEXCOORD_0 and TEXCOORD_1"],
    );
}

#[test]
fn vertex_colours_second_uvs_and_tangents_are_read() {
    let mut bin = Bin::default();
    let floats = |bin: &mut Bin, v: &[f32], kind: &str, count: usize| {
        let bytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
        bin.push(
            &bytes,
            json!({"componentType": 5126, "count": count, "type": kind}),
        )
    };
    let colour = floats(
        &mut bin,
        &[
            1.0, 0.5, 0.25, 1.0, 0.0, 1.0, 0.0, 0.5, 0.2, 0.2, 0.2, 1.0, 0.9, 0.9, 0.9, 1.0,
        ],
        "VEC4",
        4,
    );
    let uv1 = floats(
        &mut bin,
        &[0.5, 0.5, 0.6, 0.5, 0.6, 0.6, 0.5, 0.6],
        "VEC2",
        4,
    );
    let tangent = floats(&mut bin, &[0.0, 1.0, 0.0, -1.0].repeat(4), "VEC4", 4);
    let material = json!({"normalTexture": {"index": 0}});
    let rest = json!({"images": [{"uri": format!("data:image/png;base64,{}", b64(&png(1, 1, &[[128, 128, 255, 255]])))}],
                      "textures": [{"source": 0}],
                      "nodes": [{"mesh": 0, "scale": [-1.0, 1.0, 1.0]}]});
    let doc = textured_doc(
        &mut bin,
        material,
        rest,
        &[
            ("COLOR_0", colour),
            ("TEXCOORD_1", uv1),
            ("TANGENT", tangent),
        ],
    );
    let s = load_json("attributes.gltf", &bin.doc(doc)).unwrap();
    assert_eq!(s.attributes[0].color, glam::Vec4::new(1.0, 0.5, 0.25, 1.0));
    assert_eq!(s.attributes[1].color.w, 0.5);
    assert_eq!(s.attributes[2].uv[1], Vec2::new(0.6, 0.6));
    // TANGENT +Y with w = −1, under a mirroring node: still +Y in world space, and the sign
    // flips with the handedness.
    for t in s.tangents.iter().flatten() {
        assert!(
            (t.truncate() - Vec3::Y).length() < 1e-5 && t.w == 1.0,
            "{t}"
        );
    }
}

#[test]
fn specular_colour_factor_and_textures_are_read() {
    let mut bin = Bin::default();
    let material = json!({"pbrMetallicRoughness": {"metallicFactor": 0.0},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5,
            "specularColorFactor": [1.0, 0.5, 0.25],
            "specularTexture": {"index": 0}, "specularColorTexture": {"index": 0}}}});
    let rest = json!({"images": [{"uri": format!("data:image/png;base64,{}", b64(&png(1, 1, &[[255, 128, 0, 200]])))}],
                      "textures": [{"source": 0}], "extensionsUsed": ["KHR_materials_specular"]});
    let doc = textured_doc(&mut bin, material, rest, &[]);
    let s = load_json("specular.gltf", &bin.doc(doc)).unwrap();
    let m = &s.materials[0];
    assert_eq!(m.kind, BsdfKind::Plastic);
    assert_eq!(
        (m.specular, m.specular_color),
        (0.5, Vec3::new(1.0, 0.5, 0.25))
    );
    assert!(m.textures.specular.is_some() && m.textures.specular_color.is_some());
    // F0 = min(0.04 · colour, 1) · 0.5, F90 = 0.5, packed as 16-bit unorms.
    let g = crate::gpu::scene_buffers::gpu_material(m);
    let unorm = |w: u32| [(w & 0xffff) as f32 / 65535.0, (w >> 16) as f32 / 65535.0];
    let coat = [unorm(g.coat[0]), unorm(g.coat[1])].concat();
    for (a, b) in coat.iter().zip([0.02, 0.01, 0.005, 0.5]) {
        assert!((a - b).abs() < 1e-5, "{coat:?}");
    }
}

#[test]
fn transmission_factor_texture_and_volume_choose_the_kind() {
    let png_uri = || {
        format!(
            "data:image/png;base64,{}",
            b64(&png(1, 1, &[[128, 0, 0, 255]]))
        )
    };
    let load = |ext: Value, pbr: Value| {
        let mut bin = Bin::default();
        let mut material = json!({"pbrMetallicRoughness": pbr.clone(), "extensions": ext});
        material["pbrMetallicRoughness"]["metallicFactor"] =
            pbr.get("metallicFactor").cloned().unwrap_or(json!(0.0));
        let rest = json!({"images": [{"uri": png_uri()}], "textures": [{"source": 0}],
            "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_volume"]});
        let doc = textured_doc(&mut bin, material, rest, &[]);
        load_json("transmission.gltf", &bin.doc(doc))
            .unwrap()
            .materials[0]
            .clone()
    };
    let volume = json!({"thicknessFactor": 0.1});
    // Rough and full: the microfacet dielectric, refracting with a volume.
    let m = load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_volume": volume}),
        json!({"roughnessFactor": 0.4}),
    );
    assert_eq!((m.kind, m.thin_walled), (BsdfKind::RoughDielectric, false));
    let m = load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}}),
        json!({"roughnessFactor": 0.4}),
    );
    assert_eq!((m.kind, m.thin_walled), (BsdfKind::RoughDielectric, true));
    // Smooth and full: the delta kinds, as before.
    let m = load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}}),
        json!({"roughnessFactor": 0.0}),
    );
    assert_eq!(m.kind, BsdfKind::ThinDielectric);
    // Textured: the mixed kind, whose transmitting share varies per texel.
    let m = load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 1.0, "transmissionTexture": {"index": 0}}}),
        json!({"roughnessFactor": 0.0}),
    );
    assert_eq!(m.kind, BsdfKind::MetallicRoughness);
    assert!(m.textures.transmission.is_some() && m.transmission == 1.0);
    // A full metal does not transmit.
    let m = load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}}),
        json!({"metallicFactor": 1.0, "roughnessFactor": 0.5}),
    );
    assert_eq!(m.kind, BsdfKind::RoughConductor);
    let g = crate::gpu::scene_buffers::gpu_material(&load(
        json!({"KHR_materials_transmission": {"transmissionFactor": 0.25}}),
        json!({"metallicFactor": 0.5}),
    ));
    assert_eq!((g.flags & 0xff, g.flags >> 11 & 1), (6, 1));
    assert_eq!(g.transmission, 0.25);
}
