//! Pipeline caches (docs/architecture.md, "Pipeline cache"), validation
//! on: a device's own cache seeded from saved data only when that data is
//! this device's (`cobble::vk::cache::data_matches`), cobble's envelope
//! round trip and every damaged form of it refused without a panic, and a
//! host's own `VkPipelineCache` used for every pipeline and left alive.

use cobble::scene::Scene;
use cobble::vk::{ash::vk, cache::data_matches};
use cobble::{
    unwrap_pipeline_cache, wrap_pipeline_cache, RenderOptions, Renderer, StaleCache, View,
};

use crate::common;

fn opts() -> RenderOptions {
    RenderOptions {
        width: 64,
        height: 64,
        ..Default::default()
    }
}

/// Renders the default scene on `r`; the frame's RGBA bytes.
fn frame(r: &mut Renderer) -> Vec<u8> {
    let scene = Scene::sidewalk();
    let mut p = r.prepare(&scene, &opts()).unwrap();
    r.render(&mut p, &View::of(&scene), &opts()).unwrap().rgba8
}

/// Data a run saves seeds the next device's cache; the envelope returns
/// it as it was; foreign or damaged data seeds nothing; pictures agree.
#[test]
fn saved_data_seeds_the_next_device_only_when_it_is_its_own() {
    let d = common::device();
    assert!(
        !d.create_pipeline_cache(&[]).unwrap(),
        "nothing to seed with"
    );
    let mut r = Renderer::new(d.clone()).unwrap();
    let cold = frame(&mut r);
    let data = d.pipeline_cache_data().unwrap();
    assert!(
        data_matches(&d, &data),
        "the driver's data names this device"
    );
    let wrapped = wrap_pipeline_cache(&d, &data);
    assert_eq!(unwrap_pipeline_cache(&d, &wrapped), Ok(&data[..]));
    common::assert_clean(&d);
    drop(r);

    let e = common::device();
    assert!(e.create_pipeline_cache(&data).unwrap(), "seeded");
    let mut r = Renderer::new(e.clone()).unwrap();
    assert_eq!(frame(&mut r), cold, "the same picture from a warm cache");
    // Foreign or damaged Vulkan data never reaches the driver.
    let mut other = data.clone();
    other[16] ^= 1; // pipelineCacheUUID
    for bad in [&other[..], &data[..31], &[0u8; 64][..], b"COBBLEPC"] {
        assert!(!data_matches(&e, bad));
        assert!(!e.create_pipeline_cache(bad).unwrap());
    }
    assert_eq!(frame(&mut r), cold);
    common::assert_clean(&e);
}

/// Every truncation and every flipped byte of a wrapped cache is refused
/// (the header's identity, length and the data's checksum), none panics.
#[test]
fn damaged_envelopes_are_refused() {
    let d = common::device();
    let data: Vec<u8> = (0..200u32).map(|i| (i * 37 % 251) as u8).collect();
    let good = wrap_pipeline_cache(&d, &data);
    for n in 0..good.len() {
        assert!(unwrap_pipeline_cache(&d, &good[..n]).is_err(), "{n} bytes");
    }
    for at in 0..good.len() {
        let mut b = good.clone();
        b[at] ^= 0x10;
        let e = unwrap_pipeline_cache(&d, &b).expect_err("flipped");
        let want = match at {
            0..=7 => StaleCache::NotCobble,
            8..=11 => StaleCache::Version(1 ^ (0x10 << (8 * (at - 8)))),
            12..=39 => StaleCache::OtherDevice,
            40..=47 => StaleCache::OtherShaders,
            48..=55 => StaleCache::Length {
                have: 200,
                want: 200 ^ (0x10 << (8 * (at - 48))),
            },
            _ => StaleCache::Checksum,
        };
        assert_eq!(e, want, "byte {at}");
    }
    let mut longer = good.clone();
    longer.push(0);
    assert!(matches!(
        unwrap_pipeline_cache(&d, &longer),
        Err(StaleCache::Length {
            have: 201,
            want: 200
        })
    ));
}

/// A host's cache: every pipeline cobble creates goes through it (its
/// data grows past the header on drivers that store anything, and it is
/// the device's cache), and cobble leaves it for the host to destroy.
#[test]
fn a_hosts_cache_is_used_and_left_alive() {
    let d = common::device();
    // SAFETY: the raw device is used only for the host's own cache.
    let raw = unsafe { d.raw() }.clone();
    // SAFETY: a cache of this device, destroyed below after every use.
    let host = unsafe { raw.create_pipeline_cache(&vk::PipelineCacheCreateInfo::default(), None) }
        .unwrap();
    // SAFETY: `host` outlives the renderer, which makes every pipeline.
    unsafe { d.use_pipeline_cache(host) };
    assert_eq!(d.pipeline_cache(), host);
    let mut r = Renderer::new(d.clone()).unwrap();
    frame(&mut r);
    drop(r);
    // SAFETY: live (cobble does not destroy a lent cache).
    let data = unsafe { raw.get_pipeline_cache_data(host) }.unwrap();
    assert!(data_matches(&d, &data));
    assert_eq!(d.pipeline_cache_data().unwrap(), data);
    // SAFETY: no pipeline is being created; cobble no longer uses it.
    unsafe {
        d.use_pipeline_cache(vk::PipelineCache::null());
        raw.destroy_pipeline_cache(host, None);
    }
    assert!(d.pipeline_cache_data().unwrap().is_empty());
    common::assert_clean(&d);
}
