//! The implicit-surface polygonizer (`skin::implicit`) and the seeded random bodies
//! (`testgen`), checked against analytic shapes and mesh invariants computed here from scratch.

mod common;
use common::winding_number;

use std::collections::HashMap;
use std::f64::consts::PI;
use std::time::Instant;

use glam::{Quat, Vec3};
use sinew::body::muscle::enclosed_volume;
use sinew::body::{Body, RigidShape};
use sinew::skin::implicit::{self, polygonize, polygonize_with, PolygonizeOptions};
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};

// ---------------------------------------------------------------------------------------------
// Mesh invariants, computed independently of the code under test.

/// Every undirected edge is used by exactly two triangles, once in each direction (closed and
/// consistently wound). Returns the number of undirected edges.
fn assert_closed_and_consistent(triangles: &[[u32; 3]]) -> usize {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for e in 0..3 {
            *directed.entry((t[e], t[(e + 1) % 3])).or_insert(0) += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(
            n, 1,
            "directed edge {a}->{b} used {n} times (folded or duplicate triangles)"
        );
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}-{b} has no opposite half: the mesh is open or misoriented"
        );
    }
    directed.len() / 2
}

/// Number of connected components of the triangles (vertices joined through triangles).
fn components(vertex_count: usize, triangles: &[[u32; 3]]) -> usize {
    let mut parent: Vec<usize> = (0..vertex_count).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut used = vec![false; vertex_count];
    for t in triangles {
        for &v in t {
            used[v as usize] = true;
        }
        let a = find(&mut parent, t[0] as usize);
        for &v in &t[1..] {
            let b = find(&mut parent, v as usize);
            parent[b] = a;
        }
    }
    (0..vertex_count)
        .filter(|&i| used[i] && find(&mut parent, i) == i)
        .count()
}

/// V - E + F over the vertices that triangles use.
fn euler_characteristic(triangles: &[[u32; 3]], edges: usize) -> i64 {
    let mut used: Vec<u32> = triangles.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    used.len() as i64 - edges as i64 + triangles.len() as i64
}

