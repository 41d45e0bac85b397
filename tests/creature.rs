//! The built-in creature (`sinew::creature`): its skin is a closed one-piece surface with the
//! whole anatomy inside it, its vertex count follows the resolution knob, and its trot stays
//! within the joint limits, moves diagonal legs together and makes the muscles work.
//!
//! Truth here is independent of the code under test: inside/outside is the generalized winding
//! number of the mesh (a sum of solid angles, in f64), topology is counted edge by edge, phase
//! is a correlation of sampled angle curves, and muscle lengths come from the slice frames.

mod common;
use common::winding_number;

use std::collections::HashMap;
use std::sync::OnceLock;

use glam::Vec3;
use sinew::body::{Body, Pose, RigidShape};
use sinew::creature::Creature;
use sinew::layout::SliceFrame;
use sinew::model::{FrameInput, PackedMuscles};

/// The creature at about 5000 vertices, built once for the tests that only read it.
fn small() -> &'static Creature {
    static C: OnceLock<Creature> = OnceLock::new();
    C.get_or_init(|| Creature::new(5_000))
}

/// Number of connected components (through shared vertices) among the triangles.
fn components(vertex_count: usize, triangles: &[[u32; 3]]) -> usize {
    let mut parent: Vec<usize> = (0..vertex_count).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for t in triangles {
        let a = find(&mut parent, t[0] as usize);
        for &v in &t[1..] {
            let b = find(&mut parent, v as usize);
            parent[b] = a;
        }
    }
    let mut roots: Vec<usize> = triangles
        .iter()
        .map(|t| find(&mut parent, t[0] as usize))
        .collect();
    roots.sort_unstable();
    roots.dedup();
    roots.len()
}

/// The muscles' slice frames for a pose.
fn slice_frames(body: &Body, packed: &PackedMuscles, pose: &Pose) -> Vec<SliceFrame> {
    let input = FrameInput::new(body, pose);
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    frames
}

/// Points that must lie inside the skin at rest, with a label: every rigid ellipsoid's center
/// and 26 points on its surface, and every vertex of every muscle's drawn mesh (slice rings and
/// end centers).
fn anatomy_points(body: &Body) -> Vec<(String, Vec3)> {
    let world = body.skeleton.rest_world();
    let mut out = Vec::new();
    for r in &body.rigids {
        let RigidShape::Ellipsoid(_) = &r.shape else {
            panic!("{}: the creature has only ellipsoids", r.name)
        };
        let m = world[r.segment] * r.local_transform();
        out.push((format!("{} center", r.name), m.transform_point3(Vec3::ZERO)));
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    if (x, y, z) != (0, 0, 0) {
                        let d = Vec3::new(x as f32, y as f32, z as f32).normalize();
                        out.push((format!("{} surface {d}", r.name), m.transform_point3(d)));
                    }
                }
            }
        }
    }
    let packed = PackedMuscles::new(body);
    let frames = slice_frames(body, &packed, &Pose::rest(body.skeleton.len()));
    for (mi, m) in body.muscles.iter().enumerate() {
        for (k, f) in packed.frames_of(mi, &frames).iter().enumerate() {
            out.push((
                format!("{} slice {k} center", m.name),
                Vec3::new(f.center[0], f.center[1], f.center[2]),
            ));
        }
        let (verts, _) = sinew::body::muscle::drawn_mesh(packed.frames_of(mi, &frames), m.ring);
        for (i, v) in verts.into_iter().enumerate() {
            out.push((format!("{} drawn vertex {i}", m.name), v));
        }
    }
    out
}

fn skin_edges(triangles: &[[u32; 3]]) -> HashMap<(u32, u32), usize> {
    let mut directed = HashMap::new();
    for t in triangles {
        for e in 0..3 {
            *directed.entry((t[e], t[(e + 1) % 3])).or_insert(0) += 1;
        }
    }
    directed
}

#[test]
fn winding_number_tells_inside_from_outside() {
    // A unit cube, outward wound: the helper the other tests trust.
    let v: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    assert!((winding_number(&v, &t, Vec3::splat(0.5)) - 1.0).abs() < 1e-9);
    assert!((winding_number(&v, &t, Vec3::new(0.9, 0.1, 0.2)) - 1.0).abs() < 1e-9);
    assert!(winding_number(&v, &t, Vec3::new(1.5, 0.5, 0.5)).abs() < 1e-9);
    assert!(winding_number(&v, &t, Vec3::new(-3.0, 2.0, 9.0)).abs() < 1e-9);
    assert!((sinew::body::muscle::enclosed_volume(&v, &t) - 1.0).abs() < 1e-9);
}

