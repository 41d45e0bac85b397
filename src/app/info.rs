//! `sinew info`: every adapter wgpu can see, and the one the environment picks.

use crate::error::Result;
use crate::gpu::{context::list_adapters, AdapterSummary, GpuContext};

/// Prints every adapter with its limits, the one `GpuContext::new` selects under
/// `WGPU_BACKEND` / `WGPU_ADAPTER_NAME` (or why none), and the CPU reference's thread count.
pub fn run() -> Result<()> {
    let adapters = list_adapters();
    println!("adapters ({}):", adapters.len());
    for (info, limits, features) in &adapters {
        println!("  {}", AdapterSummary::new(info));
        println!(
            "    max_storage_buffer_binding_size {} B, max_buffer_size {} B, max_compute_workgroups_per_dimension {}, max_compute_invocations_per_workgroup {}",
            limits.max_storage_buffer_binding_size, limits.max_buffer_size, limits.max_compute_workgroups_per_dimension, limits.max_compute_invocations_per_workgroup
        );
        println!(
            "    subgroup size {}..{}, timestamp queries: {}",
            info.subgroup_min_size,
            info.subgroup_max_size,
            features.contains(wgpu::Features::TIMESTAMP_QUERY)
        );
    }
    match GpuContext::new() {
        Ok(ctx) => println!(
            "selected (WGPU_BACKEND={:?}, WGPU_ADAPTER_NAME={:?}): {}",
            std::env::var("WGPU_BACKEND").ok(),
            std::env::var("WGPU_ADAPTER_NAME").ok(),
            ctx.summary()
        ),
        Err(e) => println!("selected: none — {e}"),
    }
    println!("CPU reference: {} threads", rayon::current_num_threads());
    Ok(())
}
