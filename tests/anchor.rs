//! Anchoring (SPEC §4) against independent truth: brute-force nearest components, the rest
//! pose reproduced by the forward map, rigid motion of rigid anchors, and the tri-affine
//! inverse on bent and twisted muscles.

use glam::{Affine3A, DVec3, Quat, Vec3};
use sinew::anchor::ellipsoid::nearest_on_axis_aligned;
use sinew::anchor::section::MuscleSections;
use sinew::anchor::{
    amplification, anchor_skin, build_model, rest_slice_frames, Anchoring, MAX_AMPLIFICATION,
};
use sinew::body::muscle::drawn_mesh;
use sinew::body::{
    Body, Ellipsoid, MeshBone, Muscle, Pose, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use sinew::bvh::closest_point_on_triangle;
use sinew::cpu::forward_map::forward_map_vertex;
use sinew::layout::{SliceFrame, VertexAnchor};
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, PackedMuscles, SkinParams};

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// A small UV sphere (rings x segments) scaled and moved: a closed triangle mesh.
fn uv_sphere(rings: usize, segs: usize, center: Vec3, radii: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut v = vec![center + Vec3::new(0.0, radii.y, 0.0)];
    for i in 1..rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segs {
            let ph = std::f32::consts::TAU * j as f32 / segs as f32;
            v.push(center + Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * radii);
        }
    }
    v.push(center - Vec3::new(0.0, radii.y, 0.0));
    let ring = |i: usize, j: usize| (1 + (i - 1) * segs + j % segs) as u32;
    let last = (v.len() - 1) as u32;
    let mut t = Vec::new();
    for j in 0..segs {
        t.push([0, ring(1, j + 1), ring(1, j)]);
        t.push([last, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segs {
            t.push([ring(i, j), ring(i, j + 1), ring(i + 1, j)]);
            t.push([ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)]);
        }
    }
    (v, t)
}

fn segment(name: &str, parent: Option<usize>, t: Vec3, r: Quat) -> Segment {
    Segment {
        name: name.into(),
        parent,
        rest_translation: t,
        rest_rotation: r,
        limits_min: Vec3::splat(-2.0),
        limits_max: Vec3::splat(2.0),
    }
}

fn ellipsoid(
    name: &str,
    kind: TissueKind,
    segment: usize,
    center: Vec3,
    rotation: Quat,
    radii: Vec3,
) -> Rigid {
    Rigid {
        name: name.into(),
        kind,
        segment,
        shape: RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation,
            radii,
        }),
    }
}

/// An arm: upper and lower segments (the lower turned a little at rest), two long ellipsoid
/// bones, a mesh bone for the hand, two identical pieces of stuffing (the second can only ever
/// tie with the first), and two muscles across the elbow, one of them twisted.
fn arm() -> Body {
    let segments = vec![
        segment("upper", None, Vec3::new(0.0, 0.2, 0.0), Quat::IDENTITY),
        segment(
            "lower",
            Some(0),
            Vec3::new(0.0, -1.0, 0.0),
            Quat::from_rotation_z(0.15),
        ),
    ];
    let (hand_v, hand_t) = uv_sphere(
        6,
        10,
        Vec3::new(0.0, -1.05, 0.0),
        Vec3::new(0.1, 0.12, 0.05),
    );
    let rigids = vec![
        ellipsoid(
            "humerus",
            TissueKind::Bone,
            0,
            Vec3::new(0.0, -0.5, 0.0),
            Quat::IDENTITY,
            Vec3::new(0.08, 0.45, 0.08),
        ),
        ellipsoid(
            "ulna",
            TissueKind::Bone,
            1,
            Vec3::new(0.0, -0.5, 0.0),
            Quat::from_rotation_x(0.1),
            Vec3::new(0.06, 0.45, 0.07),
        ),
        Rigid {
            name: "hand".into(),
            kind: TissueKind::Bone,
            segment: 1,
            shape: RigidShape::Mesh(MeshBone::new(hand_v, hand_t)),
        },
        ellipsoid(
            "fat",
            TissueKind::Stuffing,
            0,
            Vec3::new(0.1, -0.3, 0.05),
            Quat::from_rotation_y(0.4),
            Vec3::new(0.1, 0.2, 0.12),
        ),
        ellipsoid(
            "fat_twin",
            TissueKind::Stuffing,
            0,
            Vec3::new(0.1, -0.3, 0.05),
            Quat::from_rotation_y(0.4),
            Vec3::new(0.1, 0.2, 0.12),
        ),
    ];
    let mut body = Body {
        skeleton: Skeleton { segments },
        rigids,
        bone_count: 3,
        muscles: Vec::new(),
    };
    let biceps = Muscle::new(
        "biceps",
        [
            body.attachment(0, Vec3::new(1.0, 0.5, 0.3)),
            body.attachment(0, Vec3::new(1.0, 0.5, -0.3)),
        ],
        [
            body.attachment(1, Vec3::new(1.0, 0.8, 0.3)),
            body.attachment(1, Vec3::new(1.0, 0.8, -0.3)),
        ],
        0.16,
    );
    let mut triceps = Muscle::new(
        "triceps",
        [
            body.attachment(0, Vec3::new(-1.0, 0.6, 0.2)),
            body.attachment(0, Vec3::new(-1.0, 0.6, -0.2)),
        ],
        [
            body.attachment(1, Vec3::new(-1.0, 0.9, 0.2)),
            body.attachment(1, Vec3::new(-1.0, 0.9, -0.2)),
        ],
        0.14,
    );
    triceps.twist = (0..triceps.slices).map(|k| 0.25 * k as f32).collect();
    body.muscles = vec![biceps, triceps];
    body
}