fn bits(v: &[Vec3]) -> Vec<[u32; 3]> {
    v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

// ---------------------------------------------------------------------------------------------
// Polygonizer.

#[test]
fn sphere_is_closed_genus_zero_on_the_surface_and_outward() {
    let (c, r) = (Vec3::new(0.1, -0.2, 0.3), 0.7f32);
    let lo = c - Vec3::splat(1.1 * r);
    let hi = c + Vec3::splat(1.1 * r);
    let (v, t) = polygonize(|p| implicit::sphere(p, c, r), lo, hi, r / 30.0).unwrap();
    assert!(v.len() > 5000, "{} vertices", v.len());
    let edges = assert_closed_and_consistent(&t);
    assert_eq!(components(v.len(), &t), 1);
    assert_eq!(euler_characteristic(&t, edges), 2);
    assert_eq!(
        v.len() as i64 - edges as i64 + t.len() as i64,
        2,
        "no unused vertices"
    );

    // On the surface: the edge search converges to the root, not to a linear interpolation.
    let worst = v
        .iter()
        .map(|p| ((*p - c).length() - r).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= 1e-4 * r, "worst distance from the sphere {worst}");

    // Volume of the inscribed polyhedron, positive for outward winding.
    let exact = 4.0 / 3.0 * PI * (r as f64).powi(3);
    let vol = enclosed_volume(&v, &t);
    assert!(vol > 0.0);
    assert!((vol / exact - 1.0).abs() < 0.01, "volume {vol} vs {exact}");

    // Every triangle faces away from the center.
    for tri in &t {
        let [a, b, cc] = tri.map(|i| v[i as usize]);
        let n = (b - a).cross(cc - a);
        assert!(
            n.dot((a + b + cc) / 3.0 - c) > 0.0,
            "inward triangle {tri:?}"
        );
    }
}

#[test]
fn coarse_sphere_volume_converges() {
    // The inscribed polyhedron's volume deficit shrinks as the cell does (second order).
    let r = 1.0f32;
    let exact = 4.0 / 3.0 * PI;
    let err = |cell: f32| {
        let (v, t) = polygonize(
            |p| implicit::sphere(p, Vec3::ZERO, r),
            Vec3::splat(-1.3),
            Vec3::splat(1.3),
            cell,
        )
        .unwrap();
        assert_closed_and_consistent(&t);
        1.0 - enclosed_volume(&v, &t) / exact
    };
    let (e1, e2) = (err(0.2), err(0.1));
    assert!(
        e1 > 0.0 && e2 > 0.0,
        "inscribed: volume below the sphere's ({e1}, {e2})"
    );
    assert!(
        e2 < 0.4 * e1,
        "halving the cell should cut the error about 4x: {e1} -> {e2}"
    );
}

#[test]
fn torus_has_euler_characteristic_zero() {
    let (c, axis, big, small) = (
        Vec3::new(-0.3, 0.2, 0.1),
        Vec3::new(1.0, 2.0, 0.5).normalize(),
        0.8f32,
        0.3f32,
    );
    let f = |p: Vec3| implicit::torus(p, c, axis, big, small);
    let ext = Vec3::splat(big + small + 0.1);
    let (v, t) = polygonize(f, c - ext, c + ext, small / 15.0).unwrap();
    let edges = assert_closed_and_consistent(&t);
    assert_eq!(components(v.len(), &t), 1);
    assert_eq!(euler_characteristic(&t, edges), 0);
    let worst = v.iter().map(|p| f(*p).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1e-4 * small, "worst |f| {worst}");
    let exact = 2.0 * PI * PI * big as f64 * (small as f64).powi(2);
    let vol = enclosed_volume(&v, &t);
    assert!((vol / exact - 1.0).abs() < 0.01, "volume {vol} vs {exact}");
    // The hole is outside, the tube inside.
    assert!(winding_number(&v, &t, c).abs() < 1e-6);
    let tube = c + axis.any_orthonormal_vector() * big;
    assert!((winding_number(&v, &t, tube) - 1.0).abs() < 1e-6);
}

/// Two spheres, one torus and a capsule in a smooth union: many slabs, blocks and cases.
fn blobby(p: Vec3) -> f32 {
    let a = implicit::sphere(p, Vec3::new(-0.5, 0.0, 0.0), 0.45);
    let b = implicit::sphere(p, Vec3::new(0.5, 0.1, 0.0), 0.35);
    let c = implicit::torus(p, Vec3::new(0.0, 0.0, 0.6), Vec3::Z, 0.5, 0.12);
    let d = implicit::capsule(
        p,
        Vec3::new(0.0, -0.8, -0.3),
        Vec3::new(0.2, 0.7, -0.4),
        0.1,
    );
    let ab = implicit::smooth_min(a, b, 0.2);
    implicit::smooth_min(implicit::smooth_min(ab, c, 0.1), d, 0.15)
}

#[test]
fn output_is_the_same_for_any_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| polygonize(blobby, Vec3::splat(-1.2), Vec3::splat(1.2), 0.02).unwrap())
    };
    let (v1, t1) = run(1);
    let (v2, t2) = run(2);
    let (v3, t3) = run(3);
    assert!(v1.len() > 20000);
    assert!(bits(&v1) == bits(&v2) && t1 == t2, "1 and 2 threads differ");
    assert!(bits(&v1) == bits(&v3) && t1 == t3, "1 and 3 threads differ");
    let edges = assert_closed_and_consistent(&t1);
    // Two balls joined with a torus handle hanging on... whatever the genus, it is closed and even.
    assert_eq!(euler_characteristic(&t1, edges) % 2, 0);
}

