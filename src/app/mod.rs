//! The command line's commands, as library functions so that tests can drive them.

pub mod backend;
pub mod commands;
pub mod compare;
pub mod conformance;
pub mod info;
pub mod job;
pub mod pictures;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

pub use backend::{BackendChoice, Deformed, Deformer};

use crate::error::Result;

#[derive(Parser, Debug)]
#[command(
    name = "sinew",
    version,
    about = "Anatomy-driven skin deformation on the GPU (Schneider & Wilhelms 1998)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The built-in creature deformed through its trot; writes frames, a report and pictures.
    Demo {
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        /// Number of frames (default: one trot cycle).
        #[arg(long)]
        frames: Option<usize>,
        /// Approximate number of skin vertices of the generated creature.
        #[arg(long, default_value_t = 20000)]
        resolution: usize,
        #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
        backend: BackendChoice,
        /// Replace existing output files.
        #[arg(long)]
        force: bool,
    },
    /// Deforms a rig's skin through its animation.
    Deform(DeformArgs),
    /// Anchoring only: per-component counts and distances, Newton failures.
    Anchor {
        rig: PathBuf,
        #[command(flatten)]
        output: ReportArgs,
    },
    /// Builds an editable rig with an anatomy fitted inside a rigged glTF skin.
    Fit {
        gltf: PathBuf,
        #[arg(long)]
        clip: Option<String>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        force: bool,
    },
    /// sinew against linear blend and dual-quaternion skinning on a rigged glTF clip: fits an
    /// anatomy, deforms frames k/N of the clip with all three, prints and reports the measures.
    Compare(compare::CompareArgs),
    /// Runs every pass on the CPU reference and on this machine's adapter and compares them.
    Conformance {
        rig: Option<PathBuf>,
        #[command(flatten)]
        output: ReportArgs,
    },
    /// The benchmarks of SPEC §9.
    Bench {
        #[arg(long, default_value = "64k,256k,1m")]
        sizes: String,
        #[arg(long, default_value_t = 64)]
        iterations: u32,
        #[command(flatten)]
        output: ReportArgs,
    },
    /// The deformation live in a window: orbit, zoom and pan with the mouse; space plays or
    /// pauses, the arrows step, A shows the anatomy, B puts LBS and DQS beside sinew.
    View(crate::view::ViewArgs),
    /// Adapters, backend, limits and features.
    Info,
}

/// `--report FILE` and `--force`, shared (flattened) by every command that writes a JSON report.
#[derive(clap::Args, Debug, Clone, Default, PartialEq, Eq)]
pub struct ReportArgs {
    /// Where to write the JSON report (`deform`: DIR/report.json when not given; the others
    /// write none without it).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Replace existing output files (without it, a file that exists is an error).
    #[arg(long)]
    pub force: bool,
}

/// `sinew deform RIG`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct DeformArgs {
    pub rig: PathBuf,
    /// Half-open frame range A..B (frames A to B-1).
    #[arg(long)]
    pub frames: Option<String>,
    #[arg(long, default_value = "out/deform")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = OutputFormat::Obj)]
    pub format: OutputFormat,
    /// Also render pictures (PNG per frame, a contact sheet and an animated GIF).
    #[arg(long)]
    pub render: bool,
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Poses deformed per GPU submit (1: one frame at a time, with per-pass GPU times in the
    /// report; more: N poses recorded in one command buffer and read back in one mapping).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub batch: u32,
    #[command(flatten)]
    pub output: ReportArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    Obj,
    Gltf,
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info => info::run(),
        Command::Fit {
            gltf,
            clip,
            out,
            force,
        } => {
            crate::output::refuse_existing(&out, force)?;
            let r = crate::fit::fit_gltf(&gltf, clip.as_deref(), &out)?;
            eprint!("{}", r.summary());
            Ok(())
        }
        Command::Demo {
            out,
            frames,
            resolution,
            backend,
            force,
        } => commands::demo(out, frames, resolution, backend, force),
        Command::Deform(args) => commands::deform(&args),
        Command::Bench {
            sizes,
            iterations,
            output,
        } => crate::bench::run(&sizes, iterations, output.report.as_deref(), output.force),
        Command::Compare(args) => compare::run(&args).map(|_| ()),
        Command::View(args) => crate::view::run(&args),
        Command::Conformance { rig, output } => {
            conformance::run(rig.as_deref(), output.report.as_deref(), output.force)
        }
        Command::Anchor { rig, output } => {
            commands::anchor(&rig, output.report.as_deref(), output.force).map(|_| ())
        }
    }
}