/// Skin-like points: a lat-long ellipsoid around the arm plus random points near it.
fn skin_points(rng: &mut SplitMix64) -> Vec<Vec3> {
    let mut p = Vec::new();
    for i in 0..=30 {
        for j in 0..40 {
            let th = std::f32::consts::PI * i as f32 / 30.0;
            let ph = std::f32::consts::TAU * j as f32 / 40.0;
            p.push(
                Vec3::new(0.0, -0.75, 0.0)
                    + Vec3::new(
                        0.22 * th.sin() * ph.cos(),
                        1.05 * th.cos(),
                        0.2 * th.sin() * ph.sin(),
                    ),
            );
        }
    }
    for _ in 0..3000 {
        p.push(Vec3::new(0.0, -0.75, 0.0) + rng.in_unit_ball() * Vec3::new(0.3, 1.1, 0.3));
    }
    p
}

/// Distances from `x` to every component by brute force: ellipsoids in their own frame (the
/// solid), mesh bones and muscles by scanning every triangle.
fn brute_distances(
    body: &Body,
    input: &FrameInput,
    frames: &[SliceFrame],
    packed: &PackedMuscles,
    x: Vec3,
) -> Vec<f64> {
    let mut d = Vec::new();
    for r in &body.rigids {
        let seg = input.segment_world[r.segment].to_affine();
        match &r.shape {
            RigidShape::Ellipsoid(e) => {
                let frame = seg * Affine3A::from_rotation_translation(e.rotation, e.center);
                let local = frame.inverse().transform_point3(x).as_dvec3();
                let radii = e.radii.as_dvec3();
                d.push(if (local / radii).length_squared() <= 1.0 {
                    0.0
                } else {
                    (nearest_on_axis_aligned(radii, local) - local).length()
                });
            }
            RigidShape::Mesh(m) => {
                let w: Vec<Vec3> = m
                    .vertices
                    .iter()
                    .map(|v| seg.transform_point3(*v))
                    .collect();
                d.push(triangle_scan(&w, &m.triangles, x));
            }
        }
    }
    for (m, muscle) in body.muscles.iter().enumerate() {
        let (w, t) = drawn_mesh(packed.frames_of(m, frames), muscle.ring);
        d.push(triangle_scan(&w, &t, x));
    }
    d
}

fn triangle_scan(v: &[Vec3], t: &[[u32; 3]], x: Vec3) -> f64 {
    t.iter()
        .map(|tr| {
            let [a, b, c] = tr.map(|i| v[i as usize]);
            (closest_point_on_triangle(x, a, b, c) - x).length() as f64
        })
        .fold(f64::INFINITY, f64::min)
}

struct Setup {
    body: Body,
    packed: PackedMuscles,
    frames: Vec<SliceFrame>,
    rest: FrameInput,
    points: Vec<Vec3>,
    anchoring: Anchoring,
    extent: f32,
}

fn setup() -> Setup {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let rest = FrameInput::new(&body, &Pose::rest(body.skeleton.len()));
    let mut rng = SplitMix64(17);
    let points = skin_points(&mut rng);
    let anchoring = anchor_skin(&body, &packed, &frames, &points).unwrap();
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    Setup {
        body,
        packed,
        frames,
        rest,
        points,
        anchoring,
        extent: (hi - lo).length(),
    }
}