#[test]
fn skin_is_closed_one_piece_and_oriented() {
    let c = small();
    let skin = &c.skin;
    let w = &skin.warnings;
    assert_eq!(
        (
            w.degenerate_triangles,
            w.duplicate_triangles,
            w.welded_vertices,
            w.isolated_vertices
        ),
        (0, 0, 0, 0),
        "{w:?}"
    );
    assert_eq!((w.boundary_edges, w.non_manifold_edges), (0, 0), "{w:?}");
    // Every undirected edge in exactly two triangles, and once in each direction: closed,
    // manifold and consistently oriented.
    let directed = skin_edges(&skin.triangles);
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "edge {a}->{b} used {n} times in one direction");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}-{b} has no twin: the skin has a hole"
        );
    }
    assert_eq!(directed.len(), 3 * skin.triangles.len());
    // Closed and one piece: Euler characteristic V - E + F = 2 (a sphere).
    assert_eq!(components(skin.vertex_count(), &skin.triangles), 1);
    let euler =
        skin.vertex_count() as i64 - (directed.len() / 2) as i64 + skin.triangles.len() as i64;
    assert_eq!(euler, 2, "genus 0 expected");
    let volume = skin.volume(&skin.positions);
    assert!(
        volume > 0.0,
        "outward triangles enclose a positive volume, got {volume}"
    );
}

