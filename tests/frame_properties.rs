//! Whole-frame properties of the CPU reference on seeded random bodies (SPEC §5):
//! the rest pose is a fixed point, the root moves the skin rigidly, relaxation reaches a force
//! equilibrium, and `compress_ratio` / `prestretch` act in the direction the paper describes.

use glam::{Affine3A, Vec3};
use sinew::anchor::build_model;
use sinew::body::Pose;
use sinew::cpu;
use sinew::model::{Model, SkinParams};
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};

fn model(seed: u64, target_vertices: usize, params: SkinParams) -> Model {
    let opts = RandomBodyOptions {
        seed,
        target_vertices,
        ..RandomBodyOptions::default()
    };
    let (body, skin) = random_body(&opts);
    build_model(body, skin, params, Default::default())
        .unwrap()
        .0
}

fn v(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

#[test]
fn rest_pose_returns_the_input_skin() {
    for seed in [1u64, 2, 3, 4] {
        let m = model(seed, 3000, SkinParams::default());
        let extent = m.skin.extent();
        let out = cpu::frame(&m, &m.frame_input(&Pose::rest(m.body.skeleton.len())), None)
            .expect("CPU frame");
        let worst = out
            .positions
            .iter()
            .zip(&m.skin.positions)
            .map(|(p, r)| (v(*p) - *r).length())
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 1e-6 * extent,
            "seed {seed}: rest pose moved a vertex by {worst} (extent {extent})"
        );
    }
}

/// `T * p` for a rigid map given as the root's extra translation and rotation.
fn moved_root_pose(m: &Model, base: &Pose, t: Vec3, r: Vec3) -> Pose {
    let mut p = base.clone();
    let root = m
        .body
        .skeleton
        .segments
        .iter()
        .position(|s| s.parent.is_none())
        .unwrap();
    p.translations[root] += t;
    p.angles[root] += r;
    p
}

const FRACTION: f32 = 0.8;

#[test]
fn moving_the_root_moves_the_skin_rigidly() {
    // A fixed schedule (tolerance 0: all 64 iterations on both sides) so both runs do the same
    // arithmetic up to the rigid motion; strong poses. This holds to float precision only because
    // the compressive/tensile switch is continuous (cpu::relax::SWITCH_BAND): with a hard switch
    // rounding flips springs sitting at their rest length and the result jumps by ~1e-4 extent.
    let params = SkinParams {
        iterations: 64,
        tolerance: 0.0,
        ..SkinParams::default()
    };
    for seed in [5u64, 6, 7, 8, 9, 10, 11, 12] {
        let m = model(seed, 4000, params.clone());
        let extent = m.skin.extent();
        let n = m.body.skeleton.len();
        let base = random_pose(&m.body, seed, FRACTION);
        // Keep the root's own joint at zero so that the rigid motion is exactly known.
        let root = m
            .body
            .skeleton
            .segments
            .iter()
            .position(|s| s.parent.is_none())
            .unwrap();
        let mut base = base;
        base.angles[root] = Vec3::ZERO;
        base.translations = vec![Vec3::ZERO; n];
        let a = cpu::frame(&m, &m.frame_input(&base), None).expect("CPU frame");

        let (t, r) = (
            Vec3::new(0.3, -0.2, 0.5) * extent,
            Vec3::new(0.2, -0.3, 0.25),
        );
        let moved = moved_root_pose(&m, &base, t, r);
        let b = cpu::frame(&m, &m.frame_input(&moved), None).expect("CPU frame");

        // The root's world map with and without the motion gives the rigid map between them.
        let seg = &m.body.skeleton.segments[root];
        let rest = Affine3A::from_rotation_translation(seg.rest_rotation, seg.rest_translation);
        let with =
            rest * Affine3A::from_rotation_translation(sinew::math::quat_from_euler_rad(r), t);
        let rigid = with * rest.inverse();
        let worst = a
            .positions
            .iter()
            .zip(&b.positions)
            .map(|(p, q)| (rigid.transform_point3(v(*p)) - v(*q)).length())
            .fold(0.0f32, f32::max);
        assert_eq!((a.relax.iterations, b.relax.iterations), (64, 64));
        assert!(
            m.frame_input(&moved).clamps.is_empty(),
            "the root motion must stay inside its limits"
        );
        assert!(
            worst <= 1e-5 * extent,
            "seed {seed}: not rigid by {worst} (extent {extent})"
        );
    }
}

