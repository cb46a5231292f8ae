//! Tests of the rules for untrusted scenes: URIs that leave the scene's folder, declared
//! buffer lengths and the memory cap. A child of `gltf_import_tests`, whose builders it uses.

use super::*;
use std::path::PathBuf;

/// A folder `root/scene` holding scene.gltf whose buffer URI is `uri`, with the quad's data
/// written to `root/scene/quad.bin` and to `root/outside.bin`.
fn scene_with_buffer_uri(root: &Path, uri: &str) -> PathBuf {
    let (bin, mesh) = quad_bin();
    let rest = json!({"meshes": [mesh], "materials": [lambert()], "nodes": [{"mesh": 0}]});
    let dir = root.join("scene");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("quad.bin"), &bin.data).unwrap();
    std::fs::write(root.join("outside.bin"), &bin.data).unwrap();
    let file = dir.join("scene.gltf");
    std::fs::write(&file, bin.doc_with_uri(rest, Some(uri)).to_string()).unwrap();
    file
}

fn allow() -> LoadOptions {
    LoadOptions {
        allow_outside_paths: true,
        ..Default::default()
    }
}

fn refused(file: &Path, uri: &str, why: &str) {
    let msg = format!(
        "{:#}",
        load_gltf(file, &LoadOptions::default()).expect_err("the URI must be refused")
    );
    for w in [
        &file.display().to_string(),
        "buffer 0",
        &format!("uri '{uri}'"),
        why,
        "outside the scene's folder",
        "--allow-outside-paths",
    ] {
        assert!(msg.contains(w), "'{w}' missing: {msg}");
    }
    let s = load_gltf(file, &allow()).expect("allowed with allow_outside_paths");
    assert_eq!(s.triangles.len(), 2);
}

#[test]
fn buffer_uris_that_climb_above_the_folder_are_refused() {
    let root = tempfile::tempdir().unwrap();
    let file = scene_with_buffer_uri(root.path(), "../outside.bin");
    refused(&file, "../outside.bin", "climbs above the folder");
    // Percent-encoding does not hide the climb.
    let file = scene_with_buffer_uri(root.path(), "sub/%2E%2E/%2E%2E/outside.bin");
    std::fs::create_dir_all(root.path().join("scene/sub")).unwrap();
    refused(&file, "sub/../../outside.bin", "climbs above the folder");
}

#[test]
fn absolute_buffer_uris_are_refused() {
    let root = tempfile::tempdir().unwrap();
    let outside = root.path().join("outside.bin");
    let uri = outside.display().to_string();
    let file = scene_with_buffer_uri(root.path(), &uri);
    refused(&file, &uri, "is an absolute path");
}

#[cfg(unix)]
#[test]
fn symlinks_that_resolve_outside_the_folder_are_refused() {
    let root = tempfile::tempdir().unwrap();
    let file = scene_with_buffer_uri(root.path(), "link.bin");
    let dir = root.path().join("scene");
    std::os::unix::fs::symlink(root.path().join("outside.bin"), dir.join("link.bin")).unwrap();
    refused(&file, "link.bin", "resolves to");
    // A linked folder, then `..` from inside it: the OS climbs from the link's target.
    let file = scene_with_buffer_uri(root.path(), "elsewhere/../outside.bin");
    std::fs::create_dir(root.path().join("deep")).unwrap();
    std::fs::write(
        root.path().join("outside.bin"),
        std::fs::read(dir.join("quad.bin")).unwrap(),
    )
    .unwrap();
    std::os::unix::fs::symlink(root.path().join("deep"), dir.join("elsewhere")).unwrap();
    refused(&file, "elsewhere/../outside.bin", "resolves to");
}

#[cfg(unix)]
#[test]
fn paths_and_links_that_stay_inside_the_folder_load() {
    let root = tempfile::tempdir().unwrap();
    for uri in ["quad.bin", "./quad.bin", "sub/../quad.bin", "inner.bin"] {
        let file = scene_with_buffer_uri(root.path(), uri);
        let dir = root.path().join("scene");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        if !dir.join("inner.bin").exists() {
            std::os::unix::fs::symlink(dir.join("quad.bin"), dir.join("inner.bin")).unwrap();
        }
        let s =
            load_gltf(&file, &LoadOptions::default()).unwrap_or_else(|e| panic!("{uri}: {e:#}"));
        assert_eq!(s.triangles.len(), 2);
    }
    // A scene given by a bare file name resolves against the current folder.
    let folder = SceneFolder::of(Path::new("scene.gltf"), false);
    assert_eq!(folder.locate("a.bin").unwrap(), Path::new("./a.bin"));
}

