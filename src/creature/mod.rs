//! The built-in creature of `sinew demo`: a four-legged animal made entirely by the project —
//! anatomy, skin and a trot — so the deformer can be shown and tested with no files at all.
//!
//! - [`anatomy`]: 26 segments (pelvis as root, spine, chest, neck, head, tail, and four legs of
//!   four segments each), an ellipsoid bone along every segment, stuffing in the barrel, chest,
//!   neck and haunches, and seven muscles per side across shoulders, elbows, hips, stifles and
//!   hocks.
//! - [`skin`]: the skin is *not* derived from those components. It is an implicit surface of
//!   its own (a smooth union of tapered capsules and ellipsoids with its own radii, modelled
//!   over the same joint positions, as an artist would model around a skeleton), polygonized
//!   by marching tetrahedra into a closed, one-piece mesh with everything inside it.
//! - [`trot`]: one looping stride, diagonal legs in phase.
//!
//! The creature is about 1 unit tall at the withers, stands on `y = 0` and faces +Z, with its
//! left side toward +X. Everything is deterministic: the same resolution gives the same skin,
//! bit for bit, on any machine and thread count.

pub mod anatomy;
pub mod skin;
pub mod trot;

use crate::animation::Animation;
use crate::body::Body;
use crate::error::{Error, Result};
use crate::model::SkinParams;
use crate::skin::{EdgeWeights, Skin};

/// Smallest and largest accepted `resolution` (target skin vertex count).
pub const MIN_RESOLUTION: usize = 1_000;
/// Largest accepted `resolution`: 20 million skin vertices.
pub const MAX_RESOLUTION: usize = 20_000_000;

/// The built-in creature: its body, its skin at rest (over that body), the trot and skin
/// parameters that suit it.
#[derive(Clone, Debug)]
pub struct Creature {
    /// The anatomy of [`anatomy::body`]: 26 segments, ellipsoid bones, stuffing and muscles.
    pub body: Body,
    /// The polygonized implicit skin at rest, welded into a spring network.
    pub skin: Skin,
    /// One looping trot stride ([`trot::trot`]).
    pub animation: Animation,
    /// Skin parameters tuned for this skin ([`params`] at its extent).
    pub params: SkinParams,
    /// The polygonizer's cell size the skin was made with (skin units).
    pub cell: f32,
}

impl Creature {
    /// The creature with a skin of about `resolution` vertices. The resolution is clamped to
    /// `[MIN_RESOLUTION, MAX_RESOLUTION]`; below a few thousand vertices the skin may come out
    /// with more vertices than asked, since the grid must stay fine enough for the thinnest
    /// parts (see `skin::max_cell`).
    pub fn new(resolution: usize) -> Creature {
        let r = resolution.clamp(MIN_RESOLUTION, MAX_RESOLUTION);
        // In range, the creature's own shape and box always polygonize.
        Creature::try_new(r)
            .unwrap_or_else(|e| unreachable!("built-in creature at resolution {r}: {e}"))
    }

    /// As [`Creature::new`], but a resolution out of range is an error instead of clamped.
    pub fn try_new(resolution: usize) -> Result<Creature> {
        if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&resolution) {
            return Err(Error::input(
                "creature: resolution",
                format!("{resolution} vertices is outside [{MIN_RESOLUTION}, {MAX_RESOLUTION}]"),
            ));
        }
        let body = anatomy::body();
        let shape = skin::SkinShape::new();
        let (vertices, triangles, cell) = skin::polygonize(&shape, resolution)?;
        let skin = Skin::new(&vertices, &triangles);
        let animation = trot::trot(&body.skeleton);
        let params = params(skin.extent());
        Ok(Creature {
            body,
            skin,
            animation,
            params,
            cell,
        })
    }
}

/// Skin parameters for the creature whose skin is `extent` across (its box's diagonal): the defaults of the rig file (64 Jacobi iterations,
/// compress ratio 0.5, no prestretch, so the rest skin is a fixed point), with uniform edge
/// weights. Area weights are a poor fit for a marching-tetrahedra mesh: its triangles range from
/// slivers to fat ones, and area over rest length squared spreads over four orders of magnitude,
/// so a few very short edges would take most of the weight and leave the typical spring weaker
/// than its anchor.
pub fn params(extent: f32) -> SkinParams {
    SkinParams {
        edge_weights: EdgeWeights::Uniform,
        // Compressed skin pushes back weakly (the paper's "pull harder than push"): where a
        // flexing joint folds skin together it gives way instead of buckling into wrinkles.
        compress_ratio: 0.1,
        // Soften the anchors along the seams where leg skin meets trunk skin, so that the
        // springs spread the shear of a bending joint instead of creasing (see `seams`).
        seam_band: 0.12,
        seam_stiffness: 0.05,
        // And blend the anchors across the seams (`anchor`), so that they do not jump there:
        // the creases behind the shoulders and at the elbows and stifles go. Wider bands start
        // to pull leg skin toward the trunk's lumps.
        blend_band: 0.05,
        volume_projections: crate::fit::VOLUME_PROJECTIONS,
        // Skin–skin contact as a fitted rig has it (`skin::contact`): the legs' skin against
        // the belly's and the neck's against the chest's as the creature trots.
        contact_steps: crate::fit::CONTACT_STEPS,
        contact_thickness: crate::fit::CONTACT_THICKNESS_FRACTION * extent,
        ..SkinParams::default()
    }
}
