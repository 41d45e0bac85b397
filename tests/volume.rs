//! The volume projection (`cpu::volume`) against independent truth: the divergence-theorem
//! volume against the f64 signed-tetrahedra sum, a shrunken sphere projected back onto its
//! rest volume (and onto the sphere itself: the step is along the normals), rigid motions
//! left alone, 0 projections changing nothing, and with `locality` the correction confined to
//! the skin that is off its anchors. The GPU twin is compared with it in
//! `tests/gpu_conformance/` (the fitted horse holds its volume).

use glam::{Quat, Vec3};
use sinew::cpu::volume::{enclosed_volume, project_volume};
use sinew::layout::VolumeParams;
use sinew::skin::Skin;

/// An icosphere of radius 1 (`levels` subdivisions of the icosahedron), as a welded skin.
fn icosphere(levels: usize) -> Skin {
    let (mut p, mut t) = sinew::testgen::icosahedron();
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for tri in &t {
            let mut m = [0u32; 3];
            for e in 0..3 {
                let (a, b) = (tri[e].min(tri[(e + 1) % 3]), tri[e].max(tri[(e + 1) % 3]));
                m[e] = *mid.entry((a, b)).or_insert_with(|| {
                    p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                    (p.len() - 1) as u32
                });
            }
            next.extend([
                [tri[0], m[0], m[2]],
                [tri[1], m[1], m[0]],
                [tri[2], m[2], m[1]],
                [m[0], m[1], m[2]],
            ]);
        }
        t = next;
    }
    let p: Vec<Vec3> = p.iter().map(|v| v.normalize()).collect();
    Skin::new(&p, &t)
}

fn as4(p: &[Vec3]) -> Vec<[f32; 4]> {
    p.iter().map(|v| [v.x, v.y, v.z, 1.0]).collect()
}

fn params_for(skin: &Skin, rest: &[[f32; 4]]) -> VolumeParams {
    VolumeParams {
        rest_volume: enclosed_volume(
            rest,
            &skin.triangles,
            &skin.triangle_offsets,
            &skin.vertex_triangles,
        ),
        stiffness: 1.0,
        partial_count: 0,
        vertex_count: skin.vertex_count() as u32,
        locality: 0.0,
        clearance: 0.0,
        _pad1: 0.0,
        _pad2: 0.0,
    }
}

/// Without locality the anchors do not matter: the rest positions stand in for them.
fn project(skin: &Skin, params: &VolumeParams, projections: u32, x: &mut [[f32; 4]]) {
    let anchors = as4(&skin.positions);
    project_local(skin, params, &anchors, projections, x);
}

fn project_local(
    skin: &Skin,
    params: &VolumeParams,
    anchors: &[[f32; 4]],
    projections: u32,
    x: &mut [[f32; 4]],
) {
    project_volume(
        params,
        anchors,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
        &[],
        &[],
        projections,
        x,
    );
}

fn volume_f64(skin: &Skin, x: &[[f32; 4]]) -> f64 {
    let p: Vec<Vec3> = x.iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect();
    skin.volume(&p)
}

#[test]
fn the_divergence_theorem_volume_is_the_tetrahedra_sum() {
    let skin = icosphere(4); // 2,562 vertices
    let rest = as4(&skin.positions);
    let v = enclosed_volume(
        &rest,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
    ) as f64;
    let truth = skin.volume(&skin.positions);
    assert!((v - truth).abs() < 1e-6 * truth, "{v} vs {truth}");
    // And close to the ball's 4/3 pi (the icosphere is inscribed: a little less).
    let ball = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(truth < ball && truth > 0.99 * ball, "{truth}");
    // Far from the origin the sum is taken about vertex 0 and keeps its digits.
    let far: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| {
            let q = *p + Vec3::new(1000.0, -2000.0, 500.0);
            [q.x, q.y, q.z, 1.0]
        })
        .collect();
    let v_far = enclosed_volume(
        &far,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
    ) as f64;
    assert!((v_far - truth).abs() < 1e-3 * truth, "{v_far} vs {truth}");
}

