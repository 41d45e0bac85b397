//! The phases of fitting an anatomy inside a rigged skin, in the order `fit_asset` runs them.
//!
//! Two come before the fit proper: the skin to fit inside ([`FitSkin`]) and the rig's
//! segments ([`fit_segments`]), whose skeleton the joints (`Joints`) are read at. A [`Fit`]
//! then holds what every later phase reads: the asset, the skin, the joints, the fitter, each
//! joint's bone axis and the chains they form ([`Chains`]), the spine; and what the phases
//! noticed so far (what they skipped and why, [`Skipped`], and the warnings). Each later phase
//! is one method of it, taking the results of the earlier phases it needs and returning its
//! own: the limbs ([`Fit::find_limbs`]), the bones ([`Fit::fit_bones`]), the stuffing along
//! the spine ([`Fit::fit_stuffing`]), the body so far ([`Fit::assemble_body`]), the muscles
//! across the limbs' joints ([`Fit::fit_muscles`]), and the rig file with the report
//! ([`Fit::write_rig`], the last, which ends the fit).

use glam::Vec3;

use super::joints::{Axis, Joints, MIN_DOMINATED};
use super::shapes::{self, Fitter, WorldEllipsoid};
use super::write::{empty_rig, write_muscles, write_rigids};
use super::*;

/// The skin the anatomy is fitted inside: the welded mesh, its surface for the inside tests,
/// its extent (the fit's sizes are fractions of it) and the margin every tested point keeps.
pub(super) struct FitSkin {
    /// The asset's welded skin.
    pub(super) mesh: crate::skin::Skin,
    /// The rest skin for inside tests and clearances.
    surface: SkinSurface,
    /// Diagonal of the skin's rest bounding box.
    pub(super) extent: f32,
    /// `MARGIN_FRACTION` of the extent.
    margin: f32,
}

impl FitSkin {
    /// The asset's skin; an error when it has no triangles to fit inside.
    pub(super) fn new(asset: &GltfAsset) -> Result<FitSkin> {
        let mesh = asset.skin();
        if mesh.triangles.is_empty() {
            return Err(Error::input(
                &asset.source,
                "the skinned mesh has no triangles to fit inside",
            ));
        }
        let extent = mesh.extent();
        let margin = MARGIN_FRACTION * extent;
        let surface = SkinSurface::new(&mesh.positions, &mesh.triangles);
        Ok(FitSkin {
            mesh,
            surface,
            extent,
            margin,
        })
    }
}

/// The rig's segments as the rig file writes them: the glTF's joints at the bind pose,
/// rotations as XYZ degrees.
pub(super) struct Segments {
    /// One per glTF joint, in the glTF's order.
    defs: Vec<SegmentDef>,
    /// The largest rest rotation lost to writing rotations as degrees, degrees.
    round_trip_deg: f32,
}

/// The first phase: the rig's segments, and the skeleton exactly as the rig loader will build
/// it from their numbers (the joints are read at it, and it becomes the body's).
pub(super) fn fit_segments(asset: &GltfAsset) -> (Segments, Skeleton) {
    let bind = asset.skeleton();
    let defs: Vec<SegmentDef> = bind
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
        segments: defs
            .iter()
            .zip(&bind.segments)
            .map(|(d, s)| Segment {
                name: d.name.clone(),
                parent: s.parent,
                rest_translation: v3(d.rest.translation),
                rest_rotation: quat_from_euler_deg(d.rest.rotation_deg),
                limits_min: crate::math::radians([-LIMIT_DEG; 3]),
                limits_max: crate::math::radians([LIMIT_DEG; 3]),
            })
            .collect(),
    };
    let round_trip_deg = bind
        .segments
        .iter()
        .zip(&skeleton.segments)
        .map(|(a, b)| rotation_angle(a.rest_rotation, b.rest_rotation).to_degrees() as f32)
        .fold(0.0f32, f32::max);
    (
        Segments {
            defs,
            round_trip_deg,
        },
        skeleton,
    )
}

