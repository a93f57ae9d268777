//! Swapchain tests on a real window: a private Xvfb server, a winit window
//! on it, and the Vulkan driver's X11 presentation (lavapipe on CI), with
//! validation and synchronization validation on. Without Xvfb, the X11
//! client libraries or a Vulkan driver they fail and say what to install.
//!
//! winit allows one event loop per process, so everything runs in one test
//! with one window; each part makes its own instance, surface and device,
//! and checks its own validation log once all of them are gone.

use std::os::unix::net::UnixStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use cobble_vk::{
    vk, Access, Buffer, CommandBuffer, Device, Instance, InstanceDesc, Memory, PresentMode,
    PresentStatus, Surface, Swapchain, ValidationLog, VkError,
};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::pump_events::EventLoopExtPumpEvents;
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

const INSTALL: &str = "this test needs Xvfb, the X11 client libraries winit loads and a Vulkan \
                       driver with the validation layers: install them with ./tools/setup-debian.sh \
                       or `apt-get install xvfb libx11-6 libx11-xcb1 libxcursor1 libxi6 libxcb1 \
                       libxkbcommon0 libxkbcommon-x11-0 libvulkan1 mesa-vulkan-drivers \
                       vulkan-validationlayers`";

/// A private X server on the first free display of :90..:120, killed on
/// drop (with its lock file and socket, which a killed server leaves).
struct Xvfb {
    child: Child,
    display: u32,
}

fn lock_file(n: u32) -> String {
    format!("/tmp/.X{n}-lock")
}

fn socket_file(n: u32) -> String {
    format!("/tmp/.X11-unix/X{n}")
}

/// The process id in display `n`'s lock file, if there is one.
fn lock_owner(n: u32) -> Option<u32> {
    std::fs::read_to_string(lock_file(n))
        .ok()?
        .trim()
        .parse()
        .ok()
}

