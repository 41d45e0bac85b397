//! Bad input and faults (issue 7), end to end: every wrong input ends in a clear error — what
//! is wrong and where (file, line, item, field) — with exit status 2 for bad input or usage and
//! 1 for failures at run time, never a panic, a hang or silently wrong output.
//!
//! The loaders' own error tables live in tests/obj.rs, tests/rig/ and tests/gltf_import.rs,
//! anchoring's in tests/anchor/ and the engine's limits in tests/gpu_conformance/. This crate
//! covers what they do not: the same faults as a user meets them through the `sinew` binary
//! (messages on stderr, exit codes, outputs left alone), the skin defects that are handled with
//! a warning, far vertices counted against an analytic distance, the GPU backend policy without
//! an adapter, a device lost mid-run, and atomic, non-clobbering outputs.
//!
//! GPU tests need an adapter: `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` on a machine
//! without a GPU. They fail, never skip, without one.

mod bad_files;
mod command_line;
mod corrupt_models;
mod gpu_backend;
mod outputs;
mod skin_warnings;
mod support;
