//! The two baselines, linear blend skinning (`import::lbs`) and dual-quaternion skinning
//! (`import::dqs`), on plain inputs with known answers: a rigid motion shared by every joint,
//! a closed two-bone cylinder twisted and bent at its middle (LBS's candy wrapper and collapsed
//! elbow against DQS), and antipodal quaternions.

use glam::{DAffine3, DQuat, DVec3, Vec3};
use sinew::import::dqs::{self, DualQuat};
use sinew::import::{lbs, Influences};

/// Enclosed volume by signed tetrahedra against the origin, f64 (independent of the crate's).
fn volume(p: &[Vec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn extent(p: &[Vec3]) -> f32 {
    let lo = p.iter().fold(Vec3::splat(f32::MAX), |m, v| m.min(*v));
    let hi = p.iter().fold(Vec3::splat(f32::MIN), |m, v| m.max(*v));
    (hi - lo).max_element()
}

/// A small seeded generator (xorshift), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A closed cylinder along +X from 0 to `LENGTH`, radius `RADIUS`: `AROUND` vertices per ring,
/// `RINGS` rings, a centre vertex on each cap; triangles wound counter-clockwise from outside.
/// Two joints: joint 0 holds the left half, joint 1 the right, with a smooth ramp of weight
/// across `x` in [0.6, 1.4] (the "elbow" at x = 1).
struct Cylinder {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    influences: Influences,
}

const LENGTH: f32 = 2.0;
const RADIUS: f32 = 0.25;
const AROUND: usize = 32;
const RINGS: usize = 41;

fn cylinder() -> Cylinder {
    let mut positions = Vec::new();
    for i in 0..RINGS {
        let x = LENGTH * i as f32 / (RINGS - 1) as f32;
        for k in 0..AROUND {
            let a = std::f32::consts::TAU * k as f32 / AROUND as f32;
            positions.push(Vec3::new(x, RADIUS * a.cos(), RADIUS * a.sin()));
        }
    }
    let (left, right) = (positions.len() as u32, positions.len() as u32 + 1);
    positions.push(Vec3::ZERO);
    positions.push(Vec3::new(LENGTH, 0.0, 0.0));
    let at = |i: usize, k: usize| (i * AROUND + k % AROUND) as u32;
    let mut triangles = Vec::new();
    for i in 0..RINGS - 1 {
        for k in 0..AROUND {
            // The ring's angle runs from +Y toward +Z: outward is (ring i, k), (i, k+1), (i+1, k).
            triangles.push([at(i, k), at(i, k + 1), at(i + 1, k)]);
            triangles.push([at(i, k + 1), at(i + 1, k + 1), at(i + 1, k)]);
        }
    }
    for k in 0..AROUND {
        triangles.push([left, at(0, k + 1), at(0, k)]);
        triangles.push([right, at(RINGS - 1, k), at(RINGS - 1, k + 1)]);
    }
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    for p in &positions {
        let w = ramp(p.x as f64) as f32;
        joints.extend([0u16, 1]);
        weights.extend([1.0 - w, w]);
    }
    Cylinder {
        positions,
        triangles,
        influences: Influences {
            per_vertex: 2,
            joints,
            weights,
        },
    }
}

/// Joint 0 still, joint 1 rotated by `r` about the elbow at (1, 0, 0).
fn elbow(r: DQuat) -> Vec<DAffine3> {
    let c = DVec3::new(1.0, 0.0, 0.0);
    let m = DAffine3::from_translation(c) * DAffine3::from_quat(r) * DAffine3::from_translation(-c);
    vec![DAffine3::IDENTITY, m]
}

/// Relative volume change of LBS and DQS for joint 1 rotated by `r`.
fn volume_changes(r: DQuat) -> (f64, f64) {
    let cyl = cylinder();
    let mats = elbow(r);
    let rest = volume(&cyl.positions, &cyl.triangles);
    let l = lbs::skin_points(&cyl.positions, &cyl.influences, &mats);
    let d = dqs::skin_points(&cyl.positions, &cyl.influences, &mats);
    (
        volume(&l, &cyl.triangles) / rest - 1.0,
        volume(&d, &cyl.triangles) / rest - 1.0,
    )
}

#[test]
fn the_cylinder_is_closed_and_outward() {
    let cyl = cylinder();
    // The 32-gon's area times the length.
    let n = AROUND as f64;
    let prism =
        0.5 * n * (RADIUS as f64).powi(2) * (std::f64::consts::TAU / n).sin() * LENGTH as f64;
    let v = volume(&cyl.positions, &cyl.triangles);
    assert!((v - prism).abs() < 1e-6 * prism, "{v} vs {prism}");
    // Closed: moving it does not change its volume.
    let moved: Vec<Vec3> = cyl
        .positions
        .iter()
        .map(|p| *p + Vec3::new(3.0, -2.0, 7.0))
        .collect();
    assert!((volume(&moved, &cyl.triangles) - v).abs() < 1e-5 * v);
}

#[test]
fn one_rigid_motion_for_every_joint_moves_the_skin_rigidly() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let positions: Vec<Vec3> = (0..500)
        .map(|_| Vec3::new(rng.next() as f32, rng.next() as f32, rng.next() as f32) * 4.0 - 2.0)
        .collect();
    // Four influences per vertex, random weights summing to 1, one of them sometimes 0.
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    for v in 0..positions.len() {
        let w: Vec<f64> = (0..4)
            .map(|k| {
                if k == 3 && v % 3 == 0 {
                    0.0
                } else {
                    rng.next() + 0.01
                }
            })
            .collect();
        let sum: f64 = w.iter().sum();
        for (k, wk) in w.iter().enumerate() {
            joints.push(((v + k) % 6) as u16);
            weights.push((wk / sum) as f32);
        }
    }
    let influences = Influences {
        per_vertex: 4,
        joints,
        weights,
    };
    let r = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.7).normalize(), 2.4);
    let t = DVec3::new(1.5, -0.5, 3.0);
    let m = DAffine3::from_rotation_translation(r, t);
    let mats = vec![m; 6];
    let truth: Vec<Vec3> = positions
        .iter()
        .map(|p| (r * p.as_dvec3() + t).as_vec3())
        .collect();
    let tol = 1e-5 * extent(&positions);
    for (name, got) in [
        ("LBS", lbs::skin_points(&positions, &influences, &mats)),
        ("DQS", dqs::skin_points(&positions, &influences, &mats)),
    ] {
        let worst = got
            .iter()
            .zip(&truth)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0f32, f32::max);
        assert!(
            worst < tol,
            "{name}: {worst} from the rigid motion (bound {tol})"
        );
    }
}