#[test]
fn a_shrunken_sphere_is_projected_back_onto_itself() {
    let skin = icosphere(3);
    let rest = as4(&skin.positions);
    let params = params_for(&skin, &rest);
    let v0 = volume_f64(&skin, &rest);
    for shrink in [0.9f32, 0.97, 1.05] {
        let mut x: Vec<[f32; 4]> = skin
            .positions
            .iter()
            .map(|p| [p.x * shrink, p.y * shrink, p.z * shrink, 1.0])
            .collect();
        let before = volume_f64(&skin, &x);
        assert!(((before - v0) / v0).abs() > 0.1 * (1.0 - shrink.powi(3)).abs() as f64);
        project(&skin, &params, 3, &mut x);
        let after = volume_f64(&skin, &x);
        assert!(
            ((after - v0) / v0).abs() < 1e-5,
            "shrink {shrink}: {before} -> {after}, rest {v0}"
        );
        // The step is along the area vectors, which on a sphere point out radially: every
        // vertex moved along its own radius, in or out as the volume asks.
        for (a, b) in x.iter().zip(&skin.positions) {
            let moved = Vec3::new(a[0], a[1], a[2]) - *b * shrink;
            let cos = moved.normalize().dot(b.normalize()) * (1.0 - shrink).signum();
            assert!(
                cos > 0.999,
                "shrink {shrink}: a vertex moved off its radius (cos {cos})"
            );
        }
        assert!(x.iter().all(|v| v[3] == 1.0), "w is kept");
    }
    // One projection removes the first-order error only (the skin's area grows as it moves
    // out), so from a 27 % loss it leaves a few percent, and the next ones the rest.
    let mut x: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| [p.x * 0.9, p.y * 0.9, p.z * 0.9, 1.0])
        .collect();
    project(&skin, &params, 1, &mut x);
    let one = ((volume_f64(&skin, &x) - v0) / v0).abs();
    assert!(one < 0.05 && one > 1e-4, "after one projection: {one}");
    project(&skin, &params, 1, &mut x);
    let two = ((volume_f64(&skin, &x) - v0) / v0).abs();
    assert!(
        two < 0.05 * one,
        "after two projections: {two} (one: {one})"
    );
}

#[test]
fn rigid_motions_and_no_projections_change_nothing() {
    let skin = icosphere(3);
    let rest = as4(&skin.positions);
    let params = params_for(&skin, &rest);
    let q = Quat::from_euler(glam::EulerRot::XYZ, 0.4, -1.2, 2.0);
    let moved: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| {
            let r = q * *p + Vec3::new(3.0, -1.0, 7.5);
            [r.x, r.y, r.z, 1.0]
        })
        .collect();
    let mut x = moved.clone();
    project(&skin, &params, 3, &mut x);
    let worst = x
        .iter()
        .zip(&moved)
        .map(|(a, b)| (Vec3::new(a[0], a[1], a[2]) - Vec3::new(b[0], b[1], b[2])).length())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-5,
        "a rigidly moved skin keeps its volume: moved {worst}"
    );

    let mut squashed: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| [p.x, 0.5 * p.y, p.z, 1.0])
        .collect();
    let before = squashed.clone();
    project(&skin, &params, 0, &mut squashed);
    assert_eq!(squashed, before, "0 projections: the volume term is off");
}

/// With `locality`, a vertex on its virtual anchor takes no correction at all, one at
/// `locality` or farther takes it in full, and the volume is still restored: a sphere whose
/// top cap the "springs" pulled in (those vertices lie inside their anchors, the sphere) gets
/// its volume back from the cap alone, pushed out along the normals, while the rest of the
/// sphere, on its anchors, does not move by a single bit.
#[test]
fn locality_confines_the_correction_to_skin_off_its_anchors() {
    let skin = icosphere(3);
    let rest = as4(&skin.positions);
    let mut params = params_for(&skin, &rest);
    params.locality = 0.01;
    let v0 = volume_f64(&skin, &rest);
    let dent = |p: Vec3| {
        if p.y > 0.5 {
            p * (1.0 - 0.2 * (p.y - 0.5))
        } else {
            p
        }
    };
    let start: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| {
            let q = dent(*p);
            [q.x, q.y, q.z, 1.0]
        })
        .collect();
    let off = skin.positions.iter().filter(|p| p.y > 0.5).count();
    assert!(
        off > 50 && off < skin.vertex_count() / 2,
        "{off} dented vertices"
    );
    let mut x = start.clone();
    project_local(&skin, &params, &rest, 3, &mut x);
    let after = volume_f64(&skin, &x);
    assert!(((after - v0) / v0).abs() < 1e-5, "{after} vs {v0}");
    for (i, p) in skin.positions.iter().enumerate() {
        if p.y > 0.5 {
            let moved = Vec3::new(
                x[i][0] - start[i][0],
                x[i][1] - start[i][1],
                x[i][2] - start[i][2],
            );
            assert!(moved.dot(*p) > 0.0, "dented vertex {i} moved in");
        } else {
            assert_eq!(x[i], start[i], "vertex {i} on its anchor moved");
        }
    }
    // Without locality the same dent is spread over the whole sphere.
    params.locality = 0.0;
    let mut y = start.clone();
    project_local(&skin, &params, &rest, 3, &mut y);
    let far_moved = skin
        .positions
        .iter()
        .zip(y.iter().zip(&start))
        .filter(|(p, (a, b))| p.y < 0.0 && a != b)
        .count();
    assert!(
        far_moved > 100,
        "the plain projection moves the far side too ({far_moved})"
    );
}

