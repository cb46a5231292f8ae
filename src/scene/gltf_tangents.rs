//! Tangent frames for normal maps: TANGENT transformed to world space where the file gives it,
//! MikkTSpace tangents (the `mikktspace` crate, the reference algorithm that glTF names)
//! where it does not. Stored per triangle corner, so the split corners MikkTSpace makes at
//! UV seams and mirrored halves keep their own frames.
//!
//! How well the crate fits: it is a mechanical translation of the C reference, so its
//! tangents match what bakers produce, but it indexes out of bounds (a panic, found by the
//! fuzzer) when all of a primitive's positions coincide along their longest axis, where its
//! spatial hash divides 0 by 0. Such primitives (no area, nothing to normal-map) are not
//! given to it; they keep the unperturbed shading normal.

use super::*;

/// One primitive's well-formed triangles (`faces`: scene triangle indices) as MikkTSpace
/// sees them. Every callback checks its indices: the translated C calls back with
/// out-of-range ones on degenerate input (found by the fuzzer).
struct Corners<'a> {
    scene: &'a Scene,
    faces: Vec<usize>,
    texcoord: usize,
    out: Vec<[Vec4; 3]>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> Option<usize> {
        let t = self.scene.triangles.get(*self.faces.get(face)?)?;
        Some(*t.indices.get(vert)? as usize)
    }

    fn uv(&self, v: usize) -> Vec2 {
        self.scene
            .attributes
            .get(v)
            .map_or(Vec2::ZERO, |a| a.uv[self.texcoord])
    }
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.faces.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert)
            .map_or([0.0; 3], |v| self.scene.positions[v].to_array())
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert)
            .map_or([0.0, 0.0, 1.0], |v| self.scene.normals[v].to_array())
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.vertex(face, vert).map_or(Vec2::ZERO, |v| self.uv(v));
        // MikkTSpace expects v up (OpenGL); glTF's v points down the image, and a normal
        // map's green channel points up it.
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        if let Some(slot) = self.out.get_mut(face).and_then(|f| f.get_mut(vert)) {
            *slot = Vec4::from_array(tangent);
        }
    }
}

impl Importer<'_> {
    /// Appends the tangents of the triangles from `first` on (one primitive, whose vertices
    /// start at `base`): from `given` (TANGENT in the primitive's space, its world transform
    /// and whether that mirrors), or generated.
    pub(super) fn add_tangents(
        &mut self,
        first: usize,
        base: usize,
        texcoord: usize,
        given: Option<&(Vec<Vec4>, Mat4, bool)>,
    ) {
        self.s.tangents.resize(first, [Vec4::ZERO; 3]);
        let count = self.s.triangles.len() - first;
        if let Some((tangents, world, flip)) = given {
            let linear = Mat3::from_mat4(*world);
            let sign = if *flip { -1.0 } else { 1.0 };
            for t in &self.s.triangles[first..] {
                self.s.tangents.push(t.indices.map(|i| {
                    let g = tangents[i as usize - base];
                    let w = if g.w < 0.0 { -sign } else { sign };
                    unit(linear * g.truncate()).map_or(Vec4::ZERO, |t| t.extend(w))
                }));
            }
            return;
        }
        // Only triangles with area in both position and texture space have a tangent frame.
        let mut corners = Corners {
            scene: &self.s,
            faces: Vec::new(),
            texcoord,
            out: Vec::new(),
        };
        let mut bounds = Aabb::EMPTY;
        for (k, t) in self.s.triangles[first..].iter().enumerate() {
            let [a, b, c] = t.indices.map(|i| self.s.positions[i as usize]);
            let [ta, tb, tc] = t.indices.map(|i| corners.uv(i as usize));
            let area = (b - a).cross(c - a).length();
            let uv_area = (tb - ta).perp_dot(tc - ta);
            if area > 0.0 && area.is_finite() && uv_area != 0.0 && uv_area.is_finite() {
                corners.faces.push(first + k);
                [a, b, c].iter().for_each(|&p| bounds.grow(p));
            }
        }
        corners.out = vec![[Vec4::ZERO; 3]; corners.faces.len()];
        let extent = bounds.extent().max_element();
        let ok = !corners.faces.is_empty()
            && extent > 0.0
            && extent.is_finite()
            && mikktspace::generate_tangents(&mut corners);
        if !ok && !corners.faces.is_empty() {
            log::warn!(
                "{}: tangents could not be generated for a normal-mapped primitive; its normal map is ignored",
                self.label
            );
        }
        let mut out = vec![[Vec4::ZERO; 3]; count];
        if ok {
            for (&f, t) in corners.faces.iter().zip(&corners.out) {
                out[f - first] = *t;
            }
        }
        self.s.tangents.extend(out);
    }
}
