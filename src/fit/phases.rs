//! The phases of fitting an anatomy inside a rigged skin, in the order `fit_asset` runs them:
//! segments from the glTF's joints, bone axes and the chains they form, limbs, bones, stuffing
//! along the spine, the body so far, muscles across the limbs' joints, and the rig file. Each
//! phase takes what the earlier ones made and says what it skipped and why (`Skipped`).

use glam::Vec3;

use super::joints::{self, Axis, Joints};
use super::shapes::{Fitter, WorldEllipsoid};
use super::*;

/// The rig's segments: the glTF's joints at the bind pose, rotations written as XYZ degrees;
/// the skeleton exactly as the rig loader will build it from those numbers; and the largest
/// rest rotation lost to that rounding (degrees).
pub(super) fn fit_segments(asset: &GltfAsset) -> (Vec<SegmentDef>, Skeleton, f32) {
    let bind = asset.skeleton();
    let segments: Vec<SegmentDef> = bind
        .segments
        .iter()
        .map(|s| SegmentDef {
            name: s.name.clone(),
            parent: s.parent.map(|p| bind.segments[p].name.clone()),
            rest: RestDef {
                translation: s.rest_translation.to_array(),
                rotation_deg: euler_deg_from_quat(s.rest_rotation),
            },
            limits_deg: Some(LimitsDef {
                min: [-LIMIT_DEG; 3],
                max: [LIMIT_DEG; 3],
            }),
        })
        .collect();
    let skeleton = Skeleton {
        segments: segments
            .iter()
            .zip(&bind.segments)
            .map(|(d, s)| Segment {
                name: d.name.clone(),
                parent: s.parent,
                rest_translation: v3(d.rest.translation),
                rest_rotation: quat_from_euler_deg(d.rest.rotation_deg),
                limits_min: v3([-LIMIT_DEG; 3]) * (std::f32::consts::PI / 180.0),
                limits_max: v3([LIMIT_DEG; 3]) * (std::f32::consts::PI / 180.0),
            })
            .collect(),
    };
    let round_trip = bind
        .segments
        .iter()
        .zip(&skeleton.segments)
        .map(|(a, b)| rotation_angle(a.rest_rotation, b.rest_rotation).to_degrees() as f32)
        .fold(0.0f32, f32::max);
    (segments, skeleton, round_trip)
}

/// Each joint's bone axis, and the detached joint (an IK foot) that continues its chain end.
pub(super) struct Chains {
    axes: Vec<Option<Axis>>,
    pub(super) detached: Vec<Option<usize>>,
    /// For each joint that continues a chain: the chain end it continues, and how far it lies
    /// from that bone's end.
    claimed_by: Vec<Option<(usize, f32)>>,
}

impl Chains {
    /// Bone axes; a chain end continued by a detached joint (an IK foot) aims at it.
    pub(super) fn new(joints: &Joints, positions: &[Vec3]) -> Chains {
        let mut axes: Vec<Option<Axis>> = (0..joints.len())
            .map(|j| joints.axis(j, positions))
            .collect();
        let mut detached: Vec<Option<usize>> = (0..joints.len())
            .map(|j| axes[j].and_then(|a| joints.detached_continuation(j, &a)))
            .collect();
        // Each detached joint continues one chain end: the one whose bone ends nearest to it.
        let mut claimed_by: Vec<Option<(usize, f32)>> = vec![None; joints.len()];
        for (j, k) in detached.iter().enumerate() {
            if let (Some(k), Some(a)) = (*k, axes[j]) {
                let d = (joints.head[k] - a.end).length();
                if claimed_by[k].is_none_or(|(_, best)| d < best) {
                    claimed_by[k] = Some((j, d));
                }
            }
        }
        for (j, k) in detached.iter_mut().enumerate() {
            if k.is_some_and(|k| claimed_by[k].map(|c| c.0) != Some(j)) {
                *k = None;
            }
        }
        for (j, k) in detached.iter().enumerate() {
            if let Some(k) = *k {
                axes[j] = Some(Axis {
                    start: joints.head[j],
                    end: joints.head[k],
                });
            }
        }
        Chains {
            axes,
            detached,
            claimed_by,
        }
    }

    /// The chain from `j`, going on through detached continuations.
    fn limb_chain(&self, joints: &Joints, j: usize) -> Vec<usize> {
        let mut chain = joints.chain_from(j);
        while let Some(k) = self.detached[*chain.last().expect("non-empty")] {
            if chain.contains(&k) {
                break;
            }
            chain.extend(joints.chain_from(k));
        }
        chain
    }
}

