//! Packs an environment map and its sampling CDFs into the one `array<f32>` of bindings.wgsl
//! group 0 binding 9 (`environment`). Layout (shaders/environment.wgsl reads it):
//!
//! | index | content |
//! |---|---|
//! | 0 | width W (u32 bits); 0 = no map (the 1-element dummy) |
//! | 1 | height H (u32 bits) |
//! | 2, 3 | cos ρ, sin ρ of the rotation about +Y (counter-clockwise seen from above) |
//! | 4, 5, 6 | offsets (u32 bits) of the texels, the marginal CDF and the conditional CDFs |
//! | 7 | unused |
//! | texels | W·H × 3 floats: rgb radiance (texel × intensity), row 0 (the top, +Y) first |
//! | marginal | H + 1 floats, 0 … 1, over rows |
//! | conditional | H × (W + 1) floats: per row, 0 … 1, over columns |

use crate::scene::environment::EnvironmentMap;

/// Floats before the texels.
pub const HEADER_FLOATS: usize = 8;

/// The floats the buffer of a `width` × `height` map holds.
pub fn environment_floats(width: usize, height: usize) -> usize {
    HEADER_FLOATS + 3 * width * height + (height + 1) + height * (width + 1)
}

/// The buffer's contents: the packed map, or one 0 (no map) when there is none.
pub fn pack_environment(map: Option<&EnvironmentMap>) -> Vec<f32> {
    let Some(m) = map else {
        return vec![0.0];
    };
    let (w, h) = (m.width, m.height);
    let texels = HEADER_FLOATS;
    let marginal = texels + 3 * w * h;
    let conditional = marginal + h + 1;
    let (c, s) = m.rotation();
    let bits = |x: usize| f32::from_bits(x as u32);
    let mut out = Vec::with_capacity(environment_floats(w, h));
    out.extend([
        bits(w),
        bits(h),
        c,
        s,
        bits(texels),
        bits(marginal),
        bits(conditional),
        0.0,
    ]);
    out.extend(m.texels.iter().flat_map(|t| t.map(|x| x * m.intensity)));
    out.extend(&m.distribution.marginal);
    out.extend(&m.distribution.conditional);
    debug_assert_eq!(out.len(), environment_floats(w, h));
    out
}