#[test]
fn every_vertex_goes_to_the_brute_force_nearest_component() {
    let s = setup();
    let a = &s.anchoring;
    let mut clear_wins = 0;
    let mut kinds = [0usize; 3];
    for (i, &x) in s.points.iter().enumerate() {
        let d = brute_distances(&s.body, &s.rest, &s.frames, &s.packed, x);
        let (best, best_d) =
            d.iter().enumerate().fold(
                (0, f64::INFINITY),
                |b, (c, &dc)| if dc < b.1 { (c, dc) } else { b },
            );
        let chosen = a.component[i] as usize;
        // The chosen component is as near as the nearest, up to f32 rounding...
        let tol = 1e-6 * s.extent as f64;
        assert!(
            d[chosen] <= best_d + tol,
            "vertex {i} at {x}: chose {chosen} at {}, nearest is {best} at {best_d}",
            d[chosen]
        );
        assert!(
            (a.distance[i] as f64 - d[chosen]).abs() <= tol,
            "vertex {i}: reported {} vs {}",
            a.distance[i],
            d[chosen]
        );
        // ...and is the nearest outright whenever the runner-up is not within rounding.
        let runner_up = d
            .iter()
            .enumerate()
            .filter(|&(c, _)| c != best)
            .map(|(_, &dc)| dc)
            .fold(f64::INFINITY, f64::min);
        if runner_up - best_d > 10.0 * tol {
            assert_eq!(chosen, best, "vertex {i} at {x}: distances {d:?}");
            clear_wins += 1;
        }
        // Exact ties (several solids holding the vertex): the lowest index.
        if best_d == 0.0 {
            assert_eq!(
                chosen,
                d.iter().position(|&dc| dc == 0.0).unwrap(),
                "vertex {i}: tie not to the lower index"
            );
        }
        // A reanchored vertex goes to the nearest rigid component on its muscle's segments.
        if let Some(r) = a.report.reanchored.iter().find(|r| r.vertex == i) {
            let m = &s.body.muscles[r.muscle - s.body.rigids.len()];
            let ends: Vec<usize> = m
                .origins
                .iter()
                .chain(&m.insertions)
                .map(|a| a.segment)
                .collect();
            let own: Vec<usize> = (0..s.body.rigids.len())
                .filter(|&c| ends.contains(&s.body.rigids[c].segment))
                .collect();
            assert!(own.contains(&r.component), "vertex {i}: {r:?}");
            let nearest_own = own.iter().map(|&c| d[c]).fold(f64::INFINITY, f64::min);
            assert!(
                d[r.component] <= nearest_own + tol,
                "vertex {i}: {r:?} {d:?}"
            );
        }
        kinds[match s.body.component_kind(chosen).as_str() {
            "bone" => 0,
            "stuffing" => 1,
            _ => 2,
        }] += 1;
    }
    assert!(clear_wins > s.points.len() * 9 / 10, "{clear_wins}");
    assert!(
        kinds.iter().all(|&k| k > 50),
        "every kind gets vertices: {kinds:?}"
    );
}

#[test]
fn report_counts_and_ties() {
    let s = setup();
    let r = &s.anchoring.report;
    assert_eq!(r.vertices, s.points.len());
    assert_eq!(
        r.components.iter().map(|c| c.vertices).sum::<usize>(),
        s.points.len()
    );
    let names: Vec<&str> = r.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["humerus", "ulna", "hand", "fat", "fat_twin", "biceps", "triceps"]
    );
    // The twin is identical to "fat" and comes later: it ties every time and never wins.
    assert!(r.components[3].vertices > 0);
    assert_eq!(r.components[4].vertices, 0);
    for (c, cr) in r.components.iter().enumerate() {
        let mine: Vec<f32> = (0..s.points.len())
            .filter(|&i| s.anchoring.component[i] as usize == c)
            .map(|i| s.anchoring.distance[i])
            .collect();
        assert_eq!(cr.vertices, mine.len());
        assert_eq!(cr.max_distance, mine.iter().copied().fold(0.0, f32::max));
    }
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    // Far: the threshold is a tenth of the extent; these points are all close to the arm.
    assert!((r.far.threshold - 0.1 * s.extent).abs() < 1e-6);
    let worst = s.anchoring.distance.iter().copied().fold(0.0, f32::max);
    assert_eq!(r.far.worst_distance, worst);
    assert_eq!(s.anchoring.distance[r.far.worst_vertex.unwrap()], worst);
    assert_eq!(
        r.far.count,
        s.anchoring
            .distance
            .iter()
            .filter(|&&d| d > r.far.threshold)
            .count()
    );
    // The JSON names kinds as the rig file does.
    let json = serde_json::to_value(r).unwrap();
    let kinds: Vec<&str> = json["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        ["bone", "bone", "bone", "stuffing", "stuffing", "muscle", "muscle"]
    );
}

#[test]
fn a_far_vertex_is_reported() {
    let s = setup();
    let mut points = s.points.clone();
    points.push(Vec3::new(3.0, -0.75, 0.0));
    let a = anchor_skin(&s.body, &s.packed, &s.frames, &points).unwrap();
    let far = &a.report.far;
    assert_eq!(far.worst_vertex, Some(points.len() - 1));
    assert!(far.count >= 1 && far.worst_distance > 2.5, "{far:?}");
}

#[test]
fn rest_pose_forward_map_gives_back_the_skin() {
    let s = setup();
    let a = &s.anchoring;
    let tol = 1e-6 * s.extent;
    let mut muscle_vertices = 0;
    let mut reanchored = 0;
    for (i, (anchor, x)) in a.anchors.iter().zip(&s.points).enumerate() {
        let p = v3(forward_map_vertex(
            &s.rest.component_world,
            &s.frames,
            anchor,
        ));
        assert!(
            (p - *x).length() <= tol,
            "vertex {i} ({anchor:?}): {p} vs {x}"
        );
        let c = a.component[i] as usize;
        if !anchor.is_muscle() && c >= s.body.rigids.len() {
            // Nearest to a muscle but held by a rigid component: only when reported.
            let r = a
                .report
                .reanchored
                .iter()
                .find(|r| r.vertex == i)
                .expect("reported");
            assert_eq!((r.muscle, r.component), (c, anchor.index() as usize));
            assert!(r.amplification > MAX_AMPLIFICATION);
            reanchored += 1;
        } else if c >= s.body.rigids.len() {
            // A muscle anchor names one of its muscle's sections (not its last slice), and is
            // well-conditioned.
            let g = &s.packed.muscles[c - s.body.rigids.len()];
            assert!(anchor.is_muscle());
            assert!(
                (g.slice_base..g.slice_base + g.slice_count - 1).contains(&anchor.index()),
                "{anchor:?}"
            );
            assert!(amplification(anchor.q) <= MAX_AMPLIFICATION, "{anchor:?}");
            muscle_vertices += 1;
        } else {
            assert_eq!(
                *anchor,
                VertexAnchor {
                    q: anchor.q,
                    code: c as u32
                }
            );
        }
        // The anchor point (nearest point of the component) is at the reported distance.
        let q = v3(forward_map_vertex(
            &s.rest.component_world,
            &s.frames,
            &a.surface[i],
        ));
        assert!(
            ((q - *x).length() - a.distance[i]).abs() <= 2.0 * tol,
            "vertex {i}: anchor point {q} at {} not {}",
            (q - *x).length(),
            a.distance[i]
        );
    }
    assert!(muscle_vertices > 100, "{muscle_vertices}");
    assert_eq!(reanchored, a.report.reanchored.len());
    eprintln!("{muscle_vertices} muscle anchors, {reanchored} reanchored");
}