/// Limbs: left/right branches of the spine with leg-sized chains (a branch that continues a
/// leg, an IK foot, is part of that leg instead). Shorter branches (ears) get a bone on every
/// joint like the rest, so that the clip's ear motion is kept.
pub(super) fn find_limbs(
    joints: &Joints,
    chains: &Chains,
    spine: &[usize],
    extent: f32,
) -> Vec<Limb> {
    let mut limbs: Vec<Limb> = Vec::new();
    for (si, &g) in spine.iter().enumerate() {
        for &c in &joints.children[g] {
            if !joints.is_branch(c)
                || chains.claimed_by[c].is_some_and(|(j, _)| chains.detached[j] == Some(c))
            {
                continue;
            }
            let chain = chains.limb_chain(joints, c);
            let length: f32 = chain
                .iter()
                .filter_map(|&j| chains.axes[j].map(|a| a.length()))
                .sum();
            if length >= LIMB_FRACTION * extent {
                limbs.push(Limb {
                    girdle: g,
                    spine_index: si,
                    chain,
                });
            }
        }
    }
    limbs
}

/// A bone along each joint's axis that moves skin, as far inside the skin as the margin asks;
/// and per joint, the index of its bone.
pub(super) fn fit_bones(
    fitter: &Fitter,
    joints: &Joints,
    chains: &Chains,
    skipped: &mut Vec<Skipped>,
) -> (Vec<BoneFit>, Vec<Option<usize>>) {
    let names = &joints.names;
    let mut bones: Vec<BoneFit> = Vec::new();
    let mut bone_of = vec![None; joints.len()];
    for j in 0..joints.len() {
        if joints.weight[j] <= 0.0 {
            skipped.push(Skipped {
                item: format!("segment \"{}\"", names[j]),
                reason: "moves no skin (no vertex has weight on it): kept as a segment, no bone"
                    .into(),
            });
            continue;
        }
        let Some(axis) = chains.axes[j] else {
            skipped.push(Skipped {
                item: format!("bone of \"{}\"", names[j]),
                reason: format!(
                    "no child joint to aim it at, and it dominates fewer than {} skin vertices",
                    joints::MIN_DOMINATED
                ),
            });
            continue;
        };
        match fitter.bone(&axis) {
            Ok((e, clearance)) => {
                bone_of[j] = Some(bones.len());
                bones.push(BoneFit {
                    joint: j,
                    name: format!("{}_bone", names[j]),
                    axis,
                    e,
                    clearance,
                });
            }
            Err(reason) => skipped.push(Skipped {
                item: format!("bone of \"{}\"", names[j]),
                reason,
            }),
        }
    }
    (bones, bone_of)
}

/// Stuffing fitted along the spine: (joint, role, ellipsoid, clearance), named for where it
/// sits between the limbs (`spine_role`).
pub(super) fn fit_stuffing(
    fitter: &Fitter,
    joints: &Joints,
    spine: &[usize],
    limbs: &[Limb],
    skipped: &mut Vec<Skipped>,
) -> Vec<Stuff> {
    let hind = limbs.iter().map(|l| l.spine_index).min();
    let front = limbs.iter().map(|l| l.spine_index).max();
    let last = spine.len().saturating_sub(1);
    let mut stuffs: Vec<Stuff> = Vec::new();
    for (si, &j) in spine.iter().enumerate() {
        if joints.dominated[j].is_empty() {
            continue;
        }
        match fitter.stuffing(j) {
            Ok((e, clearance)) => stuffs.push((j, spine_role(si, hind, front, last), e, clearance)),
            Err(reason) => skipped.push(Skipped {
                item: format!("stuffing of \"{}\"", joints.names[j]),
                reason,
            }),
        }
    }
    stuffs
}

/// Fitted stuffing: its spine joint, role, ellipsoid and clearance.
pub(super) type Stuff = (usize, &'static str, WorldEllipsoid, f32);

/// The body so far: bones then stuffing, in the segment frames, as the loader builds them.
pub(super) fn assemble_body(
    skeleton: Skeleton,
    joints: &Joints,
    bones: &[BoneFit],
    stuffs: &[Stuff],
) -> Body {
    let stuffing_names = number_repeats(&stuffs.iter().map(|s| s.1).collect::<Vec<_>>());
    let mut body = Body {
        skeleton,
        bone_count: bones.len(),
        ..Default::default()
    };
    for b in bones {
        body.rigids.push(Rigid {
            name: b.name.clone(),
            kind: TissueKind::Bone,
            segment: b.joint,
            shape: RigidShape::Ellipsoid(b.e.to_local(&joints.world[b.joint])),
        });
    }
    for ((j, _, e, _), name) in stuffs.iter().zip(&stuffing_names) {
        body.rigids.push(Rigid {
            name: name.clone(),
            kind: TissueKind::Stuffing,
            segment: *j,
            shape: RigidShape::Ellipsoid(e.to_local(&joints.world[*j])),
        });
    }
    body
}

/// The fitted bones, each joint's bone, and the spine: what the muscles attach to.
pub(super) struct BoneEnds<'a> {
    pub(super) bones: &'a [BoneFit],
    pub(super) bone_of: &'a [Option<usize>],
    pub(super) spine: &'a [usize],
}

