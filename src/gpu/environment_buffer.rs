//! Packs an environment map and its sampling CDFs into the one `array<f32>` of bindings.wgsl
//! group 0 binding 9 (`environment`). Layout (shaders/environment.wgsl reads it):
//!
//! | index | content |
//! |---|---|
//! | 0 | width W (u32 bits); 0 = no map (the 1-element dummy) |
//! | 1 | height H (u32 bits) |
//! | 2, 3 | cos ρ, sin ρ of the rotation about +Y (counter-clockwise seen from above) |
//! | 4, 5, 6 | offsets (u32 bits) of the texels, the plain marginal CDF and the plain conditional CDFs |
//! | 7, 8 | offsets (u32 bits) of the compensated marginal and conditional CDFs; the plain ones' (5, 6) for a map without a compensated distribution (a constant map) |
//! | texels | W·H × 3 floats: rgb radiance (texel × intensity), row 0 (the top, +Y) first |
//! | marginal | H + 1 floats, 0 … 1, over rows (plain: luminance × sin θ) |
//! | conditional | H × (W + 1) floats: per row, 0 … 1, over columns |
//! | compensated marginal, conditional | the same for max(0, luminance − mean) × sin θ, when the map has them |
//!
//! The plain CDFs are what light subpaths emit with, the compensated ones what next-event
//! estimation samples (src/scene/environment.rs says which pdf each MIS quantity uses).

use crate::scene::environment::EnvironmentMap;

/// Floats before the texels.
pub const HEADER_FLOATS: usize = 9;

/// The floats of one distribution's CDFs for a `width` × `height` map.
fn cdf_floats(width: usize, height: usize) -> usize {
    (height + 1) + height * (width + 1)
}

/// The floats the buffer of `map` holds.
pub fn environment_floats(map: &EnvironmentMap) -> usize {
    let (w, h) = (map.width, map.height);
    let distributions = 1 + usize::from(map.compensated.is_some());
    HEADER_FLOATS + 3 * w * h + distributions * cdf_floats(w, h)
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
    let (comp_marginal, comp_conditional) = match m.compensated {
        Some(_) => {
            let cm = marginal + cdf_floats(w, h);
            (cm, cm + h + 1)
        }
        None => (marginal, conditional),
    };
    let (c, s) = m.rotation();
    let bits = |x: usize| f32::from_bits(x as u32);
    let mut out = Vec::with_capacity(environment_floats(m));
    out.extend([
        bits(w),
        bits(h),
        c,
        s,
        bits(texels),
        bits(marginal),
        bits(conditional),
        bits(comp_marginal),
        bits(comp_conditional),
    ]);
    out.extend(m.texels.iter().flat_map(|t| t.map(|x| x * m.intensity)));
    out.extend(&m.distribution.marginal);
    out.extend(&m.distribution.conditional);
    if let Some(d) = &m.compensated {
        debug_assert_eq!(out.len(), comp_marginal);
        out.extend(&d.marginal);
        out.extend(&d.conditional);
    }
    debug_assert_eq!(out.len(), environment_floats(m));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header_u32(buf: &[f32], i: usize) -> usize {
        buf[i].to_bits() as usize
    }

    /// Both distributions are where the header says; a constant map's compensated offsets
    /// are the plain ones, and it takes no more room than before.
    #[test]
    fn the_header_points_at_both_distributions() {
        let (w, h) = (6, 3);
        let mut t = vec![[0.5f32; 3]; w * h];
        let flat = EnvironmentMap::from_texels("flat".into(), w, h, t.clone(), 2.0, 0.0);
        let buf = pack_environment(Some(&flat));
        assert_eq!(buf.len(), environment_floats(&flat));
        assert_eq!(buf.len(), HEADER_FLOATS + 3 * w * h + cdf_floats(w, h));
        assert_eq!(header_u32(&buf, 7), header_u32(&buf, 5));
        assert_eq!(header_u32(&buf, 8), header_u32(&buf, 6));
        t[4] = [50.0, 40.0, 30.0];
        let sun = EnvironmentMap::from_texels("sun".into(), w, h, t, 2.0, 0.0);
        let buf = pack_environment(Some(&sun));
        assert_eq!(buf.len(), environment_floats(&sun));
        assert_eq!(buf.len(), HEADER_FLOATS + 3 * w * h + 2 * cdf_floats(w, h));
        let comp = sun.compensated.as_ref().unwrap();
        let at = |i: usize, n: usize| &buf[header_u32(&buf, i)..header_u32(&buf, i) + n];
        assert_eq!(at(4, 3)[..], [1.0, 1.0, 1.0]);
        assert_eq!(at(5, h + 1), &sun.distribution.marginal[..]);
        assert_eq!(at(6, h * (w + 1)), &sun.distribution.conditional[..]);
        assert_eq!(at(7, h + 1), &comp.marginal[..]);
        assert_eq!(at(8, h * (w + 1)), &comp.conditional[..]);
        assert_eq!(pack_environment(None), vec![0.0]);
    }
}
