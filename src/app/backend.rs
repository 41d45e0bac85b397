//! Which machine deforms: the GPU engine or the CPU reference (SPEC §7 `--backend`).
//!
//! `auto` takes a GPU adapter when there is one and otherwise the CPU reference, saying so on
//! stderr; `gpu` fails with the adapter error (which says how to get one); `cpu` never opens a
//! device. Both give the same `Deformed` frame, in welded vertex order.

use crate::cpu;
use crate::error::Result;
use crate::gpu::{Engine, GpuContext, PassMs};
use crate::model::{FrameInput, Model};

/// The `--backend` choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    #[default]
    Auto,
    Gpu,
    Cpu,
}

/// One deformed frame, whichever backend made it.
#[derive(Clone, Debug, PartialEq)]
pub struct Deformed {
    pub positions: Vec<[f32; 4]>,
    pub normals: Vec<[f32; 4]>,
    /// The virtual anchors this frame (`A`), for the anchor-distance measure.
    pub anchors: Vec<[f32; 4]>,
    pub iterations: u32,
    pub residual: f32,
    pub pass_ms: Option<PassMs>,
}

/// A model bound to a backend. (One per run: the GPU variant's size does not matter.)
#[expect(
    clippy::large_enum_variant,
    reason = "one per run: the GPU variant's size does not matter"
)]
pub enum Deformer<'m> {
    Cpu {
        model: &'m Model,
    },
    Gpu {
        model: &'m Model,
        engine: Box<Engine>,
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

    /// "cpu" or the adapter's description.
    pub fn backend_name(&self) -> &'static str {
        match self {
            Deformer::Cpu { .. } => "cpu",
            Deformer::Gpu { .. } => "gpu",
        }
    }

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

    pub fn model(&self) -> &Model {
        match self {
            Deformer::Cpu { model } | Deformer::Gpu { model, .. } => model,
        }
    }

    /// Deforms one frame and brings the result to the CPU.
    pub fn frame(&mut self, input: &FrameInput) -> Result<Deformed> {
        match self {
            Deformer::Cpu { model } => {
                let out = cpu::frame(model, input, None);
                Ok(Deformed {
                    positions: out.positions,
                    normals: out.normals,
                    anchors: out.anchors,
                    iterations: out.relax.iterations,
                    residual: out.relax.residual,
                    pass_ms: None,
                })
            }
            Deformer::Gpu { engine, .. } => {
                engine.frame(input)?;
                let r = engine.read_back()?;
                let anchors = engine.read_anchors()?;
                Ok(Deformed {
                    positions: r.positions,
                    normals: r.normals,
                    anchors,
                    iterations: r.iterations,
                    residual: r.residual,
                    pass_ms: r.pass_ms,
                })
            }
        }
    }

    /// Deforms every pose of `inputs` and brings the results to the CPU: on the GPU in as
    /// few submits as the engine's read-back budget allows (`Engine::frames`), on the CPU one
    /// after the other. The same frames as [`Deformer::frame`] per pose, without pass times.
    pub fn frames(&mut self, inputs: &[FrameInput]) -> Result<Vec<Deformed>> {
        match self {
            Deformer::Cpu { .. } => inputs.iter().map(|i| self.frame(i)).collect(),
            Deformer::Gpu { engine, .. } => Ok(engine
                .frames(inputs)?
                .into_iter()
                .map(|f| Deformed {
                    positions: f.result.positions,
                    normals: f.result.normals,
                    anchors: f.anchors,
                    iterations: f.result.iterations,
                    residual: f.result.residual,
                    pass_ms: None,
                })
                .collect()),
        }
    }
}