/// A fit in progress over one asset's skin and joints: what every phase reads, and what the
/// phases have skipped and warned about so far. One method per phase, in `fit_asset`'s order.
pub(super) struct Fit<'a> {
    /// The asset fitted (its name for the report).
    asset: &'a GltfAsset,
    /// The skin fitted inside.
    skin: &'a FitSkin,
    /// The glTF joints at the rig's skeleton.
    joints: &'a Joints,
    /// Sizes components to the skin and keeps them inside it.
    fitter: Fitter<'a>,
    /// Each joint's bone axis, continued through a detached joint (an IK foot).
    chains: Chains,
    /// The spine's joints, root first.
    spine: Vec<usize>,
    /// What the phases left out, and why, in the order they met it.
    skipped: Vec<Skipped>,
    /// The glTF loader's warnings, then the fit's own.
    warnings: Vec<String>,
}

impl<'a> Fit<'a> {
    /// Starts fitting inside `skin` over `joints`: each joint's bone axis and the chains they
    /// form (`Chains::new`), the spine, and the loader's warnings with one for an open skin.
    pub(super) fn new(asset: &'a GltfAsset, skin: &'a FitSkin, joints: &'a Joints) -> Fit<'a> {
        // What the loader noticed reaches the user with what the fit noticed.
        let mut warnings = asset.warnings.clone();
        let open = &skin.mesh.warnings;
        if open.boundary_edges > 0 || open.non_manifold_edges > 0 {
            warnings.push(format!(
                "the skin is not closed ({} boundary and {} non-manifold edges): \"inside\" is only approximate near them",
                open.boundary_edges, open.non_manifold_edges
            ));
        }
        Fit {
            asset,
            skin,
            joints,
            fitter: Fitter {
                surface: &skin.surface,
                positions: &skin.mesh.positions,
                joints,
                margin: skin.margin,
                unit_sphere: shapes::default_samples(),
            },
            chains: Chains::new(joints, &skin.mesh.positions),
            spine: joints.spine(),
            skipped: Vec::new(),
            warnings,
        }
    }

    /// Limbs: left/right branches of the spine with leg-sized chains (a branch that continues
    /// a leg, an IK foot, is part of that leg instead); a warning when there are none, as
    /// there will be no muscles. Shorter branches (ears) get a bone on every joint like the
    /// rest, so that the clip's ear motion is kept.
    pub(super) fn find_limbs(&mut self) -> Vec<Limb> {
        let (joints, chains) = (self.joints, &self.chains);
        let mut limbs: Vec<Limb> = Vec::new();
        for (si, &g) in self.spine.iter().enumerate() {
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
                if length >= LIMB_FRACTION * self.skin.extent {
                    limbs.push(Limb {
                        girdle: g,
                        spine_index: si,
                        chain,
                    });
                }
            }
        }
        if limbs.is_empty() {
            self.warnings.push(format!(
                "no limbs: no left/right branch of the spine (\"{}\") has bones adding up to {LIMB_FRACTION} of the skin's extent, so no muscles",
                self.spine.iter().map(|&j| joints.names[j].as_str()).collect::<Vec<_>>().join(" > ")
            ));
        }
        limbs
    }