#[test]
fn skipping_blocks_by_lipschitz_bound_changes_nothing() {
    // Signed distances and their smooth union are 1-Lipschitz: the blocks skipped are exactly
    // blocks without a crossing, so the mesh is identical, bit for bit.
    let lo = Vec3::splat(-1.2);
    let hi = Vec3::splat(1.2);
    let plain = polygonize_with(
        blobby,
        lo,
        hi,
        0.015,
        &PolygonizeOptions {
            lipschitz: None,
            projection_passes: 2,
        },
    )
    .unwrap();
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let counted = |p: Vec3| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        blobby(p)
    };
    let skipped = polygonize_with(
        counted,
        lo,
        hi,
        0.015,
        &PolygonizeOptions {
            lipschitz: Some(1.0),
            projection_passes: 2,
        },
    )
    .unwrap();
    assert_eq!(plain.0.len(), skipped.0.len());
    assert!(
        bits(&plain.0) == bits(&skipped.0) && plain.1 == skipped.1,
        "skipping changed the mesh"
    );
    // And it does skip: the full grid alone would be 161^3 = 4.2M samples.
    let n = calls.load(std::sync::atomic::Ordering::Relaxed);
    assert!(n < 2_500_000, "{n} evaluations");
}

#[test]
fn surface_through_grid_points_stays_manifold() {
    // A plane-faced box aligned with the grid puts f = 0 exactly on grid points: the roots
    // there are held off the edge ends so no two vertices coincide and the mesh stays closed.
    let half = Vec3::new(0.5, 0.25, 0.75);
    let f = |p: Vec3| {
        let q = p.abs() - half;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    };
    let (v, t) = polygonize(f, Vec3::splat(-1.0), Vec3::splat(1.0), 0.125).unwrap();
    let edges = assert_closed_and_consistent(&t);
    assert_eq!(euler_characteristic(&t, edges), 2);
    let mut seen = std::collections::HashSet::new();
    for p in &v {
        assert!(
            seen.insert(p.to_array().map(f32::to_bits)),
            "two vertices at {p}"
        );
    }
    let skin = sinew::skin::Skin::new(&v, &t);
    assert_eq!(skin.warnings.boundary_edges, 0);
    assert_eq!(skin.warnings.non_manifold_edges, 0);
    assert_eq!(skin.warnings.degenerate_triangles, 0);
    // Vertices are on the box (those held off a grid point are projected back).
    let worst = v.iter().map(|p| f(*p).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3 * 0.125, "worst |f| {worst}");
    // Vertices on a convex box enclose less than it; sampling cuts its 12 sharp edges (total
    // length 12) by a chamfer of legs about one cell, h²/2 per unit length.
    let vol = enclosed_volume(&v, &t);
    let exact = 8.0 * (half.x * half.y * half.z) as f64;
    let chamfer = 12.0 * 0.125f64.powi(2) / 2.0;
    assert!(
        vol <= exact && vol >= exact - chamfer,
        "{vol} vs {exact} - {chamfer}"
    );
}

#[test]
fn bad_grids_are_errors_not_panics() {
    let f = |p: Vec3| p.length() - 0.5;
    assert!(polygonize(f, Vec3::splat(-1.0), Vec3::splat(1.0), 0.0).is_err());
    assert!(polygonize(f, Vec3::splat(-1.0), Vec3::splat(1.0), f32::NAN).is_err());
    assert!(polygonize(f, Vec3::splat(1.0), Vec3::splat(-1.0), 0.1).is_err());
    assert!(polygonize(
        f,
        Vec3::splat(-1.0),
        Vec3::new(1.0, f32::INFINITY, 1.0),
        0.1
    )
    .is_err());
    let e = polygonize(f, Vec3::splat(-1e6), Vec3::splat(1e6), 1e-3).unwrap_err();
    assert!(e.to_string().contains("cell"), "{e}");
    let lip = PolygonizeOptions {
        lipschitz: Some(-1.0),
        ..Default::default()
    };
    assert!(polygonize_with(f, Vec3::splat(-1.0), Vec3::splat(1.0), 0.1, &lip).is_err());
    // Nothing inside: an empty mesh.
    let (v, t) = polygonize(|_| 1.0, Vec3::splat(-1.0), Vec3::splat(1.0), 0.1).unwrap();
    assert!(v.is_empty() && t.is_empty());
}

