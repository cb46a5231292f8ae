//! Where the external URIs of a glTF file (buffers and images) are read from, and the rule for
//! untrusted scenes: a URI may not leave the scene's folder unless
//! [`LoadOptions::allow_outside_paths`](super::LoadOptions::allow_outside_paths) is set.
//!
//! A URI leaves the folder when it is absolute, when its `..` components climb above the
//! folder, or when it resolves (through symlinks) to a file whose canonical path is not under
//! the folder's canonical path. `data:` URIs never reach this module.

use std::io::Read;
use std::path::{Component, Path, PathBuf};

use super::gltf_import::Res;

/// The source of the external URIs of one glTF file.
pub(super) trait UriSource {
    /// The bytes of an external buffer; at most `max_bytes` are read (the declared byteLength).
    fn buffer(&self, uri: &str, max_bytes: u64) -> Res<Vec<u8>>;
    /// Checks an external image URI against the rules without reading it (textures are not
    /// loaded yet, so nothing is read).
    fn check_image(&self, uri: &str) -> Res<()>;
}

/// URIs resolved by the caller of `load_gltf_from_memory`, which owns the policy.
pub(super) struct MemorySource<'a>(pub &'a dyn Fn(&str) -> Option<Vec<u8>>);

impl UriSource for MemorySource<'_> {
    fn buffer(&self, uri: &str, _max_bytes: u64) -> Res<Vec<u8>> {
        (self.0)(uri).ok_or_else(|| format!("external buffer '{uri}' not found"))
    }

    fn check_image(&self, _uri: &str) -> Res<()> {
        Ok(())
    }
}

/// URIs relative to the folder of a scene file on disk.
pub(super) struct SceneFolder {
    dir: PathBuf,
    allow_outside: bool,
}

impl SceneFolder {
    /// The folder that holds `scene_file`.
    pub(super) fn of(scene_file: &Path, allow_outside: bool) -> Self {
        let dir = match scene_file.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        SceneFolder { dir, allow_outside }
    }

    /// The file `uri` names. Refused when it leaves the folder (unless allowed); a file that
    /// does not exist is returned as it is, for the read to report.
    pub(super) fn locate(&self, uri: &str) -> Res<PathBuf> {
        if uri.contains("://") {
            return Err(format!(
                "uri '{uri}': only relative paths and data: URIs are supported"
            ));
        }
        let file = self.dir.join(uri);
        if self.allow_outside {
            return Ok(file);
        }
        let refuse = |why: String| {
            Err(format!(
                "uri '{uri}' {why}, outside the scene's folder {}; refused \
                 (--allow-outside-paths reads it anyway)",
                self.dir.display()
            ))
        };
        if let Some(why) = lexical_escape(Path::new(uri)) {
            return refuse(why.into());
        }
        // Symlinks: compare canonical paths. Only files that exist can be resolved.
        if let (Ok(dir), Ok(real)) = (self.dir.canonicalize(), file.canonicalize())
            && !real.starts_with(&dir)
        {
            return refuse(format!("resolves to {}", real.display()));
        }
        Ok(file)
    }
}

impl UriSource for SceneFolder {
    fn buffer(&self, uri: &str, max_bytes: u64) -> Res<Vec<u8>> {
        let file = self.locate(uri)?;
        read_capped(&file, max_bytes)
            .map_err(|e| format!("cannot read '{uri}' ({}): {e}", file.display()))
    }

    fn check_image(&self, uri: &str) -> Res<()> {
        self.locate(uri).map(|_| ())
    }
}

/// Applies the rules to every external image URI of the document (`data:` URIs are fine).
pub(super) fn check_image_uris(doc: &gltf::Document, src: &dyn UriSource) -> Res<()> {
    // From the JSON: gltf's Image::source() panics on an image with neither uri nor
    // bufferView (found by the fuzzer), which validation lets through.
    for (i, image) in doc.as_json().images.iter().enumerate() {
        if let Some(uri) = &image.uri
            && !uri.starts_with("data:")
        {
            let what = super::gltf_data::quoted(image.name.as_deref(), "image", i);
            src.check_image(&super::gltf_data::percent_decode(uri))
                .map_err(|e| format!("{what}: {e}"))?;
        }
    }
    Ok(())
}

/// Why a relative path climbs out of its folder without looking at the disk, if it does.
fn lexical_escape(p: &Path) -> Option<&'static str> {
    let mut depth = 0usize;
    for c in p.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => return Some("is an absolute path"),
            Component::CurDir => {}
            Component::ParentDir if depth == 0 => return Some("climbs above the folder"),
            Component::ParentDir => depth -= 1,
            Component::Normal(_) => depth += 1,
        }
    }
    None
}

/// Reads at most `max_bytes` of a regular file. Devices, FIFOs and folders are refused, so a
/// URI can neither block the loader nor stream without end.
pub(super) fn read_capped(file: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let f = std::fs::File::open(file)?;
    let meta = f.metadata()?;
    if !meta.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    let expect = meta.len().min(max_bytes);
    let mut out = Vec::with_capacity(usize::try_from(expect).unwrap_or(0));
    f.take(max_bytes).read_to_end(&mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lexical_escapes() {
        let esc = |s: &str| lexical_escape(Path::new(s));
        assert_eq!(esc("a.bin"), None);
        assert_eq!(esc("sub/../a.bin"), None);
        assert_eq!(esc("./sub/./a.bin"), None);
        assert_eq!(esc("../a.bin"), Some("climbs above the folder"));
        assert_eq!(esc("sub/../../a.bin"), Some("climbs above the folder"));
        assert_eq!(esc("/etc/passwd"), Some("is an absolute path"));
    }
}
