//! The one way every subcommand reaches the GPU: the instance (its
//! validation log handed to `main`, which reports it at exit), the adapter
//! `COBBLE_DEVICE` or the default choice picks, the device (presenting to
//! a window's surface for the viewer), its pipeline cache (kept on disk
//! between runs, `pipeline_disk`) and the renderer on it.
//!
//! Invariant: the log is published as soon as the instance exists, before
//! anything else can fail, so every validation message of the run is
//! counted however the run ends.

use std::sync::Arc;

use cobble::vk::{Device, Instance, InstanceDesc, Surface, ValidationLog};
use cobble::Renderer;

use crate::pipeline_disk::DiskCache;
use raw_window_handle::RawDisplayHandle;

/// Where the validation log of the run goes (set once the instance exists).
pub type LogSlot<'a> = &'a mut Option<Arc<ValidationLog>>;

/// A device, its pipeline cache's file and the renderer on it. Whoever
/// creates pipelines saves the cache when done ([`DiskCache::save`]).
pub struct Gpu {
    pub renderer: Renderer,
    pub cache: DiskCache,
}

impl Gpu {
    /// Instance, log, adapter, device and renderer, for offscreen work.
    pub fn open(desc: &InstanceDesc, log: LogSlot) -> anyhow::Result<Gpu> {
        Gpu::on(Gpu::instance(desc, None, log)?, None)
    }

    /// The instance `desc` describes (with the extensions a window on
    /// `display` needs, when given); its log goes to `log`.
    pub fn instance(
        desc: &InstanceDesc,
        display: Option<RawDisplayHandle>,
        log: LogSlot,
    ) -> anyhow::Result<Arc<Instance>> {
        let mut desc = desc.clone();
        if let Some(display) = display {
            desc.extensions
                .extend(Surface::required_extensions(display)?);
        }
        let instance = Arc::new(Instance::new(&desc)?);
        *log = Some(instance.log().clone());
        Ok(instance)
    }

    /// The adapter, device and renderer on `instance`; the device can
    /// present to `surface` when given (which must come from `instance`).
    pub fn on(instance: Arc<Instance>, surface: Option<&Surface>) -> anyhow::Result<Gpu> {
        let adapter = instance.choose_adapter()?;
        let device = match surface {
            Some(surface) => Device::with_surface(instance, adapter, surface)?,
            None => Device::with_adapter(instance, adapter)?,
        };
        // Before the renderer: it creates pipelines of its own.
        let cache = DiskCache::open(&device);
        Ok(Gpu {
            renderer: Renderer::new(device)?,
            cache,
        })
    }
}
