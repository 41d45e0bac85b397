//! `sinew bench` (SPEC §9). (Being written.)

use std::path::Path;

use crate::error::{Error, Result};

pub fn run(_sizes: &str, _iterations: u32, _report: Option<&Path>, _force: bool) -> Result<()> {
    Err(Error::Runtime("sinew bench: not built yet".into()))
}
