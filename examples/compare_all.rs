//! The README's table of the dev models: for each model and clip, `sinew fit`'s anatomy and,
//! over 8 frames at t = k/8 x T, the worst-frame volume change and the most crossings beyond
//! the bind pose of sinew, LBS and DQS, and the largest edge strain of sinew and LBS.
//!
//! `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe cargo run --release --example compare_all`
//! (`OVERRIDE='{"anchor_stiffness": 1}'`: the fitted rigs with these `skin_params` replaced,
//! `sinew::compare::fit_model_with`)
//! (sinew on the GPU when there is one, else on the CPU reference; the two agree to 1e-5 of
//! the extent). Reads the assets directory (`sinew::assets`: `SINEW_ASSETS`, default
//! `../shared/data`).

use sinew::backend::BackendChoice;
use sinew::compare::{
    compare_clip, fit_model, fit_model_with, most_crossings, worst_frame, Method,
};

use sinew::assets::DEV_CASES as CASES;

fn main() -> sinew::Result<()> {
    let data = sinew::assets::dir();
    println!("| model / clip | anatomy (bones, stuffing, muscles) | worst-frame volume change sinew / LBS / DQS | most crossings beyond bind sinew / LBS / DQS | largest edge strain sinew / LBS | frames sinew strains more than LBS |");
    println!("|---|---|---|---|---|---|");
    for (model, clip) in CASES {
        let f = match std::env::var("OVERRIDE") {
            Ok(o) => fit_model_with(&data.join(model), clip, &o)?,
            Err(_) => fit_model(&data.join(model), clip)?,
        };
        let rows = compare_clip(&f.asset, &f.model, clip, 8, BackendChoice::Auto)?;
        let vol = Method::ALL.map(|m| 100.0 * worst_frame(&rows, m).unwrap().of(m).volume_change);
        let cross = Method::ALL.map(|m| most_crossings(&rows, m).unwrap().of(m).crossings);
        let strain = |m: Method| rows.iter().map(|r| r.of(m).strain_max).fold(0.0, f64::max);
        let worse = rows
            .iter()
            .filter(|r| r.sinew.strain_max > r.lbs.strain_max)
            .count();
        let name = model.split('/').next().unwrap_or(model);
        println!(
            "| {name} {clip} | {}, {}, {} | {:+.2} % / {:+.2} % / {:+.2} % | {} / {} / {} | {:.2} / {:.2} | {worse} of {} |",
            f.fit.bones, f.fit.stuffing, f.fit.muscles,
            vol[0], vol[1], vol[2],
            cross[0], cross[1], cross[2],
            strain(Method::Sinew), strain(Method::Lbs),
            rows.len()
        );
    }
    Ok(())
}
