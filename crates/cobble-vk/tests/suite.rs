//! The device layer's integration tests without a window in one binary (one
//! link, one process). `swapchain` stays a binary of its own: it points
//! `DISPLAY` at its own X server, which no other test's thread may read
//! meanwhile. Run one file's tests with
//! `cargo test -p cobble-vk --test suite <file>::`.

mod device;
mod layers;
mod reader;
