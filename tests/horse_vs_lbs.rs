//! The real horse (../shared/data/horse), fitted by `sinew fit` and deformed through its Gallop
//! on the GPU (lavapipe), against the glTF's own linear blend skinning at the same poses: at the
//! worst Gallop frame (LBS's largest volume loss) sinew must lose less volume and have no more
//! self-intersecting triangle pairs. (The rows also hold dual-quaternion skinning, printed.)

use sinew::backend::BackendChoice;
use sinew::compare::{fit_and_compare, CompareRow};

/// The horse fitted and compared over `frames` frames of its Gallop (GPU), and the frame where
/// LBS loses the most volume.
fn gallop(frames: usize) -> (Vec<CompareRow>, CompareRow) {
    let gltf = sinew::assets::path("horse/Horse.gltf");
    let rows = fit_and_compare(&gltf, "Gallop", frames, BackendChoice::Gpu)
        .expect("a GPU adapter (lavapipe: see README) and the horse data");
    let worst = rows
        .iter()
        .max_by(|a, b| (-a.lbs.volume_change).total_cmp(&-b.lbs.volume_change))
        .unwrap()
        .clone();
    (rows, worst)
}

#[test]
fn sinew_keeps_volume_better_than_lbs_on_the_gallop() {
    sinew::require_assets!();
    let (rows, worst) = gallop(8);
    println!("{}", sinew::compare::table("Gallop", &rows));
    // The reference poses' own figures (SOURCE.md): LBS loses up to ~8 % and self-intersects.
    assert!(
        worst.lbs.volume_change < -0.05,
        "LBS's worst Gallop frame loses {:.2} %",
        100.0 * worst.lbs.volume_change
    );
    assert!(worst.lbs.self_intersections > 0);
    assert!(
        worst.sinew.volume_change.abs() < worst.lbs.volume_change.abs(),
        "frame {}: sinew {:.2} % vs LBS {:.2} %",
        worst.frame,
        100.0 * worst.sinew.volume_change,
        100.0 * worst.lbs.volume_change
    );
    println!(
        "self-intersecting pairs at frame {}: sinew {}, LBS {}",
        worst.frame, worst.sinew.self_intersections, worst.lbs.self_intersections
    );
    assert!(
        worst.sinew.self_intersections <= worst.lbs.self_intersections,
        "frame {}: sinew {} self-intersecting pairs vs LBS {}",
        worst.frame,
        worst.sinew.self_intersections,
        worst.lbs.self_intersections
    );
    // And over the whole clip sinew's largest volume change stays below LBS's largest.
    let most =
        |f: &dyn Fn(&sinew::compare::CompareRow) -> f64| rows.iter().map(f).fold(0.0f64, f64::max);
    assert!(most(&|r| r.sinew.volume_change.abs()) < most(&|r| r.lbs.volume_change.abs()));
}

/// The same comparison at the clip's own key rate: 18 frames at k/18 of its 0.6 s, every 30 fps
/// key but the last. LBS's worst frame there (t = 1/6 s) is worse than any of the 8 reference
/// poses.
#[test]
fn sinew_beats_lbs_at_the_worst_frame_of_the_gallop_at_its_key_rate() {
    sinew::require_assets!();
    let (_, worst) = gallop(18);
    println!(
        "worst LBS frame {} (t = {:.3} s): volume sinew {:.2} % LBS {:.2} % DQS {:.2} %, self-intersecting pairs sinew {} LBS {} DQS {}",
        worst.frame,
        worst.time,
        100.0 * worst.sinew.volume_change,
        100.0 * worst.lbs.volume_change,
        100.0 * worst.dqs.volume_change,
        worst.sinew.self_intersections,
        worst.lbs.self_intersections,
        worst.dqs.self_intersections
    );
    assert!(worst.lbs.volume_change < -0.08);
    assert!(worst.sinew.volume_change.abs() < worst.lbs.volume_change.abs());
    assert!(worst.sinew.self_intersections <= worst.lbs.self_intersections);
}