impl BoneEnds<'_> {
    /// The bones at the ends of a limb's joints, its girdle first. A girdle joint without a
    /// bone of its own (the human's "Body", a stub the hips hang under) lends the limb the
    /// spine bone nearest the limb's root instead: the muscles across the hip still start on
    /// the pelvis.
    fn of_limb(&self, joints: &Joints, limb: &Limb) -> Vec<Option<usize>> {
        let joints_and_parents = std::iter::once(limb.girdle).chain(limb.chain.iter().copied());
        let mut ends: Vec<Option<usize>> = joints_and_parents.map(|j| self.bone_of[j]).collect();
        if ends[0].is_none() {
            let root = joints.head[limb.chain[0]];
            ends[0] = self
                .spine
                .iter()
                .filter_map(|&j| self.bone_of[j])
                .min_by(|&a, &b| {
                    self.bones[a]
                        .axis
                        .distance_to(root)
                        .total_cmp(&self.bones[b].axis.distance_to(root))
                });
        }
        ends
    }
}

/// Muscles across the joints of every limb, from the parent's bone to the joint's own, two
/// a joint (anterior and posterior), each inflated as far as the skin allows.
pub(super) fn fit_muscles(
    fitter: &Fitter,
    body: &Body,
    joints: &Joints,
    limbs: &[Limb],
    ends_of: &BoneEnds,
    skipped: &mut Vec<Skipped>,
) -> Vec<(Muscle, f32)> {
    let (names, bones) = (&joints.names, ends_of.bones);
    let mut muscles: Vec<(Muscle, f32)> = Vec::new();
    for limb in limbs {
        // A limb's first bone is a connector when it runs sideways and the limb turns away
        // from it (by more than 60°); a limb held out sideways all along (a T-posed arm) has
        // none, and gets muscles across every joint.
        let connector = |b: usize, next: Option<usize>| {
            let dir = bones[b].axis.dir();
            dir.dot(joints.lateral).abs() > SIDEWAYS
                && next.is_none_or(|n| dir.dot(bones[n].axis.dir()).abs() < 0.5)
        };
        let ends = ends_of.of_limb(joints, limb);
        for (k, pair) in ends.windows(2).enumerate() {
            let (Some(p), Some(c)) = (pair[0], pair[1]) else {
                let missing = if pair[0].is_none() {
                    limb_joint(limb, k)
                } else {
                    limb_joint(limb, k + 1)
                };
                skipped.push(Skipped {
                    item: format!("muscles across \"{}\"", names[limb_joint(limb, k + 1)]),
                    reason: format!("\"{}\" has no bone to attach them to", names[missing]),
                });
                continue;
            };
            // A sideways connector (the horse's "shoulders" run across the body to the leg)
            // holds the muscles that cross the next joint, but gets none across its own.
            let next = ends.get(k + 2).copied().flatten();
            if k == 0 && connector(c, next) {
                skipped.push(Skipped {
                    item: format!("muscles across \"{}\"", names[bones[c].joint]),
                    reason: "its bone is a sideways connector (it runs across the body to the limb, which turns away from it): it holds the muscles of the next joint instead".into(),
                });
                continue;
            }
            // From the spine or a connector, muscles start where it is nearest the limb.
            let from_trunk = k == 0 || (k == 1 && connector(p, Some(c)));
            for (side, side_name) in [(1.0f32, "anterior"), (-1.0, "posterior")] {
                let name = format!("{}_{side_name}", names[bones[c].joint]);
                let (o, i) = muscle_ends(&bones[p], &bones[c], from_trunk, side, joints.lateral);
                let attach = |bone: usize, at: Vec3| body.attachment(bone, at);
                let to_at = |bone: usize, q: Vec3| {
                    let r = &body.rigids[bone];
                    (joints.world[r.segment] * r.local_transform())
                        .inverse()
                        .transform_point3(q)
                };
                let muscle = Muscle::new(
                    &name,
                    [attach(p, to_at(p, o[0])), attach(p, to_at(p, o[1]))],
                    [attach(c, to_at(c, i[0])), attach(c, to_at(c, i[1]))],
                    1.0,
                );
                match fitter.inflate(body, muscle) {
                    Ok(m) => muscles.push(m),
                    Err(reason) => skipped.push(Skipped {
                        item: format!("muscle \"{name}\""),
                        reason,
                    }),
                }
            }
        }
    }
    muscles
}

