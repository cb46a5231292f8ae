//! The wgpu instance, adapter, device and queue that every pass runs on.
//!
//! A hardware adapter is preferred; any adapter (Mesa's lavapipe on a machine without a GPU)
//! is the fallback, and `--adapter NAME` picks one by a substring of its name.

use anyhow::{Context, Result, bail};
use std::sync::{Arc, Mutex};

/// Everything needed to create and run GPU work. Clones share the same device.
#[derive(Clone)]
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Whether timestamp queries inside compute passes are available (per-pass GPU times).
    pub has_timestamps: bool,
    /// Device loss and GPU errors reported by wgpu, checked after each submission.
    pub health: DeviceHealth,
}

/// What wgpu reported as going wrong with the device: its loss (a driver reset, a removed
/// GPU, `Device::destroy`) or an error outside an error scope. wgpu's default is to panic on
/// the latter; a renderer should instead stop, keep what it has, and say what happened.
#[derive(Clone, Default)]
pub struct DeviceHealth {
    first_problem: Arc<Mutex<Option<String>>>,
}

impl DeviceHealth {
    /// Installs the device-lost callback and the uncaptured-error handler on `device`.
    pub fn watch(device: &wgpu::Device) -> DeviceHealth {
        let health = DeviceHealth::default();
        let lost = health.clone();
        device.set_device_lost_callback(move |reason, message| {
            let detail = if message.is_empty() {
                String::new()
            } else {
                format!(": {message}")
            };
            lost.record_loss(format!("the GPU device was lost ({reason:?}){detail}"));
        });
        let errors = health.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            errors.record(format!("GPU error: {}", describe(&error)));
        }));
        health
    }

    /// Records a GPU error (the first one is kept).
    pub fn record(&self, problem: String) {
        log::error!("{problem}");
        let mut slot = self.first_problem.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(problem);
    }

    /// A loss is the cause of the errors that come before its report (work on a destroyed
    /// device fails before the lost callback runs), so it replaces them.
    fn record_loss(&self, problem: String) {
        log::error!("{problem}");
        let mut slot = self.first_problem.lock().unwrap_or_else(|p| p.into_inner());
        if !slot
            .as_deref()
            .is_some_and(|p| p.starts_with("the GPU device was lost"))
        {
            *slot = Some(problem);
        }
    }

    /// The first problem reported, if any.
    pub fn problem(&self) -> Option<String> {
        self.first_problem
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Fails with the first problem reported, if any.
    pub fn check(&self) -> Result<()> {
        match self.problem() {
            Some(p) => bail!("{p}"),
            None => Ok(()),
        }
    }
}

const NO_ADAPTER_HELP: &str = "no GPU adapter found. Install any Vulkan, Metal or DX12 GPU driver, \
or Mesa's software Vulkan driver lavapipe (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)";

impl GpuContext {
    /// Opens a device. `adapter_name` selects by a case-insensitive substring of the adapter
    /// name; otherwise a hardware adapter is preferred over a software one.
    pub fn new(adapter_name: Option<&str>) -> Result<GpuContext> {
        // WGPU_BACKEND and the other standard wgpu variables may restrict the backends.
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        if adapters.is_empty() {
            bail!("{NO_ADAPTER_HELP}");
        }
        let adapter = match adapter_name {
            Some(name) => {
                let needle = name.to_lowercase();
                let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&needle))
                    .with_context(|| {
                        format!(
                            "no adapter matches --adapter '{name}'; available: {}",
                            names.join(", ")
                        )
                    })?
            }
            None => pick_preferred(adapters),
        };
        let info = adapter.get_info();
        log::info!(
            "adapter: {} ({:?}, {:?}), driver: {} {}",
            info.name,
            info.device_type,
            info.backend,
            info.driver,
            info.driver_info
        );

        // The adapter's own limits: buffers are sized from them, never from guesses.
        let limits = adapter.limits();
        Self::open(instance, adapter, limits)
    }

    /// A second context on the same adapter whose device has `limits` (at most the
    /// adapter's), for tests that need a device with smaller limits than the adapter's.
    pub fn with_limits(&self, limits: wgpu::Limits) -> Result<GpuContext> {
        Self::open(self.instance.clone(), self.adapter.clone(), limits)
    }

    /// A context over a device opened elsewhere (the web page's, which eframe opens on the
    /// browser's WebGPU adapter with the adapter's limits).
    pub fn from_existing(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> GpuContext {
        let health = DeviceHealth::watch(&device);
        GpuContext {
            health,
            info: adapter.get_info(),
            has_timestamps: device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            instance,
            adapter,
            device,
            queue,
        }
    }

    fn open(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
        limits: wgpu::Limits,
    ) -> Result<GpuContext> {
        let info = adapter.get_info();
        let wanted = wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::SHADER_FLOAT32_ATOMIC
            | wgpu::Features::PIPELINE_CACHE;
        let features = adapter.features() & wanted;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("bidir"),
            required_features: features,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .with_context(|| format!("cannot open a device on adapter '{}'", info.name))?;
        let health = DeviceHealth::watch(&device);
        Ok(GpuContext {
            health,
            instance,
            adapter,
            device,
            queue,
            has_timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            info,
        })
    }

    /// The adapter name, for logs and stats.
    pub fn adapter_label(&self) -> String {
        self.info.name.clone()
    }

    /// "driver driver_info", for logs and stats.
    pub fn driver_label(&self) -> String {
        format!("{} {}", self.info.driver, self.info.driver_info)
            .trim()
            .to_string()
    }

    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Blocks until all submitted work is done.
    pub fn wait_idle(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the GPU")?;
        Ok(())
    }
}

/// A wgpu error with its full description (its Display is only the kind: "Validation Error").
pub fn describe(error: &wgpu::Error) -> String {
    match error {
        wgpu::Error::Validation { description, .. } | wgpu::Error::Internal { description, .. } => {
            description.trim().to_string()
        }
        other => other.to_string(),
    }
}

fn pick_preferred(adapters: Vec<wgpu::Adapter>) -> wgpu::Adapter {
    let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    adapters
        .into_iter()
        .min_by_key(rank)
        .expect("caller checked that the list is not empty")
}
