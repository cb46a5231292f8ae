//! `--environment` and the lightless-scene default from the command line: bad map files are
//! errors naming the file, a scene without lights gets the white sky with one warning, and
//! `--background 0,0,0` keeps it black.

use super::{assert_clean_failure, bidir, stderr};
use std::path::Path;

const TINY: [&str; 7] = ["--width", "8", "--height", "8", "--spp", "1", "--quiet"];

/// A quad facing +Z in front of the default framing camera, with no light at all.
fn lightless_scene(dir: &Path) -> &'static str {
    let p: [f32; 12] = [
        -1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0,
    ];
    let i: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = p.iter().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend(i.iter().flat_map(|v| v.to_le_bytes()));
    std::fs::write(dir.join("quad.bin"), bin).unwrap();
    let json = r#"{"asset":{"version":"2.0"},
        "buffers":[{"uri":"quad.bin","byteLength":60}],
        "bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
                      "min":[-1,-1,0],"max":[1,1,0]},
                     {"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
        "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#;
    std::fs::write(dir.join("quad.gltf"), json).unwrap();
    "quad.gltf"
}

#[test]
fn missing_and_corrupt_environment_maps_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bidir(
        &[&["render", "--environment", "nope.exr"][..], &TINY].concat(),
        d,
    );
    assert_clean_failure(&o, &["nope.exr", "cannot read"]);
    std::fs::write(d.join("bad.exr"), b"this is not an OpenEXR file at all").unwrap();
    let o = bidir(
        &[&["render", "--environment", "bad.exr"][..], &TINY].concat(),
        d,
    );
    assert_clean_failure(&o, &["bad.exr", "OpenEXR"]);
    std::fs::write(d.join("bad.hdr"), b"#?RADIANCE\nFORMAT=garbage\n\n-Y 3 +X").unwrap();
    let o = bidir(
        &[&[
            "view",
            "--environment",
            "bad.hdr",
            "--exit-after-frames",
            "1",
        ][..]]
        .concat(),
        d,
    );
    assert_clean_failure(&o, &["bad.hdr"]);
    std::fs::write(d.join("map.png"), b"png").unwrap();
    let o = bidir(
        &[&["converge", "--environment", "map.png", "--out", "c"][..]].concat(),
        d,
    );
    assert_clean_failure(&o, &["map.png", ".exr or .hdr"]);
    let o = bidir(
        &[
            &[
                "render",
                "--environment",
                "bad.exr",
                "--background",
                "1,1,1",
            ][..],
            &TINY,
        ]
        .concat(),
        d,
    );
    assert_clean_failure(&o, &["--background", "--environment"]);
}

#[test]
fn a_lightless_scene_gets_a_white_sky_with_one_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = lightless_scene(d);
    let o = bidir(
        &[&["render", scene, "-o", "sky.exr"][..], &TINY].concat(),
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let warnings = stderr(&o).matches("uniform white sky").count();
    assert_eq!(warnings, 1, "one warning line: {}", stderr(&o));
    let lit = bidir::image::read_exr(&d.join("sky.exr")).unwrap().mean();
    // The quad is black-on-white Lambert under a sky of 1; the sky itself is seen around it.
    assert!(
        lit.iter().all(|m| *m > 0.3),
        "the image should be lit: {lit:?}"
    );

    let o = bidir(
        &[
            &["render", scene, "--background", "0,0,0", "-o", "black.exr"][..],
            &TINY,
        ]
        .concat(),
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("white sky"), "{}", stderr(&o));
    let black = bidir::image::read_exr(&d.join("black.exr")).unwrap().mean();
    assert_eq!(black, [0.0; 3], "--background 0,0,0 keeps it black");
}