#[test]
fn image_uris_follow_the_same_rule() {
    let mut doc = quad_doc();
    let with_image = |doc: &mut Value, uri: &str| {
        doc["images"] = json!([{"name": "albedo", "uri": uri}]);
    };
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("scene");
    std::fs::create_dir(&dir).unwrap();
    let file = dir.join("tex.gltf");
    for ok in [
        "albedo.png",
        "textures/missing.png",
        "data:image/png;base64,AAAA",
    ] {
        with_image(&mut doc, ok);
        std::fs::write(&file, doc.to_string()).unwrap();
        load_gltf(&file, &LoadOptions::default()).unwrap_or_else(|e| panic!("{ok}: {e:#}"));
    }
    for bad in ["../albedo.png", "/etc/passwd"] {
        with_image(&mut doc, bad);
        std::fs::write(&file, doc.to_string()).unwrap();
        let msg = format!(
            "{:#}",
            load_gltf(&file, &LoadOptions::default()).unwrap_err()
        );
        assert!(
            msg.contains("tex.gltf")
                && msg.contains("image 'albedo'")
                && msg.contains(&format!("uri '{bad}'")),
            "{msg}"
        );
        load_gltf(&file, &allow()).unwrap();
    }
}

#[test]
fn network_uris_and_non_files_are_errors() {
    let root = tempfile::tempdir().unwrap();
    let file = scene_with_buffer_uri(root.path(), "http://example.com/quad.bin");
    let msg = format!("{:#}", load_gltf(&file, &allow()).unwrap_err());
    assert!(msg.contains("only relative paths and data: URIs"), "{msg}");
    // A folder (or a device, or a FIFO) is no buffer, and is not read.
    let file = scene_with_buffer_uri(root.path(), "sub");
    std::fs::create_dir_all(root.path().join("scene/sub")).unwrap();
    let msg = format!(
        "{:#}",
        load_gltf(&file, &LoadOptions::default()).unwrap_err()
    );
    assert!(
        msg.contains("buffer 0") && msg.contains("not a regular file"),
        "{msg}"
    );
}

#[test]
fn a_short_file_on_disk_is_named_with_both_lengths() {
    let root = tempfile::tempdir().unwrap();
    let file = scene_with_buffer_uri(root.path(), "quad.bin");
    let bin = root.path().join("scene/quad.bin");
    let data = std::fs::read(&bin).unwrap();
    std::fs::write(&bin, &data[..data.len() - 10]).unwrap();
    let msg = format!(
        "{:#}",
        load_gltf(&file, &LoadOptions::default()).unwrap_err()
    );
    let (declared, real) = (data.len().to_string(), (data.len() - 10).to_string());
    for w in ["scene.gltf", "buffer 0", "byteLength", &declared, &real] {
        assert!(msg.contains(w), "'{w}' missing: {msg}");
    }
}

#[test]
fn huge_declared_buffers_are_refused_before_reading() {
    let read = std::cell::Cell::new(0);
    let (bin, mesh) = quad_bin();
    let rest = json!({"meshes": [mesh], "materials": [lambert()], "nodes": [{"mesh": 0}]});
    let mut doc = bin.doc_with_uri(rest, Some("big.bin"));
    doc["buffers"][0]["name"] = json!("big");
    doc["buffers"][0]["byteLength"] = json!(5u64 << 30);
    let resolve = |_: &str| {
        read.set(read.get() + 1);
        Some(Vec::new())
    };
    let r = load_gltf_from_memory("big.gltf", doc.to_string().as_bytes(), &resolve, &allow());
    let msg = format!("{:#}", r.unwrap_err());
    for w in ["big.gltf", "buffer 0 ('big')", "5.0 GiB", "cap"] {
        assert!(msg.contains(w), "'{w}' missing: {msg}");
    }
    assert_eq!(read.get(), 0, "nothing may be read before the check");
    // Many buffers that only add up to too much.
    let buffers: Vec<Value> = (0..5)
        .map(|_| json!({"byteLength": 1u64 << 30, "uri": "big.bin"}))
        .collect();
    doc["buffers"] = json!(buffers);
    let r = load_gltf_from_memory("many.gltf", doc.to_string().as_bytes(), &resolve, &allow());
    let msg = format!("{:#}", r.unwrap_err());
    assert!(
        msg.contains("many.gltf") && msg.contains("buffer 4"),
        "{msg}"
    );
    assert_eq!(read.get(), 0);
}

