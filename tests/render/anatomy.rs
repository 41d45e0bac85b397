//! Anatomy views: a hand-built leg's tissues show in their colours bare and under the skin
//! and not in the skin-only view, its meshes follow the pose, and the creature at rest hides
//! its anatomy behind opaque skin and shows it through translucent skin.

use std::path::PathBuf;

use glam::{Quat, Vec3};
use image::RgbaImage;
use sinew::body::muscle::{drawn_mesh, enclosed_volume};
use sinew::body::{Body, Ellipsoid, Muscle, Pose, Rigid, RigidShape, TissueKind};
use sinew::layout::SliceFrame;
use sinew::model::{FrameInput, PackedMuscles};
use sinew::render::{self, AnatomyMeshes, Camera, PartKind, Renderer, SkinMesh};

use crate::common;
use crate::common::pixels::{count, is_bone, is_muscle, is_stuffing};
use crate::support::{coverage, ctx, keep, sphere, H, W};

/// Thigh (segment 0) hanging from the origin, shank (segment 1) below the knee at y = -1, an
/// ellipsoid bone in each, a muscle from the femur to the tibia in front of the knee (+X), and
/// a pad of stuffing on the shank toward +Z.
fn leg() -> Body {
    let skeleton = common::thigh_and_shank();
    let ellipsoid = |name: &str, kind, segment, center: Vec3, radii: Vec3| Rigid {
        name: name.into(),
        kind,
        segment,
        shape: RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation: Quat::IDENTITY,
            radii,
        }),
    };
    let mut body = Body {
        skeleton,
        rigids: vec![
            ellipsoid(
                "femur",
                TissueKind::Bone,
                0,
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(0.08, 0.5, 0.08),
            ),
            ellipsoid(
                "tibia",
                TissueKind::Bone,
                1,
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(0.08, 0.5, 0.08),
            ),
            ellipsoid(
                "calf pad",
                TissueKind::Stuffing,
                1,
                Vec3::new(0.0, -0.55, 0.13),
                Vec3::new(0.1, 0.3, 0.1),
            ),
        ],
        bone_count: 2,
        muscles: vec![],
    };
    let o = [
        body.attachment(0, Vec3::new(0.5, 0.6, 0.5)),
        body.attachment(0, Vec3::new(0.5, 0.6, -0.5)),
    ];
    let i = [
        body.attachment(1, Vec3::new(0.6, 0.5, 0.4)),
        body.attachment(1, Vec3::new(0.6, 0.5, -0.4)),
    ];
    body.muscles.push(Muscle::new("quad", o, i, 0.22));
    body
}

fn leg_anatomy(knee: f32) -> (Body, AnatomyMeshes, Vec<SliceFrame>) {
    let body = leg();
    let packed = PackedMuscles::new(&body);
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
    let (world, _) = body.skeleton.forward_kinematics(&pose);
    let input = FrameInput::from_segment_world(&body, &world, Vec::new());
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    let anatomy = AnatomyMeshes::from_body(&body, &world, &frames, &packed).unwrap();
    (body, anatomy, frames)
}

