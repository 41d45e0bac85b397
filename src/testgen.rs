//! Seeded random bodies with skins, for tests and benchmarks.
//!
//! A body is a random tree of segments: a root ("torso") with limb-like chains off its sides
//! and, now and then, off the end of another limb. Each segment's frame has its origin at its
//! joint and its bone along local +Y, from the joint toward where its children hang. Every
//! segment gets an ellipsoid bone along that axis; some get stuffing; muscles cross the joints
//! from the parent's bone to the child's.
//!
//! The skin is *not* built from those primitives. It stands for a skin modelled elsewhere around
//! the anatomy: the implicit surface of a smooth union of tapered capsules along the segment
//! axes, with radii drawn independently of the bones (1.5 to 2 times the bone's radius, each
//! end on its own), polygonized by `skin::implicit` at a cell chosen for the requested vertex
//! count. A coarse skin is a fat one: no capsule is thinner than the cell, so no limb falls
//! between grid points and every bone stays inside at any count. Below 100 vertices the skin is
//! a low-resolution closed polyhedron around the body.
//!
//! Everything follows from the seed (`math::SplitMix64`), with one random stream per part
//! (skeleton, skin, stuffing, muscles), so that turning muscles or stuffing off leaves the
//! skeleton and the skin as they were.

use std::f32::consts::PI;

use glam::{Quat, Vec3};

use crate::body::{
    Body, Ellipsoid, Muscle, Pose, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use crate::math::SplitMix64;
use crate::skin::implicit::{self, PolygonizeOptions};
use crate::skin::Skin;

/// What `random_body` makes.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomBodyOptions {
    /// Seeds every random stream (skeleton, skin, stuffing, muscles): same seed, same body.
    pub seed: u64,
    /// Number of segments (at least 1: the root).
    pub segments: usize,
    /// About how many skin vertices (within a factor 2 from 1k up).
    pub target_vertices: usize,
    /// Muscles across the joints.
    pub muscles: bool,
    /// Stuffing ellipsoids.
    pub stuffing: bool,
}

impl Default for RandomBodyOptions {
    fn default() -> Self {
        RandomBodyOptions {
            seed: 1,
            segments: 10,
            target_vertices: 5000,
            muscles: true,
            stuffing: true,
        }
    }
}

/// A random body and a skin around it, both determined by `opts`.
pub fn random_body(opts: &RandomBodyOptions) -> (Body, Skin) {
    let skeleton_rng = SplitMix64(opts.seed ^ 0x5EED_0000_0000_0001);
    let mut skin_rng = SplitMix64(opts.seed ^ 0x5EED_0000_0000_0002);
    let mut stuffing_rng = SplitMix64(opts.seed ^ 0x5EED_0000_0000_0003);
    let mut muscle_rng = SplitMix64(opts.seed ^ 0x5EED_0000_0000_0004);

    let plan = plan_skeleton(skeleton_rng, opts.segments.max(1));
    let mut body = Body {
        skeleton: Skeleton {
            segments: plan.iter().map(|p| p.segment.clone()).collect(),
        },
        rigids: plan
            .iter()
            .enumerate()
            .map(|(i, p)| Rigid {
                name: format!("bone_{i}"),
                kind: TissueKind::Bone,
                segment: i,
                shape: RigidShape::Ellipsoid(p.bone.clone()),
            })
            .collect(),
        bone_count: plan.len(),
        muscles: Vec::new(),
    };
    if opts.stuffing {
        add_stuffing(&mut body, &plan, &mut stuffing_rng);
    }
    if opts.muscles {
        add_muscles(&mut body, &plan, &mut muscle_rng);
    }

    let skin = make_skin(&body, &plan, &mut skin_rng, opts.target_vertices.max(1));
    (body, skin)
}

/// A random pose: every joint angle uniform in `fraction` times its limits (a `fraction` above
/// 1 asks for angles past the limits, which forward kinematics clamps and reports). No
/// translation offsets.
pub fn random_pose(body: &Body, seed: u64, fraction: f32) -> Pose {
    let mut rng = SplitMix64(seed ^ 0x9053_0000_0000_0005);
    let mut pose = Pose::rest(body.skeleton.len());
    for (angles, seg) in pose.angles.iter_mut().zip(&body.skeleton.segments) {
        for dof in 0..3 {
            angles[dof] = fraction * rng.range(seg.limits_min[dof], seg.limits_max[dof]);
        }
    }
    pose
}

