//! Scene arrays larger than one storage binding, split over several.
//!
//! An adapter caps each storage binding (`max_storage_buffer_binding_size`: 128 MiB on
//! lavapipe, 1–4 GiB on most GPUs), not the memory behind all of them. The four arrays that
//! grow with the scene — the BVH nodes, the triangles, their normals, the texels with the
//! triangles' attributes — are therefore cut into parts of a power-of-two number of elements, each part its
//! own buffer and binding. Part 0 keeps the array's binding in `shaders/bindings.wgsl`; the
//! parts after it take the bindings from [`FIRST_EXTRA_BINDING`] on, in the order of
//! [`SplitArray::ALL`]. The WGSL that declares them, and the one accessor per array that every
//! pass reads the array through (`bvh_node(i)`, `tri_geometry_at(i)`, …), is generated here
//! ([`BindingParts::wgsl`]), so the pass modules are the same for any number of parts.
//! (`surface_data` is read through `surface_data_at(i)`, and bindings.wgsl reads its words and
//! attributes through that.)
//!
//! With one part (every scene that fits one binding) the accessor is a plain index and the
//! compiled kernels are those of an unsplit array. With more, it picks the part by the index's
//! high bits. WGSL has no arrays of storage bindings without a native-only feature
//! (`binding_array`), so the pick is a short chain of branches.

use crate::scene::limits::human_bytes;

/// The first binding of group 0 after the fixed ones (bindings.wgsl has 0..=5).
pub const FIRST_EXTRA_BINDING: u32 = 6;

/// How many arrays may be split.
const SPLIT_ARRAYS: usize = 4;

/// An array of group 0 that may be split.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SplitArray {
    BvhNodes,
    TriGeometry,
    TriNormals,
    SurfaceData,
}

impl SplitArray {
    pub const ALL: [SplitArray; SPLIT_ARRAYS] = [
        SplitArray::BvhNodes,
        SplitArray::TriGeometry,
        SplitArray::TriNormals,
        SplitArray::SurfaceData,
    ];

    fn index(self) -> usize {
        self as usize
    }

    /// The WGSL name of part 0 (bindings.wgsl); part k > 0 is `{name}_{k}`.
    pub fn name(self) -> &'static str {
        match self {
            SplitArray::BvhNodes => "bvh_nodes",
            SplitArray::TriGeometry => "tri_geometry",
            SplitArray::TriNormals => "tri_normals",
            SplitArray::SurfaceData => "surface_data",
        }
    }

    /// The function the passes read the array through.
    pub fn accessor(self) -> &'static str {
        match self {
            SplitArray::BvhNodes => "bvh_node",
            SplitArray::TriGeometry => "tri_geometry_at",
            SplitArray::TriNormals => "tri_normals_at",
            SplitArray::SurfaceData => "surface_data_at",
        }
    }

    fn element_type(self) -> &'static str {
        match self {
            SplitArray::BvhNodes => "QuantizedNode",
            SplitArray::TriGeometry => "vec4<f32>",
            SplitArray::TriNormals | SplitArray::SurfaceData => "vec4<u32>",
        }
    }

    /// Bytes per element (a QuantizedNode is 48; the rest are vec4s).
    pub fn element_bytes(self) -> u64 {
        match self {
            SplitArray::BvhNodes => 48,
            SplitArray::TriGeometry | SplitArray::TriNormals | SplitArray::SurfaceData => 16,
        }
    }

    /// Part 0's binding in group 0 (bindings.wgsl).
    pub fn first_binding(self) -> u32 {
        match self {
            SplitArray::BvhNodes => 1,
            SplitArray::TriGeometry => 2,
            SplitArray::TriNormals => 3,
            SplitArray::SurfaceData => 5,
        }
    }
}

/// How each split array is cut: its number of parts and log2 of the elements per part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BindingParts {
    parts: [u32; SPLIT_ARRAYS],
    shift: [u32; SPLIT_ARRAYS],
}

impl Default for BindingParts {
    /// Every array in one binding.
    fn default() -> Self {
        BindingParts {
            parts: [1; SPLIT_ARRAYS],
            shift: [31; SPLIT_ARRAYS],
        }
    }
}