/// The rig file (its segments, the body's bones and stuffing as ellipsoids, the muscles, and
/// the fit's skin parameters) and each component's line of the report, in body order.
pub(super) fn write_rig(
    segments: Vec<SegmentDef>,
    body: &Body,
    joints: &Joints,
    bones: &[BoneFit],
    stuffs: &[Stuff],
    muscles: &[(Muscle, f32)],
    extent: f32,
) -> (RigFile, Vec<ComponentFit>) {
    let names = &joints.names;
    // The rig file and the report, components in body order.
    let mut components = Vec::new();
    let mut rig = empty_rig(segments, extent);
    write_rigids(&mut rig, &mut components, body, names, bones, stuffs);
    write_muscles(&mut rig, &mut components, body, names, muscles);
    (rig, components)
}

/// The rig file with its segments and the fit's skin parameters, and no components yet.
fn empty_rig(segments: Vec<SegmentDef>, extent: f32) -> RigFile {
    RigFile {
        format: "sinew-rig".into(),
        version: 1,
        skin: SkinDef::default(),
        segments,
        bones: Vec::new(),
        stuffing: Vec::new(),
        muscles: Vec::new(),
        // An artist's mesh has well-shaped triangles, where Van Gelder's area weights model the
        // membrane better than uniform ones (on the horse's Gallop they cut self-intersecting
        // pairs at the worst frame from 52 to 38 at the same volume).
        skin_params: crate::model::SkinParams {
            edge_weights: crate::skin::EdgeWeights::Area,
            anchor_stiffness: ANCHOR_STIFFNESS,
            blend_band: BLEND_BAND_FRACTION * extent,
            volume_projections: VOLUME_PROJECTIONS,
            volume_locality: VOLUME_LOCALITY_FRACTION * extent,
            volume_clearance: VOLUME_CLEARANCE_FRACTION * extent,
            lbs_blend: LBS_BLEND,
            lbs_blend_gap: LBS_BLEND_GAP_FRACTION * extent,
            contact_steps: CONTACT_STEPS,
            contact_thickness: CONTACT_THICKNESS_FRACTION * extent,
            ..crate::model::SkinParams::default()
        },
        animation: None,
    }
}

/// Appends the body's bones and stuffing to the rig as ellipsoids, and their report lines.
fn write_rigids(
    rig: &mut RigFile,
    components: &mut Vec<ComponentFit>,
    body: &Body,
    names: &[String],
    bones: &[BoneFit],
    stuffs: &[Stuff],
) {
    for (r, clearance) in body.rigids.iter().zip(
        bones
            .iter()
            .map(|b| b.clearance)
            .chain(stuffs.iter().map(|s| s.3)),
    ) {
        let RigidShape::Ellipsoid(e) = &r.shape else {
            unreachable!("the fit makes ellipsoids only")
        };
        let def = EllipsoidDef {
            center: e.center.to_array(),
            radii: e.radii.to_array(),
            rotation_deg: euler_deg_from_quat(e.rotation),
        };
        let segment = names[r.segment].clone();
        match r.kind {
            TissueKind::Bone => rig.bones.push(BoneDef {
                name: r.name.clone(),
                segment: segment.clone(),
                ellipsoid: Some(def),
                mesh: None,
            }),
            TissueKind::Stuffing => rig.stuffing.push(StuffingDef {
                name: r.name.clone(),
                segment: segment.clone(),
                ellipsoid: def,
            }),
        }
        components.push(ComponentFit {
            name: r.name.clone(),
            kind: if r.kind == TissueKind::Bone {
                "bone"
            } else {
                "stuffing"
            }
            .into(),
            segment,
            bones: None,
            min_clearance: clearance,
        });
    }
}

