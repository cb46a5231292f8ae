//! Which bindings of groups 0 and 1 each pass uses, read from its WGSL by naga's reflection,
//! so that a pass's pipeline layout holds those and no others.
//!
//! WebGPU counts the storage buffers of a pipeline's layout against
//! `maxStorageBuffersPerShaderStage`: 8 guaranteed, 10 in Chromium's SwiftShader, 32 on
//! lavapipe. The two groups declare 17, but no pass uses more than 10 of them (the connection
//! pass; 12 with the strategy images, which a browser does not offer). Binding 0 of group 0,
//! the per-wave parameters with their dynamic offset, is in every pass's layout; it is a
//! read-only storage buffer (bindings.wgsl says why), so it counts.

/// The bindings one pass's entry point uses, in increasing order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PassBindings {
    /// Group 0 (the scene), always with binding 0 (the per-wave parameters).
    pub scene: Vec<u32>,
    /// Group 1 (the path state).
    pub state: Vec<u32>,
}

impl PassBindings {
    /// The bindings `entry_point` of the WGSL `source` uses.
    pub fn of(source: &str, entry_point: &str) -> Result<PassBindings, String> {
        let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
        let index = module
            .entry_points
            .iter()
            .position(|e| e.name == entry_point)
            .ok_or_else(|| format!("no entry point {entry_point}"))?;
        let used = info.get_entry_point(index);
        let mut bindings = PassBindings {
            scene: vec![0],
            state: Vec::new(),
        };
        for (handle, global) in module.global_variables.iter() {
            let Some(b) = &global.binding else {
                continue;
            };
            if used[handle].is_empty() {
                continue;
            }
            match b.group {
                0 if b.binding != 0 => bindings.scene.push(b.binding),
                1 => bindings.state.push(b.binding),
                _ => {}
            }
        }
        bindings.scene.sort_unstable();
        bindings.state.sort_unstable();
        Ok(bindings)
    }

    /// Storage buffers in the pass's layout, the parameters included.
    pub fn storage_buffers(&self) -> u32 {
        (self.scene.len() + self.state.len()) as u32
    }
}

/// The most storage buffers any pass reads besides the parts of split arrays, over every
/// kernel configuration (fixed-point splats and the strategy images use the most).
pub fn busiest_pass_storage_buffers() -> u32 {
    use super::binding_parts::BindingParts;
    use super::shaders::{Pass, SplatMode, pass_source};
    static BUSIEST: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *BUSIEST.get_or_init(|| {
        Pass::ALL
            .into_iter()
            .map(|pass| {
                let src = pass_source(
                    pass,
                    SplatMode::Fixed,
                    true,
                    &BindingParts::default(),
                    crate::scene::bvh_wide::TRAVERSAL_STACK,
                );
                PassBindings::of(&src, pass.entry_point())
                    .expect("the passes' WGSL validates")
                    .storage_buffers()
            })
            .max()
            .expect("there are passes")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::binding_parts::BindingParts;
    use crate::gpu::shaders::{Pass, SplatMode, pass_source};

    fn bindings(pass: Pass, parts: &BindingParts) -> PassBindings {
        let src = pass_source(
            pass,
            SplatMode::Fixed,
            false,
            parts,
            crate::scene::bvh_wide::TRAVERSAL_STACK,
        );
        PassBindings::of(&src, pass.entry_point()).unwrap()
    }

    #[test]
    fn each_pass_names_the_bindings_it_reads() {
        let sum = bindings(Pass::SumEyeContributions, &BindingParts::default());
        // eye_vertices (the subpath's length), contributions, counters, eye_image.
        assert_eq!(sum.scene, [0]);
        assert_eq!(sum.state, [0, 1, 3, 5]);
        let eye = bindings(Pass::TraceEyeSubpaths, &BindingParts::default());
        assert!(eye.scene.contains(&1) && eye.scene.contains(&2), "{eye:?}");
        assert!(
            !eye.state.contains(&4),
            "the eye pass reads no light vertices: {eye:?}"
        );
        let counts: Vec<u32> = Pass::ALL
            .into_iter()
            .map(|p| bindings(p, &BindingParts::default()).storage_buffers())
            .collect();
        let connect = bindings(Pass::ConnectEyeVertices, &BindingParts::default());
        assert_eq!(
            counts.iter().max(),
            Some(&connect.storage_buffers()),
            "{counts:?}"
        );
        let declared =
            1 + crate::gpu::pipelines::SCENE_BINDINGS + crate::gpu::pipelines::STATE_BINDINGS;
        assert!(
            connect.storage_buffers() < declared,
            "{counts:?} of {declared}"
        );
    }

    /// Chromium's WebGPU (SwiftShader) allows 10 storage buffers per stage, and the page
    /// renders with fixed-point splats and without strategy images: every pass fits, the
    /// connection pass exactly, so a scene whose arrays must be split is refused there
    /// (scene_buffers.rs names the limit).
    #[test]
    fn every_pass_fits_a_browsers_storage_buffer_limit() {
        let counts: Vec<(&str, u32)> = Pass::ALL
            .into_iter()
            .map(|p| {
                (
                    p.entry_point(),
                    bindings(p, &BindingParts::default()).storage_buffers(),
                )
            })
            .collect();
        assert!(counts.iter().all(|&(_, n)| n <= 10), "{counts:?}");
    }

    #[test]
    fn a_split_array_brings_its_parts_into_the_passes_that_read_it() {
        let parts = BindingParts::plan([9, 65, 32, 1], 1000, "limit", 10).unwrap();
        let eye = bindings(Pass::TraceEyeSubpaths, &parts);
        let whole = bindings(Pass::TraceEyeSubpaths, &BindingParts::default());
        assert_eq!(
            eye.storage_buffers(),
            whole.storage_buffers() + parts.extra_bindings()
        );
        let sum = bindings(Pass::SumEyeContributions, &parts);
        assert_eq!(sum.scene, [0]);
    }
}
