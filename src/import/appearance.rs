//! How a glTF skin looks, carried from the input to the glTF output unchanged: its materials
//! (with their textures, samplers and images), which material each primitive uses, and the
//! vertex colours (`COLOR_0`). The texture coordinates are read with the geometry
//! (`GltfAsset::source_texcoords`).
//!
//! sinew deforms positions only, so the look is data passed through: materials, textures and
//! samplers are copied as the file wrote them (their extensions too), and every image is
//! carried as bytes — from a buffer view, a data URI or a file beside the glTF — so that the
//! output `.glb` is self-contained and opens in a DCC tool as the user's character.

use std::path::Path;

use gltf::mesh::Semantic;

/// One image of the file.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageData {
    /// The encoded image (PNG, JPEG, ...), to be embedded.
    Bytes {
        /// The image's glTF `name`, if it has one.
        name: Option<String>,
        /// The file's `mimeType`, else the data URI's, else sniffed (`image/png` or `image/jpeg`).
        mime_type: String,
        /// The encoded file, read from a buffer view, a base64 data URI or a file.
        bytes: Vec<u8>,
    },
    /// An image that could not be read (a missing file): its URI as written, kept so that
    /// texture indices still hold; the loader warned about it.
    Unread {
        /// The image's glTF `name`, if it has one.
        name: Option<String>,
        /// The `uri` as written (not percent-decoded); empty for an unreadable buffer view.
        uri: String,
    },
}

/// The materials of the file and how the skinned mesh uses them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Appearance {
    /// The file's `materials`, `textures` and `samplers` arrays as JSON, indices unchanged.
    pub materials: Vec<serde_json::Value>,
    /// The file's `textures` array as JSON (each names a sampler and an image by index).
    pub textures: Vec<serde_json::Value>,
    /// The file's `samplers` array as JSON (filters and wrap modes).
    pub samplers: Vec<serde_json::Value>,
    /// The file's `images`, in order (textures index them).
    pub images: Vec<ImageData>,
    /// The file's `extensionsUsed` that concern materials and textures.
    pub extensions_used: Vec<String>,
    /// Per primitive of the skinned mesh (the order of `GltfAsset::primitives`), its material.
    pub primitive_materials: Vec<Option<usize>>,
    /// `COLOR_0` as RGBA of every merged (unwelded) vertex, when any primitive has it
    /// (primitives without it are white, glTF's default).
    pub colors: Option<Vec<[f32; 4]>>,
}

/// The JSON parts of [`Appearance`], taken from the document before it is validated.
pub struct AppearanceJson {
    materials: Vec<serde_json::Value>,
    textures: Vec<serde_json::Value>,
    samplers: Vec<serde_json::Value>,
    extensions_used: Vec<String>,
}

impl AppearanceJson {
    /// Copies the document's `materials`, `textures` and `samplers` (empty where they do not
    /// serialize) and the `extensionsUsed` the output keeps (materials, textures, lights).
    pub fn of(root: &gltf::json::Root) -> AppearanceJson {
        let values = |v: serde_json::Result<serde_json::Value>| match v {
            Ok(serde_json::Value::Array(a)) => a,
            _ => Vec::new(),
        };
        AppearanceJson {
            materials: values(serde_json::to_value(&root.materials)),
            textures: values(serde_json::to_value(&root.textures)),
            samplers: values(serde_json::to_value(&root.samplers)),
            extensions_used: root
                .extensions_used
                .iter()
                .filter(|e| is_look_extension(e))
                .cloned()
                .collect(),
        }
    }
}

/// Extensions about materials and textures (what the output keeps declaring).
fn is_look_extension(name: &str) -> bool {
    [
        "KHR_materials_",
        "KHR_texture_",
        "EXT_texture_",
        "KHR_lights_",
    ]
    .iter()
    .any(|p| name.starts_with(p))
}

