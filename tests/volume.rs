//! The volume projection (`cpu::volume`) against independent truth: the divergence-theorem
//! volume against the f64 signed-tetrahedra sum, a shrunken sphere projected back onto its
//! rest volume (and onto the sphere itself: the step is along the normals), rigid motions
//! left alone, and 0 projections changing nothing. The GPU twin is compared with it in
//! `tests/gpu_conformance.rs` (the fitted horse holds its volume).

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
    }
}

fn project(skin: &Skin, params: &VolumeParams, projections: u32, x: &mut [[f32; 4]]) {
    project_volume(
        params,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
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