/// One segment as planned: its description, its bone, and the numbers the skin is sized from.
struct Planned {
    segment: Segment,
    /// Bone length along local +Y.
    length: f32,
    bone: Ellipsoid,
}

impl Planned {
    /// The bone's larger cross-section radius.
    fn radius(&self) -> f32 {
        self.bone.radii.x.max(self.bone.radii.z)
    }
}

/// The random tree: a root, then chains of 1 to 4 segments off the root's sides (70%) or off
/// the end of a segment already made (30%), until `n` segments exist.
fn plan_skeleton(mut rng: SplitMix64, n: usize) -> Vec<Planned> {
    let mut plan: Vec<Planned> = Vec::with_capacity(n);
    let root_length = rng.range(0.8, 1.2);
    let root_radius = root_length * rng.range(0.10, 0.16);
    let root_translation = Vec3::new(0.0, rng.range(0.5, 1.5), 0.0);
    let root_rotation = random_rotation(&mut rng);
    plan.push(planned(
        &mut rng,
        "root".into(),
        None,
        root_translation,
        root_rotation,
        root_length,
        root_radius,
    ));
    let mut chain_index = 0;
    while plan.len() < n {
        let chain = (1 + rng.below(4)).min(n - plan.len());
        let (mut parent, mut translation, mut rotation, mut length, mut radius);
        if plan.len() == 1 || rng.next_f32() < 0.7 {
            // Off the root's side: the joint sits on the root bone's surface, the limb points away.
            let root = &plan[0];
            let dir = loop {
                let d = rng.unit_vector();
                if d.y.abs() < 0.7 {
                    break d;
                }
            };
            let side = Vec3::new(dir.x, 0.0, dir.z).normalize_or(Vec3::X);
            parent = 0;
            translation =
                Vec3::new(0.0, root.length * rng.range(0.15, 0.85), 0.0) + side * root.radius();
            rotation =
                Quat::from_rotation_arc(Vec3::Y, dir) * Quat::from_rotation_y(rng.range(-PI, PI));
            length = root.length * rng.range(0.35, 0.6);
            radius = (length * rng.range(0.08, 0.13)).min(0.8 * root.radius());
            (length, radius) = floors(length, radius, root);
        } else {
            // Off the end of another limb, like a digit off a hand.
            parent = 1 + rng.below(plan.len() - 1);
            let p = &plan[parent];
            translation = Vec3::new(0.0, p.length, 0.0);
            rotation = bend(&mut rng, 20.0, 70.0);
            length = p.length * rng.range(0.5, 0.9);
            radius = (length * rng.range(0.08, 0.13)).min(0.9 * p.radius());
            (length, radius) = floors(length, radius, &plan[0]);
        }
        for j in 0..chain {
            let name = format!("limb{chain_index}_{j}");
            let made = planned(
                &mut rng,
                name,
                Some(parent),
                translation,
                rotation,
                length,
                radius,
            );
            parent = plan.len();
            translation = Vec3::new(0.0, made.length, 0.0);
            rotation = bend(&mut rng, 10.0, 50.0);
            length = made.length * rng.range(0.7, 1.0);
            radius = (length * rng.range(0.08, 0.13)).min(0.95 * made.radius());
            (length, radius) = floors(length, radius, &plan[0]);
            plan.push(made);
        }
        chain_index += 1;
    }
    plan
}

/// Chains of chains shrink geometrically; no limb gets shorter than 15% of the root's length or
/// thinner than 20% of its radius.
fn floors(length: f32, radius: f32, root: &Planned) -> (f32, f32) {
    (
        length.max(0.15 * root.length),
        radius.max(0.2 * root.radius()),
    )
}

