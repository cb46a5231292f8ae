//! The driver's pipeline cache on disk, where the adapter has one (wgpu's PIPELINE_CACHE,
//! Vulkan only). Compiled pipelines of earlier runs, for any feature set, are then loaded
//! instead of compiled again. The file lives in `$BIDIR_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/bidir`, else `~/.cache/bidir`, named by wgpu's key for the adapter;
//! `BIDIR_PIPELINE_CACHE=off` disables it.

use super::GpuContext;
use std::path::PathBuf;

pub struct DiskPipelineCache {
    pub cache: wgpu::PipelineCache,
    file: PathBuf,
}

fn cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("BIDIR_CACHE_DIR") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("bidir"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("bidir"))
}

impl DiskPipelineCache {
    /// The cache for `ctx`'s adapter, seeded from disk; None where the adapter has no
    /// pipeline cache or it is switched off.
    pub fn open(ctx: &GpuContext) -> Option<DiskPipelineCache> {
        if std::env::var("BIDIR_PIPELINE_CACHE").is_ok_and(|v| v == "off")
            || !ctx
                .device
                .features()
                .contains(wgpu::Features::PIPELINE_CACHE)
        {
            return None;
        }
        let key = wgpu::util::pipeline_cache_key(&ctx.info)?;
        let file = cache_dir()?.join(key);
        let data = std::fs::read(&file).ok();
        // SAFETY: the data was written by `save` from `PipelineCache::get_data` for an adapter
        // with the same cache key; the driver validates its header and, with `fallback`,
        // starts empty when it does not match (another driver version, a damaged file).
        let cache = unsafe {
            ctx.device
                .create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some("bidir pipelines"),
                    data: data.as_deref(),
                    fallback: true,
                })
        };
        Some(DiskPipelineCache { cache, file })
    }

    /// Writes the cache back (atomically, by rename). Failure only costs compile time
    /// next run, so it is logged, not returned.
    pub fn save(&self) {
        let Some(data) = self.cache.get_data() else {
            return;
        };
        let write = || -> std::io::Result<()> {
            if let Some(dir) = self.file.parent() {
                std::fs::create_dir_all(dir)?;
            }
            let tmp = self
                .file
                .with_extension(format!("tmp{}", std::process::id()));
            std::fs::write(&tmp, &data)?;
            std::fs::rename(&tmp, &self.file)
        };
        if let Err(e) = write() {
            log::debug!("pipeline cache not saved to {}: {e}", self.file.display());
        }
    }
}