#[test]
fn rigid_anchors_move_rigidly_with_their_segment() {
    let s = setup();
    let mut pose = Pose::rest(2);
    pose.angles[0] = Vec3::new(0.2, -0.3, 0.1);
    pose.angles[1] = Vec3::new(0.0, 0.4, -0.9);
    pose.translations[0] = Vec3::new(0.5, 0.1, -0.2);
    let posed = FrameInput::new(&s.body, &pose);
    let mut frames = vec![SliceFrame::default(); s.packed.slices.len()];
    sinew::cpu::slice_frames(
        &posed.segment_world,
        &s.packed.muscles,
        &s.packed.slices,
        &mut frames,
    );
    for (i, anchor) in s.anchoring.anchors.iter().enumerate() {
        if anchor.is_muscle() {
            continue;
        }
        let seg = s.body.rigids[anchor.index() as usize].segment;
        let motion =
            posed.segment_world[seg].to_affine() * s.rest.segment_world[seg].to_affine().inverse();
        let expect = motion.transform_point3(s.points[i]);
        let p = v3(forward_map_vertex(&posed.component_world, &frames, anchor));
        assert!(
            (p - expect).length() <= 4e-6 * s.extent,
            "vertex {i}: {p} vs {expect}"
        );
    }
}

/// Muscles of `arm()` bent at the elbow (and one twisted): frames at that pose.
fn bent_frames(body: &Body, packed: &PackedMuscles) -> Vec<SliceFrame> {
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(0.3, 0.2, 1.1);
    let input = FrameInput::new(body, &pose);
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    frames
}

/// `F_k(s, t, u)` in f64 straight from the slice corners (the trilinear corner weights).
fn trilinear64(f0: &SliceFrame, f1: &SliceFrame, stu: Vec3) -> DVec3 {
    let (s, t, u) = (stu.x as f64, stu.y as f64, stu.z as f64);
    let w = [
        (1.0 - s) * (1.0 - t),
        (1.0 + s) * (1.0 - t),
        (1.0 - s) * (1.0 + t),
        (1.0 + s) * (1.0 + t),
    ];
    let wide = |c: [f32; 4]| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
    let mut p = DVec3::ZERO;
    for ((c0, c1), w) in f0.corners.iter().zip(&f1.corners).zip(w) {
        p += (wide(*c0) * (1.0 - u) + wide(*c1) * u) * (w / 4.0);
    }
    p
}