#[test]
fn count_targeting_and_largest_component() {
    // Two separate spheres: the bigger one has ~4x the vertices.
    let f = |p: Vec3| {
        implicit::sphere(p, Vec3::new(-1.0, 0.0, 0.0), 0.6).min(implicit::sphere(
            p,
            Vec3::new(1.0, 0.0, 0.0),
            0.3,
        ))
    };
    let opts = PolygonizeOptions {
        lipschitz: Some(1.0),
        ..Default::default()
    };
    let (v, t, cell) = implicit::polygonize_to_count(
        f,
        Vec3::new(-1.8, -0.8, -0.8),
        Vec3::new(1.5, 0.8, 0.8),
        20_000,
        None,
        &opts,
    )
    .unwrap();
    assert!(
        (17_000..=23_000).contains(&v.len()),
        "{} vertices at cell {cell}",
        v.len()
    );
    assert_eq!(components(v.len(), &t), 2);
    let (kv, kt) = implicit::largest_component(&v, &t);
    assert_closed_and_consistent(&kt);
    assert_eq!(components(kv.len(), &kt), 1);
    assert!(kv.iter().all(|p| p.x < 0.0), "kept the big sphere");
    let frac = kv.len() as f64 / v.len() as f64;
    assert!(
        (frac - 0.8).abs() < 0.03,
        "area share 0.36/(0.36+0.09) = 0.8, got {frac}"
    );
}

#[test]
fn round_cone_and_ellipsoid_helpers() {
    // A round cone with equal radii is a capsule.
    let (a, b) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
    for p in [
        Vec3::new(0.3, 2.0, 0.1),
        Vec3::new(-1.0, 0.0, 0.5),
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::new(2.0, 1.0, -1.0),
    ] {
        let d1 = implicit::round_cone(p, a, b, 0.2, 0.2);
        let d2 = implicit::capsule(p, a, b, 0.2);
        assert!((d1 - d2).abs() < 1e-5, "{p}: {d1} vs {d2}");
    }
    // The ellipsoid approximation is exact on the axes and has the right sign.
    let (c, q, r) = (
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_z(0.5),
        Vec3::new(0.5, 1.0, 2.0),
    );
    let on_axis = c + q * Vec3::new(0.0, 1.5, 0.0);
    assert!((implicit::ellipsoid(on_axis, c, q, r) - 0.5).abs() < 1e-5);
    assert!(implicit::ellipsoid(c + q * Vec3::new(0.2, 0.2, 0.2), c, q, r) < 0.0);
    assert!(implicit::ellipsoid(c + q * Vec3::new(0.5, 0.0, 0.1), c, q, r) > 0.0);
}

// ---------------------------------------------------------------------------------------------
// Random bodies.

fn opts(seed: u64, segments: usize, target: usize) -> RandomBodyOptions {
    RandomBodyOptions {
        seed,
        segments,
        target_vertices: target,
        ..RandomBodyOptions::default()
    }
}

/// World centers of all rigid components at rest.
fn rigid_centers(body: &Body) -> Vec<Vec3> {
    let world = body.skeleton.rest_world();
    body.rigids
        .iter()
        .map(|r| {
            let local = match &r.shape {
                RigidShape::Ellipsoid(e) => e.center,
                RigidShape::Mesh(m) => m.bbox_center,
            };
            world[r.segment].transform_point3(local)
        })
        .collect()
}