/// A segment with random joint limits of ±(30..90)° per degree of freedom, and its bone: an
/// ellipsoid from 5% to 95% of the segment's length, a little out of round, turned about its axis.
fn planned(
    rng: &mut SplitMix64,
    name: String,
    parent: Option<usize>,
    rest_translation: Vec3,
    rest_rotation: Quat,
    length: f32,
    radius: f32,
) -> Planned {
    let limit = |rng: &mut SplitMix64| rng.range(30.0, 90.0).to_radians();
    let limits_min = Vec3::new(-limit(rng), -limit(rng), -limit(rng));
    let limits_max = Vec3::new(limit(rng), limit(rng), limit(rng));
    let bone = Ellipsoid {
        center: Vec3::new(0.0, 0.5 * length, 0.0),
        rotation: Quat::from_rotation_y(rng.range(0.0, PI)),
        radii: Vec3::new(
            radius * rng.range(0.85, 1.15),
            0.45 * length,
            radius * rng.range(0.85, 1.15),
        ),
    };
    Planned {
        segment: Segment {
            name,
            parent,
            rest_translation,
            rest_rotation,
            limits_min,
            limits_max,
        },
        length,
        bone,
    }
}

/// A rest rotation that bends +Y by `lo..hi` degrees about a random perpendicular axis, with a
/// random twist about the segment's own axis.
fn bend(rng: &mut SplitMix64, lo: f32, hi: f32) -> Quat {
    let phi = rng.range(-PI, PI);
    let axis = Vec3::new(phi.cos(), 0.0, phi.sin());
    Quat::from_axis_angle(axis, rng.range(lo, hi).to_radians())
        * Quat::from_rotation_y(rng.range(-PI, PI))
}

fn random_rotation(rng: &mut SplitMix64) -> Quat {
    let axis = rng.unit_vector();
    Quat::from_axis_angle(axis, rng.range(-PI, PI))
}

/// One or two ellipsoids of tissue around the root's bone (a belly), and one around a limb's
/// bone now and then (a calf), each a little thicker than the bone and shorter.
fn add_stuffing(body: &mut Body, plan: &[Planned], rng: &mut SplitMix64) {
    for (s, p) in plan.iter().enumerate() {
        let count = if s == 0 {
            1 + rng.below(2)
        } else {
            (rng.next_f32() < 0.3) as usize
        };
        for _ in 0..count {
            let r = p.radius();
            let phi = rng.range(-PI, PI);
            let shift = Vec3::new(phi.cos(), 0.0, phi.sin()) * (0.1 * r * rng.next_f32());
            let e = Ellipsoid {
                center: Vec3::new(0.0, p.length * rng.range(0.3, 0.7), 0.0) + shift,
                rotation: Quat::from_rotation_y(rng.range(0.0, PI)),
                radii: Vec3::new(
                    r * rng.range(1.05, 1.25),
                    p.length * rng.range(0.2, 0.35),
                    r * rng.range(1.05, 1.25),
                ),
            };
            let name = format!("stuffing_{}", body.rigids.len() - body.bone_count);
            body.rigids.push(Rigid {
                name,
                kind: TissueKind::Stuffing,
                segment: s,
                shape: RigidShape::Ellipsoid(e),
            });
        }
    }
}

/// One muscle per joint, and a second on the other side half of the time. A muscle runs along
/// one side of the joint: its origins on the parent's bone, leaning toward the joint, its
/// insertions on the child's bone near its start, both pairs spread across the muscle.
fn add_muscles(body: &mut Body, plan: &[Planned], rng: &mut SplitMix64) {
    for (c, child) in plan.iter().enumerate() {
        let Some(p) = child.segment.parent else {
            continue;
        };
        let parent = &plan[p];
        let joint_in_parent = child.segment.rest_translation;
        let to_parent = child.segment.rest_rotation; // child frame -> parent frame, at rest
        let child_axis = to_parent * Vec3::Y;
        let count = 1 + (rng.next_f32() < 0.5) as usize;
        let first_side = perpendicular(rng.unit_vector(), child_axis);
        for m in 0..count {
            let side = if m == 0 { first_side } else { -first_side };
            let across = child_axis.cross(side);
            let spread = rng.range(10.0, 25.0).to_radians();
            let origins = surface_pair(&parent.bone, joint_in_parent, side, across, spread);
            let insertions = surface_pair(
                &child.bone,
                Vec3::ZERO,
                to_parent.inverse() * side,
                to_parent.inverse() * across,
                spread,
            );
            let (o, i) = (
                origins.map(|at| body.attachment(p, at)),
                insertions.map(|at| body.attachment(c, at)),
            );
            let belly_width = (parent.radius() + child.radius()) * rng.range(0.6, 1.0);
            let mut muscle =
                Muscle::new(&format!("muscle_{}", body.muscles.len()), o, i, belly_width);
            muscle.slices = 3 + rng.below(8);
            muscle.ring = 6 + rng.below(11);
            muscle.thickness_ratio = rng.range(0.5, 1.0);
            muscle.volume_exponent = [1.0, 1.0, 0.5, 0.0][rng.below(4)];
            let n = muscle.slices;
            if rng.next_f32() < 0.3 {
                muscle.scale = (0..n)
                    .map(|_| [rng.range(0.8, 1.25), rng.range(0.8, 1.25)])
                    .collect();
            }
            if rng.next_f32() < 0.3 {
                let w = 0.5 * belly_width;
                muscle.offset = (0..n)
                    .map(|_| Vec3::new(rng.range(-0.1, 0.1) * w, rng.range(-0.1, 0.1) * w, 0.0))
                    .collect();
            }
            if rng.next_f32() < 0.3 {
                muscle.twist = (0..n)
                    .map(|_| rng.range(-20.0, 20.0).to_radians())
                    .collect();
            }
            body.muscles.push(muscle);
        }
    }
}