/// Weight of joint 1 at `x` (the cylinder's ramp).
fn ramp(x: f64) -> f64 {
    let s = ((x - 0.6) / 0.8).clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// LBS's volume change for a twist by `theta` about the axis, from the cross-sections: at
/// weight w a point and its image turned by θ average to `|(1 − w) + w e^{iθ}|` of the radius,
/// so each section's area scales by `1 − 2 w (1 − w) (1 − cos θ)` (midpoint rule, fine steps).
fn lbs_twist_truth(theta: f64) -> f64 {
    let n = 20000;
    let l = LENGTH as f64;
    (0..n)
        .map(|i| {
            let w = ramp((i as f64 + 0.5) / n as f64 * l);
            -2.0 * w * (1.0 - w) * (1.0 - theta.cos())
        })
        .sum::<f64>()
        / n as f64
}

/// The twist: joint 1 turned about the cylinder's own axis. At weight ½, LBS averages a point
/// with its image turned by θ, at cos(θ/2) of the radius (the candy wrapper); DQS turns it by
/// θ/2 at full radius, so only the faceting between rings turned by different angles changes
/// its volume (measured: +0.05 % at 90°, −0.02 % at 150°).
#[test]
fn twisting_collapses_lbs_and_not_dqs() {
    for deg in [90.0, 150.0] {
        let theta = f64::to_radians(deg);
        let (l, d) = volume_changes(DQuat::from_rotation_x(theta));
        let truth = lbs_twist_truth(theta);
        println!(
            "twist {deg}°: LBS {:+.3} % (sections: {:+.3} %), DQS {:+.3} %",
            100.0 * l,
            100.0 * truth,
            100.0 * d
        );
        // Measured −10.27 % and −19.27 %; the sections say −10.29 % and −19.19 %.
        assert!(l < -0.09, "twist {deg}°: LBS changes the volume by {l}");
        assert!(
            (l - truth).abs() < 0.01 * truth.abs(),
            "twist {deg}°: LBS {l} vs {truth}"
        );
        assert!(
            d.abs() < 0.002,
            "twist {deg}°: DQS changes the volume by {d}"
        );
    }
}

/// The bend: joint 1 turned 90° about Z at the elbow. LBS pinches the inside of the elbow;
/// DQS keeps the cross-sections round. Measured: LBS −5.24 %, DQS −0.12 %.
#[test]
fn bending_loses_less_volume_with_dqs() {
    let (l, d) = volume_changes(DQuat::from_rotation_z(f64::to_radians(90.0)));
    println!("bend 90°: LBS {:+.3} %, DQS {:+.3} %", 100.0 * l, 100.0 * d);
    assert!(l < -0.04, "LBS: {l}");
    assert!(d.abs() < 0.01, "DQS: {d}");
    assert!(d.abs() < 0.1 * l.abs(), "DQS {d} vs LBS {l}");
}

/// `q̂` and `−q̂` are one motion: flipping any joint's sign (the vertex's heaviest one
/// included) changes nothing, and the half-and-half blend of 0° and 90° about Z is the
/// rotation by 45°, not a blend the long way round.
#[test]
fn antipodal_quaternions_give_the_same_skin() {
    let positions: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new(1.0 + i as f32 * 0.1, 0.5 - i as f32 * 0.2, 0.3 * i as f32))
        .collect();
    let influences = Influences {
        per_vertex: 2,
        joints: [0u16, 1].repeat(positions.len()),
        // Equal weights, then one side heavier (the pivot is joint 0 or joint 1).
        weights: (0..positions.len())
            .flat_map(|i| match i % 3 {
                0 => [0.5f32, 0.5],
                1 => [0.7, 0.3],
                _ => [0.2, 0.8],
            })
            .collect(),
    };
    let r = DQuat::from_rotation_z(f64::to_radians(90.0));
    let t = DVec3::new(0.0, 0.0, 1.0);
    let q = [
        DualQuat::from_rotation_translation(DQuat::IDENTITY, DVec3::ZERO),
        DualQuat::from_rotation_translation(r, t),
    ];
    let base = dqs::skin_points_dq(&positions, &influences, &q);
    for flipped in [
        [q[0].neg(), q[1]],
        [q[0], q[1].neg()],
        [q[0].neg(), q[1].neg()],
    ] {
        assert_eq!(dqs::skin_points_dq(&positions, &influences, &flipped), base);
    }
    // Weights ½, ½: the blend of (identity) and (90° about Z, then +Z) is 45° about Z and a
    // translation on the screw's path; the Z offset is exactly half (the screw axis is Z).
    for i in (0..positions.len()).step_by(3) {
        let x = positions[i].as_dvec3();
        let rotated = DQuat::from_rotation_z(f64::to_radians(45.0)) * x;
        let got = base[i].as_dvec3();
        assert!(
            (got.z - (x.z + 0.5)).abs() < 1e-6,
            "vertex {i}: {got} from {x}"
        );
        // A rotation about Z keeps the distance to the Z axis: the blend's translation here
        // is along Z only, since the motion rotates about the Z axis through the origin.
        assert!(
            (got.truncate() - rotated.truncate()).length() < 1e-6,
            "vertex {i}: {got} vs {rotated}"
        );
    }
}