#[test]
fn same_seed_same_body_other_seed_other_body() {
    let a = random_body(&opts(42, 8, 2000));
    let b = random_body(&opts(42, 8, 2000));
    assert!(a.0 == b.0, "same seed, different bodies");
    assert!(a.1 == b.1, "same seed, different skins");
    let c = random_body(&opts(43, 8, 2000));
    assert_ne!(a.0.skeleton, c.0.skeleton);
    assert_ne!(a.1.positions, c.1.positions);
    // Parts have their own random streams: without muscles and stuffing the skeleton, the bones
    // and the skin are the same.
    let bare = random_body(&RandomBodyOptions {
        muscles: false,
        stuffing: false,
        ..opts(42, 8, 2000)
    });
    assert_eq!(bare.0.skeleton, a.0.skeleton);
    assert_eq!(bare.0.bones(), a.0.bones());
    assert!(bare.1 == a.1, "muscles and stuffing changed the skin");
    assert!(bare.0.muscles.is_empty() && bare.0.rigids.len() == bare.0.bone_count);
    assert!(!a.0.muscles.is_empty());
}

#[test]
fn skins_are_closed_single_and_hold_the_rigid_parts() {
    for seed in 0..8u64 {
        let (body, skin) = random_body(&opts(seed, 4 + seed as usize * 3, 6000));
        let w = &skin.warnings;
        assert_eq!(
            (
                w.boundary_edges,
                w.non_manifold_edges,
                w.degenerate_triangles,
                w.isolated_vertices
            ),
            (0, 0, 0, 0),
            "seed {seed}"
        );
        let edges = assert_closed_and_consistent(&skin.triangles);
        assert_eq!(
            components(skin.vertex_count(), &skin.triangles),
            1,
            "seed {seed}"
        );
        assert_eq!(euler_characteristic(&skin.triangles, edges) % 2, 0);
        assert!(skin.volume(&skin.positions) > 0.0, "outward");
        let centers = rigid_centers(&body);
        for (i, c) in centers.iter().enumerate() {
            let wn = winding_number(&skin.positions, &skin.triangles, *c);
            assert!(
                wn > 0.5,
                "seed {seed}: {} center {c} outside the skin (winding {wn})",
                body.rigids[i].name
            );
        }
        assert!(
            body.rigids.len() > body.bone_count,
            "seed {seed} has stuffing"
        );
    }
}

#[test]
fn muscles_cross_joints_from_parent_bone_to_child_bone() {
    let (body, _) = random_body(&opts(7, 20, 500));
    assert!(body.muscles.len() >= 19, "one per joint at least");
    let world = body.skeleton.rest_world();
    let mut with_arrays = 0;
    for m in &body.muscles {
        let (o, i) = (&m.origins, &m.insertions);
        assert_eq!(o[0].bone, o[1].bone);
        assert_eq!(i[0].bone, i[1].bone);
        assert!(
            o[0].bone < body.bone_count && i[0].bone < body.bone_count,
            "attached to bones"
        );
        assert_ne!(
            o[0].segment, i[0].segment,
            "{}: both ends on one segment",
            m.name
        );
        assert_eq!(
            body.skeleton.segments[i[0].segment].parent,
            Some(o[0].segment),
            "{} crosses one joint",
            m.name
        );
        for a in o.iter().chain(i.iter()) {
            assert!((a.at.length() - 1.0).abs() < 1e-5, "on the bone surface");
            let RigidShape::Ellipsoid(e) = &body.rigids[a.bone].shape else {
                panic!("ellipsoid bones")
            };
            let q = (e.rotation.inverse() * (a.local - e.center)) / e.radii;
            assert!((q.length() - 1.0).abs() < 1e-4);
        }
        assert!(o[0].at != o[1].at && i[0].at != i[1].at, "pairs are spread");
        assert!((3..=10).contains(&m.slices));
        let wpt = |a: &sinew::body::Attachment| world[a.segment].transform_point3(a.local);
        let len = ((wpt(&i[0]) + wpt(&i[1])) - (wpt(&o[0]) + wpt(&o[1]))).length() * 0.5;
        assert!(
            len > 0.5 * m.belly_width,
            "{}: length {len} against belly {}",
            m.name,
            m.belly_width
        );
        for v in [&m.scale.len(), &m.offset.len(), &m.twist.len()] {
            assert!(*v == 0 || *v == m.slices);
        }
        with_arrays +=
            (!m.scale.is_empty() || !m.offset.is_empty() || !m.twist.is_empty()) as usize;
    }
    assert!(with_arrays > 0 && with_arrays < body.muscles.len());
}

