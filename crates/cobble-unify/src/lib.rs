//! Feature alignment only (see its `Cargo.toml`): no code. The CLI
//! depends on it so that its build and the workspace's test build compile
//! their shared dependencies with the same features.
#![no_std]
