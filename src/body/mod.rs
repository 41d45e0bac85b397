//! The anatomy under the skin (SPEC §2–§3): a segment hierarchy, rigid components attached to
//! segments (ellipsoid bones, mesh bones, ellipsoid stuffing), and muscles that stretch between
//! two bones and change shape as the joints between them move.
//!
//! Components are numbered in one global order used everywhere (anchoring reports, the GPU's
//! component transform table): bones in file order, then stuffing, then muscles.

pub mod muscle;
pub mod skeleton;

use glam::{Affine3A, Quat, Vec3};

pub use muscle::{Attachment, Muscle, MuscleRest, TriAffine};
pub use skeleton::{Clamp, Pose, Segment, Skeleton};

/// Whether an ellipsoid stands for bone or for generalized tissue; same geometry either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TissueKind {
    /// An entry of the rig file's `bones`; counted in `Body::bone_count`, stored first.
    Bone,
    /// An entry of the rig file's `stuffing` (generalized tissue), stored after the bones.
    Stuffing,
}

/// An ellipsoid fixed in a segment's frame: `p = center + rotation * (radii ⊙ unit_sphere)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Centre in the segment frame, skin units (the rig file's `ellipsoid.center`).
    pub center: Vec3,
    /// Orientation of the principal axes in the segment frame (from `rotation_deg`, XYZ Euler).
    pub rotation: Quat,
    /// Semi-axis lengths along the rotated X, Y, Z axes, skin units (`ellipsoid.radii`).
    pub radii: Vec3,
}

impl Ellipsoid {
    /// Maps unit-sphere parameters into the segment frame: `T(center) R(rotation) S(radii)`.
    /// Its inverse gives an ellipsoid's virtual-anchor parameters.
    pub fn local_transform(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.radii, self.rotation, self.center)
    }
}

/// A triangle-mesh bone. Vertices are already placed in the segment frame (the file's
/// translation, rotation and scale applied at load); the bounding box is of those vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshBone {
    /// Vertices in the segment frame (from a rig: its OBJ's, with `translation`, `rotation_deg`
    /// and `scale` applied).
    pub vertices: Vec<Vec3>,
    /// Triangles as 0-based indices into `vertices` (a rig's OBJ faces, in file order).
    pub triangles: Vec<[u32; 3]>,
    /// Centre of the vertices' axis-aligned bounding box, in the segment frame.
    pub bbox_center: Vec3,
    /// Half-extents of that box (each > 0, see `new`); parameter ±1 reaches its faces.
    pub bbox_half: Vec3,
}

impl MeshBone {
    /// Builds a mesh bone from vertices already in the segment frame, computing its box.
    /// Zero-thickness axes of the box get a tiny half-extent so parameters stay finite.
    pub fn new(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> MeshBone {
        let (lo, hi) = vertices.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        let center = (lo + hi) * 0.5;
        let half = ((hi - lo) * 0.5).max(Vec3::splat(1e-6 * (hi - lo).length().max(1e-6)));
        MeshBone {
            vertices,
            triangles,
            bbox_center: center,
            bbox_half: half,
        }
    }

    /// Maps box parameters (`[-1,1]^3` spans the box) into the segment frame:
    /// `T(bbox_center) S(bbox_half)`. Its inverse gives a mesh bone's virtual-anchor parameters.
    pub fn local_transform(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.bbox_half, Quat::IDENTITY, self.bbox_center)
    }
}

/// The shape of a rigid component.
#[derive(Clone, Debug, PartialEq)]
pub enum RigidShape {
    /// An analytic ellipsoid (any stuffing, or a bone with `ellipsoid` in the rig file).
    Ellipsoid(Ellipsoid),
    /// A triangle-mesh bone loaded from an OBJ (a bone with `mesh` in the rig file).
    Mesh(MeshBone),
}