/// Reads the images' bytes, the primitives' materials and the vertex colours of `mesh`.
/// `base` is the glTF's directory (for image files); what cannot be read is warned about.
pub fn read_appearance<'s>(
    json: AppearanceJson,
    doc: &gltf::Document,
    mesh: &gltf::Mesh,
    get: &(impl Fn(gltf::Buffer) -> Option<&'s [u8]> + Clone),
    base: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Appearance {
    let images = doc
        .images()
        .map(|image| read_image(&image, get, base, warnings))
        .collect();
    let prims: Vec<_> = mesh.primitives().collect();
    let any_color = prims.iter().any(|p| p.get(&Semantic::Colors(0)).is_some());
    let colors = any_color.then(|| {
        let mut all = Vec::new();
        for p in &prims {
            let n = p.get(&Semantic::Positions).map_or(0, |a| a.count());
            let read: Option<Vec<[f32; 4]>> = p
                .reader(get.clone())
                .read_colors(0)
                .map(|c| c.into_rgba_f32().collect());
            match read {
                Some(c) if c.len() == n => all.extend(c),
                other => {
                    if other.is_some() {
                        warnings.push(format!(
                            "meshes[{}].primitives[{}].attributes.COLOR_0: unreadable or of the wrong count; white used",
                            mesh.index(),
                            p.index()
                        ));
                    }
                    all.extend(std::iter::repeat_n([1.0; 4], n));
                }
            }
        }
        all
    });
    Appearance {
        materials: json.materials,
        textures: json.textures,
        samplers: json.samplers,
        images,
        extensions_used: json.extensions_used,
        primitive_materials: prims.iter().map(|p| p.material().index()).collect(),
        colors,
    }
}

fn read_image<'s>(
    image: &gltf::Image,
    get: &impl Fn(gltf::Buffer) -> Option<&'s [u8]>,
    base: Option<&Path>,
    warnings: &mut Vec<String>,
) -> ImageData {
    let name = image.name().map(str::to_string);
    let (bytes, mime, uri) = match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            let bytes = get(view.buffer())
                .and_then(|b| b.get(view.offset()..view.offset() + view.length()))
                .map(<[u8]>::to_vec);
            (bytes, Some(mime_type.to_string()), None)
        }
        gltf::image::Source::Uri { uri, mime_type } => {
            let bytes = if let Some(rest) = uri.strip_prefix("data:") {
                rest.split_once(";base64,")
                    .and_then(|(_, b64)| base64::decode(b64).ok())
            } else {
                let file = base.unwrap_or(Path::new(".")).join(percent_decode(uri));
                std::fs::read(file).ok()
            };
            let mime = mime_type.map(str::to_string).or_else(|| {
                uri.strip_prefix("data:")
                    .and_then(|r| r.split_once(';'))
                    .map(|(m, _)| m.to_string())
            });
            (bytes, mime, Some(uri.to_string()))
        }
    };
    match bytes {
        Some(bytes) => {
            let mime_type = mime
                .filter(|m| !m.is_empty())
                .unwrap_or_else(|| sniff_mime(&bytes).to_string());
            ImageData::Bytes {
                name,
                mime_type,
                bytes,
            }
        }
        None => {
            let uri = uri.unwrap_or_default();
            warnings.push(format!(
                "images[{}] (\"{uri}\") cannot be read; the output refers to it by URI, as the input does",
                image.index()
            ));
            ImageData::Unread { name, uri }
        }
    }
}

/// The MIME type glTF allows for images, from their first bytes (PNG, else JPEG).
fn sniff_mime(bytes: &[u8]) -> &'static str {
    if bytes.starts_with(b"\x89PNG") {
        "image/png"
    } else {
        "image/jpeg"
    }
}

/// `%20` and friends in a relative URI, as glTF writers escape file names.
fn percent_decode(uri: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push(h * 16 + l);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_are_percent_decoded() {
        assert_eq!(percent_decode("a%20b.png"), "a b.png");
        assert_eq!(percent_decode("plain.png"), "plain.png");
        assert_eq!(percent_decode("bad%2"), "bad%2");
    }

    #[test]
    fn image_types_are_sniffed() {
        assert_eq!(sniff_mime(b"\x89PNG\r\n"), "image/png");
        assert_eq!(sniff_mime(&[0xFF, 0xD8, 0xFF]), "image/jpeg");
    }
}