/// The largest volume loss of LBS and DQS over frames k/8 of a clip (k = 0..8) of a data
/// set, in per cent, and the bind pose's edge–triangle crossings.
fn worst_losses(file: &str, clip: &str) -> (f64, f64, usize) {
    let path = sinew::assets::path(file);
    let asset = sinew::import::load_gltf(&path).expect("the shared data sets");
    let skin = sinew::skin::Skin::new(&asset.positions, &asset.triangles);
    let rest = volume(&skin.positions, &skin.triangles);
    let duration = asset.clip_duration(clip).unwrap();
    let (mut l, mut d) = (0.0f64, 0.0f64);
    for k in 0..8 {
        let t = k as f32 / 8.0 * duration;
        let change = |p: Vec<Vec3>| 100.0 * (1.0 - volume(&p, &skin.triangles) / rest);
        l = l.max(change(lbs::skin_clip(&asset, clip, t).unwrap()));
        d = d.max(change(dqs::skin_clip(&asset, clip, t).unwrap()));
    }
    let crossings = sinew::quality::edge_triangle_crossings(&skin.positions, &skin.triangles);
    (l, d, crossings.len())
}

/// The figures the data sets' SOURCE.md files give (to 0.1 %), measured independently of
/// this crate: the fox's Run (LBS 8.8 %, DQS 7.4 %), the wolf's Gallop (10.5 %, 8.4 %) and the
/// human's Walk (3.1 %, 0.9 %, and 152 edge–triangle crossings at bind).
#[test]
fn the_data_sets_lose_the_documented_volume() {
    sinew::require_assets!();
    for (file, clip, lbs_loss, dqs_loss, bind_crossings) in [
        ("fox/Fox.glb", "Run", 8.8, 7.4, 0),
        ("wolf/Wolf.gltf", "Gallop", 10.5, 8.4, 0),
        ("human/BaseCharacter.gltf", "Walk", 3.1, 0.9, 152),
    ] {
        let (l, d, c) = worst_losses(file, clip);
        println!("{file} {clip}: LBS loses up to {l:.2} %, DQS {d:.2} %; {c} crossings at bind");
        assert!(
            (l - lbs_loss).abs() <= 0.05,
            "{file}: LBS {l:.3} % vs {lbs_loss} %"
        );
        assert!(
            (d - dqs_loss).abs() <= 0.05,
            "{file}: DQS {d:.3} % vs {dqs_loss} %"
        );
        assert_eq!(c, bind_crossings, "{file}: crossings at bind");
    }
}