/// f64 force on every vertex at positions x: k_a (A - x) + Σ w (x_j + r d - x).
fn max_force_over_stiffness(m: &Model, anchors: &[[f32; 4]], x: &[[f32; 4]]) -> f64 {
    let p = &m.relax_params;
    let mut worst = 0.0f64;
    for i in 0..m.vertex_count() {
        let xi = v(x[i]).as_dvec3();
        let mut f = (v(anchors[i]).as_dvec3() - xi) * p.anchor_stiffness as f64;
        let mut den = p.anchor_stiffness as f64;
        for s in &m.springs[m.spring_offsets()[i] as usize..m.spring_offsets()[i + 1] as usize] {
            let xj = v(x[s.neighbour as usize]).as_dvec3();
            let d = xi - xj;
            let dist = d.length();
            let w = s.stiffness as f64
                * sinew::cpu::relax::compress_weight(p.compress_ratio, dist as f32, s.rest_length)
                    as f64;
            f += (xj + d / dist * s.rest_length as f64 - xi) * w;
            den += w;
        }
        worst = worst.max(f.length() / den);
    }
    worst
}

#[test]
fn relaxation_reaches_equilibrium_below_tolerance() {
    let params = SkinParams {
        iterations: 4000,
        tolerance: 1e-5,
        check_every: 8,
        ..SkinParams::default()
    };
    let m = model(8, 3000, params);
    let pose = random_pose(&m.body, 8, 0.8);
    let out = cpu::frame(&m, &m.frame_input(&pose), None).expect("CPU frame");
    assert!(
        out.relax.converged,
        "did not converge in 4000 iterations: residual {}",
        out.relax.residual
    );
    assert!(out.relax.iterations < 4000 && out.relax.iterations.is_multiple_of(8));
    let threshold = m.relax_params.step_threshold as f64;
    // The force residual (normalized as a step) is what the convergence test bounds; Jacobi's
    // step is exactly force / stiffness, so the independent f64 force must be below it too
    // (with float slack of a few ulps of the coordinates).
    let force = max_force_over_stiffness(&m, &out.anchors, &out.positions);
    assert!(
        force < threshold * 1.01 + 1e-6 * m.skin.extent() as f64,
        "force {force} vs threshold {threshold}"
    );
    // And before relaxing (x = A) the skin was far from equilibrium.
    let start = max_force_over_stiffness(&m, &out.anchors, &out.anchors);
    assert!(start > 20.0 * threshold, "start force {start}");
}

/// Per undirected edge: (deformed length, rest length).
fn edge_lengths(m: &Model, x: &[[f32; 4]]) -> Vec<(f64, f64)> {
    let mut s = Vec::new();
    for i in 0..m.vertex_count() {
        for e in m.skin.ring(i) {
            let j = m.skin.neighbours[e] as usize;
            if j > i {
                s.push((
                    (v(x[i]) - v(x[j])).length() as f64,
                    m.skin.rest_lengths[e] as f64,
                ));
            }
        }
    }
    s
}

/// Length-weighted strain of a set of edges: Σ (l - r) / Σ r. Unlike the mean of per-edge
/// ratios it is not dominated by the polygonizer's few very short edges.
fn total_strain(edges: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (d, r) = edges.fold((0.0, 0.0), |(d, r), (l, r0)| (d + l - r0, r + r0));
    d / r
}