/// The mesh's enclosed volume against the shape's own volume, counted on a fine grid: the
/// polygonizer's chords cut a little off convex parts, nothing more.
#[test]
fn skin_volume_matches_its_implicit_shape() {
    let c = small();
    let shape = sinew::creature::skin::SkinShape::new();
    let (lo, hi) = shape.bounds();
    let h = 0.005f32;
    let n = ((hi - lo) / h).ceil().as_uvec3();
    let mut inside = 0u64;
    for z in 0..n.z {
        for y in 0..n.y {
            for x in 0..n.x {
                let p = lo + (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * h;
                inside += (shape.value(p) < 0.0) as u64;
            }
        }
    }
    let grid_volume = inside as f64 * (h as f64).powi(3);
    let mesh_volume = c.skin.volume(&c.skin.positions);
    let rel = (mesh_volume - grid_volume) / grid_volume;
    println!(
        "volume: mesh {mesh_volume:.5}, grid {grid_volume:.5}, difference {:.2}%",
        100.0 * rel
    );
    assert!(
        rel.abs() < 0.02,
        "mesh volume {mesh_volume} vs shape volume {grid_volume}"
    );
}

#[test]
fn vertex_count_tracks_resolution() {
    for target in [5_000usize, 50_000] {
        let v = if target == 5_000 {
            small().skin.vertex_count()
        } else {
            Creature::new(target).skin.vertex_count()
        };
        let ratio = v as f64 / target as f64;
        println!("resolution {target}: {v} vertices ({ratio:.2}x)");
        assert!(
            (0.5..=2.0).contains(&ratio),
            "resolution {target} gave {v} vertices"
        );
    }
}

#[test]
fn anatomy_is_inside_the_skin_at_rest() {
    let c = small();
    let body = &c.body;
    // Bones first, then stuffing; a bone along every segment.
    assert!(body.rigids[..body.bone_count]
        .iter()
        .all(|r| r.kind == sinew::body::TissueKind::Bone));
    assert!(body.rigids[body.bone_count..]
        .iter()
        .all(|r| r.kind == sinew::body::TissueKind::Stuffing));
    for (i, s) in body.skeleton.segments.iter().enumerate() {
        assert!(
            body.bones().iter().any(|b| b.segment == i),
            "segment {} has no bone",
            s.name
        );
    }
    for name in [
        "belly",
        "chest_tissue",
        "neck_tissue",
        "haunch_l",
        "haunch_r",
    ] {
        assert!(
            body.rigids[body.bone_count..]
                .iter()
                .any(|r| r.name == name),
            "no stuffing {name}"
        );
    }
    let points = anatomy_points(body);
    assert!(points.len() > 1000);
    let outside: Vec<(String, f64)> = points
        .iter()
        .map(|(n, p)| {
            (
                n.clone(),
                winding_number(&c.skin.positions, &c.skin.triangles, *p),
            )
        })
        .filter(|(_, w)| *w < 0.5)
        .collect();
    assert!(
        outside.is_empty(),
        "{} of {} anatomy points outside the skin: {:?}",
        outside.len(),
        points.len(),
        &outside[..outside.len().min(10)]
    );
    // And the winding number is not trivially 1: below the belly, between the legs, is outside.
    for p in [
        Vec3::new(0.0, 0.3, 0.0),
        Vec3::new(0.0, 0.2, 0.35),
        Vec3::new(0.0, 1.5, 0.0),
    ] {
        assert!(
            winding_number(&c.skin.positions, &c.skin.triangles, p).abs() < 1e-6,
            "{p} should be outside"
        );
    }
}

#[test]
fn trot_stays_within_joint_limits() {
    let c = small();
    let a = &c.animation;
    assert!(a.looping);
    assert_eq!(a.interpolation, sinew::animation::Interpolation::Smooth);
    assert!((8..=13).contains(&a.keys.len()), "{} keys", a.keys.len());
    let duration = a.keys.last().unwrap().time;
    assert!((0.6..=1.0).contains(&duration), "stride of {duration} s");
    assert_eq!(
        a.keys.first().unwrap().angles,
        a.keys.last().unwrap().angles,
        "closing key repeats the first"
    );
    let n = c.body.skeleton.len();
    // Every frame, and ten samples between frames (the spline may overshoot between keys).
    for k in 0..a.frame_count() * 10 {
        let t = k as f32 / (10.0 * a.fps);
        let pose = a.sample(n, t);
        let (_, clamps) = c.body.skeleton.clamp_pose(&pose);
        assert!(
            clamps.is_empty(),
            "t = {t}: {:?}",
            clamps
                .iter()
                .map(|cl| (&c.body.skeleton.segments[cl.segment].name, cl))
                .collect::<Vec<_>>()
        );
    }
}

fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (
        a.iter().map(|&x| x as f64).sum::<f64>() / n,
        b.iter().map(|&x| x as f64).sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        let (dx, dy) = (x as f64 - ma, y as f64 - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

#[test]
fn trot_moves_diagonal_legs_together() {
    let c = small();
    let a = &c.animation;
    let sk = &c.body.skeleton;
    let n = sk.len();
    // One stride, frame by frame (the closing frame repeats frame 0, so leave it out).
    let poses: Vec<Pose> = (0..a.frame_count() - 1)
        .map(|k| a.sample_frame(n, k))
        .collect();
    let curve = |seg: &str, dof: usize| -> Vec<f32> {
        let i = sk
            .index_of(seg)
            .unwrap_or_else(|| panic!("no segment {seg}"));
        poses.iter().map(|p| p.angles[i][dof]).collect()
    };
    let range = |v: &[f32]| {
        v.iter().cloned().fold(f32::MIN, f32::max) - v.iter().cloned().fold(f32::MAX, f32::min)
    };
    let (lf, rf, lh, rh) = (
        curve("shoulder_l", 0),
        curve("shoulder_r", 0),
        curve("hip_l", 0),
        curve("hip_r", 0),
    );
    let pairs = [
        (&lf, &rh, 1.0),
        (&rf, &lh, 1.0),
        (&lf, &rf, -1.0),
        (&lh, &rh, -1.0),
        (&lf, &lh, -1.0),
    ];
    for (x, y, sign) in pairs {
        let r = correlation(x, y);
        assert!(r * sign > 0.9, "correlation {r}, expected sign {sign}");
    }
    // The legs fold at elbow, knee, stifle and hock, by tens of degrees.
    for seg in [
        "elbow_l",
        "knee_l",
        "stifle_r",
        "hock_r",
        "front_fetlock_l",
        "hind_fetlock_r",
    ] {
        let r = range(&curve(seg, 0)).to_degrees();
        assert!(r > 20.0, "{seg} moves only {r} degrees");
    }
    // Neck and tail sway a little; the root bobs a little.
    for (seg, dof) in [("neck_1", 1), ("neck_1", 0), ("tail_1", 1), ("tail_3", 1)] {
        let r = range(&curve(seg, dof)).to_degrees();
        assert!(r > 1.0 && r < 40.0, "{seg} dof {dof} moves {r} degrees");
    }
    let root = sk.index_of("pelvis").unwrap();
    let bob: Vec<f32> = poses.iter().map(|p| p.translations[root].y).collect();
    let r = range(&bob);
    assert!(r > 0.005 && r < 0.05, "root bob {r}");
}

#[test]
fn muscles_change_length_and_bulge_over_the_trot() {
    let c = small();
    let body = &c.body;
    let packed = PackedMuscles::new(body);
    let n = body.skeleton.len();
    assert!(body.muscles.len() >= 8);
    for leg in ["supraspinatus", "triceps", "gluteus", "quadriceps"] {
        for side in ["_l", "_r"] {
            assert!(
                body.muscles
                    .iter()
                    .any(|m| m.name == format!("{leg}{side}")),
                "no {leg}{side}"
            );
        }
    }
    let m_count = body.muscles.len();
    let (mut lo, mut hi, mut fattest) = (
        vec![f32::MAX; m_count],
        vec![f32::MIN; m_count],
        vec![0.0f32; m_count],
    );
    for k in 0..c.animation.frame_count() {
        let frames = slice_frames(body, &packed, &c.animation.sample_frame(n, k));
        for mi in 0..m_count {
            let f = packed.frames_of(mi, &frames);
            let length = f[0].y_axis[3];
            lo[mi] = lo[mi].min(length);
            hi[mi] = hi[mi].max(length);
            // Mid-belly radius against its rest value.
            let mid = f.len() / 2;
            fattest[mi] = fattest[mi].max(f[mid].center[3] / packed.rest[mi].a0[mid]);
        }
    }
    for (mi, m) in body.muscles.iter().enumerate() {
        let rest = packed.rest[mi].rest_length;
        let change = (hi[mi] - lo[mi]) / rest;
        assert!(
            change >= 0.05,
            "{}: length {}..{} of rest {rest} changes only {:.1}%",
            m.name,
            lo[mi],
            hi[mi],
            100.0 * change
        );
        // Volume preservation: the shortest frame's belly is (L0 / L)^(1/2) fatter.
        let expected = (rest / lo[mi]).sqrt();
        assert!(
            (fattest[mi] - expected).abs() < 1e-4 * expected,
            "{}: {} vs {expected}",
            m.name,
            fattest[mi]
        );
    }
    // Most muscles shorten enough somewhere in the stride to swell visibly (4% or more).
    let bulging = fattest.iter().filter(|&&f| f >= 1.04).count();
    assert!(
        bulging * 3 >= m_count * 2,
        "only {bulging} of {m_count} muscles swell by 4%: {fattest:?}"
    );
}

#[test]
fn anchoring_the_creature_is_clean() {
    let c = Creature::new(20_000);
    let extent = c.skin.extent();
    let (model, report) =
        sinew::anchor::build_model(c.body, c.skin, c.params, Default::default()).unwrap();
    assert_eq!(report.vertices, model.vertex_count());
    assert!(
        report.failures.is_empty(),
        "{} Newton failures: {:?}",
        report.failures.len(),
        &report.failures[..report.failures.len().min(5)]
    );
    let worst = report
        .components
        .iter()
        .map(|r| r.max_distance)
        .fold(0.0f32, f32::max);
    println!("largest anchor distance {worst:.4} of extent {extent:.3}");
    assert!(
        worst < 0.15 * extent,
        "anchor distance {worst} vs extent {extent}"
    );
    // The creature blends its anchors across seams: the report counts the vertices that do,
    // and they are the model's vertices with a blend weight.
    let blended = model.blend_weights.iter().filter(|&&w| w > 0.0).count();
    println!("{blended} vertices blend across seams");
    assert_eq!(report.blended, blended);
    assert!(blended > 0);
    assert!(model
        .blend_weights
        .iter()
        .all(|&w| (0.0..=0.5).contains(&w)));
    // Every kind of component holds some skin.
    for kind in [
        sinew::body::ComponentKind::Bone,
        sinew::body::ComponentKind::Stuffing,
        sinew::body::ComponentKind::Muscle,
    ] {
        assert!(
            report
                .components
                .iter()
                .any(|r| r.kind == kind && r.vertices > 0),
            "no vertex on any {kind:?}"
        );
    }
    // Muscle anchors are well conditioned. In a straight section a point at distance d from
    // the muscle has |s| <= 1 + d / a and |t| <= 1 + d / b; fusiform sections bend that a
    // little, hence the factor 2. Extrapolating a section that narrows to zero width gives
    // s, t in the hundreds.
    let packed = &model.packed;
    let thinnest = packed
        .rest
        .iter()
        .flat_map(|r| r.a0.iter().chain(&r.b0))
        .fold(f32::MAX, |m, &x| m.min(x));
    let bound = 2.0 * (1.0 + worst / thinnest);
    let largest = model
        .anchors
        .iter()
        .filter(|a| a.is_muscle())
        .map(|a| a.q[0].abs().max(a.q[1].abs()))
        .fold(0.0f32, f32::max);
    println!("largest muscle |s|, |t| {largest:.2} (bound {bound:.1})");
    assert!(
        largest <= bound,
        "a muscle anchor at |s| or |t| = {largest}, beyond {bound}"
    );
    // At the rest pose the forward map gives back the rest skin (the anchors are consistent).
    let out = sinew::cpu::frame(
        &model,
        &model.frame_input(&Pose::rest(model.body.skeleton.len())),
        Some(0),
    )
    .expect("CPU frame");
    let err = out
        .anchors
        .iter()
        .zip(&model.skin.positions)
        .map(|(a, p)| (Vec3::new(a[0], a[1], a[2]) - *p).length())
        .fold(0.0f32, f32::max);
    assert!(err < 1e-5 * extent, "rest forward map error {err}");
}

#[test]
fn generation_is_deterministic_and_fast() {
    let t = std::time::Instant::now();
    let big = Creature::new(20_000);
    let secs = t.elapsed().as_secs_f64();
    println!(
        "resolution 20000: {} vertices in {secs:.3} s (cell {})",
        big.skin.vertex_count(),
        big.cell
    );
    assert!(secs < 2.0, "creature at 20k took {secs} s");
    let again = Creature::new(5_000);
    assert_eq!(again.skin.positions, small().skin.positions);
    assert_eq!(again.skin.triangles, small().skin.triangles);
    assert_eq!(again.body, small().body);
    assert_eq!(again.animation, small().animation);
}

#[test]
fn resolution_out_of_range_is_an_error() {
    for r in [0usize, 10, sinew::creature::MAX_RESOLUTION + 1] {
        match Creature::try_new(r) {
            Err(sinew::Error::Input { location, .. }) => {
                assert!(location.contains("resolution"), "{location}");
            }
            other => panic!(
                "resolution {r}: expected an input error, got {:?}",
                other.map(|c| c.skin.vertex_count())
            ),
        }
    }
}

/// The skin function is 1-Lipschitz, which the polygonizer relies on to skip empty blocks.
#[test]
fn skin_function_is_one_lipschitz() {
    let shape = sinew::creature::skin::SkinShape::new();
    let (lo, hi) = shape.bounds();
    let mut rng = sinew::math::SplitMix64(7);
    let mut worst = 0.0f64;
    for _ in 0..200_000 {
        let p = Vec3::new(
            rng.range(lo.x, hi.x),
            rng.range(lo.y, hi.y),
            rng.range(lo.z, hi.z),
        );
        let q = p + rng.unit_vector() * rng.range(1e-3, 0.05);
        let slope = (shape.value(p) as f64 - shape.value(q) as f64).abs() / (p - q).length() as f64;
        worst = worst.max(slope);
    }
    println!("largest slope {worst:.5}");
    assert!(worst <= 1.0 + 1e-3, "slope {worst}");
}

/// Over the whole trot the deformed skin keeps its volume and stays near its anchors: no
/// vertex's virtual anchor jumps away from its neighbours (which a badly conditioned muscle
/// anchor would do, far past a tapered muscle's end). At 20k vertices, where such vertices
/// were first seen.
#[test]
fn trot_keeps_the_skin_near_its_anchors_and_volume() {
    let c = Creature::new(20_000);
    let extent = c.skin.extent();
    let animation = c.animation.clone();
    let (model, _) =
        sinew::anchor::build_model(c.body, c.skin, c.params, Default::default()).unwrap();
    let n = model.body.skeleton.len();
    let rest_volume = model.skin.volume(&model.skin.positions);
    let (mut worst_anchor, mut worst_volume) = (0.0f64, 0.0f64);
    for k in 0..animation.frame_count() {
        let out = sinew::cpu::frame(
            &model,
            &model.frame_input(&animation.sample_frame(n, k)),
            None,
        )
        .expect("CPU frame");
        let stats = sinew::stats::frame_stats(&model, rest_volume, &out.positions, &out.anchors);
        worst_anchor = worst_anchor.max(stats.max_anchor_distance);
        worst_volume = worst_volume.max(stats.volume_change.abs());
    }
    println!("over the trot: largest |x - A| {worst_anchor:.4} (extent {extent:.3}), largest volume change {:.2}%", 100.0 * worst_volume);
    assert!(
        worst_anchor < 0.05 * extent as f64,
        "a vertex sits {worst_anchor} from its anchor"
    );
    assert!(worst_volume < 0.02, "volume changes by {worst_volume}");
}
