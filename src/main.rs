//! The `sinew` command line (SPEC §7). Exit status: 0 success, 1 runtime failure, 2 bad input
//! or usage (clap's own usage errors exit with 2 as well).

use clap::Parser;

fn main() {
    // Before any thread or Vulkan instance exists (see the function's docs).
    sinew::gpu::context::quiet_device_select_probe();
    let cli = sinew::app::Cli::parse();
    if let Err(e) = sinew::app::run(cli) {
        eprintln!("sinew: {e}");
        std::process::exit(e.exit_code());
    }
}