impl BindingParts {
    /// Cuts arrays of `elements[a]` elements (in [`SplitArray::ALL`] order) into parts of at
    /// most `max_binding` bytes, using at most `spare_bindings` bindings beyond the fixed
    /// ones. The error says what each array needs and what the adapter allows.
    pub fn plan(
        elements: [u64; SPLIT_ARRAYS],
        max_binding: u64,
        max_binding_name: &str,
        spare_bindings: u32,
    ) -> Result<BindingParts, String> {
        let mut plan = BindingParts::default();
        for a in SplitArray::ALL {
            let (i, each) = (a.index(), a.element_bytes());
            let count = elements[i].max(1);
            let bytes = count.saturating_mul(each);
            if bytes <= max_binding {
                continue;
            }
            let per_part = max_binding / each;
            if per_part == 0 {
                return Err(format!(
                    "{max_binding_name} of {} is smaller than one element of {} ({each} bytes)",
                    human_bytes(max_binding),
                    a.name()
                ));
            }
            let shift = per_part.ilog2();
            let parts = count.div_ceil(1 << shift);
            plan.shift[i] = shift;
            plan.parts[i] = u32::try_from(parts).unwrap_or(u32::MAX);
        }
        let extra = plan.extra_bindings();
        if extra > spare_bindings {
            let split: Vec<String> = SplitArray::ALL
                .into_iter()
                .filter(|&a| plan.parts(a) > 1)
                .map(|a| {
                    let bytes = elements[a.index()].saturating_mul(a.element_bytes());
                    format!(
                        "{} would need {} in {} parts",
                        a.name(),
                        human_bytes(bytes),
                        plan.parts(a)
                    )
                })
                .collect();
            return Err(format!(
                "{}: with {max_binding_name} of {} that is {extra} storage bindings beyond \
                 the passes' own, and this adapter's max_storage_buffers_per_shader_stage \
                 leaves {spare_bindings}",
                split.join(", "),
                human_bytes(max_binding),
            ));
        }
        Ok(plan)
    }

    pub fn parts(&self, array: SplitArray) -> u32 {
        self.parts[array.index()]
    }

    /// Elements in each part but the last.
    pub fn elements_per_part(&self, array: SplitArray) -> u64 {
        1 << self.shift[array.index()]
    }

    /// Bindings beyond the fixed ones of bindings.wgsl.
    pub fn extra_bindings(&self) -> u32 {
        self.parts.iter().map(|p| p - 1).sum()
    }

    /// The binding of `part` of `array` in group 0.
    pub fn binding(&self, array: SplitArray, part: u32) -> u32 {
        if part == 0 {
            return array.first_binding();
        }
        let before: u32 = SplitArray::ALL[..array.index()]
            .iter()
            .map(|&a| self.parts(a) - 1)
            .sum();
        FIRST_EXTRA_BINDING + before + part - 1
    }

    /// Every binding of group 0 that holds a part after the first.
    pub fn extra_binding_numbers(&self) -> impl Iterator<Item = u32> {
        FIRST_EXTRA_BINDING..FIRST_EXTRA_BINDING + self.extra_bindings()
    }