#[test]
fn tri_affine_inverse_round_trips_inside_and_outside() {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let mut rng = SplitMix64(23);
    for frames in [
        rest_slice_frames(&body, &packed),
        bent_frames(&body, &packed),
    ] {
        for m in 0..body.muscles.len() {
            let g = packed.muscles[m];
            let mf = packed.frames_of(m, &frames);
            let length = packed.rest[m].rest_length;
            let sections = MuscleSections::new(mf, length);
            for k in 0..mf.len() - 1 {
                for trial in 0..200 {
                    let reach = if trial < 100 { 1.0 } else { 3.0 };
                    let stu = [
                        rng.range(-reach, reach),
                        rng.range(-reach, reach),
                        rng.range(0.0, 1.0),
                    ];
                    let x = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k as u32, stu),
                    ));
                    let r = sections.solve_in(k, x);
                    assert!(
                        r.converged && r.error <= 1e-7 * length,
                        "muscle {m} section {k} stu {stu:?}: {r:?}"
                    );
                    // The residual, recomputed in f64 from the corners: the tolerance, plus the
                    // rounding of (s, t, u) to f32.
                    let back = trilinear64(&mf[k], &mf[k + 1], r.stu);
                    let residual = (back - x.as_dvec3()).length();
                    assert!(
                        residual <= 2e-7 * length as f64,
                        "muscle {m} section {k}: residual {residual:e}"
                    );
                    // Inside the muscle the map is one-to-one: the same parameters come back.
                    if reach == 1.0 {
                        let d = r.stu - Vec3::from(stu);
                        assert!(
                            d.abs().max_element() < 1e-4,
                            "muscle {m} section {k}: {stu:?} -> {}",
                            r.stu
                        );
                    }
                    // Through the f32 forward map, x comes back to f32 precision.
                    let a = VertexAnchor::muscle(g.slice_base + k as u32, r.stu.into());
                    let y = v3(forward_map_vertex(&[], &frames, &a));
                    assert!((y - x).length() <= 4e-6 * length + 1e-6, "{y} vs {x}");
                    // Locating over all sections keeps u in [0, 1], no farther off the axis.
                    let p = sections.locate(x).unwrap();
                    assert!((-1e-6..=1.0 + 1e-6).contains(&p.stu.z), "{p:?}");
                    if (-1e-6..=1.0 + 1e-6).contains(&r.stu.z) {
                        let radial = |v: Vec3| v.x * v.x + v.y * v.y;
                        assert!(
                            radial(p.stu) <= radial(r.stu) * (1.0 + 1e-6) + 1e-9,
                            "{p:?} vs {:?}",
                            r.stu
                        );
                    }
                    if reach == 1.0 && stu[2] > 0.01 && stu[2] < 0.99 {
                        assert_eq!(p.section, k, "stu {stu:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn sections_join_continuously() {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let mut rng = SplitMix64(31);
    for frames in [
        rest_slice_frames(&body, &packed),
        bent_frames(&body, &packed),
    ] {
        for g in &packed.muscles {
            for k in 0..g.slice_count - 2 {
                for _ in 0..50 {
                    let (s, t) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
                    let end = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k, [s, t, 1.0]),
                    ));
                    let start = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k + 1, [s, t, 0.0]),
                    ));
                    assert!(
                        (end - start).length() <= 1e-6,
                        "section {k} at ({s}, {t}): {end} vs {start}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_flat_muscle_falls_back_to_its_origin_bone() {
    let mut body = arm();
    // Zero thickness: every section's map is singular across the muscle, so Newton cannot run.
    body.muscles[0].scale = vec![[1.0, 0.0]; body.muscles[0].slices];
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let mid = &packed.frames_of(0, &frames)[3];
    let x = v3(mid.center) + v3(mid.y_axis) * 0.002 + v3(mid.x_axis) * 0.01;
    let a = anchor_skin(&body, &packed, &frames, &[x]).unwrap();
    assert_eq!(a.component[0], 5, "the flat muscle is nearest");
    let f = &a.report.failures;
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!((f[0].vertex, f[0].component), (0, 5));
    assert!(
        f[0].error > 0.0 && f[0].fallback.contains("humerus"),
        "{f:?}"
    );
    assert_eq!(a.anchors[0].code, 0, "rigid on bone 0, the origin bone");
    let rest = FrameInput::new(&body, &Pose::rest(2));
    let p = v3(forward_map_vertex(
        &rest.component_world,
        &frames,
        &a.anchors[0],
    ));
    assert!((p - x).length() < 1e-6, "{p} vs {x}");
}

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

/// Slice frames by hand: slice k centered at `c(k)` with axes `x(k)`, `y(k)` and radii a, b.
fn frames_from(
    n: usize,
    c: impl Fn(usize) -> Vec3,
    x: impl Fn(usize) -> Vec3,
    y: impl Fn(usize) -> Vec3,
    a: f32,
    b: f32,
) -> Vec<SliceFrame> {
    (0..n)
        .map(|k| {
            let (c, x, y) = (c(k), x(k), y(k));
            let corner = |s: f32, t: f32| {
                let p = c + x * (a * s) + y * (b * t);
                [p.x, p.y, p.z, 1.0]
            };
            SliceFrame {
                center: [c.x, c.y, c.z, a],
                x_axis: [x.x, x.y, x.z, b],
                y_axis: [y.x, y.y, y.z, 1.0],
                corners: [
                    corner(-1.0, -1.0),
                    corner(1.0, -1.0),
                    corner(-1.0, 1.0),
                    corner(1.0, 1.0),
                ],
            }
        })
        .collect()
}

#[test]
fn the_section_nearest_the_axis_wins_and_ends_extrapolate() {
    // A tube bent round a circle of radius 1, 0.6 rad per section: a point inside the circle
    // is reached from its own side (small |s|) and, through the center, from the opposite side.
    let step = 0.6f32;
    let dir = |phi: f32| Vec3::new(phi.cos(), phi.sin(), 0.0);
    let frames = frames_from(
        8,
        |k| dir(step * k as f32),
        |k| dir(step * k as f32),
        |_| Vec3::Z,
        0.2,
        0.1,
    );
    let sections = MuscleSections::new(&frames, 1.0);
    let x = dir(1.5 * step) * 0.5 + Vec3::Z * 0.02;
    let far_side = sections.solve_in(6, x);
    assert!(
        far_side.converged && (0.0..=1.0).contains(&far_side.stu.z),
        "precondition: {far_side:?}"
    );
    assert!(far_side.stu.x < -7.0, "{far_side:?}");
    let p = sections.locate(x).unwrap();
    assert_eq!(p.section, 1, "{p:?}");
    // On the bisector: u = 1/2, where the chord between the slices' directions has length
    // cos(0.3), so (1 + 0.2 s) cos(0.3) = 0.5.
    let s_expect = (0.5 / (0.5 * step).cos() - 1.0) / 0.2;
    assert!(
        (p.stu - Vec3::new(s_expect, 0.2, 0.5)).length() < 1e-5,
        "{p:?}"
    );

    // A straight muscle along +Y: points past either end take the end section, u beyond [0, 1].
    let frames = frames_from(
        5,
        |k| Vec3::Y * k as f32 * 0.25,
        |_| Vec3::X,
        |_| Vec3::Z,
        0.1,
        0.05,
    );
    let sections = MuscleSections::new(&frames, 1.0);
    let past = sections.locate(Vec3::new(0.02, 1.3, 0.01)).unwrap();
    assert_eq!(past.section, 3);
    assert!(
        (past.stu - Vec3::new(0.2, 0.2, 2.2)).length() < 1e-5,
        "{past:?}"
    );
    let before = sections.locate(Vec3::new(-0.05, -0.1, 0.0)).unwrap();
    assert_eq!(before.section, 0);
    assert!(
        (before.stu - Vec3::new(-0.5, 0.0, -0.4)).length() < 1e-5,
        "{before:?}"
    );
}

#[test]
fn skin_beside_a_needle_thin_muscle_end_goes_to_the_nearest_bone_the_muscle_spans() {
    // Two small spheres 1 apart on two segments; a muscle from floating points off the first
    // to points off the second that are only 0.0004 apart, so its last slice is a needle.
    // A third sphere on a third segment lies nearer to the skin beside the needle than either
    // end bone: the skin must still go to the muscle's own bone (b), not across to c.
    let segments = vec![
        segment("a", None, Vec3::ZERO, Quat::IDENTITY),
        segment("b", Some(0), Vec3::X, Quat::IDENTITY),
        segment("c", Some(0), Vec3::new(0.8, 0.15, 0.0), Quat::IDENTITY),
    ];
    let sphere = |name: &str, seg: usize| {
        ellipsoid(
            name,
            TissueKind::Bone,
            seg,
            Vec3::ZERO,
            Quat::IDENTITY,
            Vec3::splat(0.05),
        )
    };
    let mut body = Body {
        skeleton: Skeleton { segments },
        rigids: vec![sphere("a", 0), sphere("b", 1), sphere("c", 2)],
        bone_count: 3,
        muscles: vec![],
    };
    let o = [
        body.attachment(0, Vec3::new(4.0, 0.0, 0.2)),
        body.attachment(0, Vec3::new(4.0, 0.0, -0.2)),
    ];
    let i = [
        body.attachment(1, Vec3::new(-4.0, 0.0, 0.004)),
        body.attachment(1, Vec3::new(-4.0, 0.0, -0.004)),
    ];
    body.muscles.push(Muscle::new("needle", o, i, 0.1));
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    // Beside the needle, just before its end, and beside its fat belly.
    let points = [Vec3::new(0.7995, 0.02, 0.0), Vec3::new(0.5, 0.04, 0.0)];
    let a = anchor_skin(&body, &packed, &frames, &points).unwrap();
    assert_eq!(a.component, [3, 3], "the muscle is nearest to both");
    // Sphere c is the nearest rigid component to the skin beside the needle (0.08 against
    // 0.15 to b), but the muscle does not span its segment.
    let to_sphere = |c: Vec3| (points[0] - c).length() - 0.05;
    assert!(to_sphere(Vec3::new(0.8, 0.15, 0.0)) < 0.6 * to_sphere(Vec3::X));
    let r = &a.report.reanchored;
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!((r[0].vertex, r[0].muscle, r[0].component), (0, 3, 1));
    // t = 0.02 / b, b = 0.6 x the radius there (about 3.3e-4): about 100.
    assert!(
        r[0].amplification > 60.0 && r[0].amplification < 200.0,
        "{r:?}"
    );
    assert_eq!(a.anchors[0].code, 1, "rigid on sphere b");
    assert!(
        a.anchors[1].is_muscle() && amplification(a.anchors[1].q) < 4.0,
        "{:?}",
        a.anchors[1]
    );
    let rest = FrameInput::new(&body, &Pose::rest(3));
    for (anchor, x) in a.anchors.iter().zip(&points) {
        assert!(
            (v3(forward_map_vertex(&rest.component_world, &frames, anchor)) - *x).length() < 1e-6
        );
    }
    assert!(a.report.failures.is_empty());
}

/// Spheres of radius 0.1: bone_a on segment a (at 0), bone_b on segment b (at x = 1), and
/// stuffing fat_a on segment a at `fat`; with `third_segment`, a segment c (at y = 1) with no
/// component.
fn two_bones_and_fat(fat: Vec3, third_segment: bool) -> Body {
    let mut segments = vec![
        segment("a", None, Vec3::ZERO, Quat::IDENTITY),
        segment("b", Some(0), Vec3::X, Quat::IDENTITY),
    ];
    if third_segment {
        segments.push(segment("c", Some(0), Vec3::Y, Quat::IDENTITY));
    }
    let sphere = |name: &str, kind, seg: usize, center: Vec3| {
        ellipsoid(name, kind, seg, center, Quat::IDENTITY, Vec3::splat(0.1))
    };
    Body {
        skeleton: Skeleton { segments },
        rigids: vec![
            sphere("bone_a", TissueKind::Bone, 0, Vec3::ZERO),
            sphere("bone_b", TissueKind::Bone, 1, Vec3::ZERO),
            sphere("fat_a", TissueKind::Stuffing, 0, fat),
        ],
        bone_count: 2,
        muscles: vec![],
    }
}

/// `BoneRestriction`: a bone holds only the vertices it is allowed; stuffing holds any; a vertex
/// that may use nothing uses the nearest of everything.
#[test]
fn bones_hold_only_the_skin_they_are_allowed() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions, BoneRestriction};
    let restricted = |body: &Body, packed, frames, points: &[Vec3], r| {
        anchor_skin_with(
            body,
            packed,
            frames,
            points,
            AnchorOptions {
                bones: Some(r),
                blend_band: 0.0,
            },
        )
    };
    // Bones on segments a (at 0) and b (at x = 1), stuffing on a at x = 3; segment c has none.
    let body = two_bones_and_fat(Vec3::new(3.0, 0.0, 0.0), true);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    // Nearest bone_a (0.2 away); bone_b 0.6 away; the stuffing 2.6 away.
    let near_a = Vec3::new(0.3, 0.0, 0.0);
    // Nearest the stuffing (0.2), then bone_b (1.6), then bone_a (2.6).
    let near_fat = Vec3::new(2.7, 0.0, 0.0);
    let points = [near_a, near_a, near_a, near_fat, near_fat];
    let lists = [
        vec![],  // any bone: bone_a
        vec![1], // only b's bone: bone_b
        vec![2], // only c's, which has no bone: the stuffing, the nearest it may use
        vec![1], // stuffing is always open: the stuffing
        vec![0], // a's bone is allowed but farther than the stuffing: the stuffing
    ];
    let r = BoneRestriction::from_lists(&lists);
    let a = restricted(&body, &packed, &frames, &points, &r).unwrap();
    assert_eq!(a.component, [0, 1, 2, 2, 2]);
    for (i, d) in [0.2f32, 0.6, 2.6, 0.2, 0.2].iter().enumerate() {
        assert!(
            (a.distance[i] - d).abs() < 1e-5,
            "vertex {i}: {}",
            a.distance[i]
        );
    }
    // Without the stuffing, a vertex allowed only c's (absent) bone may use nothing: it falls
    // back to the nearest of all.
    let mut bones_only = body.clone();
    bones_only.rigids.pop();
    let packed = PackedMuscles::new(&bones_only);
    let frames = rest_slice_frames(&bones_only, &packed);
    let r = BoneRestriction::from_lists(&[vec![2], vec![1]]);
    let a = restricted(&bones_only, &packed, &frames, &[near_a, near_a], &r).unwrap();
    assert_eq!(a.component, [0, 1]);
    // A restriction for another skin is refused, not indexed out of bounds.
    let r = BoneRestriction::from_lists(&[vec![1]]);
    let e = restricted(&bones_only, &packed, &frames, &[near_a, near_a], &r);
    assert!(e
        .unwrap_err()
        .to_string()
        .contains("1 vertices on a skin of 2"));
}

