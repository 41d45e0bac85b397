//! The adapter policy and the device.
//!
//! `GpuContext::new` follows the environment the way wgpu's own tools do: `WGPU_BACKEND` picks
//! the backends (e.g. `vulkan`), `WGPU_ADAPTER_NAME` a case-insensitive substring of the
//! adapter's name (e.g. `llvmpipe`). Without a name it takes wgpu's default adapter
//! (`initialize_adapter_from_env_or_default`). A name that matches no adapter is an error that
//! lists the adapters there are, never a silent fallback to another one.
//!
//! The device gets exactly the limits the adapter has (so a 128 MiB binding on lavapipe, more
//! on a real GPU) and, of the optional features, only `TIMESTAMP_QUERY` when the adapter has it
//! (per-pass timings; never required). A renderer that already owns a device and queue builds
//! the context with [`GpuContext::from_device`] and shares the output buffers directly.

use crate::error::{Error, Result};

/// How to get a GPU and what to set when there is none: the advice every adapter error ends with.
pub const ADAPTER_ADVICE: &str = "to run on the CPU through Mesa lavapipe, install it \
     (`apt-get install -y mesa-vulkan-drivers libvulkan1`) and set WGPU_BACKEND=vulkan \
     WGPU_ADAPTER_NAME=llvmpipe; or use --backend cpu";

/// Which adapter to open.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdapterRequest {
    /// Backends to search; `None` = wgpu's defaults.
    pub backends: Option<wgpu::Backends>,
    /// A case-insensitive substring of the adapter's name; `None` = the default adapter.
    pub name: Option<String>,
}

impl AdapterRequest {
    /// `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`, as wgpu reads them.
    pub fn from_env() -> AdapterRequest {
        AdapterRequest {
            backends: wgpu::Backends::from_env(),
            name: std::env::var("WGPU_ADAPTER_NAME")
                .ok()
                .filter(|s| !s.is_empty()),
        }
    }
}

/// What a report says about the adapter (serializable; wgpu's `AdapterInfo` is not, here).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AdapterSummary {
    /// The adapter's name as the driver reports it, e.g. `llvmpipe (LLVM 15.0.7, 256 bits)`.
    pub name: String,
    /// The graphics API it is reached through, wgpu's `Backend` in Debug form (`Vulkan`).
    pub backend: String,
    /// wgpu's `DeviceType` in Debug form: `Cpu` for lavapipe, `DiscreteGpu`, `IntegratedGpu`...
    pub device_type: String,
    /// The driver's name (`llvmpipe`, `NVIDIA`); empty where the backend does not say.
    pub driver: String,
    /// The driver's version or build string; empty where the backend does not say.
    pub driver_info: String,
}

impl AdapterSummary {
    /// The adapter's name, backend, device type and driver, for reports.
    pub fn new(info: &wgpu::AdapterInfo) -> AdapterSummary {
        AdapterSummary {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
        }
    }
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, {}, {} {})",
            self.name, self.backend, self.device_type, self.driver, self.driver_info
        )
    }
}

/// A device and its queue, with what is known about the adapter behind them. wgpu 30 handles
/// are reference-counted, so clones share the device.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The device, with the adapter's own limits and at most `TIMESTAMP_QUERY` (module docs).
    pub device: wgpu::Device,
    /// The device's only queue: every upload, dispatch and readback is submitted here.
    pub queue: wgpu::Queue,
    /// The adapter behind the device, as wgpu describes it; [`GpuContext::summary`] for reports.
    pub info: wgpu::AdapterInfo,
    /// Set (with wgpu's reason) when a device this context opened is lost; `None` until then,
    /// and always for a caller's device (`from_device`), whose lost callback is the caller's.
    pub lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

impl GpuContext {
    /// Opens the adapter the environment asks for (see the module docs).
    pub fn new() -> Result<GpuContext> {
        GpuContext::with_request(&AdapterRequest::from_env())
    }

    /// Opens the adapter `request` asks for.
    pub fn with_request(request: &AdapterRequest) -> Result<GpuContext> {
        GpuContext::open(&instance(request), request, None).map(|(ctx, _)| ctx)
    }

