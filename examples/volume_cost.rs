//! The cost of the volume term (`skin_params.volume_projections`, `cpu::volume`): one whole
//! frame of the built-in creature (64 relax iterations, as `sinew bench`'s frames) with the
//! term off, with the creature's 3 projections, and with those and the clearance of `sinew
//! fit` (`skin_params.volume_clearance` 2 % of the extent; its candidate search, done once
//! when the model is built, timed apart), on the GPU (lavapipe here) and on the CPU
//! reference, best of 3 after a warm-up (one run above 200,000 vertices); and with the creature's contact term on top (as
//! `sinew fit` writes it: `skin_params.contact_steps` 2, `contact_thickness` 0.5 % of the
//! extent; any skin size, its pairs found each step by a hash; the clearance stops at
//! `skin::clearance::MAX_VERTICES`). For benches/RESULTS.md:
//!
//!     WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe cargo run --release --example volume_cost -- 20000 1000000

use std::time::Instant;

use sinew::creature::Creature;
use sinew::gpu::{Engine, GpuContext, RelaxRun};

fn best_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> sinew::Result<()> {
    let ctx = GpuContext::new()?;
    println!("adapter: {}", ctx.summary().name);
    println!("| skin vertices | GPU frame off | GPU frame on (3 projections) | GPU on + clearance | GPU + contact | CPU frame off | CPU frame on | CPU on + clearance | CPU + contact | clearance candidates (build) | contact hash table (build) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for arg in std::env::args().skip(1) {
        let resolution: usize = arg
            .parse()
            .map_err(|_| sinew::Error::Runtime(format!("not a size: {arg}")))?;
        let creature = Creature::try_new(resolution)?;
        let pose = creature.animation.sample(creature.body.skeleton.len(), 0.3);
        // The creature's own contact (on by default) is the last column; the others go without.
        let mut base = creature.params.clone();
        base.contact_steps = 0;
        let mut clear_params = base.clone();
        clear_params.volume_clearance =
            sinew::fit::VOLUME_CLEARANCE_FRACTION * creature.skin.extent();
        let started = Instant::now();
        let (clear, _) = sinew::anchor::build_model(
            creature.body.clone(),
            creature.skin.clone(),
            clear_params,
            Default::default(),
        )?;
        let with_clearance_s = started.elapsed().as_secs_f64();
        let mut contact_params = clear.params.clone();
        contact_params.contact_steps = creature.params.contact_steps;
        let started = Instant::now();
        let (contact, _) = sinew::anchor::build_model(
            creature.body.clone(),
            creature.skin.clone(),
            contact_params,
            Default::default(),
        )?;
        let with_contact_s = started.elapsed().as_secs_f64();
        let started = Instant::now();
        let (on, _) =
            sinew::anchor::build_model(creature.body, creature.skin, base, Default::default())?;
        let build_s = started.elapsed().as_secs_f64();
        let mut off = on.clone();
        off.params.volume_projections = 0;
        let input = on.frame_input(&pose);
        // Best of 3 after a warm-up; one run after it above 200,000 vertices (a 1M frame with
        // contact takes tens of seconds on lavapipe).
        let runs = if on.vertex_count() > 200_000 { 1 } else { 3 };
        let mut row = Vec::new();
        for model in [&off, &on, &clear, &contact] {
            let mut engine = Engine::new(&ctx, model)?;
            row.push(best_ms(runs, || {
                engine.frame_with(&input, RelaxRun::exactly(64)).unwrap();
                engine.wait().unwrap();
            }));
        }
        for model in [&off, &on, &clear, &contact] {
            row.push(best_ms(runs, || {
                std::hint::black_box(sinew::cpu::frame(model, &input, Some(64)).unwrap());
            }));
        }
        println!(
            "| {} | {:.2} ms | {:.2} ms | {:.2} ms | {:.2} ms | {:.2} ms | {:.2} ms | {:.2} ms | {:.2} ms | {} entries (+{:.2} s) | {} table entries (+{:.2} s) |",
            on.vertex_count(),
            row[0],
            row[1],
            row[2],
            row[3],
            row[4],
            row[5],
            row[6],
            row[7],
            clear.clearance_triangles.len(),
            with_clearance_s - build_s,
            sinew::layout::table_entries(&contact.contact_params),
            with_contact_s - with_clearance_s
        );
    }
    Ok(())
}