/// The locality the issue asks for (12, point 5), on the fitted horse: only its left hind leg
/// (BackShoulder.L .. BackLowerLeg.L, the IK foot IKBackLeg.L and its hoof FFB.L) takes the
/// gallop's pose of frame 2 (the frame where LBS loses most), everything else stays at rest.
/// With the volume and contact terms on (the fit's 3 projections, with its locality, and its 2
/// contact steps), skin farther than 25 % of the extent from that leg's skin moves by less than
/// 0.1 % of the extent compared with both off; the leg's own skin does move (the term is on there). CPU reference; the GPU twin
/// is held to it by tests/gpu_conformance/.
#[test]
fn on_the_horse_the_volume_term_stays_near_the_leg_that_moves() {
    sinew::require_assets!();
    let gltf = sinew::assets::path("horse/Horse.gltf");
    let fitted = sinew::compare::fit_model(&gltf, "Gallop").unwrap();
    let model = &fitted.model;
    assert!(model.params.volume_projections > 0 && model.params.volume_locality > 0.0);
    assert!(model.contact_steps() > 0, "the fit turns contact on");
    let t = 2.0 / 8.0 * fitted.asset.clip_duration("Gallop").unwrap();
    let clip = sinew::compare::pose_for(&fitted.asset, model, "Gallop", t).unwrap();
    let leg = [
        "BackShoulder.L",
        "BackLeg.L",
        "BackUpperLeg.L",
        "BackLowerLeg.L",
        "IKBackLeg.L",
        "FFB.L",
    ];
    let segments = &model.body.skeleton.segments;
    let mut pose = sinew::body::Pose::rest(segments.len());
    let mut found = 0;
    for (i, s) in segments.iter().enumerate() {
        if leg.contains(&s.name.as_str()) {
            pose.angles[i] = clip.angles[i];
            pose.translations[i] = clip.translations[i];
            found += 1;
        }
    }
    assert_eq!(found, leg.len(), "the horse's leg joints");
    let input = model.frame_input(&pose);
    let on = sinew::cpu::frame(model, &input, None)
        .expect("CPU frame, terms on")
        .positions;
    let mut off_model = model.clone();
    off_model.params.volume_projections = 0;
    off_model.params.contact_steps = 0;
    let off = sinew::cpu::frame(&off_model, &input, None)
        .expect("CPU frame, terms off")
        .positions;

    // The leg's skin: vertices the artist weighted mostly to the leg's joints.
    let asset = &fitted.asset;
    let joint_names: Vec<&str> = asset
        .skin_joints
        .iter()
        .map(|&j| asset.joints[j].name.as_str())
        .collect();
    let rest = &model.skin.positions;
    let leg_skin: Vec<glam::Vec3> = (0..rest.len())
        .filter(|&v| {
            let w: f32 = asset
                .influences
                .of(v)
                .filter(|(j, _)| leg.contains(&joint_names[*j as usize]))
                .map(|(_, w)| w)
                .sum();
            w > 0.5
        })
        .map(|v| rest[v])
        .collect();
    assert!(leg_skin.len() > 30, "{} leg vertices", leg_skin.len());
    let (lo, hi) = sinew::skin::bounding_box(rest).unwrap();
    let extent = (hi - lo).max_element();
    let moved = |v: usize| {
        Vec3::new(
            on[v][0] - off[v][0],
            on[v][1] - off[v][1],
            on[v][2] - off[v][2],
        )
        .length()
    };
    let (mut far, mut far_worst, mut near_worst) = (0, 0.0f32, 0.0f32);
    for (v, x) in rest.iter().enumerate() {
        let d = leg_skin
            .iter()
            .map(|p| p.distance(*x))
            .fold(f32::MAX, f32::min);
        if d > 0.25 * extent {
            far += 1;
            far_worst = far_worst.max(moved(v));
        } else {
            near_worst = near_worst.max(moved(v));
        }
    }
    assert!(far > rest.len() / 4, "{far} far vertices");
    assert!(
        far_worst < 1e-3 * extent,
        "far skin moved {far_worst} ({:.4} % of the extent)",
        100.0 * far_worst / extent
    );
    assert!(
        near_worst > 1e-3 * extent,
        "the terms moved the leg's skin by {near_worst} only"
    );
    println!(
        "far skin (beyond 25 % of the extent {extent:.2}) moved at most {:.5} % of the extent; near the leg {:.3} %",
        100.0 * far_worst / extent,
        100.0 * near_worst / extent
    );
}