    /// `data` (the whole array's bytes) cut into its parts.
    pub fn split<'a>(&self, array: SplitArray, data: &'a [u8]) -> Vec<&'a [u8]> {
        let part_bytes = (self.elements_per_part(array) * array.element_bytes()) as usize;
        if self.parts(array) == 1 {
            return vec![data];
        }
        data.chunks(part_bytes).collect()
    }

    /// The WGSL after bindings.wgsl: the extra parts' declarations and every accessor.
    pub fn wgsl(&self) -> String {
        let mut out = String::from(
            "// Generated by src/gpu/binding_parts.rs: the split scene arrays' accessors.\n",
        );
        for a in SplitArray::ALL {
            let (name, ty, f) = (a.name(), a.element_type(), a.accessor());
            let parts = self.parts(a);
            for k in 1..parts {
                out += &format!(
                    "@group(0) @binding({}) var<storage, read> {name}_{k}: array<{ty}>;\n",
                    self.binding(a, k)
                );
            }
            if parts == 1 {
                out += &format!("fn {f}(i: u32) -> {ty} {{\n    return {name}[i];\n}}\n");
                continue;
            }
            let shift = self.shift[a.index()];
            out += &format!(
                "fn {f}(i: u32) -> {ty} {{\n    let part = i >> {shift}u;\n    let j = i & {:#x}u;\n    if part == 0u {{\n        return {name}[j];\n    }}\n",
                (1u64 << shift) - 1
            );
            for k in 1..parts - 1 {
                out += &format!("    if part == {k}u {{\n        return {name}_{k}[j];\n    }}\n");
            }
            out += &format!("    return {name}_{}[j];\n}}\n", parts - 1);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_sizes_are_the_uploaded_ones() {
        use std::mem::size_of;
        let sizes = [
            size_of::<crate::scene::bvh_quantized::QuantizedNode>(),
            size_of::<[f32; 4]>(),
            size_of::<[u32; 4]>(),
            size_of::<[u32; 4]>(),
        ];
        for (a, s) in SplitArray::ALL.into_iter().zip(sizes) {
            assert_eq!(a.element_bytes(), s as u64, "{}", a.name());
        }
    }

    #[test]
    fn arrays_that_fit_stay_whole() {
        let p = BindingParts::plan([10, 30, 10, 100], 1 << 20, "limit", 0).unwrap();
        assert_eq!(p, BindingParts::default());
        assert_eq!(p.extra_bindings(), 0);
        assert!(p.wgsl().contains("return bvh_nodes[i];"));
    }

    #[test]
    fn big_arrays_are_cut_into_power_of_two_parts() {
        // 1000 B limit: 20 nodes (→ 16 per part), 62 vec4s (→ 32).
        let p = BindingParts::plan([36, 65, 32, 75], 1000, "limit", 10).unwrap();
        assert_eq!(
            (
                p.parts(SplitArray::BvhNodes),
                p.elements_per_part(SplitArray::BvhNodes)
            ),
            (3, 16)
        );
        assert_eq!(p.parts(SplitArray::TriGeometry), 3);
        assert_eq!(p.parts(SplitArray::TriNormals), 1);
        assert_eq!(p.parts(SplitArray::SurfaceData), 3);
        assert_eq!(p.extra_bindings(), 6);
        let b: Vec<u32> = [
            (SplitArray::BvhNodes, 1),
            (SplitArray::BvhNodes, 2),
            (SplitArray::TriGeometry, 1),
            (SplitArray::TriGeometry, 2),
            (SplitArray::SurfaceData, 1),
            (SplitArray::SurfaceData, 2),
        ]
        .iter()
        .map(|&(a, k)| p.binding(a, k))
        .collect();
        assert_eq!(b, (6..12).collect::<Vec<_>>());
        assert_eq!(p.binding(SplitArray::TriNormals, 0), 3);
        let data = vec![0u8; 36 * 48];
        let parts = p.split(SplitArray::BvhNodes, &data);
        assert_eq!(
            parts.iter().map(|d| d.len()).collect::<Vec<_>>(),
            [768, 768, 192]
        );
    }

    #[test]
    fn too_many_parts_is_a_clear_error() {
        let e = BindingParts::plan([36, 65, 32, 75], 1000, "the binding cap", 5).unwrap_err();
        for w in [
            "bvh_nodes",
            "3 parts",
            "6 storage bindings",
            "leaves 5",
            "the binding cap",
        ] {
            assert!(e.contains(w), "'{w}' missing: {e}");
        }
    }

    #[test]
    fn the_generated_wgsl_validates_and_picks_parts_by_the_high_bits() {
        let p = BindingParts::plan([36, 65, 32, 75], 1000, "limit", 10).unwrap();
        let src = format!(
            "{}\n{}\n{}",
            crate::gpu::shaders::modules::COMMON,
            crate::gpu::shaders::modules::BINDINGS,
            p.wgsl()
        );
        crate::gpu::shaders::validated_module(&src, Default::default());
        let w = p.wgsl();
        assert!(w.contains("let part = i >> 4u;"), "{w}");
        assert!(w.contains("return bvh_nodes_2[j];"), "{w}");
        assert!(
            w.contains("@group(0) @binding(11) var<storage, read> surface_data_2"),
            "{w}"
        );
    }
}
