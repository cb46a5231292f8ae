//! Reading glTF accessors and buffer views for the importer, every byte range checked
//! against the real buffer before it is read (dense data, then sparse substitutions).

use super::*;

impl Importer<'_> {
    /// The bytes of a buffer view, checked against its buffer.
    pub(super) fn view_bytes(&self, view: &gltf::buffer::View) -> Res<&[u8]> {
        let buf = &self.buffers[view.buffer().index()];
        check_range(view.offset(), 0, view.length(), 1, buf.len()).map_err(|e| {
            format!(
                "bufferView {} (buffer {}): {e}",
                view.index(),
                view.buffer().index()
            )
        })?;
        Ok(&buf[view.offset()..view.offset() + view.length()])
    }

    /// Reads all elements of an accessor (dense part, then sparse substitutions), after checking
    /// every byte range. `decode` gets exactly `accessor.size()` bytes.
    pub(super) fn read_accessor<T: Copy>(
        &self,
        acc: &gltf::Accessor,
        what: &str,
        zero: T,
        decode: &dyn Fn(&[u8]) -> T,
    ) -> Res<Vec<T>> {
        let ctx = format!("accessor {} ({what})", acc.index());
        let elem = acc.size();
        let count = acc.count();
        let mut out = match acc.view() {
            None if count > MAX_ZERO_ACCESSOR => {
                return Err(format!("{ctx}: {count} elements without a bufferView"));
            }
            None => vec![zero; count],
            Some(view) => {
                let data = self.view_bytes(&view).map_err(|e| format!("{ctx}: {e}"))?;
                let stride = view.stride().unwrap_or(elem);
                if stride < elem {
                    return Err(format!(
                        "{ctx}: byteStride {stride} is smaller than the element size {elem}"
                    ));
                }
                let off = acc.offset();
                check_range(off, stride, elem, count, data.len())
                    .map_err(|e| format!("{ctx}: bufferView {}: {e}", view.index()))?;
                (0..count)
                    .map(|i| decode(&data[off + i * stride..off + i * stride + elem]))
                    .collect()
            }
        };
        if let Some(sparse) = &self.doc.as_json().accessors[acc.index()].sparse {
            let n = sparse.count.0 as usize;
            let isize = match sparse.indices.component_type {
                Checked::Valid(t) => component_size(t.0),
                Checked::Invalid => return Err(format!("{ctx}: invalid sparse index type")),
            };
            let view = |i: usize| {
                self.doc
                    .views()
                    .nth(i)
                    .ok_or_else(|| format!("{ctx}: sparse bufferView {i} does not exist"))
            };
            let idata = self.view_bytes(&view(sparse.indices.buffer_view.value())?)?;
            let vdata = self.view_bytes(&view(sparse.values.buffer_view.value())?)?;
            let (ioff, voff) = (
                sparse.indices.byte_offset.0 as usize,
                sparse.values.byte_offset.0 as usize,
            );
            check_range(ioff, isize, isize, n, idata.len())
                .and_then(|_| check_range(voff, elem, elem, n, vdata.len()))
                .map_err(|e| format!("{ctx}: sparse data: {e}"))?;
            for k in 0..n {
                let i = read_uint(&idata[ioff + k * isize..ioff + (k + 1) * isize]) as usize;
                let slot = out.get_mut(i).ok_or_else(|| {
                    format!("{ctx}: sparse index {i} out of range ({count} elements)")
                })?;
                *slot = decode(&vdata[voff + k * elem..voff + (k + 1) * elem]);
            }
        }
        Ok(out)
    }

    pub(super) fn read_vec3s(&self, acc: &gltf::Accessor, what: &str) -> Res<Vec<Vec3>> {
        if acc.dimensions() != Dimensions::Vec3 {
            return Err(format!(
                "accessor {} ({what}): type {:?}, expected VEC3",
                acc.index(),
                acc.dimensions()
            ));
        }
        let (dt, norm) = (acc.data_type(), acc.normalized());
        let cs = component_size(dt);
        self.read_accessor(acc, what, Vec3::ZERO, &|b| {
            Vec3::new(
                read_float(&b[..cs], dt, norm),
                read_float(&b[cs..2 * cs], dt, norm),
                read_float(&b[2 * cs..], dt, norm),
            )
        })
    }

    /// Reads a VEC2, VEC3 or VEC4 accessor (any component type, normalised or not) into
    /// Vec4s, the missing components filled from `fill`.
    pub(super) fn read_vecs(
        &self,
        acc: &gltf::Accessor,
        what: &str,
        allowed: &[Dimensions],
        fill: Vec4,
    ) -> Res<Vec<Vec4>> {
        let dims = acc.dimensions();
        if !allowed.contains(&dims) {
            return Err(format!(
                "accessor {} ({what}): type {dims:?}, expected one of {allowed:?}",
                acc.index()
            ));
        }
        let n = dims.multiplicity();
        let (dt, norm) = (acc.data_type(), acc.normalized());
        let cs = component_size(dt);
        self.read_accessor(acc, what, fill, &|b| {
            let mut v = fill;
            for i in 0..n {
                v[i] = read_float(&b[i * cs..(i + 1) * cs], dt, norm);
            }
            v
        })
    }

    /// TEXCOORD_0/1 and COLOR_0 of a primitive, or None when it has none of them.
    pub(super) fn read_vertex_attributes(
        &self,
        prim: &gltf::Primitive,
        here: &str,
        nverts: usize,
    ) -> Res<Option<Vec<VertexAttributes>>> {
        let mut out: Option<Vec<VertexAttributes>> = None;
        let read =
            |semantic: Semantic, dims: &[Dimensions], fill: Vec4| -> Res<Option<Vec<Vec4>>> {
                let Some(acc) = prim.get(&semantic) else {
                    return Ok(None);
                };
                let what = format!("{semantic:?} of {here}");
                let v = self.read_vecs(&acc, &what, dims, fill)?;
                if v.len() != nverts {
                    return Err(format!(
                        "accessor {} ({what}): {} elements for {nverts} positions",
                        acc.index(),
                        v.len()
                    ));
                }
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(format!(
                        "accessor {} ({what}): element {i} is not finite",
                        acc.index()
                    ));
                }
                Ok(Some(v))
            };
        for set in 0..2u32 {
            if let Some(uv) = read(Semantic::TexCoords(set), &[Dimensions::Vec2], Vec4::ZERO)? {
                let a = out.get_or_insert_with(|| vec![VertexAttributes::default(); nverts]);
                a.iter_mut()
                    .zip(uv)
                    .for_each(|(a, t)| a.uv[set as usize] = Vec2::new(t.x, t.y));
            }
        }
        let color_dims = [Dimensions::Vec3, Dimensions::Vec4];
        if let Some(c) = read(Semantic::Colors(0), &color_dims, Vec4::ONE)? {
            let a = out.get_or_insert_with(|| vec![VertexAttributes::default(); nverts]);
            a.iter_mut()
                .zip(c)
                .for_each(|(a, c)| a.color = c.clamp(Vec4::ZERO, Vec4::ONE));
        }
        Ok(out)
    }

    /// TANGENT of a primitive that has NORMAL (glTF: without normals, tangents are ignored).
    pub(super) fn read_tangents(
        &self,
        prim: &gltf::Primitive,
        here: &str,
        nverts: usize,
    ) -> Res<Option<Vec<Vec4>>> {
        let (Some(acc), Some(_)) = (prim.get(&Semantic::Tangents), prim.get(&Semantic::Normals))
        else {
            return Ok(None);
        };
        let what = format!("TANGENT of {here}");
        let t = self.read_vecs(&acc, &what, &[Dimensions::Vec4], Vec4::ZERO)?;
        if t.len() != nverts {
            return Err(format!(
                "accessor {} ({what}): {} tangents for {nverts} positions",
                acc.index(),
                t.len()
            ));
        }
        Ok(Some(t))
    }

    pub(super) fn read_indices(&self, acc: &gltf::Accessor, what: &str) -> Res<Vec<u32>> {
        let dt = acc.data_type();
        if acc.dimensions() != Dimensions::Scalar
            || !matches!(dt, DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(format!(
                "accessor {} ({what}): indices must be unsigned scalars, found {:?} {dt:?}",
                acc.index(),
                acc.dimensions()
            ));
        }
        self.read_accessor(acc, what, 0, &read_uint)
    }
}
