//! The rig file as written (SPEC §6): plain serde structs, one per JSON object, with the file's
//! own names and units (degrees, names instead of indices). Unknown keys are refused everywhere.
//! Fields with a default in the spec may be left out; they are written out in full on saving,
//! so a saved rig documents every value it uses.
//!
//! These structs check only the JSON shape; what the values mean (names that exist, positive
//! radii, an acyclic hierarchy...) is checked by `rig::validate` with the same item paths.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::model::SkinParams;

/// The whole rig file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFile {
    /// Always `"sinew-rig"`.
    pub format: String,
    /// Always 1.
    pub version: u32,
    /// `skin`: the mesh to deform (an OBJ or a glTF file).
    pub skin: SkinDef,
    /// `segments`: the hierarchy's nodes; a parent may come after its children in the file.
    pub segments: Vec<SegmentDef>,
    /// `bones` (absent: none): ellipsoids or OBJ meshes; at least one bone or stuffing needed.
    #[serde(default)]
    pub bones: Vec<BoneDef>,
    /// `stuffing` (absent: none): generalized-tissue ellipsoids, each moving with a segment.
    #[serde(default)]
    pub stuffing: Vec<StuffingDef>,
    /// `muscles` (absent: none): deformed cylinders between two bones (SPEC §3).
    #[serde(default)]
    pub muscles: Vec<MuscleDef>,
    /// `skin_params`: the springs' and relaxation's constants (SPEC §5); absent: all defaults.
    #[serde(default)]
    pub skin_params: SkinParams,
    /// `animation`: keys or a glTF clip; absent: the rest pose as the only frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationDef>,
}

/// Where the skin comes from: exactly one of `obj` and `gltf`, relative to the rig file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkinDef {
    /// `skin.obj`: path of an OBJ triangle mesh, relative to the rig file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obj: Option<String>,
    /// `skin.gltf`: path of a glTF/GLB whose skinned mesh is the skin (its weights are read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
    /// Extension, `gltf` skins only (SPEC §6 welcomes per-vertex pinning): a bone holds a
    /// vertex only when its joint carries at least this fraction of the vertex's skin weight
    /// (more than none at `0`), counting with it the joints that have no bone of their own and
    /// move with it. Stuffing and muscles stay open to every vertex. Absent: the nearest
    /// component, whatever it is (SPEC §4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bones_by_weights: Option<f32>,
}

/// A node of the hierarchy and its joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentDef {
    /// Unique name; `parent`, components' `segment` and animation keys refer to it.
    pub name: String,
    /// `null` (or absent) for a root.
    #[serde(default)]
    pub parent: Option<String>,
    /// Rest transform in the parent's frame (absent: identity).
    #[serde(default)]
    pub rest: RestDef,
    /// Absent: the joint is free (no limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits_deg: Option<LimitsDef>,
}

/// A segment's rest transform in its parent's frame.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestDef {
    /// Offset from the parent's origin, in skin units (absent: 0).
    #[serde(default)]
    pub translation: [f32; 3],
    /// Euler angles in degrees, intrinsic X then Y then Z (absent: 0).
    #[serde(default)]
    pub rotation_deg: [f32; 3],
}

/// Joint limits per degree of freedom (X, Y, Z), degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsDef {
    /// Lowest angle of each DOF, at most 0 (the rest pose); smaller pose angles are clamped.
    pub min: [f32; 3],
    /// Highest angle of each DOF, at least `min` and 0; larger pose angles are clamped.
    pub max: [f32; 3],
}

/// An ellipsoid in its segment's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipsoidDef {
    /// Centre in the segment's frame, in skin units (absent: the segment's origin).
    #[serde(default)]
    pub center: [f32; 3],
    /// Semi-axes along the ellipsoid's own X, Y, Z, in skin units; each must be positive.
    pub radii: [f32; 3],
    /// Orientation in the segment's frame: Euler degrees, X then Y then Z (absent: 0).
    #[serde(default)]
    pub rotation_deg: [f32; 3],
}

/// A mesh bone: an OBJ placed in its segment's frame by `T(translation) R(rotation) S(scale)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDef {
    /// Path of the bone's OBJ mesh, relative to the rig file.
    pub obj: String,
    /// `T`: offset in the segment's frame, in skin units (absent: 0).
    #[serde(default)]
    pub translation: [f32; 3],
    /// `R`: Euler degrees, intrinsic X then Y then Z (absent: 0).
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    /// `S`: per-axis scale of the OBJ's coordinates, none of them 0 (absent: `[1, 1, 1]`).
    #[serde(default = "ones")]
    pub scale: [f32; 3],
}

fn ones() -> [f32; 3] {
    [1.0; 3]
}

/// A bone: exactly one of `ellipsoid` and `mesh`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoneDef {
    /// Unique among bones and stuffing; muscles' `origins` and `insertions` name it.
    pub name: String,
    /// Name of the segment the bone moves rigidly with.
    pub segment: String,
    /// The bone as an ellipsoid in the segment's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipsoid: Option<EllipsoidDef>,
    /// The bone as an OBJ mesh placed in the segment's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshDef>,
}

/// A piece of generalized tissue: an ellipsoid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuffingDef {
    /// Unique among bones and stuffing; muscles may not attach to stuffing.
    pub name: String,
    /// Name of the segment the stuffing moves rigidly with.
    pub segment: String,
    /// Its shape, in the segment's frame.
    pub ellipsoid: EllipsoidDef,
}

