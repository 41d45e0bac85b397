//! The stuffing: generalized tissue, rigid ellipsoids like the bones, that fills the barrel,
//! chest, neck and haunches, so the skin there has something between it and the bones. It is
//! built after the bones because `Body::rigids` holds the bones first.

use glam::{Quat, Vec3};

use super::bones::{along, place_ellipsoid};
use super::skeleton::Builder;
use super::Side;
use crate::body::Ellipsoid;

/// Adds the stuffing: generalized tissue that fills the trunk and neck (barrel, chest, neck,
/// haunches) so the skin there has something between it and the bones.
pub(super) fn add_stuffing(b: &mut Builder) {
    let axis = |c: Vec3, r: Vec3| Ellipsoid {
        center: c,
        rotation: Quat::IDENTITY,
        radii: r,
    };
    b.stuffing(
        "belly",
        "spine_1",
        axis(Vec3::new(0.0, 0.70, -0.10), Vec3::new(0.13, 0.14, 0.28)),
    );
    b.stuffing(
        "chest_tissue",
        "chest",
        axis(Vec3::new(0.0, 0.74, 0.28), Vec3::new(0.11, 0.13, 0.13)),
    );
    b.stuffing(
        "neck_tissue",
        "neck_1",
        along(
            Vec3::new(0.0, 0.93, 0.44),
            Vec3::new(0.0, 1.08, 0.59),
            0.0,
            1.0,
            0.06,
            0.06,
        ),
    );
    for side in Side::BOTH {
        let e = place_ellipsoid(
            side,
            axis(Vec3::new(0.08, 0.74, -0.42), Vec3::new(0.06, 0.10, 0.11)),
        );
        b.stuffing(&format!("haunch{}", side.suffix()), "pelvis", e);
    }
}
