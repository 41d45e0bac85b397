//! The glTF output keeps the user's character as it looks (issue 13, point 4): texture
//! coordinates with their seams, materials, textures with their images, vertex colours, and
//! one primitive per input primitive. The horse (../shared/data, through the assets setting)
//! is given a known `TEXCOORD_0` and `COLOR_0` (read from its normals), a PNG texture and a
//! material that uses it, then fitted and deformed by the `sinew` binary with
//! `--format gltf`; the output is read back with the `gltf` crate and compared with the input
//! read the same way. (CI also runs the Khronos glTF-Validator on the demo's and the horse's
//! output: `.ci/validate-gltf.js`.)
//!
//! GPU-free: `deform --backend cpu`.

mod common;

use std::path::PathBuf;

use serde_json::json;

fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-gltf-look-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Per primitive: positions, normals (both as the file stores them) and material index.
type Primitives = Vec<(Vec<[f32; 3]>, Vec<[f32; 3]>, Option<usize>)>;

fn primitives(doc: &gltf::Document, buffers: &[Vec<u8>]) -> Primitives {
    let mesh = doc.meshes().next().unwrap();
    mesh.primitives()
        .map(|p| {
            let r = p.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
            (
                r.read_positions().unwrap().collect(),
                r.read_normals().unwrap().collect(),
                p.material().index(),
            )
        })
        .collect()
}

/// A small PNG of known pixels.
fn png() -> Vec<u8> {
    let img = image::RgbaImage::from_fn(4, 2, |x, y| {
        image::Rgba([60 * x as u8, 100 * y as u8, 7, 255])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

#[test]
fn the_output_glb_carries_uvs_materials_textures_and_colours() {
    sinew::require_assets!();
    let dir = temp_dir("horse");
    let src: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(sinew::assets::path("horse/Horse.gltf")).unwrap(),
    )
    .unwrap();
    let mut j = common::horse_with_normal_texcoords(src);
    let png = png();
    let n_prims = j["meshes"][0]["primitives"].as_array().unwrap().len();
    for p in 0..n_prims {
        let normal = j["meshes"][0]["primitives"][p]["attributes"]["NORMAL"].clone();
        j["meshes"][0]["primitives"][p]["attributes"]["COLOR_0"] = normal;
    }
    let textured = j["materials"].as_array().unwrap().len();
    j["materials"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "name": "textured", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }));
    j["samplers"] = json!([{ "magFilter": 9728, "wrapS": 33071 }]);
    j["images"] = json!([{ "name": "checker", "uri": format!("data:image/png;base64,{}", base64::encode(&png)) }]);
    j["textures"] = json!([{ "sampler": 0, "source": 0 }]);
    j["meshes"][0]["primitives"][1]["material"] = json!(textured);
    let gltf_path = dir.join("horse.gltf");
    std::fs::write(&gltf_path, serde_json::to_vec(&j).unwrap()).unwrap();

    let out = common::fit_and_deform(
        &gltf_path,
        "Gallop",
        &dir,
        &["--format", "gltf", "--frames", "0..4", "--backend", "cpu"],
    );

    let (in_doc, in_buffers, _) = gltf::import(&gltf_path).unwrap();
    let input = primitives(
        &in_doc,
        &in_buffers.iter().map(|b| b.0.clone()).collect::<Vec<_>>(),
    );
    let glb = std::fs::read(out.join("animation.glb")).unwrap();
    let g = gltf::Gltf::from_slice(&glb).expect("a valid glb");
    let blob = g.blob.clone().expect("a binary chunk");
    let doc = &g.document;
    let buffers = vec![blob];
    let output = primitives(doc, &buffers);

    // One primitive per input primitive, with the same materials.
    assert_eq!(output.len(), n_prims);
    for (p, (i, o)) in input.iter().zip(&output).enumerate() {
        assert_eq!(i.2, o.2, "primitive {p}'s material");
    }
    assert_eq!(doc.materials().count(), textured + 1);
    let m = doc.materials().nth(textured).unwrap();
    assert_eq!(m.name(), Some("textured"));
    let tex = m
        .pbr_metallic_roughness()
        .base_color_texture()
        .expect("the texture");
    assert_eq!(
        tex.texture().sampler().mag_filter(),
        Some(gltf::texture::MagFilter::Nearest)
    );
    assert_eq!(
        tex.texture().sampler().wrap_s(),
        gltf::texture::WrappingMode::ClampToEdge
    );
    // The image embedded, byte for byte.
    let image = tex.texture().source();
    assert_eq!(image.name(), Some("checker"));
    match image.source() {
        gltf::image::Source::View { view, mime_type } => {
            assert_eq!(mime_type, "image/png");
            assert_eq!(
                &buffers[0][view.offset()..view.offset() + view.length()],
                &png[..]
            );
        }
        other => panic!("the image is not embedded: {other:?}"),
    }

    // Every output vertex is the input's merged vertex in the same order: its texture
    // coordinates are the input normal's (x, y), its colour the normal, its base position the
    // input position (the bind pose).
    let mesh = doc.meshes().next().unwrap();
    let prim = mesh.primitives().next().unwrap();
    let r = prim.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
    let uv: Vec<[f32; 2]> = r
        .read_tex_coords(0)
        .expect("TEXCOORD_0")
        .into_f32()
        .collect();
    let colors: Vec<[f32; 4]> = r.read_colors(0).expect("COLOR_0").into_rgba_f32().collect();
    let base: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
    let in_positions: Vec<[f32; 3]> = input.iter().flat_map(|p| p.0.iter().copied()).collect();
    let in_normals: Vec<[f32; 3]> = input.iter().flat_map(|p| p.1.iter().copied()).collect();
    assert_eq!(uv.len(), in_positions.len());
    for v in 0..uv.len() {
        let n = in_normals[v];
        assert_eq!(uv[v], [n[0], n[1]], "vertex {v}'s texture coordinates");
        assert_eq!(colors[v], [n[0], n[1], n[2], 1.0], "vertex {v}'s colour");
        for k in 0..3 {
            assert!(
                (base[v][k] - in_positions[v][k]).abs() <= 1e-5 * (1.0 + in_positions[v][k].abs())
            );
        }
    }
    // Every primitive shares the attributes and the frames; the seams do not open: vertices
    // at one bind position stay together in every frame.
    let targets: Vec<Vec<[f32; 3]>> = r
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    assert_eq!(targets.len(), 4);
    let mut first_at = std::collections::HashMap::new();
    let mut seams = 0;
    for v in 0..base.len() {
        let key = in_positions[v].map(f32::to_bits);
        let w = *first_at.entry(key).or_insert(v);
        if w != v {
            seams += 1;
            for t in &targets {
                let (a, b) = (base[v], base[w]);
                let (pa, pb) = (
                    [a[0] + t[v][0], a[1] + t[v][1], a[2] + t[v][2]],
                    [b[0] + t[w][0], b[1] + t[w][1], b[2] + t[w][2]],
                );
                for k in 0..3 {
                    assert!((pa[k] - pb[k]).abs() < 1e-5, "vertices {v} and {w} split");
                }
            }
        }
    }
    assert!(
        seams > 100,
        "the horse's primitives share {seams} positions"
    );
    for p in mesh.primitives() {
        let a = |s: gltf::Semantic| p.get(&s).map(|a| a.index());
        assert_eq!(
            a(gltf::Semantic::Positions),
            prim.get(&gltf::Semantic::Positions).map(|a| a.index())
        );
        assert_eq!(p.morph_targets().count(), 4);
    }
}
