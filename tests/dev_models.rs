//! The bar of the dev models (horse, wolf, fox, human; two clips each, 8 frames at
//! t = k/8 x T): `sinew fit` builds muscles and stuffing, and sinew, on the GPU, keeps the
//! enclosed volume better than both linear blend skinning and dual-quaternion skinning on its
//! worst frame. Where sinew also has no more crossings beyond the bind pose than LBS, and no
//! larger edge strain on any frame, that is held too; the cases where it does not yet (the wolf's
//! crossings, one frame of the human's Walk strain) are printed with their figures and listed in
//! `NOT_YET`, so that a change that fixes one shows up here and one that breaks another fails.

use std::path::PathBuf;

use sinew::backend::BackendChoice;
use sinew::compare::{compare_clip, fit_model, most_crossings, worst_frame, CompareRow, Method};

fn data(rel: &str) -> PathBuf {
    sinew::assets::path(rel)
}

use sinew::assets::DEV_CASES as CASES;

/// (model, clip, what does not hold yet): "crossings" (more than LBS at sinew's worst frame)
/// or "strain" (a larger largest edge strain than LBS on some frame).
const NOT_YET: [(&str, &str, &str); 0] = [];

fn holds(model: &str, clip: &str, what: &str) -> bool {
    !NOT_YET.contains(&(model, clip, what))
}

fn worst_volume(rows: &[CompareRow], m: Method) -> f64 {
    worst_frame(rows, m).unwrap().of(m).volume_change
}

#[test]
fn sinew_keeps_volume_better_than_lbs_and_dqs_on_every_dev_clip() {
    sinew::require_assets!();
    let mut failures = Vec::new();
    for (model, clip) in CASES {
        let fitted = fit_model(&data(model), clip).unwrap_or_else(|e| panic!("{model}: {e}"));
        // (a) a real anatomy.
        assert!(
            fitted.fit.muscles > 0 && fitted.fit.stuffing > 0,
            "{model}: {} muscles, {} stuffing",
            fitted.fit.muscles,
            fitted.fit.stuffing
        );
        let rows = compare_clip(&fitted.asset, &fitted.model, clip, 8, BackendChoice::Gpu)
            .unwrap_or_else(|e| panic!("{model} {clip}: {e}"));
        let [s, l, d] = Method::ALL.map(|m| worst_volume(&rows, m));
        let [cs, cl, cd] = Method::ALL.map(|m| most_crossings(&rows, m).unwrap().of(m).crossings);
        let strain_worse: Vec<usize> = rows
            .iter()
            .filter(|r| r.sinew.strain_max > r.lbs.strain_max)
            .map(|r| r.frame)
            .collect();
        eprintln!(
            "{model} {clip}: worst volume sinew {:+.3} % LBS {:+.2} % DQS {:+.2} %; most crossings sinew {cs} LBS {cl} DQS {cd}; frames with more strain than LBS {strain_worse:?}",
            100.0 * s,
            100.0 * l,
            100.0 * d
        );
        // (b) smaller worst-frame |volume change| than both baselines.
        if !(s.abs() < l.abs() && s.abs() < d.abs()) {
            failures.push(format!("{model} {clip}: volume {s} vs LBS {l}, DQS {d}"));
        }
        // And held, not merely less lost: the volume term restores it to rounding.
        assert!(s.abs() < 1e-3, "{model} {clip}: {s}");
        // (c) no more crossings beyond the bind pose than LBS, where that holds already.
        if holds(model, clip, "crossings") && cs > cl {
            failures.push(format!("{model} {clip}: {cs} crossings vs LBS {cl}"));
        }
        if !holds(model, clip, "crossings") && cs <= cl {
            failures.push(format!(
                "{model} {clip}: crossings now hold ({cs} vs LBS {cl}): take it off NOT_YET"
            ));
        }
        // (d) no larger edge strain than LBS on any frame, where that holds already.
        if holds(model, clip, "strain") != strain_worse.is_empty() {
            failures.push(format!(
                "{model} {clip}: frames with more strain than LBS {strain_worse:?} (NOT_YET says {})",
                if holds(model, clip, "strain") { "none" } else { "some" }
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
