//! Every pass against the CPU on the real horse mesh: its skin over a random body's anatomy,
//! and the anatomy `sinew fit` places inside it, through its Gallop clip.

use glam::Vec3;
use sinew::conformance::run_case;
use sinew::model::FrameInput;
use sinew::skin::Skin;
use sinew::testgen::{random_body, RandomBodyOptions};

use crate::{assert_case, ctx, default_model, poses};

/// The real horse skin (1093 welded vertices, irregular triangles), with the anatomy of a
/// seeded random body; the horse is scaled uniformly and centred into that body's own skin box
/// so that the anchoring is of the usual kind.
#[test]
fn real_horse_mesh() {
    sinew::require_assets!();
    let path = sinew::assets::path("horse/horse.obj");
    let (models, _) = tobj::load_obj(
        &path,
        &tobj::LoadOptions {
            triangulate: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for m in &models {
        let base = positions.len() as u32;
        positions.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    let (body, body_skin) = random_body(&RandomBodyOptions {
        seed: 41,
        target_vertices: 2000,
        ..RandomBodyOptions::default()
    });
    let (lo, hi) = sinew::skin::bounding_box(&body_skin.positions).unwrap();
    let (hlo, hhi) = sinew::skin::bounding_box(&positions).unwrap();
    let scale = (hi - lo).length() / (hhi - hlo).length();
    let placed: Vec<Vec3> = positions
        .iter()
        .map(|p| (*p - (hlo + hhi) * 0.5) * scale + (lo + hi) * 0.5)
        .collect();
    let skin = Skin::new(&placed, &triangles);
    assert_eq!(skin.vertex_count(), 1093);
    let model = default_model(body, skin);
    assert_case(
        "horse",
        run_case(ctx(), &model, &poses(&model, 41, 4)).unwrap(),
    );
}

/// The real horse with the anatomy `sinew fit` places inside its skin (43 bones, 8 stuffing,
/// 20 muscles), through frames of its own Gallop clip.
#[test]
fn fitted_horse_gallop() {
    sinew::require_assets!();
    let gltf = sinew::assets::path("horse/Horse.gltf");
    let dir = std::env::temp_dir().join(format!("sinew-conformance-horse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig_path = dir.join("horse.rig.json");
    sinew::fit::fit_gltf(&gltf, Some("Gallop"), &rig_path).unwrap();
    let rig = sinew::rig::load_rig(&rig_path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let model =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap()
            .0;
    assert!(model.body.muscles.len() >= 10 && model.vertex_count() == 1093);
    let segments = model.body.skeleton.len();
    let inputs: Vec<FrameInput> = (0..rig.animation.frame_count())
        .step_by(4)
        .map(|k| model.frame_input(&rig.animation.sample_frame(segments, k)))
        .collect();
    assert!(inputs.len() >= 4);
    assert_case("fitted horse", run_case(ctx(), &model, &inputs).unwrap());
}