/// Blending across seams: the weight is ½ (1 - (d2 - d1) / band), partners move differently,
/// the rest pose gives the skin back, and the anchors no longer jump where the nearest
/// component changes.
#[test]
fn blended_anchors_are_continuous_across_a_seam() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    use sinew::cpu::forward_map::blended_anchor;
    // Spheres on segments a (at 0) and b (at x = 1, bending about z); stuffing on a beside
    // bone a, which moves with it and so is never a partner of bone a.
    let body = two_bones_and_fat(Vec3::new(-0.05, 0.3, 0.0), false);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let band = 0.2;
    let eps = 1e-4;
    // On the seam's two sides, a little off it, farther off, and beyond the band.
    let xs = [0.5 - eps, 0.5 + eps, 0.45, 0.3];
    let points: Vec<Vec3> = xs.iter().map(|&x| Vec3::new(x, 0.0, 0.2)).collect();
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&body, &packed, &frames, &points, options).unwrap();
    let dist = |p: Vec3, c: Vec3| (p - c).length() - 0.1;
    for (i, p) in points.iter().enumerate() {
        let (da, db) = (dist(*p, Vec3::ZERO), dist(*p, Vec3::X));
        let want = 0.5 * (1.0 - (da - db).abs() / band).clamp(0.0, 1.0);
        assert!(
            (a.blend_weights[i] - want).abs() < 1e-5,
            "vertex {i}: weight {} want {want}",
            a.blend_weights[i]
        );
        // The partner is the other bone.
        if want > 0.0 {
            let partner = a.blend_anchors[i].index();
            assert_eq!(partner, 1 - a.component[i], "vertex {i}");
        } else {
            assert_eq!(a.blend_anchors[i], a.anchors[i]);
        }
    }
    assert_eq!(a.component[..2], [0, 1]);
    assert_eq!(
        a.blend_weights[3], 0.0,
        "0.4 farther than its nearest: beyond the band"
    );

    let at = |pose: &Pose, i: usize| {
        let input = FrameInput::new(&body, pose);
        Vec3::from(blended_anchor(
            &input.component_world,
            &frames,
            &a.anchors[i],
            &a.blend_anchors[i],
            a.blend_weights[i],
        ))
    };
    // At rest the blend gives every vertex back.
    let rest = Pose::rest(2);
    for (i, p) in points.iter().enumerate() {
        assert!((at(&rest, i) - *p).length() < 1e-6, "vertex {i}");
    }
    // Bend b by 60°: the two sides of the seam stay together (the jump is of the order of
    // their distance, 2e-4), where nearest-only anchors would be 0.2 apart.
    let mut bent = Pose::rest(2);
    bent.angles[1] = Vec3::new(0.0, 0.0, 60f32.to_radians());
    let jump = (at(&bent, 0) - at(&bent, 1)).length();
    let unblended = {
        let input = FrameInput::new(&body, &bent);
        let f = |i: usize| {
            v3(forward_map_vertex(
                &input.component_world,
                &frames,
                &a.anchors[i],
            ))
        };
        (f(0) - f(1)).length()
    };
    assert!(jump < 1e-3, "blended jump {jump}");
    assert!(unblended > 0.15, "unblended jump {unblended}");
}