#[test]
fn vertex_counts_track_the_target() {
    for target in [1_000usize, 10_000, 100_000] {
        let t0 = Instant::now();
        let (body, skin) = random_body(&opts(3, 12, target));
        let dt = t0.elapsed().as_secs_f64();
        let n = skin.vertex_count();
        println!(
            "target {target}: {n} vertices, {} triangles, {} components, {dt:.3} s",
            skin.triangles.len(),
            body.component_count()
        );
        assert!(
            n * 2 >= target && n <= target * 2,
            "target {target}, got {n}"
        );
        assert_eq!(skin.warnings.boundary_edges, 0);
        assert_eq!(components(n, &skin.triangles), 1);
    }
}

#[test]
fn tiny_and_large_bodies() {
    for target in [1usize, 6, 12, 40, 99] {
        let (body, skin) = random_body(&opts(11, 6, target));
        assert!(
            skin.vertex_count() <= 2 * target.max(6) && skin.vertex_count() >= 6,
            "{target}: {}",
            skin.vertex_count()
        );
        assert_closed_and_consistent(&skin.triangles);
        assert!(skin.volume(&skin.positions) > 0.0);
        for c in rigid_centers(&body) {
            assert!(winding_number(&skin.positions, &skin.triangles, c) > 0.5);
        }
    }
    let (body, skin) = random_body(&opts(5, 1, 800));
    assert_eq!(body.skeleton.len(), 1);
    assert!(body.muscles.is_empty());
    assert_eq!(
        euler_characteristic(
            &skin.triangles,
            assert_closed_and_consistent(&skin.triangles)
        ),
        2
    );
    // A horse has 81 segments.
    let t0 = Instant::now();
    let (body, skin) = random_body(&opts(81, 81, 30_000));
    println!(
        "81 segments: {} vertices, {} muscles, {:.3} s",
        skin.vertex_count(),
        body.muscles.len(),
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(body.skeleton.len(), 81);
    assert_eq!(components(skin.vertex_count(), &skin.triangles), 1);
    assert_eq!(skin.warnings.boundary_edges, 0);
}

#[test]
fn random_poses_stay_in_their_fraction_of_the_limits() {
    let (body, _) = random_body(&opts(9, 15, 200));
    let pose = random_pose(&body, 1, 0.5);
    assert_eq!(pose, random_pose(&body, 1, 0.5));
    assert_ne!(pose, random_pose(&body, 2, 0.5));
    for (a, s) in pose.angles.iter().zip(&body.skeleton.segments) {
        for d in 0..3 {
            assert!(a[d] >= 0.5 * s.limits_min[d] && a[d] <= 0.5 * s.limits_max[d]);
            // Limits are ±(30..90)°.
            assert!(
                (30f32.to_radians() - 1e-5..=90f32.to_radians() + 1e-5).contains(&s.limits_max[d])
            );
            assert!(
                (30f32.to_radians() - 1e-5..=90f32.to_radians() + 1e-5).contains(&-s.limits_min[d])
            );
        }
    }
    assert!(
        body.skeleton.forward_kinematics(&pose).1.is_empty(),
        "within limits: nothing clamped"
    );
    assert!(
        !body
            .skeleton
            .forward_kinematics(&random_pose(&body, 1, 3.0))
            .1
            .is_empty(),
        "past them: clamps reported"
    );
}
