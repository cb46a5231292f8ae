//! The OpenGL fallback: on a machine without a Vulkan driver wgpu runs on GL (Mesa's llvmpipe
//! where there is no GPU), through naga's GLSL backend instead of SPIR-V. There the default
//! scene renders what it renders on Vulkan: the same seed, the same image up to rounding.
//! Without a GL driver the test says so and passes, unless BIDIR_REQUIRE_GL is set (CI sets
//! it; Mesa's EGL and GL drivers come with its Vulkan driver on Debian).

use super::{bidir_with_env, stderr};
use std::path::Path;
use std::process::Output;

/// `bidir render` of the default scene (BPT: every pass, the shadow-ray queues' workgroup
/// memory included) with wgpu restricted to `backend`.
fn render_on(backend: &str, out: &str, dir: &Path) -> Output {
    bidir_with_env(
        &[
            "render", "--width", "48", "--height", "48", "--spp", "16", "-o", out,
        ],
        dir,
        &[("WGPU_BACKEND", backend), ("RUST_LOG", "info")],
    )
}

#[test]
fn the_gl_fallback_renders_what_vulkan_renders() {
    let dir = tempfile::tempdir().unwrap();
    let gl = render_on("gl", "gl.exr", dir.path());
    if !gl.status.success() && stderr(&gl).contains("no GPU adapter found") {
        assert!(
            std::env::var_os("BIDIR_REQUIRE_GL").is_none(),
            "BIDIR_REQUIRE_GL is set but wgpu found no GL adapter: {}",
            stderr(&gl)
        );
        eprintln!("SKIPPED: no GL driver (apt-get install libegl-mesa0 libgl1-mesa-dri)");
        return;
    }
    assert!(gl.status.success(), "GL render failed: {}", stderr(&gl));
    // The adapter line names the backend: a test of GL that ran on Vulkan would prove nothing.
    assert!(stderr(&gl).contains(", Gl)"), "not on GL: {}", stderr(&gl));
    let vk = render_on("vulkan", "vk.exr", dir.path());
    assert!(vk.status.success(), "Vulkan render failed: {}", stderr(&vk));
    assert!(
        stderr(&vk).contains(", Vulkan)"),
        "not on Vulkan: {}",
        stderr(&vk)
    );

    let gl = bidir::image::read_exr(&dir.path().join("gl.exr")).unwrap();
    let vk = bidir::image::read_exr(&dir.path().join("vk.exr")).unwrap();
    let m = bidir::image::metrics::compare(&gl, &vk, None).unwrap();
    // Measured: relMSE 0 and MAPE 1e-6 between the two. Two renders of different seeds at
    // this size differ by a relMSE of 0.045, so a pass that computes anything else on GL
    // (or reads memory it never wrote) shows far above 1e-3.
    assert!(
        m.rel_mse < 1e-3 && m.mean_ratio.iter().all(|r| (r - 1.0).abs() < 1e-3),
        "GL against Vulkan: relMSE {:.3e}, mean ratio {:?}",
        m.rel_mse,
        m.mean_ratio
    );
}
