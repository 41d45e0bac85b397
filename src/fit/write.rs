//! Writing the fitted anatomy as a rig file (SPEC §6), with each component's line of the
//! report: the pieces of the last phase, `Fit::write_rig`.

use super::*;

/// The rig file with its segments and the fit's skin parameters, and no components yet.
pub(super) fn empty_rig(segments: Vec<SegmentDef>, extent: f32) -> RigFile {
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

/// Appends the body's bones and stuffing to the rig as ellipsoids, and their report lines
/// (`clearances`: each rigid's clearance to the skin, in body order).
pub(super) fn write_rigids(
    rig: &mut RigFile,
    components: &mut Vec<ComponentFit>,
    body: &Body,
    clearances: &[f32],
    names: &[String],
) {
    for (r, &clearance) in body.rigids.iter().zip(clearances) {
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
pub(super) fn write_muscles(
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
