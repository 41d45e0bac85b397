//! The command line's commands, as library functions so that tests can drive them.

pub mod commands;
pub mod compare;
pub mod conformance;
pub mod info;
pub mod job;
pub mod pictures;
pub mod view;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::backend::BackendChoice;

use crate::error::Result;

/// The parsed `sinew` command line (`Cli::parse()` in `main`), handed to [`run`].
#[derive(Parser, Debug)]
#[command(
    name = "sinew",
    version,
    about = "Anatomy-driven skin deformation on the GPU (Schneider & Wilhelms 1998)"
)]
pub struct Cli {
    /// The subcommand given (`sinew demo`, `sinew deform RIG`, ...) with its options.
    #[command(subcommand)]
    pub command: Command,
}

/// The `sinew` subcommands of SPEC §7 (plus `compare` and `view`), each with its options.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// The built-in creature deformed through its trot; writes frames, a report and pictures.
    Demo(DemoArgs),
    /// Deforms a rig's skin through its animation.
    Deform(DeformArgs),
    /// Anchoring only: per-component counts and distances, Newton failures.
    Anchor(AnchorArgs),
    /// Builds an editable rig with an anatomy fitted inside a rigged glTF skin.
    Fit(FitArgs),
    /// sinew against linear blend and dual-quaternion skinning on a rigged glTF clip: fits an
    /// anatomy, deforms frames k/N of the clip with all three, prints and reports the measures.
    Compare(compare::CompareArgs),
    /// Runs every pass on the CPU reference and on this machine's adapter and compares them.
    Conformance(ConformanceArgs),
    /// The benchmarks of SPEC §9.
    Bench(BenchArgs),
    /// The deformation live in a window: orbit, zoom and pan with the mouse; space plays or
    /// pauses, the arrows step, A shows the anatomy, B puts LBS and DQS beside sinew.
    View(view::ViewArgs),
    /// Adapters, backend, limits and features.
    Info,
}

/// `--force`, shared (flattened) by every command that writes files: without it a file that
/// exists is an error that says so (`io::refuse_existing`), never silently replaced.
#[derive(clap::Args, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Overwrite {
    /// Replace existing output files (without it, a file that exists is an error).
    #[arg(long)]
    pub force: bool,
}

/// `--report FILE` and `--force`, shared (flattened) by every command that writes a JSON report.
#[derive(clap::Args, Debug, Clone, Default, PartialEq, Eq)]
pub struct ReportArgs {
    /// Where to write the JSON report (`deform`: DIR/report.json when not given; the others
    /// write none without it).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

/// `sinew demo`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Output directory for the frames, animation.glb, report.json and pictures.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Number of frames (default: one trot cycle).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Approximate number of skin vertices of the generated creature.
    #[arg(long, default_value_t = 20000)]
    pub resolution: usize,
    /// What deforms: auto (a GPU adapter if there is one, else the CPU reference), gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// `--force`: replace existing output files.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

/// `sinew anchor RIG`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct AnchorArgs {
    /// The rig file (JSON, SPEC §6) whose skin is anchored to its anatomy.
    pub rig: PathBuf,
    /// `--report FILE` (the anchoring table as JSON) and `--force`.
    #[command(flatten)]
    pub output: ReportArgs,
}

/// `sinew fit GLTF --out RIG`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct FitArgs {
    /// The rigged glTF/GLB whose skin gets the anatomy.
    pub gltf: PathBuf,
    /// The clip the rig's animation is taken from (default: the first).
    #[arg(long)]
    pub clip: Option<String>,
    /// The rig file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// `--force`: replace the rig file if it exists.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

/// `sinew conformance [RIG]`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct ConformanceArgs {
    /// A rig to check (up to 8 of its frames) instead of the built-in cases.
    pub rig: Option<PathBuf>,
    /// `--report FILE` (the conformance JSON) and `--force`.
    #[command(flatten)]
    pub output: ReportArgs,
}

/// `sinew bench`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// Skin sizes, comma-separated (`k` and `m` suffixes).
    #[arg(long, default_value = "64k,256k,1m")]
    pub sizes: String,
    /// Relax iterations per measured frame.
    #[arg(long, default_value_t = 64)]
    pub iterations: u32,
    /// The sizes (of `--sizes`) whose creature rows also time whole frames; default all. A
    /// whole frame at 4M vertices takes minutes on lavapipe, its relaxation alone seconds.
    #[arg(long)]
    pub frame_sizes: Option<String>,
    /// `--report FILE` (the benchmark JSON of SPEC §9) and `--force`.
    #[command(flatten)]
    pub output: ReportArgs,
}

/// `sinew deform RIG`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct DeformArgs {
    /// The rig file (JSON, SPEC §6): skin, anatomy, skin parameters and animation.
    pub rig: PathBuf,
    /// Half-open frame range A..B (frames A to B-1).
    #[arg(long)]
    pub frames: Option<String>,
    /// Output directory: frames/NNNN.obj or animation.glb, report.json, pictures.
    #[arg(long, default_value = "out/deform")]
    pub out: PathBuf,
    /// Output format: obj (one OBJ per frame) or gltf (one morph-target animation.glb).
    #[arg(long, value_enum, default_value_t = OutputFormat::Obj)]
    pub format: OutputFormat,
    /// Also render pictures (PNG per frame, a contact sheet and an animated GIF).
    #[arg(long)]
    pub render: bool,
    /// What deforms: auto (a GPU adapter if there is one, else the CPU reference), gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Poses deformed per GPU submit (1: one frame at a time, with per-pass GPU times in the
    /// report; more: N poses recorded in one command buffer and read back in one mapping).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub batch: u32,
    /// `--report FILE` (default `OUT/report.json`) and `--force` (replace existing outputs).
    #[command(flatten)]
    pub output: ReportArgs,
}

/// `sinew deform --format`: how the deformed frames are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    /// frames/NNNN.obj, one per frame: the input skin's own vertices, faces and UVs, new normals.
    Obj,
    /// animation.glb: one binary glTF, the frames as morph targets of the rest skin.
    Gltf,
}

/// Runs the parsed command; its error's `exit_code` is the process's exit status (1 or 2).
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info => info::run(),
        Command::Fit(a) => {
            crate::io::refuse_existing(&a.out, a.overwrite.force)?;
            let r = crate::fit::fit_gltf(&a.gltf, a.clip.as_deref(), &a.out)?;
            eprint!("{}", r.summary());
            Ok(())
        }
        Command::Demo(a) => {
            commands::demo(a.out, a.frames, a.resolution, a.backend, a.overwrite.force)
        }
        Command::Deform(args) => commands::deform(&args),
        Command::Bench(a) => crate::bench::run(
            &a.sizes,
            a.frame_sizes.as_deref(),
            a.iterations,
            a.output.report.as_deref(),
            a.output.overwrite.force,
        ),
        Command::Compare(args) => compare::run(&args).map(|_| ()),
        Command::View(args) => view::run(&args),
        Command::Conformance(a) => conformance::run(
            a.rig.as_deref(),
            a.output.report.as_deref(),
            a.output.overwrite.force,
        ),
        Command::Anchor(a) => {
            commands::anchor(&a.rig, a.output.report.as_deref(), a.output.overwrite.force)
                .map(|_| ())
        }
    }
}
