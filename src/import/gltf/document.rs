//! Opening a glTF file: its JSON document and its binary buffers.
//!
//! A `.gltf` is JSON whose buffers live in side files or `data:` URIs; a `.glb` packs the same
//! JSON and one binary chunk into a single file. Either way the JSON is parsed first *without*
//! validation, so that required extensions can be judged (refused when they change how geometry
//! is stored, dropped with a warning when they only concern materials), then validated into a
//! [`::gltf::Document`]. Each buffer is then loaded and checked to hold as many bytes as it
//! declares, so that later accessor reads stay inside it.

use std::path::Path;

use super::super::appearance::AppearanceJson;
use crate::error::{Error, Result};

/// Required extensions that only concern materials, textures or lights: geometry, skinning and
/// animation read the same without them, so a file that requires them still loads (warned).
const HARMLESS_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_clearcoat",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_iridescence",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
    "KHR_texture_basisu",
    "KHR_texture_transform",
    "EXT_texture_webp",
    "MSFT_texture_dds",
];

/// The file's validated document, its materials' JSON and the GLB binary chunk (if any).
pub(super) struct Opened {
    /// The validated document.
    pub doc: ::gltf::Document,
    /// The JSON the appearance reader needs, taken before validation.
    pub look: AppearanceJson,
    /// The GLB binary chunk, for a buffer whose source is `Bin`.
    pub blob: Option<Vec<u8>>,
}

/// Reads and parses the file, judges its required extensions and validates the document.
pub(super) fn open_document(path: &Path, file: &str, warnings: &mut Vec<String>) -> Result<Opened> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;

    let raw = ::gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| Error::input(file, format!("not a readable glTF 2.0 file: {e}")))?;
    let blob = raw.blob;
    let mut root = raw.document.into_json();

    // Required extensions: refuse the ones that change how geometry or animation is stored,
    // drop the harmless ones so the validator accepts the file.
    for (i, ext) in root.extensions_required.iter().enumerate() {
        if !HARMLESS_EXTENSIONS.contains(&ext.as_str()) {
            return Err(Error::input(
                format!("{file}: extensionsRequired[{i}]"),
                format!(
                    "the file requires extension {ext}, which sinew does not support \
                     (re-export without it, e.g. without mesh compression or quantization)"
                ),
            ));
        }
        warnings.push(format!("extension {ext} (materials/textures only) ignored"));
    }
    root.extensions_required.clear();
    let look = AppearanceJson::of(&root);
    let doc = ::gltf::Document::from_json(root).map_err(|e| validation_error(file, e))?;
    Ok(Opened { doc, look, blob })
}

/// The validator's first problem (and a few more) as an error at its JSON path.
fn validation_error(file: &str, e: ::gltf::Error) -> Error {
    match e {
        ::gltf::Error::Validation(list) if !list.is_empty() => {
            let (path, err) = &list[0];
            let more = match list.len() {
                1 => String::new(),
                n => format!(
                    " (and {} more problems, e.g. {})",
                    n - 1,
                    list[1..]
                        .iter()
                        .take(3)
                        .map(|(p, e)| format!("{p}: {e}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
            };
            Error::input(
                format!("{file}: {path}"),
                format!("invalid glTF: {err}{more}"),
            )
        }
        e => Error::input(file, format!("invalid glTF: {e}")),
    }
}

/// Every buffer's bytes, in file order, each at least as long as it declares (side files are
/// looked up next to the file, in `base`).
pub(super) fn load_buffers(
    doc: &::gltf::Document,
    base: Option<&Path>,
    mut blob: Option<Vec<u8>>,
    file: &str,
) -> Result<Vec<Vec<u8>>> {
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in doc.buffers() {
        let loc = format!("{file}: buffers[{}]", buffer.index());
        let what = match buffer.source() {
            ::gltf::buffer::Source::Bin => "the GLB binary chunk".to_string(),
            ::gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                "its embedded data".to_string()
            }
            ::gltf::buffer::Source::Uri(uri) => format!("\"{uri}\""),
        };
        let data = ::gltf::buffer::Data::from_source_and_blob(buffer.source(), base, &mut blob)
            .map_err(|e| Error::input(&loc, format!("cannot load {what}: {e}")))?;
        if data.len() < buffer.length() {
            return Err(Error::input(
                &loc,
                format!(
                    "{what} holds {} bytes but the buffer declares {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data.0);
    }
    Ok(buffers)
}
