//! Every pass against the CPU on seeded random bodies: from a handful of vertices to ~100k,
//! with and without muscles, and under the other branches of the skin params (softened seams,
//! blended anchors, also past the locality reordering, area weights and prestretch).

use glam::Vec3;
use sinew::conformance::{self, run_case};
use sinew::model::SkinParams;
use sinew::testgen::{random_body, RandomBodyOptions};

use crate::{assert_case, assert_passes, ctx, default_model, poses, random_model};

/// Every pass alone from identical inputs, and whole frames, on seeded random bodies from a
/// handful of vertices up; with and without muscles.
#[test]
fn random_bodies_every_pass_within_bounds() {
    let mut cases = Vec::new();
    for (seed, vertices, frames) in [
        (11u64, 40usize, 3usize),
        (12, 400, 3),
        (13, 2000, 2),
        (14, 8000, 2),
        (15, 25_000, 1),
    ] {
        let model = random_model(seed, vertices, SkinParams::default());
        let report = run_case(ctx(), &model, &poses(&model, seed, frames)).unwrap();
        // The anchoring's promise, which the whole-frame bound relies on (see `conformance`).
        assert!(
            report.amplification <= sinew::anchor::MAX_AMPLIFICATION as f64,
            "seed {seed}: amplification {}",
            report.amplification
        );
        cases.push(assert_case(&format!("seed {seed}"), report));
    }
    for (seed, vertices) in [(16u64, 40usize), (17, 500), (18, 5000)] {
        let (body, skin) = random_body(&RandomBodyOptions {
            seed,
            target_vertices: vertices,
            muscles: false,
            ..RandomBodyOptions::default()
        });
        let model = default_model(body, skin);
        assert_eq!(model.packed.slices.len(), 0);
        let report = run_case(ctx(), &model, &poses(&model, seed, 2)).unwrap();
        assert_eq!(report.passes[0].compared, 0, "no slices to compare");
        cases.push(assert_passes(
            &format!("bones {seed}"),
            report,
            &["forward_map", "relax", "normals", "volume", "whole_frame"],
        ));
    }
    // The run-level report is the worst case per pass and stays serializable.
    let report = conformance::ConformanceReport::new(ctx().summary(), cases);
    assert!(report.ok);
    assert_eq!(report.passes.len(), 5);
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["passes"][0]["name"], "slice_frames");
    assert!(json["adapter"]["name"].is_string());
    assert_eq!(json["cases"].as_array().unwrap().len(), 8);
}

#[test]
fn hundred_thousand_vertices() {
    let model = random_model(21, 100_000, SkinParams::default());
    assert!(
        model.vertex_count() > 50_000,
        "{} vertices",
        model.vertex_count()
    );
    let report = run_case(ctx(), &model, &poses(&model, 21, 1)).unwrap();
    assert_case("100k", report);
}

#[test]
fn softened_seams_conform() {
    // Per-vertex anchor stiffness (seams.rs) travels in A.w from forward_map to relax.
    let params = SkinParams {
        seam_band: 0.3,
        seam_stiffness: 0.05,
        ..SkinParams::default()
    };
    let model = random_model(32, 3000, params);
    let soft = model.anchor_weights.iter().filter(|&&w| w < 0.999).count();
    assert!(
        soft > model.vertex_count() / 20,
        "the band must soften some vertices: {soft}"
    );
    assert!(model
        .anchor_weights
        .iter()
        .all(|&w| (0.05..=1.0).contains(&w)));
    assert_case(
        "seams",
        run_case(ctx(), &model, &poses(&model, 32, 2)).unwrap(),
    );
}

#[test]
fn blended_anchors_conform() {
    // Anchors blended across seams (`anchor`): two maps per vertex in forward_map, on muscles
    // and rigid components alike.
    let params = SkinParams {
        blend_band: 0.2,
        ..SkinParams::default()
    };
    let model = random_model(33, 3000, params);
    let blended: Vec<usize> = (0..model.vertex_count())
        .filter(|&i| model.blend_weights[i] > 0.0)
        .collect();
    assert!(
        blended.len() > model.vertex_count() / 20,
        "the band must blend some vertices: {}",
        blended.len()
    );
    assert!(model
        .blend_weights
        .iter()
        .all(|&w| (0.0..=0.5).contains(&w)));
    assert!(
        blended.iter().any(|&i| model.blend_anchors[i].is_muscle())
            && blended.iter().any(|&i| !model.blend_anchors[i].is_muscle()),
        "blend partners of both kinds"
    );
    assert_case(
        "blends",
        run_case(ctx(), &model, &poses(&model, 33, 2)).unwrap(),
    );
}

#[test]
fn blended_anchors_survive_the_locality_reordering() {
    // Past REORDER_MIN_VERTICES the model renumbers its vertices; the blend anchors and
    // weights must move with them: at rest every vertex's blended anchor is its rest position.
    let params = SkinParams {
        blend_band: 0.2,
        ..SkinParams::default()
    };
    let model = random_model(34, 40_000, params);
    assert!(model.vertex_count() >= sinew::model::REORDER_MIN_VERTICES);
    assert!(model.blend_weights.iter().filter(|&&w| w > 0.0).count() > 1000);
    let rest = model.frame_input(&sinew::body::Pose::rest(model.body.skeleton.len()));
    let out = sinew::cpu::frame(&model, &rest, Some(0)).expect("CPU frame");
    let extent = model.skin.extent();
    let worst = out
        .anchors
        .iter()
        .zip(&model.rest_positions)
        .map(|(a, r)| Vec3::new(a[0] - r[0], a[1] - r[1], a[2] - r[2]).length())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5 * extent, "rest anchors off by {worst}");
    assert_case(
        "blends 40k",
        run_case(ctx(), &model, &poses(&model, 34, 1)).unwrap(),
    );
}

#[test]
fn area_weights_compression_and_prestretch() {
    // The other branches of the spring law: area weights, prestretch, stiff anchors.
    let params = SkinParams {
        edge_weights: sinew::skin::EdgeWeights::Area,
        prestretch: 0.1,
        compress_ratio: 0.2,
        anchor_stiffness: 3.0,
        edge_stiffness: 2.0,
        ..SkinParams::default()
    };
    let model = random_model(31, 3000, params);
    assert_case(
        "area/prestretch",
        run_case(ctx(), &model, &poses(&model, 31, 2)).unwrap(),
    );
}
