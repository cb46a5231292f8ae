//! The byte level of glTF import: the GLB container, buffers (GLB chunk, data: URIs,
//! files), and range-checked reads of accessor components. Every offset is checked against
//! the real data before it is read, so a malformed file is an error, never a panic.

use super::gltf_import::{Res, SUPPORTED_EXTENSIONS};
use super::gltf_uris::UriSource;
use super::limits::{SizeLimits, SizeNeed, check_scene_size};
use gltf::accessor::DataType;
use gltf::json::validation::Validate;

/// Parses the JSON (or GLB container), checks the required extensions, validates the document.
pub(super) fn parse_document(label: &str, bytes: &[u8]) -> Res<(gltf::Document, Option<Vec<u8>>)> {
    if bytes.starts_with(b"glTF") {
        // The gltf crate subtracts before it checks; check the header ourselves.
        let field = |o: usize| {
            bytes
                .get(o..o + 4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        match (field(4), field(8)) {
            (Some(2), Some(len)) if len >= 20 && len as usize <= bytes.len() => {}
            (Some(2), Some(len)) => {
                return Err(format!(
                    "GLB header declares {len} bytes but the file has {} bytes",
                    bytes.len()
                ));
            }
            (Some(v), _) => return Err(format!("GLB version {v} is not supported (only 2)")),
            _ => return Err("truncated GLB header".into()),
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| format!("cannot parse the file as glTF: {e}"))?;
    let blob = gltf.blob;
    let mut root = gltf.document.into_json();
    let required = std::mem::take(&mut root.extensions_required);
    for ext in &required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(format!(
                "required extension '{ext}' is not supported (supported: {})",
                SUPPORTED_EXTENSIONS.join(", ")
            ));
        }
    }
    for ext in &root.extensions_used {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            log::warn!("{label}: extension '{ext}' is not supported and is ignored");
        }
    }
    // gltf-json's validation indexes the POSITION accessor without checking it exists.
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim
                .attributes
                .values()
                .find(|a| a.value() >= root.accessors.len())
            {
                let mesh = quoted(mesh.name.as_deref(), "mesh", mi);
                return Err(format!(
                    "{mesh} primitive {pi}: accessor {} does not exist",
                    a.value()
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |path, err| {
        let path = path().to_string();
        // Tolerate POSITION accessors without min/max: we compute the bounds ourselves.
        let missing_bounds = matches!(err, gltf::json::validation::Error::Missing)
            && (path.ends_with(".min") || path.ends_with(".max"));
        if !missing_bounds {
            errors.push(format!("{path}: {err}"));
        }
    });
    if !errors.is_empty() {
        errors.truncate(8);
        return Err(format!("invalid glTF: {}", errors.join("; ")));
    }
    Ok((gltf::Document::from_json_without_validation(root), blob))
}

pub(super) fn buffer_label(b: &gltf::Buffer) -> String {
    match b.name() {
        Some(n) => format!("buffer {} ('{n}')", b.index()),
        None => format!("buffer {}", b.index()),
    }
}

/// Reads every buffer, after checking that their declared byteLengths together stay under the
/// loader's cap. Each buffer must hold at least its byteLength (the excess is cut off).
pub(super) fn load_buffers(
    doc: &gltf::Document,
    blob: Option<Vec<u8>>,
    resolve: &dyn UriSource,
) -> Res<Vec<Vec<u8>>> {
    let labels: Vec<String> = doc.buffers().map(|b| buffer_label(&b)).collect();
    let needs: Vec<SizeNeed> = doc
        .buffers()
        .zip(&labels)
        .map(|(b, what)| SizeNeed::new(what, b.length() as u64, 1))
        .collect();
    check_scene_size(&needs, &SizeLimits::declared_buffers())
        .map_err(|e| format!("declared byteLength: {e}"))?;
    let mut out = Vec::new();
    for (b, what) in doc.buffers().zip(labels) {
        let mut data = match b.source() {
            // Only the declared bytes are copied, however many buffers point at the chunk.
            gltf::buffer::Source::Bin => match &blob {
                Some(blob) => blob.get(..b.length()).unwrap_or(blob).to_vec(),
                None => {
                    return Err(format!(
                        "{what} has no uri and the file has no GLB BIN chunk"
                    ));
                }
            },
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                decode_data_uri(uri).map_err(|e| format!("{what}: bad data: URI: {e}"))?
            }
            gltf::buffer::Source::Uri(uri) => resolve
                .buffer(&percent_decode(uri), b.length() as u64)
                .map_err(|e| format!("{what}: {e}"))?,
        };
        if data.len() < b.length() {
            return Err(format!(
                "{what} declares byteLength {} but only {} bytes are available (truncated?)",
                b.length(),
                data.len()
            ));
        }
        data.truncate(b.length());
        out.push(data);
    }
    Ok(out)
}

/// Decodes `data:[<mediatype>][;base64],<data>`.
pub(super) fn decode_data_uri(uri: &str) -> Res<Vec<u8>> {
    let (header, payload) = uri["data:".len()..]
        .split_once(',')
        .ok_or("no ',' after the media type")?;
    if header.ends_with(";base64") {
        base64_decode(payload)
    } else {
        Ok(percent_decode(payload).into_bytes())
    }
}

/// Standard (and URL-safe) base64, padding optional, whitespace ignored.
pub(super) fn base64_decode(s: &str) -> Res<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (i, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return Err(format!("invalid base64 character {:?} at {i}", c as char)),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

/// Decodes `%XX` escapes (invalid escapes are kept as they are).
pub fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && let (Some(h), Some(l)) = (
                b.get(i + 1).and_then(|&c| hex(c)),
                b.get(i + 2).and_then(|&c| hex(c)),
            )
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

pub(super) fn quoted(name: Option<&str>, kind: &str, index: usize) -> String {
    match name {
        Some(n) => format!("{kind} '{n}'"),
        None => format!("{kind} {index}"),
    }
}

pub(super) fn component_size(dt: DataType) -> usize {
    match dt {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component as f32, normalised per the glTF rules when `normalized`.
pub(super) fn read_float(b: &[u8], dt: DataType, normalized: bool) -> f32 {
    let (v, max) = match dt {
        DataType::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::U8 => (f32::from(b[0]), 255.0),
        DataType::I8 => (f32::from(b[0] as i8), 127.0),
        DataType::U16 => (f32::from(u16::from_le_bytes([b[0], b[1]])), 65535.0),
        DataType::I16 => (f32::from(i16::from_le_bytes([b[0], b[1]])), 32767.0),
        DataType::U32 => (read_uint(b) as f32, u32::MAX as f32),
    };
    if normalized { (v / max).max(-1.0) } else { v }
}

pub(super) fn read_uint(b: &[u8]) -> u32 {
    match b.len() {
        1 => u32::from(b[0]),
        2 => u32::from(u16::from_le_bytes([b[0], b[1]])),
        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// Checks that `count` elements of `elem` bytes, `stride` apart, starting at `offset`, fit in
/// `len` bytes.
pub(super) fn check_range(
    offset: usize,
    stride: usize,
    elem: usize,
    count: usize,
    len: usize,
) -> Res<()> {
    if count == 0 {
        return Ok(());
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(offset))
        .and_then(|x| x.checked_add(elem));
    match end {
        Some(end) if end <= len => Ok(()),
        Some(end) => Err(format!(
            "needs bytes {offset}..{end} but only {len} are available"
        )),
        None => Err("byte range overflows".into()),
    }
}
