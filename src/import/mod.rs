//! Importing a rigged, animated skin from outside (SPEC §6 `skin: { "gltf": ... }` and
//! `animation: { "gltf": ..., "clip": ... }`).
//!
//! A glTF 2.0 skin is a triangle mesh whose vertices each carry up to four (joint, weight)
//! influences per attribute set, a list of joint *nodes*, and one inverse bind matrix per joint
//! (world -> joint frame at bind time). Animation clips key the local translation, rotation and
//! scale of nodes over time. The renderer's baseline deformation is *linear blend skinning*:
//!
//! ```text
//! x = Σ_j w_j · (global(joint_j) · inverse_bind_j) · x_bind
//! ```
//!
//! - [`gltf`] loads the skinned mesh (primitives merged, then welded by position exactly as the
//!   skin loader welds an OBJ), the joint hierarchy with each node's rest transform, and every
//!   clip.
//! - [`convert`] turns them into sinew's own [`crate::body::Skeleton`] (rest = bind pose),
//!   [`crate::body::Pose`] per clip frame and [`crate::skin::Skin`].
//! - [`clip`] samples a clip at a time `t` (LINEAR, STEP, CUBICSPLINE; rotations slerped).
//! - [`lbs`] evaluates node globals, joint matrices and linear blend skinning: the baseline the
//!   anatomical deformer is compared against, and a way to check an import end to end.
//! - [`gltf::attachments`] reads the unskinned meshes under the joints (antlers, a hat, eyes), which
//!   move rigidly with their joint.
//! - [`appearance`] carries the skin's materials, textures, images and vertex colours
//!   through to the glTF output.
//! - [`dqs`] evaluates dual-quaternion skinning from the same joint matrices: the second
//!   baseline, rigid blends without LBS's collapse under twists.

pub mod appearance;
pub mod clip;
pub mod convert;
pub mod dqs;
pub mod gltf;
pub mod lbs;

pub use self::clip::{Channel, ChannelTarget, Clip, Interpolation, LocalTrs};
pub use self::gltf::attachments::{place, Attachment};
pub use self::gltf::{load_gltf, GltfAsset, Influences, JointNode, PrimitiveRange};