#[test]
fn compress_ratio_lets_compressed_skin_give_way() {
    let seed = 9;
    let stiff = SkinParams {
        compress_ratio: 1.0,
        iterations: 256,
        ..SkinParams::default()
    };
    let soft = SkinParams {
        compress_ratio: 0.1,
        ..stiff.clone()
    };
    let (m1, m2) = (model(seed, 4000, stiff), model(seed, 4000, soft));
    let pose = random_pose(&m1.body, seed, 0.9);
    let a = cpu::frame(&m1, &m1.frame_input(&pose), None).expect("CPU frame");
    let b = cpu::frame(&m2, &m2.frame_input(&pose), None).expect("CPU frame");
    // The edges that the pose compresses (shorter than rest at the anchors, before relaxing).
    let at_anchors = edge_lengths(&m1, &a.anchors);
    let compressed: Vec<bool> = at_anchors.iter().map(|(l, r)| l < r).collect();
    let strain_of = |m: &Model, x: &[[f32; 4]]| {
        total_strain(
            edge_lengths(m, x)
                .into_iter()
                .zip(&compressed)
                .filter(|(_, c)| **c)
                .map(|(e, _)| e),
        )
    };
    let (c0, ca, cb) = (
        total_strain(
            at_anchors
                .iter()
                .zip(&compressed)
                .filter(|(_, c)| **c)
                .map(|(e, _)| *e),
        ),
        strain_of(&m1, &a.positions),
        strain_of(&m2, &b.positions),
    );
    println!("strain of compressed edges: anchors {c0}, compress_ratio 1.0 -> {ca}, 0.1 -> {cb}");
    assert!(c0 < -0.005, "the pose must compress some skin: {c0}");
    // Relaxation pushes compressed skin back toward rest; weaker push-back leaves it more compressed.
    assert!(ca > c0, "relaxation relieves compression: {c0} -> {ca}");
    assert!(
        cb < ca - 0.1 * (ca - c0),
        "compress_ratio 0.1 must push back less: {ca} vs {cb}"
    );
    let dist = |m: &Model, o: &sinew::frame::Frame| {
        o.positions
            .iter()
            .zip(&o.anchors)
            .map(|(p, q)| (v(*p) - v(*q)).length())
            .sum::<f32>()
            / m.vertex_count() as f32
    };
    let (da, db) = (dist(&m1, &a), dist(&m2, &b));
    println!("mean anchor distance: {da} -> {db}");
    assert!(
        db < da,
        "soft compression must follow the anchors more closely: {da} -> {db}"
    );
}

#[test]
fn prestretch_makes_the_skin_taut_and_smoother() {
    let seed = 10;
    let base = SkinParams {
        iterations: 256,
        ..SkinParams::default()
    };
    let taut = SkinParams {
        prestretch: 0.05,
        ..base.clone()
    };
    let (m0, m1) = (model(seed, 4000, base), model(seed, 4000, taut));
    let rest = Pose::rest(m0.body.skeleton.len());
    let a = cpu::frame(&m0, &m0.frame_input(&rest), None).expect("CPU frame");
    let b = cpu::frame(&m1, &m1.frame_input(&rest), None).expect("CPU frame");
    let (sa, sb) = (
        total_strain(edge_lengths(&m0, &a.positions).into_iter()),
        total_strain(edge_lengths(&m1, &b.positions).into_iter()),
    );
    println!("strain vs rest: prestretch 0 -> {sa}, 0.05 -> {sb}");
    assert!(sa.abs() < 1e-6, "prestretch 0 at rest is the fixed point");
    assert!(
        sb < -1e-3 && sb > -0.05,
        "a prestretched skin pulls in, by less than the prestretch: {sb}"
    );
    let (va, vb) = (
        m0.skin.volume(&m0.skin.positions),
        sinew::stats::volume(&m1, &b.positions),
    );
    println!("enclosed volume: rest {va}, prestretched {vb}");
    assert!(vb < va, "a taut skin encloses less");
    // Smoother: the umbrella Laplacian (distance from the 1-ring mean) shrinks.
    let lap = |m: &Model, x: &[[f32; 4]]| {
        (0..m.vertex_count())
            .map(|i| {
                let r = m.skin.ring(i);
                let n = r.len().max(1) as f32;
                let c = r
                    .map(|e| v(x[m.skin.neighbours[e] as usize]))
                    .fold(Vec3::ZERO, |s, p| s + p)
                    / n;
                (v(x[i]) - c).length()
            })
            .sum::<f32>()
    };
    let (la, lb) = (lap(&m0, &a.positions), lap(&m1, &b.positions));
    println!("umbrella Laplacian: {la} -> {lb}");
    assert!(lb < la, "prestretch must smooth the skin: {la} -> {lb}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let m = model(12, 20000, SkinParams::default());
    let pose = random_pose(&m.body, 12, 0.7);
    let input = m.frame_input(&pose);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| cpu::frame(&m, &input, None).expect("CPU frame"));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| cpu::frame(&m, &input, None).expect("CPU frame"));
    assert_eq!(one, two);
}