/// A bone or a piece of stuffing: a shape that moves rigidly with one segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Rigid {
    /// The component's name from the rig file; reports and muscle attachments use it.
    pub name: String,
    /// Bone or stuffing: which rig-file list it came from.
    pub kind: TissueKind,
    /// Index in `Skeleton::segments` of the segment it moves with (body order, not file order).
    pub segment: usize,
    /// Its geometry, fixed in that segment's frame.
    pub shape: RigidShape,
}

impl Rigid {
    /// Component parameters -> segment frame.
    pub fn local_transform(&self) -> Affine3A {
        match &self.shape {
            RigidShape::Ellipsoid(e) => e.local_transform(),
            RigidShape::Mesh(m) => m.local_transform(),
        }
    }

    /// The point named by parametric coordinates `at` (SPEC §2.3), in the segment frame.
    /// For both shapes this is `local_transform * at`.
    pub fn parametric_point(&self, at: Vec3) -> Vec3 {
        self.local_transform().transform_point3(at)
    }
}

/// What a component is, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentKind {
    /// A rigid bone (ellipsoid or mesh), component index below `Body::bone_count`.
    Bone,
    /// A rigid stuffing ellipsoid, after the bones in `Body::rigids`.
    Stuffing,
    /// A muscle, numbered after all rigid components.
    Muscle,
}

impl ComponentKind {
    /// The lowercase name written in reports: `"bone"`, `"stuffing"` or `"muscle"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ComponentKind::Bone => "bone",
            ComponentKind::Stuffing => "stuffing",
            ComponentKind::Muscle => "muscle",
        }
    }
}

/// The whole anatomy. `rigids` holds bones first, then stuffing (`bone_count` of them are bones).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Body {
    /// The segment hierarchy every component hangs from.
    pub skeleton: Skeleton,
    /// Rigid components: bones in file order, then stuffing; indices are component numbers.
    pub rigids: Vec<Rigid>,
    /// How many leading entries of `rigids` are bones (the rig file's `bones` count).
    pub bone_count: usize,
    /// Muscles in file order; muscle `m` is component `rigids.len() + m`.
    pub muscles: Vec<Muscle>,
}

impl Body {
    /// Number of components (rigid, then muscles).
    pub fn component_count(&self) -> usize {
        self.rigids.len() + self.muscles.len()
    }

    /// Name of component `c` in the global order (rigid, then muscles); panics past the end.
    pub fn component_name(&self, c: usize) -> &str {
        if c < self.rigids.len() {
            &self.rigids[c].name
        } else {
            &self.muscles[c - self.rigids.len()].name
        }
    }

    /// Whether component `c` (global order) is a bone, stuffing or a muscle.
    pub fn component_kind(&self, c: usize) -> ComponentKind {
        if c < self.rigids.len() {
            match self.rigids[c].kind {
                TissueKind::Bone => ComponentKind::Bone,
                TissueKind::Stuffing => ComponentKind::Stuffing,
            }
        } else {
            ComponentKind::Muscle
        }
    }

    /// The bones alone: the first `bone_count` rigid components (stuffing excluded).
    pub fn bones(&self) -> &[Rigid] {
        &self.rigids[..self.bone_count]
    }

    /// Index of the first bone named `name` (also its component number); `None` if no bone
    /// has that name (stuffing is not searched).
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        self.bones().iter().position(|b| b.name == name)
    }

    /// Per rigid component, the map from its parameters to world space for the given segment
    /// world transforms: `segment world * component local transform`.
    pub fn rigid_world(&self, segment_world: &[Affine3A]) -> Vec<Affine3A> {
        self.rigids
            .iter()
            .map(|r| segment_world[r.segment] * r.local_transform())
            .collect()
    }

    /// Builds an attachment on bone `bone` at parameters `at`, resolved into its segment frame.
    pub fn attachment(&self, bone: usize, at: Vec3) -> Attachment {
        let b = &self.rigids[bone];
        Attachment {
            bone,
            at,
            segment: b.segment,
            local: b.parametric_point(at),
        }
    }
}
