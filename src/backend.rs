//! Which machine deforms: the GPU engine or the CPU reference (SPEC §7 `--backend`).
//!
//! `auto` takes a GPU adapter when there is one and otherwise the CPU reference, saying so on
//! stderr; `gpu` fails with the adapter error (which says how to get one); `cpu` never opens a
//! device. Both give the same `frame::Frame`, in welded vertex order.

use crate::cpu;
use crate::error::Result;
use crate::frame::Frame;
use crate::gpu::{Engine, GpuContext};
use crate::model::{FrameInput, Model};

/// The `--backend` choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// A GPU adapter when one opens, else the CPU reference (said on stderr)
    #[default]
    Auto,
    /// A GPU adapter, or the error that says why none opened; never the CPU
    Gpu,
    /// The CPU reference; no device is opened
    Cpu,
}

/// A model bound to a backend. (One per run: the GPU variant's size does not matter.)
#[expect(
    clippy::large_enum_variant,
    reason = "one per run: the GPU variant's size does not matter"
)]
pub enum Deformer<'m> {
    /// The CPU reference (`cpu::frame`), reading the model directly: validated once here,
    /// each frame's input checked as `cpu::frame` checks it.
    Cpu {
        /// The model deformed, validated when the backend opened.
        model: &'m Model,
    },
    /// The GPU engine, its buffers uploaded from the model once.
    Gpu {
        /// The model deformed (what the engine was built from).
        model: &'m Model,
        /// The pipelines and the model's buffers on `ctx`'s device.
        engine: Box<Engine>,
        /// The adapter, device and queue the engine runs on.
        ctx: GpuContext,
    },
}

impl<'m> Deformer<'m> {
    /// Opens the backend `choice` asks for. `auto` falls back to the CPU with a note on stderr.
    pub fn new(model: &'m Model, choice: BackendChoice) -> Result<Deformer<'m>> {
        match choice {
            BackendChoice::Cpu => {
                model.validate()?;
                Ok(Deformer::Cpu { model })
            }
            BackendChoice::Gpu => Self::open_gpu(model),
            BackendChoice::Auto => match GpuContext::new() {
                Ok(ctx) => {
                    let engine = Engine::new(&ctx, model)?;
                    Ok(Deformer::Gpu {
                        model,
                        engine: Box::new(engine),
                        ctx,
                    })
                }
                Err(e) => {
                    eprintln!("sinew: no GPU adapter ({e}); using the CPU reference");
                    model.validate()?;
                    Ok(Deformer::Cpu { model })
                }
            },
        }
    }

    fn open_gpu(model: &'m Model) -> Result<Deformer<'m>> {
        let ctx = GpuContext::new()?;
        let engine = Engine::new(&ctx, model)?;
        Ok(Deformer::Gpu {
            model,
            engine: Box::new(engine),
            ctx,
        })
    }

    /// `"cpu"` or `"gpu"`: the `backend` field of the deform and compare reports.
    pub fn backend_name(&self) -> &'static str {
        match self {
            Deformer::Cpu { .. } => "cpu",
            Deformer::Gpu { .. } => "gpu",
        }
    }

    /// The reports' `adapter` field: the GPU adapter's summary, or the CPU reference and its
    /// thread count.
    pub fn adapter(&self) -> String {
        match self {
            Deformer::Cpu { .. } => {
                format!("CPU reference ({} threads)", rayon::current_num_threads())
            }
            Deformer::Gpu { ctx, .. } => ctx.summary().to_string(),
        }
    }

    /// The device and engine, when deforming on the GPU.
    pub fn gpu(&self) -> Option<(&GpuContext, &Engine)> {
        match self {
            Deformer::Gpu { ctx, engine, .. } => Some((ctx, engine)),
            Deformer::Cpu { .. } => None,
        }
    }

    /// The model this deformer was opened on, either backend.
    pub fn model(&self) -> &Model {
        match self {
            Deformer::Cpu { model } | Deformer::Gpu { model, .. } => model,
        }
    }

    /// Deforms one frame and brings the result to the CPU.
    pub fn frame(&mut self, input: &FrameInput) -> Result<Frame> {
        match self {
            Deformer::Cpu { model } => {
                // Validated when the backend opened; the input is checked on every frame.
                model.check_input(input)?;
                Ok(cpu::frame_checked(model, input, None))
            }
            Deformer::Gpu { engine, .. } => {
                engine.frame(input)?;
                engine.read_back()
            }
        }
    }

    /// Deforms every pose of `inputs` and brings the results to the CPU: on the GPU in as
    /// few submits as the engine's read-back budget allows (`Engine::frames`), on the CPU one
    /// after the other. The same frames as [`Deformer::frame`] per pose, without pass times.
    pub fn frames(&mut self, inputs: &[FrameInput]) -> Result<Vec<Frame>> {
        match self {
            Deformer::Cpu { .. } => inputs.iter().map(|i| self.frame(i)).collect(),
            Deformer::Gpu { engine, .. } => engine.frames(inputs),
        }
    }
}
