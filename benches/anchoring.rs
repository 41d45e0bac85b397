//! B4 anchoring (SPEC §9): time to anchor 100k and 1M skin vertices to a body of 100
//! components (28 ellipsoid bones, 32 ellipsoid stuffing, 40 muscles) on a 28-segment tree.
//!
//! The body is a four-legged creature built here: a spine along +X with neck, head and tail,
//! three segments per leg. The "skin" is a cloud of points on shells around the bones (each
//! bone's ellipsoid inflated by a few centimetres, jittered), so that, as on a real skin, every
//! point lies near a few components and far from the rest.
//!
//! `cargo bench --bench anchoring`
#![expect(
    missing_docs,
    reason = "criterion_group! writes an undocumented `pub fn` per group"
)]

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Quat, Vec3};
use sinew::anchor::{anchor_skin, rest_slice_frames};
use sinew::body::{Body, Ellipsoid, Muscle, Rigid, RigidShape, Segment, Skeleton, TissueKind};
use sinew::math::SplitMix64;
use sinew::model::PackedMuscles;

fn segment(name: String, parent: Option<usize>, t: Vec3) -> Segment {
    Segment {
        name,
        parent,
        rest_translation: t,
        rest_rotation: Quat::IDENTITY,
        limits_min: Vec3::splat(-1.5),
        limits_max: Vec3::splat(1.5),
    }
}

/// The creature's segment tree, each segment with the direction and length of its bone.
struct Tree {
    segs: Vec<Segment>,
    bone_dirs: Vec<Vec3>,
}

impl Tree {
    /// The spine: 10 segments along +X, the first 1 m above the origin.
    fn spine() -> Tree {
        let mut tree = Tree {
            segs: Vec::new(),
            bone_dirs: Vec::new(),
        };
        for i in 0..10 {
            let t = if i == 0 {
                Vec3::new(0.0, 1.0, 0.0)
            } else {
                Vec3::new(0.3, 0.0, 0.0)
            };
            tree.segs.push(segment(
                format!("spine{i}"),
                if i == 0 { None } else { Some(i - 1) },
                t,
            ));
            tree.bone_dirs.push(Vec3::new(0.3, 0.0, 0.0));
        }
        tree
    }

    /// `n` segments in a row off `parent`, each `step` long (the first starts half a step out).
    fn chain(&mut self, name: &str, parent: usize, step: Vec3, n: usize) {
        let mut p = parent;
        for k in 0..n {
            self.segs.push(segment(
                format!("{name}{k}"),
                Some(p),
                if k == 0 { step * 0.5 } else { step },
            ));
            self.bone_dirs.push(step);
            p = self.segs.len() - 1;
        }
    }

    /// A three-segment leg off spine segment `spine`, on the `side` (±1) of Z.
    fn leg(&mut self, spine: usize, side: f32) {
        let first = self.segs.len();
        self.segs.push(segment(
            format!("leg{spine}_{side}_0"),
            Some(spine),
            Vec3::new(0.0, -0.1, 0.18 * side),
        ));
        self.bone_dirs.push(Vec3::new(0.0, -0.35, 0.0));
        self.segs.push(segment(
            format!("leg{spine}_{side}_1"),
            Some(first),
            Vec3::new(0.0, -0.35, 0.0),
        ));
        self.bone_dirs.push(Vec3::new(0.0, -0.35, 0.0));
        self.segs.push(segment(
            format!("leg{spine}_{side}_2"),
            Some(first + 1),
            Vec3::new(0.0, -0.35, 0.0),
        ));
        self.bone_dirs.push(Vec3::new(0.05, -0.3, 0.0));
    }
}

/// The 28 segments: the spine, neck and head off the front, tail off the back, four legs.
fn skeleton() -> Tree {
    let mut tree = Tree::spine();
    tree.chain("neck", 9, Vec3::new(0.2, 0.15, 0.0), 3);
    tree.chain("tail", 0, Vec3::new(-0.25, -0.05, 0.0), 3);
    for (spine, side) in [(2usize, 1.0f32), (2, -1.0), (8, 1.0), (8, -1.0)] {
        tree.leg(spine, side);
    }
    assert_eq!(tree.segs.len(), 28);
    tree
}

/// One bone per segment: an ellipsoid along the bone direction, from the segment origin.
fn bones(bone_dirs: &[Vec3]) -> Vec<Rigid> {
    bone_dirs
        .iter()
        .enumerate()
        .map(|(s, d)| {
            let len = d.length();
            Rigid {
                name: format!("bone{s}"),
                kind: TissueKind::Bone,
                segment: s,
                shape: RigidShape::Ellipsoid(Ellipsoid {
                    center: *d * 0.5,
                    rotation: Quat::from_rotation_arc(Vec3::X, *d / len),
                    radii: Vec3::new(0.5 * len, 0.035, 0.035),
                }),
            }
        })
        .collect()
}