    /// Opens the adapter `request` asks for on `instance` (e.g. [`instance_with_display`], for
    /// a window); with `surface`, that adapter must be able to present to it, and without a
    /// name the default adapter is one that can. The adapter comes back too (a surface is
    /// configured from its capabilities).
    pub fn open(
        instance: &wgpu::Instance,
        request: &AdapterRequest,
        surface: Option<&wgpu::Surface>,
    ) -> Result<(GpuContext, wgpu::Adapter)> {
        let adapter = match &request.name {
            Some(name) => {
                let wanted = name.to_lowercase();
                let adapters =
                    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let found: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();
                adapters.into_iter().find(|a| a.get_info().name.to_lowercase().contains(&wanted)).ok_or_else(|| {
                    Error::Gpu(format!(
                        "no adapter named like {name:?} (WGPU_ADAPTER_NAME); adapters found: {}; {ADAPTER_ADVICE}",
                        if found.is_empty() { "none".to_string() } else { found.join(", ") }
                    ))
                })?
            }
            None if std::env::var_os("WGPU_ADAPTER_NAME").is_none() => pollster::block_on(
                wgpu::util::initialize_adapter_from_env_or_default(instance, surface),
            )
            .map_err(|e| Error::Gpu(format!("no GPU adapter ({e}); {ADAPTER_ADVICE}")))?,
            // The caller asked for the default adapter while the environment names one: do not
            // let wgpu read the variable behind our back.
            None => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                compatible_surface: surface,
                ..Default::default()
            }))
            .map_err(|e| Error::Gpu(format!("no GPU adapter ({e}); {ADAPTER_ADVICE}")))?,
        };
        let info = adapter.get_info();
        if let Some(surface) = surface {
            if !adapter.is_surface_supported(surface) {
                return Err(Error::Gpu(format!(
                    "adapter {} cannot present to this window; pick another with WGPU_ADAPTER_NAME (see `sinew info`)",
                    describe(&info)
                )));
            }
        }
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sinew"),
            required_features: features,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Gpu(format!("adapter {} refused a device: {e}", describe(&info))))?;
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = flag.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });
        Ok((
            GpuContext {
                device,
                queue,
                info,
                lost,
            },
            adapter,
        ))
    }

    /// Wraps a device and queue the caller owns (e.g. a renderer's), so that the engine's output
    /// buffers can be bound as vertex buffers on the same device.
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
    ) -> GpuContext {
        GpuContext {
            device,
            queue,
            info,
            lost: Default::default(),
        }
    }

    /// An error when the device has been lost, saying what to do.
    pub fn check_lost(&self) -> Result<()> {
        check_lost(&self.lost)
    }

    /// The device's limits (the adapter's own: see the module docs).
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Whether the device can time passes (timestamp queries inside passes).
    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// The adapter, for reports.
    pub fn summary(&self) -> AdapterSummary {
        AdapterSummary::new(&self.info)
    }
}

/// Every adapter wgpu can see (for `sinew info`), with its limits and features.
pub fn list_adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits, wgpu::Features)> {
    let instance = instance(&AdapterRequest::from_env());
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| (a.get_info(), a.limits(), a.features()))
        .collect()
}

/// Keeps Mesa's device-select layer from printing `error: XDG_RUNTIME_DIR is invalid or not set
/// in the environment.` twice in every command where there is no Wayland session.
///
/// The message is libwayland-client's: `VK_LAYER_MESA_device_select`, an implicit Vulkan
/// layer that reorders GPUs for programs that take the first one, calls `wl_display_connect`
/// inside `vkEnumeratePhysicalDevices` whenever the program enabled the Wayland surface
/// extension, which wgpu always does. sinew picks its adapter itself (`WGPU_ADAPTER_NAME`, or
/// wgpu's default by power preference), so the layer has nothing to choose for it; without a
/// Wayland display (`WAYLAND_DISPLAY` unset) its probe can only fail. There the layer is
/// turned off for this process with its own switch, `NODEVICE_SELECT=1`, unless the user set
/// `NODEVICE_SELECT` or asked the layer for a device (`MESA_VK_DEVICE_SELECT`). Call it at the
/// start of `main`, before other threads exist.
pub fn quiet_device_select_probe() {
    let set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
    if !set("WAYLAND_DISPLAY") && !set("NODEVICE_SELECT") && !set("MESA_VK_DEVICE_SELECT") {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// An instance connected to a windowing system's display (a winit event loop's
/// `OwnedDisplayHandle`), for surfaces on its windows; backends as `request` says.
pub fn instance_with_display(
    request: &AdapterRequest,
    display: Box<dyn wgpu::wgt::WgpuHasDisplayHandle>,
) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_with_display_handle_from_env(display);
    if let Some(b) = request.backends {
        desc.backends = b;
    }
    wgpu::Instance::new(desc)
}

fn instance(request: &AdapterRequest) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if let Some(b) = request.backends {
        desc.backends = b;
    }
    wgpu::Instance::new(desc)
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    AdapterSummary::new(info).to_string()
}

/// `Error::Gpu` when `lost` records a lost device.
pub(crate) fn check_lost(lost: &std::sync::Mutex<Option<String>>) -> Result<()> {
    match lost.lock().ok().and_then(|l| l.clone()) {
        Some(why) => Err(Error::Gpu(format!(
            "the GPU device was lost ({why}); frames already written are complete; rerun, or use --backend cpu"
        ))),
        None => Ok(()),
    }
}