#[test]
fn anatomy_view_shows_muscle_and_bone_and_the_skin_view_hides_them() {
    let (_, anatomy, _) = leg_anatomy(0.5);
    assert_eq!(
        anatomy.parts.iter().map(|p| p.2).collect::<Vec<_>>(),
        [
            PartKind::Bone,
            PartKind::Bone,
            PartKind::Stuffing,
            PartKind::Muscle
        ]
    );
    // A skin sphere around all of it.
    let (lo, hi) = anatomy.bounds().unwrap();
    let center = (lo + hi) * 0.5;
    let radius = 0.5 * (hi - lo).length() * 1.05;
    let (p, n, t) = sphere(center, radius);
    let skin = SkinMesh::cpu(&p, &n, &t);

    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    // Framed on the anatomy: the skin sphere overflows the picture, the tissues fill it.
    r.frame_box(lo, hi, Camera::THREE_QUARTER);
    let total = (W * H) as f64;
    let under_skin = r.render_anatomy(Some(&skin), &anatomy).unwrap();
    let bare = r.render_anatomy(None, &anatomy).unwrap();
    let skin_only = r.render_skin(&skin).unwrap();
    keep("anatomy_under_skin", &under_skin);
    keep("anatomy_bare", &bare);
    keep("anatomy_skin_only", &skin_only);
    let fractions = |img: &RgbaImage| {
        [
            count(img, is_muscle),
            count(img, is_bone),
            count(img, is_stuffing),
        ]
        .map(|c| c as f64 / total)
    };
    let (a, b, s) = (
        fractions(&under_skin),
        fractions(&bare),
        fractions(&skin_only),
    );
    eprintln!(
        "muscle, bone, stuffing fractions: under the skin {a:.4?}, bare {b:.4?}, skin only {s:.4?}"
    );
    // Bare, each tissue covers a fair share of the picture; under the skin nearly all of it is
    // still recognizable by its colour; the skin alone shows none of their colours.
    assert!(
        b[0] > 0.01 && b[1] > 0.01 && b[2] > 0.005,
        "bare anatomy {b:?}"
    );
    for k in 0..3 {
        assert!(
            a[k] > 0.8 * b[k],
            "tissue {k}: {} under the skin vs {} bare",
            a[k],
            b[k]
        );
    }
    assert_eq!(s, [0.0; 3], "the skin alone must show no tissue colours");
    // Under the skin, every pixel is tinted: no background inside the skin's silhouette, and
    // the translucent skin covers about the same area as the opaque one.
    let bg = r.palette.background;
    let (covered_translucent, covered_opaque) =
        (coverage(&under_skin, bg).0, coverage(&skin_only, bg).0);
    assert!(
        (covered_translucent - covered_opaque).abs() < 0.002 * covered_opaque,
        "{covered_translucent} vs {covered_opaque}"
    );
    assert!(under_skin != bare);
}

#[test]
fn anatomy_meshes_follow_the_pose() {
    let knee = 0.9;
    let (body, anatomy, frames) = leg_anatomy(knee);
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
    let (world, _) = body.skeleton.forward_kinematics(&pose);
    // Every ellipsoid vertex maps back onto the unit sphere through its component's inverse.
    for (k, rigid) in body.rigids.iter().enumerate() {
        let inverse = (world[rigid.segment] * rigid.local_transform()).inverse();
        for q in &anatomy.parts[k].0 {
            let back = inverse.transform_point3(Vec3::from(*q));
            assert!((back.length() - 1.0).abs() < 1e-5, "{}: {back}", rigid.name);
        }
        // Closed, outward: the polyhedron's volume is positive and a little under the ellipsoid's.
        let verts: Vec<Vec3> = anatomy.parts[k].0.iter().map(|&q| Vec3::from(q)).collect();
        let volume = enclosed_volume(&verts, &anatomy.parts[k].1);
        let RigidShape::Ellipsoid(e) = &rigid.shape else {
            unreachable!()
        };
        let exact = 4.0 / 3.0 * std::f64::consts::PI * (e.radii.x * e.radii.y * e.radii.z) as f64;
        assert!(
            volume < exact && volume > 0.97 * exact,
            "{}: volume {volume} vs {exact}",
            rigid.name
        );
    }
    // The muscle is its drawn mesh for this frame's slices.
    let (mv, mt) = drawn_mesh(&frames, body.muscles[0].ring);
    assert_eq!(
        anatomy.parts[3].0,
        mv.iter().map(|v| v.to_array()).collect::<Vec<_>>()
    );
    assert_eq!(anatomy.parts[3].1, mt);
    // Mismatched inputs are errors, not panics.
    let packed = PackedMuscles::new(&body);
    assert!(AnatomyMeshes::from_body(&body, &world[..1], &frames, &packed).is_err());
    assert!(AnatomyMeshes::from_body(&body, &world, &frames[..3], &packed).is_err());
}

