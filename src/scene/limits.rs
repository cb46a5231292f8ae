//! Size caps for untrusted scenes. They are checked from counts, before the memory behind
//! them is allocated, so a scene too big for this machine or this adapter is a clear error
//! rather than an out-of-memory abort.
//!
//! The loader checks the glTF buffers it is about to read and the triangles and vertices it is
//! about to add against [`SizeLimits::cpu`]; `gpu::scene_buffers` checks the GPU buffers it is
//! about to create against the adapter's limits ([`SizeLimits::gpu`]).

/// The most bytes all glTF buffers of one file may declare together. A byteLength above this
/// is refused before anything is read.
pub const MAX_DECLARED_BUFFER_BYTES: u64 = 4 << 30;

/// The most bytes of triangles, positions and normals one loaded [`super::Scene`] may hold:
/// 1 GiB, about 38 M triangles of smooth meshes or 12 M with generated flat normals. That is
/// more than any adapter's storage bindings hold (48 bytes a triangle: 2.8 M on lavapipe's
/// 128 MiB), and a file that instances a mesh up to it still loads in about 3 s here. The BVH
/// build needs a few times as much.
pub const MAX_SCENE_BYTES: u64 = 1 << 30;

/// One array a scene needs: `count` elements of `bytes_each` bytes.
#[derive(Clone, Copy, Debug)]
pub struct SizeNeed<'a> {
    /// What the array is, for the error ("tri_geometry", "buffer 2").
    pub what: &'a str,
    pub count: u64,
    pub bytes_each: u64,
}

impl<'a> SizeNeed<'a> {
    pub fn new(what: &'a str, count: u64, bytes_each: u64) -> Self {
        SizeNeed {
            what,
            count,
            bytes_each,
        }
    }
}

/// The caps the arrays of a scene must fit.
#[derive(Clone, Copy, Debug)]
pub struct SizeLimits {
    /// The most bytes of any one array.
    pub per_array: u64,
    /// What `per_array` is, for the error.
    pub per_array_name: &'static str,
    /// The most bytes of all arrays together.
    pub total: u64,
    /// What `total` is, for the error.
    pub total_name: &'static str,
}

impl SizeLimits {
    /// The loader's cap on the scene it builds in memory.
    pub const fn cpu() -> Self {
        SizeLimits {
            per_array: MAX_SCENE_BYTES,
            per_array_name: "the loader's memory cap",
            total: MAX_SCENE_BYTES,
            total_name: "the loader's memory cap",
        }
    }

    /// The loader's cap on the glTF buffers of one file.
    pub const fn declared_buffers() -> Self {
        SizeLimits {
            per_array: MAX_DECLARED_BUFFER_BYTES,
            per_array_name: "the loader's cap on declared buffer sizes",
            total: MAX_DECLARED_BUFFER_BYTES,
            total_name: "the loader's cap on declared buffer sizes",
        }
    }

    /// A GPU adapter's limits: every scene buffer is one storage binding, so it must fit both
    /// `max_storage_buffer_binding_size` and `max_buffer_size`. Adapters report no total.
    pub fn gpu(max_storage_buffer_binding_size: u64, max_buffer_size: u64) -> Self {
        let (per_array, per_array_name) = if max_storage_buffer_binding_size <= max_buffer_size {
            (
                max_storage_buffer_binding_size,
                "this adapter's max_storage_buffer_binding_size",
            )
        } else {
            (max_buffer_size, "this adapter's max_buffer_size")
        };
        SizeLimits {
            per_array,
            per_array_name,
            total: u64::MAX,
            total_name: "the addressable memory",
        }
    }
}

