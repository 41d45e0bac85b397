//! `build_model`: anchoring the skin and reporting, taking given anchors, and refusing bad
//! options with errors that name them.

use crate::support::{arm, segment, uv_sphere, v3};
use glam::{Quat, Vec3};
use sinew::anchor::build_model;
use sinew::body::{Body, Pose, Skeleton};
use sinew::model::SkinParams;

#[test]
fn build_model_anchors_the_skin_and_reports() {
    let body = arm();
    let (v, t) = uv_sphere(
        24,
        32,
        Vec3::new(0.0, -0.75, 0.0),
        Vec3::new(0.22, 1.05, 0.2),
    );
    let skin = sinew::skin::Skin::new(&v, &t);
    let n = skin.vertex_count();
    let (model, report) =
        build_model(body, skin, SkinParams::default(), Default::default()).unwrap();
    assert_eq!(model.anchors.len(), n);
    assert_eq!(report.vertices, n);
    let out =
        sinew::cpu::frame(&model, &model.frame_input(&Pose::rest(2)), None).expect("CPU frame");
    let extent = model.skin.extent();
    for (p, r) in out.positions.iter().zip(&model.skin.positions) {
        assert!((v3(*p) - *r).length() <= 1e-6 * extent);
    }
    // No components at all: an error that names the body, not a panic.
    let empty = Body {
        skeleton: Skeleton {
            segments: vec![segment("s", None, Vec3::ZERO, Quat::IDENTITY)],
        },
        ..Body::default()
    };
    let skin = sinew::skin::Skin::new(&v, &t);
    let e = build_model(empty, skin, SkinParams::default(), Default::default()).unwrap_err();
    assert!(e.to_string().starts_with("body:"), "{e}");
}

/// The builder's other inputs: given anchors are packed as given (a rest frame gives them
/// back through the forward map), and a wrong count, an anchor naming no component or muscle
/// section, or weight lists not one per file vertex are errors naming the option, not panics.
#[test]
fn build_model_takes_given_anchors_and_refuses_bad_options() {
    let (v, t) = uv_sphere(
        12,
        16,
        Vec3::new(0.0, -0.75, 0.0),
        Vec3::new(0.22, 1.05, 0.2),
    );
    let skin = sinew::skin::Skin::new(&v, &t);
    let found = build_model(
        arm(),
        skin.clone(),
        SkinParams::default(),
        Default::default(),
    )
    .unwrap()
    .0;
    let n = skin.vertex_count();
    let given = |anchors: Vec<sinew::layout::VertexAnchor>| sinew::anchor::BuildOptions {
        anchors: Some(anchors),
        ..Default::default()
    };
    let (model, report) = build_model(
        arm(),
        skin.clone(),
        SkinParams::default(),
        given(found.anchors.clone()),
    )
    .unwrap();
    assert_eq!(model.anchors, found.anchors);
    assert_eq!((report.vertices, report.components.len()), (n, 0));

    let e = build_model(
        arm(),
        skin.clone(),
        SkinParams::default(),
        given(found.anchors[1..].to_vec()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("options.anchors:") && e.contains(&format!("{n} welded vertices")),
        "{e}"
    );
    let mut bad = found.anchors.clone();
    bad[5] = sinew::layout::VertexAnchor::rigid(99, [0.0; 3]);
    let e = build_model(arm(), skin.clone(), SkinParams::default(), given(bad))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "options.anchors[5]: no rigid component 99");
    bad = found.anchors.clone();
    bad[7] = sinew::layout::VertexAnchor::muscle(1000, [0.0; 3]);
    let e = build_model(arm(), skin.clone(), SkinParams::default(), given(bad))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "options.anchors[7]: no muscle section 1000");
    let both = sinew::anchor::BuildOptions {
        bones: Some(sinew::anchor::BoneRestriction::from_lists(&vec![
            Vec::new();
            n
        ])),
        ..given(found.anchors.clone())
    };
    let e = build_model(arm(), skin.clone(), SkinParams::default(), both)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("options: both anchors and bones given"),
        "{e}"
    );
    // Given anchors skip the search, not the checks of the skin it would have read.
    let mut nan = v.clone();
    nan[3].x = f32::NAN;
    let e = build_model(
        arm(),
        sinew::skin::Skin::new(&nan, &t),
        SkinParams::default(),
        given(found.anchors.clone()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("skin vertex ") && e.ends_with("is not finite"),
        "{e}"
    );

    let weights = sinew::anchor::BuildOptions {
        lbs_weights: Some(vec![vec![(0, 1.0)]; 3]),
        ..Default::default()
    };
    let e = build_model(arm(), skin, SkinParams::default(), weights)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("options.lbs_weights:"), "{e}");
}