/// Appends the muscles to the rig, attached by bone name, and their report lines.
fn write_muscles(
    rig: &mut RigFile,
    components: &mut Vec<ComponentFit>,
    body: &Body,
    names: &[String],
    muscles: &[(Muscle, f32)],
) {
    for (m, clearance) in muscles {
        let point = |a: &crate::body::Attachment| AttachDef {
            bone: body.rigids[a.bone].name.clone(),
            at: a.at.to_array(),
        };
        rig.muscles.push(MuscleDef {
            name: m.name.clone(),
            origins: [point(&m.origins[0]), point(&m.origins[1])],
            insertions: [point(&m.insertions[0]), point(&m.insertions[1])],
            slices: m.slices as u32,
            ring: m.ring as u32,
            belly_width: m.belly_width,
            thickness_ratio: m.thickness_ratio,
            scale: Some(m.scale.clone()),
            offset: None,
            twist_deg: None,
            volume_exponent: m.volume_exponent,
        });
        components.push(ComponentFit {
            name: m.name.clone(),
            kind: "muscle".into(),
            segment: names[m.insertions[0].segment].clone(),
            bones: Some([
                body.rigids[m.origins[0].bone].name.clone(),
                body.rigids[m.insertions[0].bone].name.clone(),
            ]),
            min_clearance: *clearance,
        });
    }
}

/// A fitted bone.
pub(super) struct BoneFit {
    joint: usize,
    name: String,
    axis: Axis,
    e: WorldEllipsoid,
    clearance: f32,
}

/// A left or right branch of the spine that is long enough to be a leg.
pub(super) struct Limb {
    /// The spine joint it hangs from, and its index along the spine.
    girdle: usize,
    spine_index: usize,
    /// The limb's joints from the branch down.
    chain: Vec<usize>,
}

/// Joint `k` of a limb counting its girdle as 0.
pub(super) fn limb_joint(limb: &Limb, k: usize) -> usize {
    if k == 0 {
        limb.girdle
    } else {
        limb.chain[k - 1]
    }
}

/// Where a spine joint sits relative to the limbs: behind and at the hind girdle "rump",
/// between the girdles "barrel", at the front girdle "chest", then "neck" up to the "head" at
/// the end of the spine. With one girdle (or none) the trunk is "trunk".
pub(super) fn spine_role(
    i: usize,
    hind: Option<usize>,
    front: Option<usize>,
    last: usize,
) -> &'static str {
    if i == last && last > 0 {
        return "head";
    }
    match (hind, front) {
        (Some(h), Some(f)) if h < f => {
            if i <= h {
                "rump"
            } else if i < f {
                "barrel"
            } else if i == f {
                "chest"
            } else {
                "neck"
            }
        }
        (Some(g), _) if i > g => "neck",
        _ => "trunk",
    }
}

/// Names roles, numbering the ones that repeat (`neck_1`, `neck_2`, ...) in order.
pub(super) fn number_repeats(roles: &[&str]) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    roles
        .iter()
        .map(|r| {
            let total = roles.iter().filter(|x| *x == r).count();
            let k = seen.entry(*r).or_insert(0);
            *k += 1;
            if total == 1 {
                r.to_string()
            } else {
                format!("{r}_{k}")
            }
        })
        .collect()
}

/// The world points of a muscle from bone `p` to bone `c` on side `side` (+1 front, -1 back):
/// origin and insertion centers on the bones' surfaces, facing the side, the origin 35% of the
/// parent bone back from the joint (or, `from_trunk`, where the spine or a sideways connector
/// is nearest the limb, facing the child's way), the insertion halfway down the child bone; each
/// pair spread across the limb by 70% of its bone's radius.
pub(super) fn muscle_ends(
    p: &BoneFit,
    c: &BoneFit,
    from_trunk: bool,
    side: f32,
    lateral: Vec3,
) -> ([Vec3; 2], [Vec3; 2]) {
    let near = p.axis.param_of(c.axis.start).clamp(0.0, 1.0);
    let u = if from_trunk {
        near.clamp(0.15, 0.85)
    } else {
        (near - 0.35).clamp(0.15, 0.85)
    };
    let front_c = c.e.rotation * Vec3::Y;
    let front_p = if from_trunk {
        front_c
    } else {
        p.e.rotation * Vec3::Y
    };
    let (rp, rc) = (p.e.cross_radius(), c.e.cross_radius());
    let o = p.axis.at(u) + front_p * (side * rp);
    let i = c.axis.at(0.5) + front_c * (side * rc);
    let along = (i - o).normalize_or_zero();
    let mut across = lateral - along * lateral.dot(along);
    if across.length() < 0.3 {
        across = front_c.cross(along);
    }
    let across = across.normalize_or_zero();
    (
        [o - across * (0.7 * rp), o + across * (0.7 * rp)],
        [i - across * (0.7 * rc), i + across * (0.7 * rc)],
    )
}