/// A blend partner moves differently from the nearest component: with stuffing on segment a
/// nearest, bone a (on a too, and nearer than bone b) is passed over for bone b.
#[test]
fn the_blend_partner_is_on_another_segment() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    let body = two_bones_and_fat(Vec3::new(0.45, 0.0, 0.45), false);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let p = Vec3::new(0.45, 0.0, 0.25);
    let band = 0.5;
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&body, &packed, &frames, &[p], options).unwrap();
    let d_fat = 0.1f32;
    let d_a = p.length() - 0.1;
    let d_b = (p - Vec3::X).length() - 0.1;
    assert!(
        d_fat < d_a && d_a + 0.05 < d_b,
        "fat, then bone a, then bone b"
    );
    assert_eq!(a.component, [2], "the stuffing is nearest");
    assert_eq!(
        a.blend_anchors[0].index(),
        1,
        "bone b, not the nearer bone a"
    );
    let want = 0.5 * (1.0 - (d_b - d_fat) / band);
    assert!(
        (a.blend_weights[0] - want).abs() < 1e-5,
        "{} vs {want}",
        a.blend_weights[0]
    );
}

/// Blend partners on the arm, against brute force: the partner of a blending vertex is the
/// nearest component that moves differently from its own (rigid components on one segment move
/// together) but for muscles passed over (ill-conditioned anchors), its weight is
/// ½ (1 - (d2 - d1) / band), and a vertex with a rigid such component well inside the band
/// blends.
#[test]
fn blend_partners_are_the_brute_force_nearest_differently_moving_components() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    let s = setup();
    let band = 0.05 * s.extent;
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&s.body, &s.packed, &s.frames, &s.points, options).unwrap();
    // Blending changes no vertex's own anchor.
    assert_eq!(a.anchors, s.anchoring.anchors);
    let rigid = s.body.rigids.len();
    let component_of = |anchor: &VertexAnchor| {
        if anchor.is_muscle() {
            rigid + s.packed.slices[anchor.index() as usize].muscle as usize
        } else {
            anchor.index() as usize
        }
    };
    let together = |p: usize, q: usize| {
        p == q || (p < rigid && q < rigid && s.body.rigids[p].segment == s.body.rigids[q].segment)
    };
    let tol = 1e-5 * s.extent as f64;
    let (mut blended, mut checked) = (0, 0);
    for (i, &x) in s.points.iter().enumerate() {
        if s.anchoring.report.reanchored.iter().any(|r| r.vertex == i) {
            continue; // re-anchored vertices do not blend
        }
        let d = brute_distances(&s.body, &s.rest, &s.frames, &s.packed, x);
        let c = a.component[i] as usize;
        let d1 = d[c];
        let (c2, d2) = d.iter().enumerate().filter(|&(k, _)| !together(c, k)).fold(
            (usize::MAX, f64::INFINITY),
            |b, (k, &dk)| if dk < b.1 { (k, dk) } else { b },
        );
        let w = a.blend_weights[i];
        if w > 0.0 {
            blended += 1;
            let partner = component_of(&a.blend_anchors[i]);
            assert!(
                !together(c, partner),
                "vertex {i}: partner {partner} moves with {c}"
            );
            // Only muscles (passed over) may be nearer than the partner.
            for (k, &dk) in d.iter().enumerate() {
                if !together(c, k) && dk < d[partner] - tol {
                    assert!(
                        k >= rigid,
                        "vertex {i}: rigid {k} at {dk} nearer than partner {partner} at {}",
                        d[partner]
                    );
                }
            }
            let want = 0.5 * (1.0 - (d[partner] - d1) / band as f64);
            assert!(
                (w as f64 - want).abs() < 1e-4,
                "vertex {i}: weight {w} vs {want}"
            );
        } else if d2 - d1 < 0.5 * band as f64 {
            // Well inside the band but no blend: every candidate there was a muscle.
            checked += 1;
            for (k, &dk) in d.iter().enumerate() {
                if !together(c, k) && dk - d1 < 0.5 * band as f64 - tol {
                    assert!(
                        k >= rigid,
                        "vertex {i}: rigid {k} inside the band refused ({c2})"
                    );
                }
            }
        }
    }
    assert!(blended > 50, "{blended} vertices blend");
    eprintln!("{blended} blended; {checked} had only ill-conditioned muscles inside the band");
}
