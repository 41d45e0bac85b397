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
    pub skin: SkinDef,
    pub segments: Vec<SegmentDef>,
    #[serde(default)]
    pub bones: Vec<BoneDef>,
    #[serde(default)]
    pub stuffing: Vec<StuffingDef>,
    #[serde(default)]
    pub muscles: Vec<MuscleDef>,
    #[serde(default)]
    pub skin_params: SkinParams,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationDef>,
}

/// Where the skin comes from: exactly one of `obj` and `gltf`, relative to the rig file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkinDef {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obj: Option<String>,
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
    pub name: String,
    /// `null` (or absent) for a root.
    #[serde(default)]
    pub parent: Option<String>,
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
    #[serde(default)]
    pub translation: [f32; 3],
    #[serde(default)]
    pub rotation_deg: [f32; 3],
}

/// Joint limits per degree of freedom (X, Y, Z), degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsDef {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// An ellipsoid in its segment's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipsoidDef {
    #[serde(default)]
    pub center: [f32; 3],
    pub radii: [f32; 3],
    #[serde(default)]
    pub rotation_deg: [f32; 3],
}

/// A mesh bone: an OBJ placed in its segment's frame by `T(translation) R(rotation) S(scale)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDef {
    pub obj: String,
    #[serde(default)]
    pub translation: [f32; 3],
    #[serde(default)]
    pub rotation_deg: [f32; 3],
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
    pub name: String,
    pub segment: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipsoid: Option<EllipsoidDef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshDef>,
}

/// A piece of generalized tissue: an ellipsoid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuffingDef {
    pub name: String,
    pub segment: String,
    pub ellipsoid: EllipsoidDef,
}

/// A parametric point on a bone (SPEC §2.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttachDef {
    pub bone: String,
    pub at: [f32; 3],
}

/// A muscle (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleDef {
    pub name: String,
    #[serde(deserialize_with = "two_points")]
    pub origins: [AttachDef; 2],
    #[serde(deserialize_with = "two_points")]
    pub insertions: [AttachDef; 2],
    #[serde(default = "default_slices")]
    pub slices: u32,
    #[serde(default = "default_ring")]
    pub ring: u32,
    pub belly_width: f32,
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
    #[default]
    Linear,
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
    #[serde(default)]
    pub interpolation: InterpolationDef,
    /// Whether time wraps from the last key back to the first.
    #[serde(default)]
    pub looping: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keys: Option<Vec<KeyDef>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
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
    pub time: f32,
    #[serde(
        default,
        deserialize_with = "unique_names",
        skip_serializing_if = "BTreeMap::is_empty"
    )]
    pub angles_deg: BTreeMap<String, [f32; 3]>,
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
