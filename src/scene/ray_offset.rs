//! Ray origin offsets that follow the scale of the geometry: the CPU twin of
//! `offset_ray_origin` and `offset_scale_decode` in `shaders/intersect.wgsl`, and the
//! per-triangle scale packed into the GPU's triangle records (`tri_geometry[3t + 2].w`).
//!
//! A new ray leaves a surface point p from slightly off the surface, so that it cannot hit the
//! surface it starts on again. Wächter and Binder (Ray Tracing Gems, ch. 6) move each
//! coordinate a few ulps along the geometric normal, which is relative to |p| and so
//! follows any scale; but a coordinate close to 0 has ulps far smaller than the rounding error
//! of the hit point, so there they move it by an absolute amount instead. Their absolute amount
//! (2⁻¹⁶ below |p| < 2⁻⁵) assumes a scene of about unit size: in a box 2·10⁻³ wide it is 1.5% of
//! the box, which moved the caustic of a glass sphere and drew dark lines where spheres touch
//! the floor (issue 15).
//!
//! The rounding error of p = b0·v0 + b1·v1 + b2·v2, coordinate c, is bounded by a few ulps of
//! max_i |v_i,c| (pbrt-v4's `pError`), the size of the triangle's own coordinates, not of p.
//! So each triangle carries, per coordinate, that magnitude rounded down to a power of two,
//! `s_c = 2^⌊log2 max(max_i |v_i,c|, m/16)⌋` with m the largest of the three maxima (the
//! floor keeps a coordinate in which the triangle is flat, say y = 0 for a floor, at an
//! offset of many ulps of the triangle's other coordinates, which the traversal's ray-space
//! shear mixes in). The absolute branch then applies below |p_c| < s_c/32 with an offset of
//! s_c/65536: for a triangle of unit size that is exactly Wächter and Binder's constants,
//! and scaling a scene by 2^k scales every offset by 2^k, bit for bit.
//!
//! Storage: the three biased f32 exponents of s (8 bits each) in one u32, so the offset costs
//! no memory: the GPU's triangle record had a free word.

use glam::Vec3;

/// The triangle's per-coordinate offset scales, packed: bits 0–7, 8–15 and 16–23 are the
/// biased f32 exponents of s_x, s_y, s_z (0 where the triangle is all zero).
pub fn offset_scale_bits(v: [Vec3; 3]) -> u32 {
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    let floor = m.max_element() / 16.0;
    let mut bits = 0;
    for c in 0..3 {
        let s = m[c].max(floor);
        let exponent = if s.is_finite() {
            s.to_bits() >> 23 & 0xff
        } else {
            0xfe
        };
        bits |= exponent << (8 * c);
    }
    bits
}

/// The scales s = (s_x, s_y, s_z) that [`offset_scale_bits`] packed (powers of two or 0).
pub fn offset_scale_decode(bits: u32) -> Vec3 {
    let s = |c: u32| f32::from_bits((bits >> (8 * c) & 0xff) << 23);
    Vec3::new(s(0), s(1), s(2))
}

/// p moved off its surface along n, the geometric normal on the side the new ray leaves
/// from: 16 ulps per coordinate, or s_c/65536·n_c where |p_c| < s_c/32.
pub fn offset_ray_origin(p: Vec3, n: Vec3, scale: Vec3) -> Vec3 {
    let mut out = [0.0f32; 3];
    for i in 0..3 {
        let of = (16.0 * n[i]) as i32;
        let bits = p[i].to_bits() as i32;
        let moved = f32::from_bits(if p[i] < 0.0 {
            bits.wrapping_sub(of)
        } else {
            bits.wrapping_add(of)
        } as u32);
        out[i] = if p[i].abs() < scale[i] / 32.0 {
            p[i] + scale[i] / 65536.0 * n[i]
        } else {
            moved
        };
    }
    Vec3::from_array(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box_floor() -> [Vec3; 3] {
        [
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(1.0, -1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
        ]
    }

    #[test]
    fn a_unit_triangle_gets_the_ray_tracing_gems_constants() {
        let s = offset_scale_decode(offset_scale_bits(unit_box_floor()));
        assert_eq!(s, Vec3::ONE);
        let q = offset_ray_origin(Vec3::new(0.01, -1.0, 0.3), Vec3::Y, s);
        // y is far from 0: 16 ulps; x and z do not move along n = +y.
        assert_eq!(q.y.to_bits(), (-1.0f32).to_bits() - 16);
        assert_eq!((q.x, q.z), (0.01, 0.3));
        let q = offset_ray_origin(Vec3::new(0.01, 0.0, 0.3), Vec3::Y, s);
        assert_eq!(q.y, 1.0 / 65536.0);
    }

    #[test]
    fn scaling_by_a_power_of_two_scales_the_offsets_exactly() {
        let p = Vec3::new(0.01, 0.004, -0.6);
        let n = Vec3::new(0.36, 0.48, 0.8);
        let base = offset_ray_origin(
            p,
            n,
            offset_scale_decode(offset_scale_bits(unit_box_floor())),
        );
        for k in [-20, -10, -1, 3, 12] {
            let f = 2f32.powi(k);
            let tri = unit_box_floor().map(|v| v * f);
            let q = offset_ray_origin(p * f, n, offset_scale_decode(offset_scale_bits(tri)));
            assert_eq!(q, base * f, "scale 2^{k}");
        }
    }

    #[test]
    fn the_offset_follows_the_triangle_not_the_distance_from_the_origin() {
        // A box 2e-3 wide: the offset near the origin is 1e-3 of what the unit box gets,
        // where the old absolute 2^-16 was 1.5% of the box.
        let tri = unit_box_floor().map(|v| v * 1e-3);
        let s = offset_scale_decode(offset_scale_bits(tri));
        let q = offset_ray_origin(Vec3::new(0.0, 0.0, 0.0), Vec3::Y, s);
        assert!(q.y > 0.0 && q.y < 1e-3 / 65536.0, "{q}");
        // A flat coordinate (y = 0 everywhere) keeps 1/16 of the largest one.
        let flat = [
            Vec3::new(-8.0, 0.0, 0.0),
            Vec3::new(8.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 8.0),
        ];
        assert_eq!(
            offset_scale_decode(offset_scale_bits(flat)),
            Vec3::new(8.0, 0.5, 8.0)
        );
        assert_eq!(offset_scale_bits([Vec3::ZERO; 3]), 0);
    }

    #[test]
    fn offset_moves_points_off_the_surface_on_the_normal_side() {
        let n = Vec3::new(0.0, 1.0, 0.0);
        let s = Vec3::ONE;
        for p in [
            Vec3::new(0.3, -0.7, 2.0),
            Vec3::new(-5.0, 5.0, 0.001),
            Vec3::new(0.0, 0.0, 0.0),
        ] {
            let q = offset_ray_origin(p, n, s);
            assert!(q.y > p.y && q.x == p.x && q.z == p.z, "{p} -> {q}");
            let q = offset_ray_origin(p, -n, s);
            assert!(q.y < p.y, "{p} -> {q}");
        }
    }
}