/// `v` made perpendicular to the unit vector `axis` and unit (any perpendicular if parallel).
fn perpendicular(v: Vec3, axis: Vec3) -> Vec3 {
    (v - axis * v.dot(axis))
        .try_normalize()
        .unwrap_or_else(|| axis.any_orthonormal_vector())
}

/// Two points on an ellipsoid bone's surface, as unit-sphere parameters: toward `side` and
/// leaning toward `joint` (points in the bone's segment frame), spread by `±spread` along
/// `across`. Directions map into parameters by `radii⁻¹ ⊙ rotation⁻¹`.
fn surface_pair(bone: &Ellipsoid, joint: Vec3, side: Vec3, across: Vec3, spread: f32) -> [Vec3; 2] {
    let to_param = |v: Vec3| (bone.rotation.inverse() * v) / bone.radii;
    let toward_joint = to_param(joint - bone.center).normalize_or(Vec3::Y);
    let side = to_param(side).normalize_or(Vec3::X);
    let d = (toward_joint * 0.6 + side).normalize_or(side);
    let t = perpendicular(to_param(across).normalize_or(Vec3::Z), d);
    let (c, s) = (spread.cos(), spread.sin());
    [(d * c - t * s).normalize(), (d * c + t * s).normalize()]
}

/// A tapered capsule of the skin, in world space at rest.
struct SkinCapsule {
    a: Vec3,
    b: Vec3,
    ra: f32,
    rb: f32,
}

impl SkinCapsule {
    fn distance(&self, p: Vec3) -> f32 {
        implicit::round_cone(p, self.a, self.b, self.ra, self.rb)
    }

    /// About the area of the capsule with both radii at least `min_radius`: the cone's side and
    /// two hemispheres (overlaps with neighbours are counted twice).
    fn area(&self, min_radius: f32) -> f32 {
        let (ra, rb) = (self.ra.max(min_radius), self.rb.max(min_radius));
        let slant = ((self.b - self.a).length_squared() + (ra - rb).powi(2)).sqrt();
        PI * (ra + rb) * slant + 2.0 * PI * (ra * ra + rb * rb)
    }
}

/// The skin's signed distance: the smooth union of the two nearest capsules.
///
/// Blending only the two nearest (not folding the blend over all capsules, whose swellings add
/// up where many meet) keeps the surface within blend/4 of the capsules. Both nearest are order
/// statistics of 1-Lipschitz distances and the blend's weights sum to one, so the result is
/// 1-Lipschitz, as the polygonizer's block skipping needs.
///
/// A coarse grid over the box lists, per grid cell, the only capsules that can be among the two
/// nearest anywhere in it: over a cell of half diagonal `ρ` around `c`, capsule `i` is between
/// `d_i(c) - ρ` and `d_i(c) + ρ`, and one whose lower bound exceeds the second smallest upper
/// bound is never among the two nearest. So the culled distance is exact.
struct SkinShape {
    capsules: Vec<SkinCapsule>,
    blend: f32,
    lo: Vec3,
    hi: Vec3,
    step: f32,
    dims: [usize; 3],
    /// CSR: the candidates of grid cell `k` are `lists[offsets[k]..offsets[k + 1]]`.
    offsets: Vec<u32>,
    lists: Vec<u32>,
}