#[test]
fn a_scene_over_the_memory_cap_is_refused_from_its_counts() {
    // 3·2^30 indices: 16 GiB of triangles. Refused from the count, before the accessor is
    // read (whose bytes are not there either).
    let mut doc = quad_doc();
    doc["accessors"][2]["count"] = json!(3u64 << 30);
    let msg = expect_err(
        "huge.gltf",
        &doc,
        &["triangles", "cap", "largest: mesh 'floor' × 1"],
    );
    assert!(msg.contains("16.0 GiB") && msg.contains("1.0 GiB"), "{msg}");
}

#[test]
fn many_instances_of_a_mesh_are_counted_before_any_is_built() {
    // 3000 instances of 2^24 zero-filled indices each: 48 GiB of triangles from a tiny file.
    // Refused from the counts at once (building them would take minutes first).
    let mut doc = quad_doc();
    let n = doc["accessors"].as_array().unwrap().len();
    doc["accessors"][n - 1]["count"] = json!(3 << 22);
    doc["accessors"][n - 1]["sparse"] = json!({"count": 0,
        "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 2}});
    doc["accessors"][n - 1]
        .as_object_mut()
        .unwrap()
        .remove("bufferView");
    doc["scenes"] = json!([{"nodes": vec![0; 3000]}]);
    let t = std::time::Instant::now();
    let msg = expect_err(
        "copies.gltf",
        &doc,
        &["triangles", "largest: mesh 'floor' × 3000"],
    );
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}: {msg}", t.elapsed());
}

#[test]
fn bounds_too_large_for_f32_are_an_error_not_a_nan_camera() {
    // Found by cargo-fuzz: finite positions 3e38 apart gave an automatic camera at NaN.
    let (mut bin, _) = quad_bin();
    let p = bin.vec3(&[[-3e38, 0.0, 0.0], [3e38, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": p}}]}],
                      "nodes": [{"mesh": 0}]});
    expect_err("wide.gltf", &bin.doc(rest), &["too large for f32"]);
    // Within f32, but too far to put a camera at.
    let p = bin.vec3(&[[-1e38, -1e38, 0.0], [1e38, 1e38, 0.0], [0.0, 1.0, 0.0]]);
    let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": p}}]}],
                      "nodes": [{"mesh": 0}]});
    expect_err("far.gltf", &bin.doc(rest), &["too large to frame"]);
}

#[test]
fn tiny_and_huge_normals_come_out_unit_length() {
    // Found by the proptest fuzzer: a normal near 1e-20 came out 5% too long (subnormal
    // squares in try_normalize), and one near 1e20 was dropped for the face normal.
    let mut bin = Bin::default();
    let p = bin.vec3(&QUAD[..3]);
    let n = bin.vec3(&[[1e-20, 0.0, 3e-20], [2e20, 1e20, 0.0], [0.0, 0.0, -1.0]]);
    let rest = json!({"meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}}]}],
                      "nodes": [{"mesh": 0}]});
    let s = load_json("tiny.gltf", &bin.doc(rest)).unwrap();
    assert!(
        close(s.normals[0], Vec3::new(1.0, 0.0, 3.0).normalize()),
        "{}",
        s.normals[0]
    );
    assert!(
        close(s.normals[1], Vec3::new(2.0, 1.0, 0.0).normalize()),
        "{}",
        s.normals[1]
    );
    assert!(close(s.normals[2], Vec3::NEG_Z));
}
