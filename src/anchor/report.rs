//! What anchoring returns ([`Anchoring`]) and the `sinew anchor` report (SPEC §7): per
//! component, the vertices it holds and the farthest of them; the vertices whose muscle solve
//! failed; those re-anchored off an ill-conditioned muscle anchor; those far from every
//! component (most likely skin with no anatomy under it); and how many blend across a seam.
//! [`tally_results`] folds the per-vertex results into it in vertex order, so the report is
//! the same for any thread count.

use glam::Vec3;
use serde::{Serialize, Serializer};

use crate::body::{Body, ComponentKind};
use crate::layout::VertexAnchor;

use super::components::Components;
use super::search::VertexResult;

/// A vertex farther than this fraction of the skin's extent from every component is "far":
/// most likely a skin part with no anatomy under it.
pub const FAR_FRACTION: f32 = 0.1;

/// The anchors of a skin and what anchoring found.
#[derive(Clone, Debug, PartialEq)]
pub struct Anchoring {
    /// Per vertex, its virtual anchor: what the forward map reads.
    pub anchors: Vec<VertexAnchor>,
    /// Per vertex, its *anchor*: the nearest point of its nearest component, in that
    /// component's parameters, encoded like a virtual anchor (so `cpu::forward_map` of these
    /// gives the anchor points at any pose, for display). For an ellipsoid that contains the
    /// vertex the nearest point of the solid is the vertex itself.
    pub surface: Vec<VertexAnchor>,
    /// Per vertex, the virtual anchor on its blend partner and the weight of that one (0: no
    /// partner, and the entry repeats `anchors`). See the module docs.
    pub blend_anchors: Vec<VertexAnchor>,
    /// Per vertex, the blend weight `β` of `blend_anchors`, in `[0, 0.5]`; 0: no partner.
    pub blend_weights: Vec<f32>,
    /// Per vertex, its nearest component and the distance to it.
    pub component: Vec<u32>,
    /// Per vertex, the distance to the surface of `component` in skin units (0 inside an
    /// ellipsoid's solid).
    pub distance: Vec<f32>,
    /// What `sinew anchor` prints, tallied from the per-vertex results above.
    pub report: AnchorReport,
}

/// The `sinew anchor` report (SPEC §7).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnchorReport {
    /// Welded skin vertices anchored (a skin file's duplicates along a seam count once).
    pub vertices: usize,
    /// Per component in the global order: vertices it holds and their largest distance.
    pub components: Vec<ComponentReport>,
    /// Vertices whose tri-affine solve failed, with the fallback used.
    pub failures: Vec<AnchorFailure>,
    /// Vertices nearest to a muscle whose anchor there would be ill-conditioned, anchored to
    /// a rigid component of the muscle's instead.
    pub reanchored: Vec<Reanchored>,
    /// How many vertices lie far from every component, and the farthest one.
    pub far: FarReport,
    /// Vertices that blend toward a second component across a seam (`blend_band`).
    pub blended: usize,
}

/// One component's line of the report: its name and kind, the vertices it holds, how far.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentReport {
    /// The component's name in the rig file (`bones[i].name`, `stuffing[i].name`, …).
    pub name: String,
    /// Bone, stuffing or muscle; written to JSON as `ComponentKind::as_str` (`"bone"`, …).
    #[serde(serialize_with = "kind_name")]
    pub kind: ComponentKind,
    /// Vertices whose nearest component this is (including those listed in `failures` and
    /// `reanchored`, whose anchors are on a rigid component instead).
    pub vertices: usize,
    /// The largest distance from one of them to this component (0 without vertices).
    pub max_distance: f32,
}

/// A vertex nearest to a muscle whose `F_k(s, t, u) = x` converged in no section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnchorFailure {
    /// The welded skin vertex's index.
    pub vertex: usize,
    /// The muscle's component index.
    pub component: usize,
    /// The smallest residual `|F_k(s, t, u) - x|` reached, in skin units.
    pub error: f32,
    /// What the vertex was anchored to instead.
    pub fallback: String,
}

/// A vertex whose muscle anchor would amplify rounding by more than
/// [`MAX_AMPLIFICATION`](super::MAX_AMPLIFICATION).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reanchored {
    /// The welded skin vertex's index.
    pub vertex: usize,
    /// The muscle's component index, and the amplification its anchor would have had.
    pub muscle: usize,
    /// `amplification(s, t, u)` of the rejected muscle anchor: above `MAX_AMPLIFICATION`.
    pub amplification: f32,
    /// The rigid component that holds the vertex instead: the nearest of those on the muscle's
    /// origin and insertion segments that may hold it (any rigid one that may, when none of
    /// those may).
    pub component: usize,
}

/// Vertices far from every component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FarReport {
    /// `FAR_FRACTION` x the skin's extent.
    pub threshold: f32,
    /// Vertices farther than `threshold` from every component.
    pub count: usize,
    /// The largest nearest-component distance over all vertices, and its (lowest) vertex.
    pub worst_distance: f32,
    /// The vertex at `worst_distance` (the lowest index on a tie); `None` for an empty skin.
    pub worst_vertex: Option<usize>,
}

fn kind_name<S: Serializer>(kind: &ComponentKind, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(kind.as_str())
}

/// Tallies the per-vertex results into the report's per-component, failure, re-anchoring and
/// far-vertex entries, in vertex order.
pub(super) fn tally_results(
    body: &Body,
    components: &Components,
    positions: &[Vec3],
    results: &[VertexResult],
) -> (
    Vec<ComponentReport>,
    Vec<AnchorFailure>,
    Vec<Reanchored>,
    FarReport,
) {
    let mut report_components: Vec<ComponentReport> = (0..body.component_count())
        .map(|c| ComponentReport {
            name: body.component_name(c).to_string(),
            kind: body.component_kind(c),
            vertices: 0,
            max_distance: 0.0,
        })
        .collect();
    let mut failures = Vec::new();
    let mut reanchored = Vec::new();
    let extent = crate::skin::bounding_box(positions)
        .map(|(lo, hi)| (hi - lo).length())
        .unwrap_or(0.0);
    let mut far = FarReport {
        threshold: FAR_FRACTION * extent,
        count: 0,
        worst_distance: 0.0,
        worst_vertex: None,
    };
    for (i, r) in results.iter().enumerate() {
        let c = &mut report_components[r.component as usize];
        c.vertices += 1;
        c.max_distance = c.max_distance.max(r.distance);
        if r.distance > far.threshold {
            far.count += 1;
        }
        if far.worst_vertex.is_none() || r.distance > far.worst_distance {
            far.worst_distance = r.distance;
            far.worst_vertex = Some(i);
        }
        if let Some((amplification, component)) = r.reanchored {
            reanchored.push(Reanchored {
                vertex: i,
                muscle: r.component as usize,
                amplification,
                component: component as usize,
            });
        }
        if let Some(error) = r.failure {
            let bone = components.origin_bone(r.component as usize);
            failures.push(AnchorFailure {
                vertex: i,
                component: r.component as usize,
                error,
                fallback: format!(
                    "rigid on bone \"{}\" (component {bone}), the first origin bone of muscle \"{}\"",
                    body.component_name(bone),
                    body.component_name(r.component as usize)
                ),
            });
        }
    }

    (report_components, failures, reanchored, far)
}