/// Adds the stuffing after the `bone_count` bones: two per spine segment (belly and back),
/// one per upper leg segment, and the rest on the neck and head.
fn add_stuffing(rigids: &mut Vec<Rigid>, bone_count: usize) {
    let mut rng = SplitMix64(99);
    let mut stuff = |segment: usize, center: Vec3, radii: Vec3| {
        rigids.push(Rigid {
            name: format!("stuffing{}", rigids.len() - bone_count),
            kind: TissueKind::Stuffing,
            segment,
            shape: RigidShape::Ellipsoid(Ellipsoid {
                center,
                rotation: Quat::from_rotation_z(rng.range(-0.2, 0.2)),
                radii,
            }),
        });
    };
    for s in 0..10 {
        stuff(s, Vec3::new(0.15, -0.12, 0.0), Vec3::new(0.2, 0.14, 0.18));
        stuff(s, Vec3::new(0.15, 0.06, 0.0), Vec3::new(0.18, 0.08, 0.13));
    }
    for leg in 0..4 {
        let base = 16 + leg * 3;
        stuff(base, Vec3::new(0.0, -0.15, 0.0), Vec3::new(0.09, 0.2, 0.08));
        stuff(
            base + 1,
            Vec3::new(0.0, -0.12, 0.0),
            Vec3::new(0.06, 0.16, 0.05),
        );
    }
    for s in [10, 11, 12, 12] {
        stuff(s, Vec3::new(0.1, 0.05, 0.0), Vec3::new(0.13, 0.08, 0.08));
    }
}

/// Adds muscles across joints: every child bone to its parent's bone, two for the first 12
/// joints.
fn add_muscles(body: &mut Body) {
    let joints: Vec<(usize, usize)> = (1..28)
        .map(|s| (body.skeleton.segments[s].parent.unwrap(), s))
        .collect();
    for (j, &(p, c)) in joints.iter().chain(joints.iter().take(13)).enumerate() {
        let side = if j < joints.len() { 1.0 } else { -1.0 };
        let o = [
            body.attachment(p, Vec3::new(0.2, 0.8 * side, 0.4)),
            body.attachment(p, Vec3::new(0.2, 0.8 * side, -0.4)),
        ];
        let i = [
            body.attachment(c, Vec3::new(-0.5, 0.8 * side, 0.4)),
            body.attachment(c, Vec3::new(-0.5, 0.8 * side, -0.4)),
        ];
        body.muscles
            .push(Muscle::new(&format!("muscle{j}"), o, i, 0.14));
    }
}

/// The creature: segments, one bone per segment along the segment's offset to its child,
/// stuffing around the trunk and upper legs, muscles across joints.
fn creature() -> Body {
    let Tree { segs, bone_dirs } = skeleton();
    let mut rigids = bones(&bone_dirs);
    let bone_count = rigids.len();
    add_stuffing(&mut rigids, bone_count);
    assert_eq!(rigids.len(), 60);
    let mut body = Body {
        skeleton: Skeleton { segments: segs },
        rigids,
        bone_count,
        muscles: Vec::new(),
    };
    add_muscles(&mut body);
    assert_eq!(body.component_count(), 100);
    body
}

/// `n` points on jittered shells around the bones, in world space at rest.
fn skin(body: &Body, n: usize) -> Vec<Vec3> {
    let world = body.skeleton.rest_world();
    let mut rng = SplitMix64(5);
    let bones = body.bones();
    (0..n)
        .map(|i| {
            let b = &bones[i % bones.len()];
            let RigidShape::Ellipsoid(e) = &b.shape else {
                unreachable!()
            };
            let dir = rng.unit_vector();
            let local = e.center
                + e.rotation * (dir * (e.radii + Vec3::splat(0.08 + 0.04 * rng.next_f32())));
            world[b.segment].transform_point3(local)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let body = creature();
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let mut group = c.benchmark_group("anchoring");
    group.sample_size(10);
    for n in [100_000usize, 1_000_000] {
        let points = skin(&body, n);
        let a = anchor_skin(&body, &packed, &frames, &points).expect("anchoring");
        let muscle = a.anchors.iter().filter(|x| x.is_muscle()).count();
        eprintln!(
            "{n} vertices, {} components: {muscle} on muscles, {} reanchored, {} failures, {} far (worst {:.3})",
            body.component_count(),
            a.report.reanchored.len(),
            a.report.failures.len(),
            a.report.far.count,
            a.report.far.worst_distance
        );
        group.bench_function(format!("{n}_vertices_100_components"), |b| {
            b.iter(|| anchor_skin(&body, &packed, &frames, &points).expect("anchoring"));
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
