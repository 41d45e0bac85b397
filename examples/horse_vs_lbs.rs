//! The README's comparison table: sinew (anatomy fitted by `sinew fit`) against the glTF's own
//! linear blend skinning (LBS) and against dual-quaternion skinning (DQS), on the real horse's
//! Gallop and Walk, 8 frames each.
//!
//!     cargo run --release --example horse_vs_lbs [-- cpu]

use sinew::backend::BackendChoice;

fn main() -> sinew::Result<()> {
    let backend = match std::env::args().nth(1).as_deref() {
        Some("cpu") => BackendChoice::Cpu,
        Some("gpu") => BackendChoice::Gpu,
        _ => BackendChoice::Auto,
    };
    let gltf = sinew::assets::path("horse/Horse.gltf");
    for clip in ["Gallop", "Walk"] {
        let rows = sinew::compare::fit_and_compare(&gltf, clip, 8, backend)?;
        println!("{}", sinew::compare::table(clip, &rows));
    }
    Ok(())
}
