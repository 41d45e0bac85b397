//! Writing results: every file is written whole or not at all and an existing file is
//! replaced only when the caller says so (`io::write_atomic`).

pub mod attachments;
pub mod gltf_anim;
pub mod surface;