impl Xvfb {
    fn start() -> (Xvfb, String) {
        for n in 90..120 {
            // A lock whose owner is gone is stale: the server removes it.
            if lock_owner(n).is_some_and(|pid| Path::new(&format!("/proc/{pid}")).exists()) {
                continue;
            }
            let display = format!(":{n}");
            let child = Command::new("Xvfb")
                .args([&display, "-nolisten", "tcp", "-screen", "0", "1024x768x24"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn();
            let mut xvfb = match child {
                Ok(child) => Xvfb { child, display: n },
                Err(e) => panic!("cannot start Xvfb ({e}): {INSTALL}"),
            };
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(10) {
                // Ready once it holds the lock and accepts connections.
                if lock_owner(n) == Some(xvfb.child.id())
                    && UnixStream::connect(socket_file(n)).is_ok()
                {
                    return (xvfb, display);
                }
                // Exited: most likely another server took the display.
                if xvfb.child.try_wait().ok().flatten().is_some() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        panic!("Xvfb did not start on any display of :90..:120: {INSTALL}");
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if lock_owner(self.display) == Some(self.child.id()) {
            let _ = std::fs::remove_file(socket_file(self.display));
            let _ = std::fs::remove_file(lock_file(self.display));
        }
    }
}

/// The one window, and the last size the server reported for it.
#[derive(Default)]
struct App {
    window: Option<Window>,
    size: Option<PhysicalSize<u32>>,
    error: Option<String>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let attributes = Window::default_attributes()
            .with_title("cobble swapchain test")
            .with_inner_size(PhysicalSize::new(64u32, 48u32));
        match event_loop.create_window(attributes) {
            Ok(window) => self.window = Some(window),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        if let WindowEvent::Resized(size) = event {
            self.size = Some(size);
        }
    }
}

/// The X server, the event loop and the window, pumped by hand.
struct Harness {
    event_loop: EventLoop<()>,
    app: App,
    _xvfb: Xvfb,
}

impl Harness {
    fn new() -> Harness {
        let (xvfb, display) = Xvfb::start();
        // The only test in this binary, so no other thread reads the
        // environment meanwhile.
        std::env::set_var("DISPLAY", &display);
        let event_loop = EventLoop::builder()
            .with_x11()
            .with_any_thread(true)
            .build()
            .unwrap_or_else(|e| panic!("cannot open X display {display} ({e}): {INSTALL}"));
        let mut harness = Harness {
            event_loop,
            app: App::default(),
            _xvfb: xvfb,
        };
        let start = Instant::now();
        while harness.app.window.is_none() {
            if let Some(e) = &harness.app.error {
                panic!("cannot create a window ({e}): {INSTALL}");
            }
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "no window after 10 s"
            );
            harness.pump();
        }
        harness
    }

    fn pump(&mut self) {
        self.event_loop
            .pump_app_events(Some(Duration::from_millis(1)), &mut self.app);
    }

    fn window(&self) -> &Window {
        self.app.window.as_ref().expect("the window")
    }

    /// Resizes the window and pumps events until the server reports the
    /// new size; returns the size it has.
    fn resize(&mut self, width: u32, height: u32) -> PhysicalSize<u32> {
        let want = PhysicalSize::new(width, height);
        if let Some(now) = self.window().request_inner_size(want) {
            self.app.size = Some(now);
        }
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            self.pump();
            if self.app.size == Some(want) {
                break;
            }
        }
        self.window().inner_size()
    }
}

/// An instance with the window's surface extensions and validation on, the
/// window's surface, and a device that presents to it.
fn gpu(window: &Window) -> (Device, Surface, Arc<ValidationLog>) {
    let display = window.display_handle().expect("display handle").as_raw();
    let handle = window.window_handle().expect("window handle").as_raw();
    let extensions = Surface::required_extensions(display).expect("surface extensions");
    let instance = Instance::new(&InstanceDesc {
        validation: true,
        extensions,
    })
    .unwrap_or_else(|e| panic!("cannot create a validated Vulkan instance ({e}): {INSTALL}"));
    let instance = Arc::new(instance);
    let log = instance.log().clone();
    // SAFETY: the window and its display outlive the surface: every part
    // drops its surface and swapchains before the harness.
    let surface = unsafe { Surface::new(&instance, display, handle) }
        .unwrap_or_else(|e| panic!("cannot create a surface on the window ({e}): {INSTALL}"));
    let adapter = instance
        .choose_adapter()
        .unwrap_or_else(|e| panic!("no Vulkan device ({e}): {INSTALL}"));
    let device = Device::with_surface(instance, adapter, &surface)
        .unwrap_or_else(|e| panic!("cannot create a presenting device ({e})"));
    (device, surface, log)
}

fn assert_clean(log: &ValidationLog, part: &str) {
    assert_eq!(
        log.counts(),
        (0, 0),
        "{part}: validation messages:\n{}",
        log.report()
    );
}

/// Acquires a frame, recreating at the window's size while there is none.
fn acquire(harness: &mut Harness, swapchain: &mut Swapchain) -> cobble_vk::SwapchainFrame {
    for _ in 0..20 {
        if let Some(frame) = swapchain.acquire().expect("acquire") {
            return frame;
        }
        harness.pump();
        let size = harness.window().inner_size();
        swapchain
            .recreate(size.width, size.height)
            .expect("recreate");
    }
    panic!("no frame after 20 recreations");
}

/// Clears the frame's image to `color` and presents it.
fn present_cleared(
    harness: &mut Harness,
    device: &Device,
    swapchain: &mut Swapchain,
    cmd: &mut CommandBuffer,
    color: [f32; 4],
) -> PresentStatus {
    let frame = acquire(harness, swapchain);
    let image = swapchain.image(&frame);
    cmd.barrier(image, Access::TransferWrite);
    cmd.clear_color(image, color);
    let presented = swapchain.present(cmd, frame).expect("present");
    device.wait(presented.submit).expect("wait");
    cmd.restart().expect("restart");
    presented.status
}

/// Encodes a linear value as 8-bit sRGB.
fn srgb8(linear: f32) -> u8 {
    let s = if linear <= 0.003_130_8 {
        linear * 12.92
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// 30 frames, two in flight, each cleared to its own colour; one is copied
/// out before presenting and read back.
fn presents_and_reads_back(harness: &mut Harness) {
    let size = harness.resize(96, 64);
    let (device, surface, log) = gpu(harness.window());
    let mut swapchain = Swapchain::new(
        &device,
        &surface,
        size.width,
        size.height,
        PresentMode::Fifo,
    )
    .expect("swapchain");
    assert!(swapchain.has_images());
    let extent = swapchain.extent();
    assert_eq!((extent.width, extent.height), (96, 64));
    let format = swapchain.format();
    assert!(
        matches!(
            format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB
        ),
        "{format:?}"
    );
    let readback = Buffer::new(
        &device,
        "swapchain readback",
        u64::from(extent.width * extent.height * 4),
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Readback,
    )
    .unwrap();
    let mut cmds: Vec<CommandBuffer> = (0..cobble_vk::FRAMES_IN_FLIGHT)
        .map(|i| CommandBuffer::new(&device, &format!("frame {i}")).unwrap())
        .collect();
    let mut used = [false; cobble_vk::FRAMES_IN_FLIGHT];
    const READ: usize = 17;
    let read_color = [1.0, 0.214, 0.0, 1.0];
    let mut presented = 0;
    for i in 0..30 {
        let frame = acquire(harness, &mut swapchain);
        // The acquire waited for this slot's previous frame.
        let cmd = &mut cmds[frame.slot()];
        if used[frame.slot()] {
            cmd.restart().expect("restart of the slot's command buffer");
        }
        used[frame.slot()] = true;
        let image = swapchain.image(&frame);
        let t = i as f32 / 29.0;
        let color = if i == READ {
            read_color
        } else {
            [t, 1.0 - t, 0.5, 1.0]
        };
        cmd.barrier(image, Access::TransferWrite);
        cmd.clear_color(image, color);
        if i == READ {
            cmd.barrier(image, Access::TransferRead);
            cmd.copy_image_to_buffer(image, &readback);
            cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
        }
        let result = swapchain.present(cmd, frame).expect("present");
        assert_ne!(result.status, PresentStatus::OutOfDate, "frame {i}");
        presented += 1;
        if i == READ {
            device.wait(result.submit).unwrap();
            let (r, g, b, a) = (srgb8(1.0), srgb8(0.214), srgb8(0.0), 255);
            let expect = match format {
                vk::Format::B8G8R8A8_SRGB => [b, g, r, a],
                _ => [r, g, b, a],
            };
            let bytes = readback.read().unwrap();
            assert_eq!(bytes.len(), (extent.width * extent.height * 4) as usize);
            for px in bytes.chunks(4) {
                for (got, want) in px.iter().zip(expect) {
                    assert!(
                        got.abs_diff(want) <= 1,
                        "read back {px:?}, expected {expect:?} ({format:?})"
                    );
                }
            }
        }
        harness.pump();
    }
    assert_eq!(presented, 30);
    drop(cmds);
    drop(readback);
    drop(swapchain);
    drop(surface);
    drop(device);
    assert_clean(&log, "present and read back");
}

/// Resizes to many sizes (1×1 among them), presenting after each, then a
/// zero size (what a minimised window reports), during which there is
/// A FIFO swapchain at the window's size.
fn fifo_swapchain(harness: &Harness, device: &Device, surface: &Surface) -> Swapchain {
    let size = harness.window().inner_size();
    Swapchain::new(device, surface, size.width, size.height, PresentMode::Fifo).expect("swapchain")
}

/// nothing to acquire, and back.
fn survives_a_resize_storm(harness: &mut Harness) {
    let (device, surface, log) = gpu(harness.window());
    let mut swapchain = fifo_swapchain(harness, &device, &surface);
    let mut cmd = CommandBuffer::new(&device, "resize frame").unwrap();
    let sizes = [
        (1, 1),
        (200, 120),
        (33, 77),
        (1, 1),
        (640, 480),
        (17, 3),
        (3, 17),
        (128, 128),
        (1, 300),
        (300, 1),
        (99, 101),
        (256, 64),
        (64, 256),
        (2, 2),
        (500, 400),
        (1, 1),
        (320, 240),
        (81, 49),
        (150, 150),
        (7, 9),
        (64, 48),
    ];
    for (n, &(w, h)) in sizes.iter().enumerate() {
        let got = harness.resize(w, h);
        assert_eq!(
            (got.width, got.height),
            (w, h),
            "the server resized to {got:?}"
        );
        assert!(swapchain.recreate(w, h).expect("recreate"), "{w}x{h}");
        let extent = swapchain.extent();
        assert_eq!((extent.width, extent.height), (w, h));
        let color = [n as f32 / sizes.len() as f32, 0.3, 0.7, 1.0];
        // A frame presented just after a resize may be out of date: then
        // recreate and present another.
        let mut tries = 0;
        while present_cleared(harness, &device, &mut swapchain, &mut cmd, color)
            == PresentStatus::OutOfDate
        {
            tries += 1;
            assert!(tries < 5, "{w}x{h}: out of date {tries} times");
            swapchain.recreate(w, h).expect("recreate");
        }
        if n == 5 {
            // A frame acquired and dropped unpresented: recreating must
            // take its acquire back cleanly.
            let frame = acquire(harness, &mut swapchain);
            let err = swapchain.acquire().expect_err("a second acquire");
            assert!(matches!(err, VkError::Invalid(_)), "{err}");
            drop(frame);
            assert!(swapchain.recreate(w, h).unwrap());
            present_cleared(harness, &device, &mut swapchain, &mut cmd, color);
        }
    }

    // Minimised: Xvfb has no window manager to iconify the window, and an
    // X11 surface keeps the window's size anyway; winit reports a zero size
    // where the platform has one, so the viewer passes what winit reports.
    assert!(!swapchain.recreate(0, 0).expect("recreate at zero size"));
    assert!(!swapchain.has_images());
    assert_eq!(swapchain.extent(), vk::Extent2D::default());
    assert!(swapchain.acquire().unwrap().is_none());
    assert!(!swapchain.recreate(640, 0).unwrap());
    assert!(swapchain.acquire().unwrap().is_none());
    let size = harness.window().inner_size();
    assert!(swapchain.recreate(size.width, size.height).unwrap());
    present_cleared(
        harness,
        &device,
        &mut swapchain,
        &mut cmd,
        [0.0, 1.0, 0.0, 1.0],
    );

    // A swapchain made at zero size starts with nothing to present.
    drop(swapchain);
    let mut empty = Swapchain::new(&device, &surface, 0, 0, PresentMode::Fifo).unwrap();
    assert!(empty.acquire().unwrap().is_none());
    assert!(empty.recreate(size.width, size.height).unwrap());
    present_cleared(harness, &device, &mut empty, &mut cmd, [0.0, 0.0, 1.0, 1.0]);

    drop(cmd);
    drop(empty);
    drop(surface);
    drop(device);
    assert_clean(&log, "resize storm");
}

/// Every supported mode makes a swapchain that presents; an unsupported one
/// is refused with the list of supported ones; a device made without a
/// surface cannot make a swapchain.
fn lists_present_modes(harness: &mut Harness) {
    let (device, surface, log) = gpu(harness.window());
    let size = harness.window().inner_size();
    let supported = Swapchain::supported_modes(&device, &surface).unwrap();
    assert!(supported.contains(&PresentMode::Fifo), "{supported:?}");
    let mut cmd = CommandBuffer::new(&device, "mode frame").unwrap();
    let mut swapchain = Swapchain::new(
        &device,
        &surface,
        size.width,
        size.height,
        PresentMode::Fifo,
    )
    .unwrap();
    for &mode in &supported {
        // Made afresh (the old one dropped first) and switched in place.
        drop(swapchain);
        swapchain = Swapchain::new(&device, &surface, size.width, size.height, mode)
            .unwrap_or_else(|e| panic!("{mode:?}: {e}"));
        assert_eq!(swapchain.mode(), mode);
        for _ in 0..3 {
            present_cleared(harness, &device, &mut swapchain, &mut cmd, [0.5; 4]);
        }
        assert!(swapchain.set_mode(PresentMode::Fifo).unwrap());
        present_cleared(harness, &device, &mut swapchain, &mut cmd, [0.25; 4]);
        assert!(swapchain.set_mode(mode).unwrap());
        present_cleared(harness, &device, &mut swapchain, &mut cmd, [0.75; 4]);
    }
    drop(swapchain);
    println!("present modes supported: {supported:?}");
    for mode in PresentMode::ALL
        .into_iter()
        .filter(|m| !supported.contains(m))
    {
        match Swapchain::new(&device, &surface, size.width, size.height, mode) {
            Err(VkError::UnsupportedPresentMode {
                mode: refused,
                supported: listed,
            }) => {
                assert_eq!(refused, mode);
                assert_eq!(listed, supported);
            }
            Err(e) => panic!("{mode:?}: unexpected error {e}"),
            Ok(_) => panic!("{mode:?} is unsupported, yet a swapchain was made"),
        }
    }

    // A device for offscreen work only has no VK_KHR_swapchain.
    let offscreen =
        Device::with_adapter(device.instance().clone(), device.adapter().clone()).unwrap();
    match Swapchain::new(
        &offscreen,
        &surface,
        size.width,
        size.height,
        PresentMode::Fifo,
    ) {
        Err(VkError::Invalid(message)) => assert!(message.contains("with_surface"), "{message}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a swapchain on a device made without a surface"),
    }
    drop(offscreen);

    // An instance without the surface extensions cannot make a surface.
    let bare = Arc::new(
        Instance::new(&InstanceDesc {
            validation: true,
            extensions: Vec::new(),
        })
        .unwrap(),
    );
    let window = harness.window();
    let display = window.display_handle().unwrap().as_raw();
    let handle = window.window_handle().unwrap().as_raw();
    // SAFETY: the window outlives the call; no surface is made.
    match unsafe { Surface::new(&bare, display, handle) } {
        Err(VkError::Invalid(message)) => {
            assert!(message.contains("VK_KHR_surface"), "{message}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a surface on an instance without VK_KHR_surface"),
    }
    let bare_log = bare.log().clone();
    drop(bare);
    assert_clean(&bare_log, "surface without extensions");
    drop(cmd);
    drop(surface);
    drop(device);
    assert_clean(&log, "present modes");
}

/// The log must catch presentation errors, or an empty log proves nothing:
/// telling the tracker a cleared image is already in `Present` skips the
/// barrier, so the image is presented in the wrong layout.
fn log_catches_a_present_in_the_wrong_layout(harness: &mut Harness) {
    let (device, surface, log) = gpu(harness.window());
    let mut swapchain = fifo_swapchain(harness, &device, &surface);
    let mut cmd = CommandBuffer::new(&device, "wrong layout").unwrap();
    let frame = acquire(harness, &mut swapchain);
    let image = swapchain.image(&frame);
    cmd.barrier(image, Access::TransferWrite);
    cmd.clear_color(image, [1.0; 4]);
    image.assume_state(Access::Present);
    let presented = swapchain.present(&mut cmd, frame).unwrap();
    device.wait(presented.submit).unwrap();
    drop(cmd);
    drop(swapchain);
    drop(surface);
    drop(device);
    let messages = log.messages();
    assert!(
        messages
            .iter()
            .any(|m| m.id_name.starts_with("VUID-VkPresentInfoKHR")),
        "expected a layout error at present, got: {messages:?}"
    );
}

#[test]
fn swapchain_presents_resizes_and_lists_modes_on_a_window() {
    let mut harness = Harness::new();
    lists_present_modes(&mut harness);
    presents_and_reads_back(&mut harness);
    survives_a_resize_storm(&mut harness);
    log_catches_a_present_in_the_wrong_layout(&mut harness);
}