    /// A bone along each joint's axis that moves skin, as far inside the skin as the margin
    /// asks.
    pub(super) fn fit_bones(&mut self) -> Bones {
        let joints = self.joints;
        let mut bones = Bones {
            fits: Vec::new(),
            of_joint: vec![None; joints.len()],
        };
        for (j, name) in joints.names.iter().enumerate() {
            if joints.weight[j] <= 0.0 {
                self.skipped.push(Skipped {
                    item: format!("segment \"{name}\""),
                    reason:
                        "moves no skin (no vertex has weight on it): kept as a segment, no bone"
                            .into(),
                });
                continue;
            }
            let Some(axis) = self.chains.axes[j] else {
                self.skipped.push(Skipped {
                    item: format!("bone of \"{name}\""),
                    reason: format!(
                        "no child joint to aim it at, and it dominates fewer than {MIN_DOMINATED} skin vertices"
                    ),
                });
                continue;
            };
            match self.fitter.bone(&axis) {
                Ok((e, clearance)) => {
                    bones.of_joint[j] = Some(bones.fits.len());
                    bones.fits.push(BoneFit {
                        joint: j,
                        name: format!("{name}_bone"),
                        axis,
                        e,
                        clearance,
                    });
                }
                Err(reason) => self.skipped.push(Skipped {
                    item: format!("bone of \"{name}\""),
                    reason,
                }),
            }
        }
        bones
    }

    /// Stuffing fitted along the spine, named for where it sits between the `limbs`
    /// (`spine_role`).
    pub(super) fn fit_stuffing(&mut self, limbs: &[Limb]) -> Vec<StuffFit> {
        let hind = limbs.iter().map(|l| l.spine_index).min();
        let front = limbs.iter().map(|l| l.spine_index).max();
        let last = self.spine.len().saturating_sub(1);
        let mut stuffs: Vec<StuffFit> = Vec::new();
        for (si, &j) in self.spine.iter().enumerate() {
            if self.joints.dominated[j].is_empty() {
                continue;
            }
            match self.fitter.stuffing(j) {
                Ok((e, clearance)) => stuffs.push(StuffFit {
                    joint: j,
                    role: spine_role(si, hind, front, last),
                    e,
                    clearance,
                }),
                Err(reason) => self.skipped.push(Skipped {
                    item: format!("stuffing of \"{}\"", self.joints.names[j]),
                    reason,
                }),
            }
        }
        stuffs
    }

    /// The body so far on the rig's `skeleton`: the bones then the stuffing, in the segment
    /// frames, as the loader builds them.
    pub(super) fn assemble_body(
        &self,
        skeleton: Skeleton,
        bones: &Bones,
        stuffs: &[StuffFit],
    ) -> FittedBody {
        let world = &self.joints.world;
        let stuffing_names = number_repeats(&stuffs.iter().map(|s| s.role).collect::<Vec<_>>());
        let mut body = Body {
            skeleton,
            bone_count: bones.fits.len(),
            ..Default::default()
        };
        for b in &bones.fits {
            body.rigids.push(Rigid {
                name: b.name.clone(),
                kind: TissueKind::Bone,
                segment: b.joint,
                shape: RigidShape::Ellipsoid(b.e.to_local(&world[b.joint])),
            });
        }
        for (s, name) in stuffs.iter().zip(&stuffing_names) {
            body.rigids.push(Rigid {
                name: name.clone(),
                kind: TissueKind::Stuffing,
                segment: s.joint,
                shape: RigidShape::Ellipsoid(s.e.to_local(&world[s.joint])),
            });
        }
        let clearances = bones.fits.iter().map(|b| b.clearance);
        FittedBody {
            body,
            clearances: clearances
                .chain(stuffs.iter().map(|s| s.clearance))
                .collect(),
        }
    }

    /// Muscles across the joints of every limb, from the parent's bone to the joint's own, two
    /// a joint (anterior and posterior), each inflated as far as the skin allows.
    pub(super) fn fit_muscles(
        &mut self,
        body: &FittedBody,
        limbs: &[Limb],
        bones: &Bones,
    ) -> Vec<(Muscle, f32)> {
        let mut muscles: Vec<(Muscle, f32)> = Vec::new();
        for limb in limbs {
            self.fit_limb_muscles(&body.body, limb, bones, &mut muscles);
        }
        muscles
    }

