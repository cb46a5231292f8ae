//! libFuzzer over the glTF loader and scene validation: any bytes, as .gltf or .glb, must
//! load and validate or be refused with an error naming the file (see
//! `bidir::scene::fuzz_oracle`). External URIs resolve to nothing.
//!
//! cargo +nightly fuzz run gltf_load -- -max_total_time=600 -timeout=10 -rss_limit_mb=6144
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    bidir::scene::fuzz_oracle::check_input("fuzz.gltf", data, &|_| None);
});
