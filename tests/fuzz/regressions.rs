//! Inputs the fuzzers found that once failed, each a named test.

use bidir::scene::fuzz_oracle::{Outcome, check_input};

fn check(name: &str, json: &str) -> Outcome {
    check_input(name, json.as_bytes(), &|_| None)
}

const QUAD: &str = r#"{"asset":{"version":"2.0"},
    "buffers":[{"byteLength":36,
      "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
    "nodes":[{"mesh":0}]"#;

/// The proptest fuzzer's first find (one RemoveKey on the rich seed): an image with neither a
/// uri nor a bufferView passes glTF validation, and gltf's `Image::source()` then panics. The
/// URI check for untrusted scenes called it; it now reads the JSON.
#[test]
fn an_image_without_uri_or_buffer_view_is_not_a_panic() {
    let doc = format!(r#"{QUAD},"images":[{{}}]}}"#);
    let outcome = check("noimage.gltf", &doc);
    assert!(matches!(outcome, Outcome::Loaded(1)), "{outcome:?}");
}

fn corpus(name: &str) -> (String, Vec<u8>) {
    let path = super::root().join("fuzz/corpus/gltf_load").join(name);
    (name.to_string(), std::fs::read(path).unwrap())
}

/// cargo-fuzz's first find: a GLB whose positions are finite but ~1e38 apart loaded, and the
/// automatic camera (no camera in the file) was placed at NaN.
#[test]
fn bounds_beyond_f32_are_refused_not_framed_at_nan() {
    let (name, bytes) = corpus("crash_auto_camera_nan.glb");
    match super::check_timed(&name, &bytes) {
        Outcome::Refused(msg) => assert!(msg.contains("too large"), "{msg}"),
        other => panic!("{other:?}"),
    }
}

/// The proptest fuzzer's watchdog find: the Cornell box with one sphere listed ~1000 times in
/// its scene took over 10 s (and gigabytes) before the memory cap refused it. All instances
/// are now counted before any is built.
#[test]
fn a_mesh_instanced_a_thousand_times_is_refused_at_once() {
    let (name, bytes) = corpus("slow_cornell_instanced.gltf");
    let t = std::time::Instant::now();
    match super::check_timed(&name, &bytes) {
        Outcome::Refused(msg) => assert!(msg.contains("cap") && msg.contains("largest"), "{msg}"),
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
}