#[test]
fn the_creature_at_rest_hides_its_anatomy_and_shows_it_through_the_skin() {
    let started = std::time::Instant::now();
    let creature = sinew::creature::Creature::new(5_000);
    let skin = &creature.skin;
    let positions: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| p.extend(1.0).to_array())
        .collect();
    let normals = render::vertex_normals(
        &skin
            .positions
            .iter()
            .map(|p| p.to_array())
            .collect::<Vec<_>>(),
        &skin.triangles,
    );
    let mesh = SkinMesh::cpu(&positions, &normals, &skin.triangles);
    let mut r = Renderer::new(ctx(), W, H).unwrap();
    r.frame_points(&skin.positions, Camera::THREE_QUARTER);

    let body = &creature.body;
    let packed = PackedMuscles::new(body);
    let mut pictures = Vec::new();
    let frames = creature.animation.frame_count().max(1);
    for k in [0, frames / 4, frames / 2] {
        let pose = creature.animation.sample_frame(body.skeleton.len(), k);
        let (world, _) = body.skeleton.forward_kinematics(&pose);
        let input = FrameInput::from_segment_world(body, &world, Vec::new());
        let mut slices = vec![SliceFrame::default(); packed.slices.len()];
        sinew::cpu::slice_frames(
            &input.segment_world,
            &packed.muscles,
            &packed.slices,
            &mut slices,
        );
        let anatomy = AnatomyMeshes::from_body(body, &world, &slices, &packed).unwrap();
        assert_eq!(anatomy.parts.len(), body.component_count());
        // The skin stays at rest here (no deformation), so only the anatomy moves.
        pictures.push(r.render_anatomy(Some(&mesh), &anatomy).unwrap());
    }
    let skin_only = r.render_skin(&mesh).unwrap();
    // For the record: what a default-size picture costs on this adapter.
    let mut full = Renderer::new(ctx(), render::DEFAULT_WIDTH, render::DEFAULT_HEIGHT).unwrap();
    full.frame_points(&skin.positions, Camera::THREE_QUARTER);
    let t = std::time::Instant::now();
    full.render_skin(&mesh).unwrap();
    let skin_ms = t.elapsed().as_secs_f64() * 1e3;
    let (rest_world, _) = body
        .skeleton
        .forward_kinematics(&Pose::rest(body.skeleton.len()));
    let mut rest_slices = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &FrameInput::from_segment_world(body, &rest_world, Vec::new()).segment_world,
        &packed.muscles,
        &packed.slices,
        &mut rest_slices,
    );
    let anatomy = AnatomyMeshes::from_body(body, &rest_world, &rest_slices, &packed).unwrap();
    let t = std::time::Instant::now();
    full.render_anatomy(Some(&mesh), &anatomy).unwrap();
    eprintln!(
        "{}x{} at {} samples: skin {skin_ms:.1} ms, anatomy + skin {:.1} ms ({} skin triangles)",
        full.width(),
        full.height(),
        full.samples(),
        t.elapsed().as_secs_f64() * 1e3,
        skin.triangles.len()
    );
    keep("creature_skin", &skin_only);
    if let Some(dir) = std::env::var_os("SINEW_TEST_PICTURES") {
        let dir = PathBuf::from(dir);
        render::write_png(
            &dir.join("creature_sheet.png"),
            &render::contact_sheet(&pictures, 3),
        )
        .unwrap();
        render::write_gif(&dir.join("creature.gif"), &pictures, 4.0).unwrap();
    }
    let total = (W * H) as f64;
    let covered = coverage(&skin_only, r.palette.background).0 / total;
    let tissue = |img: &RgbaImage| {
        [
            count(img, is_muscle),
            count(img, is_bone),
            count(img, is_stuffing),
        ]
        .map(|c| c as f64 / total)
    };
    let (at_rest, alone) = (tissue(&pictures[0]), tissue(&skin_only));
    eprintln!("creature: skin covers {covered:.3} of the picture; tissue fractions under the skin {at_rest:.4?}, skin alone {alone:.4?}; {:.2} s", started.elapsed().as_secs_f64());
    assert!(
        covered > 0.15,
        "the framed creature should fill the picture, covers {covered}"
    );
    assert!(
        at_rest[0] > 0.01 && at_rest[1] > 0.003 && at_rest[2] > 0.003,
        "{at_rest:?}"
    );
    assert_eq!(alone, [0.0; 3]);
    assert!(
        pictures[0] != pictures[1],
        "the trot should move the anatomy"
    );
}