    /// `fit_muscles` on one limb: appends its muscles to `muscles`.
    fn fit_limb_muscles(
        &mut self,
        body: &Body,
        limb: &Limb,
        bones: &Bones,
        muscles: &mut Vec<(Muscle, f32)>,
    ) {
        let (joints, fits) = (self.joints, &bones.fits);
        let names = &joints.names;
        // A limb's first bone is a connector when it runs sideways and the limb turns away
        // from it (by more than 60°); a limb held out sideways all along (a T-posed arm) has
        // none, and gets muscles across every joint.
        let connector = |b: usize, next: Option<usize>| {
            let dir = fits[b].axis.dir();
            dir.dot(joints.lateral).abs() > SIDEWAYS
                && next.is_none_or(|n| dir.dot(fits[n].axis.dir()).abs() < 0.5)
        };
        let ends = self.limb_ends(bones, limb);
        for (k, pair) in ends.windows(2).enumerate() {
            let (Some(p), Some(c)) = (pair[0], pair[1]) else {
                let missing = if pair[0].is_none() {
                    limb_joint(limb, k)
                } else {
                    limb_joint(limb, k + 1)
                };
                self.skipped.push(Skipped {
                    item: format!("muscles across \"{}\"", names[limb_joint(limb, k + 1)]),
                    reason: format!("\"{}\" has no bone to attach them to", names[missing]),
                });
                continue;
            };
            // A sideways connector (the horse's "shoulders" run across the body to the leg)
            // holds the muscles that cross the next joint, but gets none across its own.
            let next = ends.get(k + 2).copied().flatten();
            if k == 0 && connector(c, next) {
                self.skipped.push(Skipped {
                    item: format!("muscles across \"{}\"", names[fits[c].joint]),
                    reason: "its bone is a sideways connector (it runs across the body to the limb, which turns away from it): it holds the muscles of the next joint instead".into(),
                });
                continue;
            }
            // From the spine or a connector, muscles start where it is nearest the limb.
            let from_trunk = k == 0 || (k == 1 && connector(p, Some(c)));
            for (side, side_name) in [(1.0f32, "anterior"), (-1.0, "posterior")] {
                let name = format!("{}_{side_name}", names[fits[c].joint]);
                let (o, i) = muscle_ends(&fits[p], &fits[c], from_trunk, side, joints.lateral);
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
                match self.fitter.inflate(body, muscle) {
                    Ok(m) => muscles.push(m),
                    Err(reason) => self.skipped.push(Skipped {
                        item: format!("muscle \"{name}\""),
                        reason,
                    }),
                }
            }
        }
    }

    /// The bones at the ends of a limb's joints, its girdle first. A girdle joint without a
    /// bone of its own (the human's "Body", a stub the hips hang under) lends the limb the
    /// spine bone nearest the limb's root instead: the muscles across the hip still start on
    /// the pelvis.
    fn limb_ends(&self, bones: &Bones, limb: &Limb) -> Vec<Option<usize>> {
        let joints_and_parents = std::iter::once(limb.girdle).chain(limb.chain.iter().copied());
        let mut ends: Vec<Option<usize>> = joints_and_parents.map(|j| bones.of_joint[j]).collect();
        if ends[0].is_none() {
            let root = self.joints.head[limb.chain[0]];
            ends[0] = self
                .spine
                .iter()
                .filter_map(|&j| bones.of_joint[j])
                .min_by(|&a, &b| {
                    bones.fits[a]
                        .axis
                        .distance_to(root)
                        .total_cmp(&bones.fits[b].axis.distance_to(root))
                });
        }
        ends
    }

    /// The last phase, which ends the fit: the rig file (the `segments`, the `body`'s bones
    /// and stuffing as ellipsoids, the `muscles`, and the fit's skin parameters) and its
    /// report, components in body order.
    pub(super) fn write_rig(
        self,
        segments: Segments,
        body: &FittedBody,
        muscles: &[(Muscle, f32)],
    ) -> (RigFile, FitReport) {
        let names = &self.joints.names;
        // The rig file and the report, components in body order.
        let mut components = Vec::new();
        let mut rig = empty_rig(segments.defs, self.skin.extent);
        write_rigids(
            &mut rig,
            &mut components,
            &body.body,
            &body.clearances,
            names,
        );
        write_muscles(&mut rig, &mut components, &body.body, names, muscles);
        let report = self.report(&rig, components, segments.round_trip_deg);
        (rig, report)
    }