/// Bytes as a short human-readable quantity ("1.5 GiB", "512 B").
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// Checks that every array fits `limits.per_array` and all of them together fit
/// `limits.total`, with overflow-checked arithmetic. Returns the total number of bytes, or an
/// error naming the first array (or the total) that does not fit and by how much.
pub fn check_scene_size(needs: &[SizeNeed], limits: &SizeLimits) -> Result<u64, String> {
    let mut total = 0u64;
    for n in needs {
        let bytes = n.count.checked_mul(n.bytes_each);
        match bytes {
            Some(b) if b <= limits.per_array => {}
            _ => {
                let size = bytes.map_or_else(|| "more than 2^64 bytes".into(), human_bytes);
                return Err(format!(
                    "{} would need {size} ({} × {} bytes), over {} of {}",
                    n.what,
                    n.count,
                    n.bytes_each,
                    limits.per_array_name,
                    human_bytes(limits.per_array)
                ));
            }
        }
        let bytes = bytes.unwrap_or(u64::MAX);
        total = match total.checked_add(bytes) {
            Some(t) if t <= limits.total => t,
            t => {
                let size = t.map_or_else(|| "more than 2^64 bytes".into(), human_bytes);
                return Err(format!(
                    "the scene would need {size} with {}, over {} of {}",
                    n.what,
                    limits.total_name,
                    human_bytes(limits.total)
                ));
            }
        };
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lavapipe's limits (DESIGN.md): 128 MiB per storage binding, 2^31 bytes per buffer.
    fn lavapipe() -> SizeLimits {
        SizeLimits::gpu(128 << 20, 1 << 31)
    }

    #[test]
    fn a_scene_that_fits_returns_its_bytes() {
        let needs = [
            SizeNeed::new("tri_geometry", 1000, 48),
            SizeNeed::new("tri_normals", 1000, 16),
        ];
        assert_eq!(check_scene_size(&needs, &lavapipe()), Ok(64_000));
        assert_eq!(check_scene_size(&[], &lavapipe()), Ok(0));
        // Exactly at the limit is allowed.
        let at = [SizeNeed::new("tri_geometry", (128 << 20) / 48, 48)];
        assert!(check_scene_size(&at, &lavapipe()).is_ok());
    }

    #[test]
    fn one_array_over_the_binding_limit_is_named() {
        // 3 M triangles × 48 bytes = 137 MiB > 128 MiB.
        let needs = [
            SizeNeed::new("bvh_nodes", 10, 32),
            SizeNeed::new("tri_geometry", 3_000_000, 48),
        ];
        let msg = check_scene_size(&needs, &lavapipe()).unwrap_err();
        for w in [
            "tri_geometry",
            "3000000 × 48",
            "137.3 MiB",
            "max_storage_buffer_binding_size",
            "128.0 MiB",
        ] {
            assert!(msg.contains(w), "'{w}' missing: {msg}");
        }
    }

    #[test]
    fn the_smaller_of_binding_and_buffer_limit_applies() {
        let l = SizeLimits::gpu(1 << 30, 1 << 20);
        assert_eq!(l.per_array, 1 << 20);
        let msg = check_scene_size(&[SizeNeed::new("lights", 1 << 16, 64)], &l).unwrap_err();
        assert!(msg.contains("max_buffer_size"), "{msg}");
    }

    #[test]
    fn overflowing_counts_are_errors_not_wraps() {
        let needs = [SizeNeed::new("buffer 0", u64::MAX, 2)];
        let msg = check_scene_size(&needs, &SizeLimits::cpu()).unwrap_err();
        assert!(msg.contains("more than 2^64 bytes"), "{msg}");
        // Two arrays each under the cap whose sum overflows u64.
        let wide = SizeLimits {
            per_array: u64::MAX,
            per_array_name: "none",
            total: u64::MAX,
            total_name: "the total",
        };
        let needs = [
            SizeNeed::new("a", u64::MAX / 2 + 1, 1),
            SizeNeed::new("b", u64::MAX / 2 + 1, 1),
        ];
        let msg = check_scene_size(&needs, &wide).unwrap_err();
        assert!(msg.contains("with b") && msg.contains("the total"), "{msg}");
    }

    #[test]
    fn the_total_cap_counts_all_arrays() {
        // Three buffers of 2 GiB: each fits, the total does not.
        let needs = [
            SizeNeed::new("buffer 0", 2 << 30, 1),
            SizeNeed::new("buffer 1", 1 << 30, 1),
            SizeNeed::new("buffer 2", 2 << 30, 1),
        ];
        let msg = check_scene_size(&needs, &SizeLimits::declared_buffers()).unwrap_err();
        assert!(
            msg.contains("buffer 2") && msg.contains("5.0 GiB") && msg.contains("4.0 GiB"),
            "{msg}"
        );
    }

    #[test]
    fn the_cpu_cap_stays_below_what_the_bvh_can_index() {
        // Bvh::build asserts triangles <= u32::MAX / 2: the cap must refuse such scenes first.
        let tris = [SizeNeed::new("triangles", u64::from(u32::MAX / 2) + 1, 16)];
        assert!(check_scene_size(&tris, &SizeLimits::cpu()).is_err());
    }

    #[test]
    fn human_bytes_units() {
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(1536), "1.5 KiB");
        assert_eq!(human_bytes(4 << 30), "4.0 GiB");
    }
}