impl SkinShape {
    fn new(capsules: Vec<SkinCapsule>, blend: f32, lo: Vec3, hi: Vec3) -> SkinShape {
        let e = hi - lo;
        // About 4096 grid cells: cheap to build for any count of capsules, and fine enough that
        // a cell holds a few of them.
        let step = ((e.x * e.y * e.z) / 4096.0)
            .cbrt()
            .max(e.max_element() / 64.0);
        let dims = [0, 1, 2].map(|a| ((e[a] / step).ceil() as usize).max(1));
        let rho = 0.5 * step * 3f32.sqrt() * 1.01;
        let mut offsets = vec![0u32];
        let mut lists = Vec::new();
        let mut d = vec![0.0f32; capsules.len()];
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let c = lo + (Vec3::new(x as f32, y as f32, z as f32) + 0.5) * step;
                    for (di, cap) in d.iter_mut().zip(&capsules) {
                        *di = cap.distance(c);
                    }
                    // The second smallest upper bound (the smallest when there is one capsule).
                    let (mut u1, mut u2) = (f32::MAX, f32::MAX);
                    for &di in &d {
                        let u = di + rho;
                        if u < u1 {
                            u2 = u1;
                            u1 = u;
                        } else if u < u2 {
                            u2 = u;
                        }
                    }
                    let bound = if u2 == f32::MAX { u1 } else { u2 };
                    lists.extend(
                        (0..capsules.len() as u32).filter(|&i| d[i as usize] - rho <= bound),
                    );
                    offsets.push(lists.len() as u32);
                }
            }
        }
        SkinShape {
            capsules,
            blend,
            lo,
            hi,
            step,
            dims,
            offsets,
            lists,
        }
    }

    fn distance(&self, p: Vec3) -> f32 {
        let (mut d1, mut d2) = (f32::MAX, f32::MAX);
        let mut take = |d: f32| {
            if d < d1 {
                d2 = d1;
                d1 = d;
            } else if d < d2 {
                d2 = d;
            }
        };
        if p.cmpge(self.lo).all() && p.cmplt(self.hi).all() {
            let g = ((p - self.lo) / self.step).as_uvec3();
            let [x, y, z] = [0, 1, 2].map(|a| (g[a] as usize).min(self.dims[a] - 1));
            let k = (z * self.dims[1] + y) * self.dims[0] + x;
            for &i in &self.lists[self.offsets[k] as usize..self.offsets[k + 1] as usize] {
                take(self.capsules[i as usize].distance(p));
            }
        } else {
            // Outside the culling grid (the polygonizer's last cubes may overhang the box).
            for c in &self.capsules {
                take(c.distance(p));
            }
        }
        if d2 == f32::MAX {
            d1
        } else {
            implicit::smooth_min(d1, d2, self.blend)
        }
    }
}

/// The box around all capsules, grown by `grow` and 2% of its diagonal.
fn capsule_bounds(capsules: &[SkinCapsule], grow: f32) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for c in capsules {
        let r = Vec3::splat(c.ra.max(c.rb));
        lo = lo.min(c.a.min(c.b) - r);
        hi = hi.max(c.a.max(c.b) + r);
    }
    let margin = Vec3::splat(grow + 0.02 * (hi - lo).length());
    (lo - margin, hi + margin)
}