    /// The report of the fit that wrote `rig`, with its `components`' lines.
    fn report(self, rig: &RigFile, components: Vec<ComponentFit>, round_trip: f32) -> FitReport {
        let names = &self.joints.names;
        FitReport {
            gltf: self.asset.source.clone(),
            rig: String::new(),
            clip: None,
            fps: None,
            skin_vertices: self.skin.mesh.vertex_count(),
            skin_triangles: self.skin.mesh.triangles.len(),
            extent: self.skin.extent,
            margin: self.skin.margin,
            segments: rig.segments.len(),
            bones: rig.bones.len(),
            stuffing: rig.stuffing.len(),
            muscles: rig.muscles.len(),
            rest_rotation_round_trip_deg: round_trip,
            components,
            continued: self
                .chains
                .detached
                .iter()
                .enumerate()
                .filter_map(|(j, k)| k.map(|k| [names[j].clone(), names[k].clone()]))
                .collect(),
            skipped: self.skipped,
            warnings: self.warnings,
            seconds: 0.0,
        }
    }
}

/// Each joint's bone axis, and the detached joint (an IK foot) that continues its chain end.
pub(super) struct Chains {
    /// Per joint, its bone's axis (`None`: no child to aim at and too little skin of its own).
    axes: Vec<Option<Axis>>,
    /// Per chain end, the detached joint that continues it.
    detached: Vec<Option<usize>>,
    /// For each joint that continues a chain: the chain end it continues, and how far it lies
    /// from that bone's end.
    claimed_by: Vec<Option<(usize, f32)>>,
}

impl Chains {
    /// Bone axes; a chain end continued by a detached joint (an IK foot) aims at it.
    fn new(joints: &Joints, positions: &[Vec3]) -> Chains {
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

/// A left or right branch of the spine that is long enough to be a leg.
pub(super) struct Limb {
    /// The spine joint it hangs from.
    girdle: usize,
    /// The girdle's index along the spine.
    spine_index: usize,
    /// The limb's joints from the branch down.
    chain: Vec<usize>,
}

/// The fitted bones, and which joint has which.
pub(super) struct Bones {
    /// In joint order, one per joint that got a bone.
    fits: Vec<BoneFit>,
    /// Per joint, the index of its bone in `fits`.
    of_joint: Vec<Option<usize>>,
}

/// A fitted bone.
pub(super) struct BoneFit {
    /// Its joint (and segment).
    joint: usize,
    /// Its name in the rig file.
    name: String,
    /// The axis it lies along.
    axis: Axis,
    /// Its ellipsoid, world space at rest.
    e: WorldEllipsoid,
    /// Its clearance to the skin.
    clearance: f32,
}

/// A fitted stuffing ellipsoid.
pub(super) struct StuffFit {
    /// Its spine joint (and segment).
    joint: usize,
    /// Where it sits between the limbs (`spine_role`), the root of its name.
    role: &'static str,
    /// Its ellipsoid, world space at rest.
    e: WorldEllipsoid,
    /// Its clearance to the skin.
    clearance: f32,
}

/// The body so far (bones then stuffing), and each rigid's clearance to the skin, in body
/// order.
pub(super) struct FittedBody {
    /// Skeleton and rigids, as the loader builds them from the rig file.
    pub(super) body: Body,
    /// Per rigid of `body`, its clearance.
    pub(super) clearances: Vec<f32>,
}

/// Joint `k` of a limb counting its girdle as 0.
fn limb_joint(limb: &Limb, k: usize) -> usize {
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
fn muscle_ends(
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