/// A parametric point on a bone (SPEC §2.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttachDef {
    /// Name of the bone (not stuffing) the point is on; it moves with that bone's segment.
    pub bone: String,
    /// Parameters `[u, v, w]` on the bone: ellipsoid `center + R (radii ⊙ at)`, mesh
    /// `bbox_center + bbox_half ⊙ at`.
    pub at: [f32; 3],
}

/// A muscle (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleDef {
    /// The muscle's name, as reports and error paths give it.
    pub name: String,
    /// Exactly two points `o1`, `o2`; their midpoint `O` is where the muscle's axis starts.
    #[serde(deserialize_with = "two_points")]
    pub origins: [AttachDef; 2],
    /// Exactly two points `i1`, `i2` on bones the origins do not use; the axis ends at their
    /// midpoint `I`.
    #[serde(deserialize_with = "two_points")]
    pub insertions: [AttachDef; 2],
    /// Slices `N`, 2 to 1024 (absent: 8); the muscle has `N - 1` sections.
    #[serde(default = "default_slices")]
    pub slices: u32,
    /// Vertices per slice of the drawn mesh (which anchoring measures against), 3 to 1024
    /// (absent: 12).
    #[serde(default = "default_ring")]
    pub ring: u32,
    /// Width at mid-belly (`u = 0.5`, before `scale`): twice the X radius there, in skin units.
    pub belly_width: f32,
    /// Every slice's Y radius over its X radius, in (0, 1] (absent: 0.6).
    #[serde(default = "default_thickness_ratio")]
    pub thickness_ratio: f32,
    /// Per slice `[sx, sy]`; `null` or absent: all 1.
    #[serde(default)]
    pub scale: Option<Vec<[f32; 2]>>,
    /// Per slice `[dx, dy, dz]` in the slice frame; `null` or absent: none.
    #[serde(default)]
    pub offset: Option<Vec<[f32; 3]>>,
    /// Per slice twist about the axis, degrees; `null` or absent: none.
    #[serde(default)]
    pub twist_deg: Option<Vec<f32>>,
    /// `γ`: interior slices scale by `(L0 / L)^(γ/2)`; 1 (absent) keeps the volume, 0 is off,
    /// at most 10.
    #[serde(default = "default_volume_exponent")]
    pub volume_exponent: f32,
}

/// Reads exactly two attachment points, saying so when there are more (serde's fixed-size
/// arrays report extra elements as "trailing characters").
fn two_points<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[AttachDef; 2], D::Error> {
    let v: Vec<AttachDef> = Deserialize::deserialize(d)?;
    let n = v.len();
    v.try_into().map_err(|_| {
        serde::de::Error::custom(format!(
            "{n} points given; a muscle has exactly 2 origins and 2 insertions"
        ))
    })
}

fn default_slices() -> u32 {
    8
}
fn default_ring() -> u32 {
    12
}
fn default_thickness_ratio() -> f32 {
    0.6
}
fn default_volume_exponent() -> f32 {
    1.0
}

/// `"linear"` or `"smooth"` (Catmull-Rom; `"catmull-rom"` is read as a synonym).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InterpolationDef {
    /// `"linear"`: straight lines between neighbouring keys (the default).
    #[default]
    Linear,
    /// `"smooth"`: a Catmull-Rom spline through the keys.
    #[serde(alias = "catmull-rom")]
    Smooth,
}

/// The animation: either `keys` in the file, or a `clip` of a glTF file (`gltf`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDef {
    /// Frames per second: frame k is the pose at time k / fps.
    #[serde(default = "default_fps")]
    pub fps: f32,
    /// How poses between `keys` are made (absent: `"linear"`).
    #[serde(default)]
    pub interpolation: InterpolationDef,
    /// Whether time wraps from the last key back to the first.
    #[serde(default)]
    pub looping: bool,
    /// Keyframes in increasing time order; give either these or `gltf`, not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keys: Option<Vec<KeyDef>>,
    /// Path of a glTF whose clip `clip` is played, relative to the rig file (may be the skin's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
    /// Name of the glTF animation to play: required with `gltf`, refused without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip: Option<String>,
}

fn default_fps() -> f32 {
    24.0
}

/// One keyframe: joint angles (degrees) and translation offsets by segment name. Segments not
/// named are at rest (zero) in this key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyDef {
    /// The key's time in seconds: 0 or more, and after the previous key's.
    pub time: f32,
    /// Joint angles `(a, b, c)` in degrees by segment name, clamped to the segment's limits.
    #[serde(
        default,
        deserialize_with = "unique_names",
        skip_serializing_if = "BTreeMap::is_empty"
    )]
    pub angles_deg: BTreeMap<String, [f32; 3]>,
    /// Translation offsets in skin units by segment name, after the rest transform (a root's
    /// moves the whole body).
    #[serde(
        default,
        deserialize_with = "unique_names",
        skip_serializing_if = "BTreeMap::is_empty"
    )]
    pub translations: BTreeMap<String, [f32; 3]>,
}

/// Reads a name -> value object, refusing a name given twice (a plain map would keep the last
/// one silently).
fn unique_names<'de, D, T>(d: D) -> Result<BTreeMap<String, T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct Names<T>(std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for Names<T> {
        type Value = BTreeMap<String, T>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object from segment names to [x, y, z]")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some(name) = map.next_key::<String>()? {
                if out.contains_key(&name) {
                    return Err(serde::de::Error::custom(format!(
                        "segment \"{name}\" is given twice"
                    )));
                }
                let value = map.next_value()?;
                out.insert(name, value);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Names(std::marker::PhantomData))
}