/// The skin: per segment a tapered capsule along its axis, radii 1.5–2 times the bone's
/// radius, drawn per end, and no thinner than the cell; smooth union with a blend of 0.6
/// times the thinnest radius.
fn make_skin(body: &Body, plan: &[Planned], rng: &mut SplitMix64, target_vertices: usize) -> Skin {
    let world = body.skeleton.rest_world();
    let mut capsules: Vec<SkinCapsule> = plan
        .iter()
        .enumerate()
        .map(|(s, p)| SkinCapsule {
            a: world[s].transform_point3(Vec3::ZERO),
            b: world[s].transform_point3(Vec3::new(0.0, p.length, 0.0)),
            ra: p.radius() * rng.range(1.5, 2.0),
            rb: p.radius() * rng.range(1.5, 2.0),
        })
        .collect();
    if target_vertices < 100 {
        let (lo, hi) = capsule_bounds(&capsules, 0.0);
        let (v, t) = tiny_hull(lo, hi, target_vertices);
        return Skin::new(&v, &t);
    }
    // A skin too coarse for a thin limb would lose it; a coarse skin is a fat one instead. The
    // cell for the target follows from the area (which fattening grows), so settle both.
    let mut cell = 0.0;
    for _ in 0..4 {
        let area: f32 = capsules.iter().map(|c| c.area(cell)).sum();
        cell = (implicit::VERTICES_PER_AREA_CELL2 * area / target_vertices as f32).sqrt();
    }
    for c in &mut capsules {
        c.ra = c.ra.max(cell);
        c.rb = c.rb.max(cell);
    }
    let blend = 0.6
        * capsules
            .iter()
            .map(|c| c.ra.min(c.rb))
            .fold(f32::MAX, f32::min);
    // The blend swells the union by at most blend/4; leave room past that.
    let (lo, hi) = capsule_bounds(&capsules, 0.25 * blend);
    let shape = SkinShape::new(capsules, blend, lo, hi);
    let distance = |p: Vec3| shape.distance(p);
    // Round cones are exact distances and the blend of the two nearest keeps that: Lipschitz 1.
    let opts = PolygonizeOptions {
        lipschitz: Some(1.0),
        ..PolygonizeOptions::default()
    };
    match implicit::polygonize_to_count(distance, lo, hi, target_vertices, Some(cell), &opts) {
        Ok((v, t, cell)) if !t.is_empty() => {
            let (mut v, t) = implicit::largest_component(&v, &t);
            // Even out the polygonizer's clusters of tiny triangles (see `smooth_onto_surface`).
            implicit::smooth_onto_surface(&distance, cell, 4, &mut v, &t);
            Skin::new(&v, &t)
        }
        // The box is built above from finite shapes, so this is not expected; a closed hull
        // around the body still gives a usable skin.
        _ => {
            let (v, t) = tiny_hull(lo, hi, target_vertices);
            Skin::new(&v, &t)
        }
    }
}

/// A closed polyhedron around the box `[lo, hi]`: an octahedron (6 vertices), an icosahedron
/// (12) or an icosahedron subdivided once (42), whichever is nearest the target, stretched to
/// three times the box's half extent so the whole box is inside.
fn tiny_hull(lo: Vec3, hi: Vec3, target_vertices: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (mut v, mut t) = if target_vertices < 9 {
        octahedron()
    } else {
        icosahedron()
    };
    if target_vertices >= 27 {
        (v, t) = subdivide(&v, &t);
    }
    let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    (v.iter().map(|p| c + *p * h * 3.0).collect(), t)
}

/// The regular octahedron on the unit sphere (vertices ±X, ±Y, ±Z), counter-clockwise from
/// outside.
pub fn octahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let v = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let t = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (v, t)
}

/// The regular icosahedron on the unit sphere, counter-clockwise from outside (12 vertices,
/// 20 triangles): the seed of icospheres in tests.
pub fn icosahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let g = (1.0 + 5f32.sqrt()) * 0.5;
    let v: Vec<Vec3> = [
        [-1.0, g, 0.0],
        [1.0, g, 0.0],
        [-1.0, -g, 0.0],
        [1.0, -g, 0.0],
        [0.0, -1.0, g],
        [0.0, 1.0, g],
        [0.0, -1.0, -g],
        [0.0, 1.0, -g],
        [g, 0.0, -1.0],
        [g, 0.0, 1.0],
        [-g, 0.0, -1.0],
        [-g, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::from(*p).normalize())
    .collect();
    let t = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (v, t)
}

/// Splits every triangle into four at its edge midpoints (pushed onto the unit sphere).
fn subdivide(v: &[Vec3], t: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut vertices = v.to_vec();
    let mut mid = std::collections::HashMap::new();
    let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<Vec3>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            vertices.push(((vertices[a as usize] + vertices[b as usize]) * 0.5).normalize());
            (vertices.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(t.len() * 4);
    for &[a, b, c] in t {
        let ab = midpoint(a, b, &mut vertices);
        let bc = midpoint(b, c, &mut vertices);
        let ca = midpoint(c, a, &mut vertices);
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    (vertices, out)
}
