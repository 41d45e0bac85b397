//! Helpers shared by several test files (each test file is its own crate; include with
//! `mod common;`). The module allows dead code, rather than expecting it, because each test
//! crate uses only some of the helpers: an expectation would go unfulfilled in the crates that
//! use them all.

#![allow(
    dead_code,
    reason = "each test crate uses some of these helpers, never the same ones"
)]

pub mod pixels;

/// The horse's glTF JSON with a `TEXCOORD_0` on every primitive that reads the (x, y) of its
/// normals through a strided view over the normal data, so that the expected coordinates are
/// known and welded vertices on hard edges carry several of them.
pub fn horse_with_normal_texcoords(mut j: serde_json::Value) -> serde_json::Value {
    let n_prims = j["meshes"][0]["primitives"].as_array().unwrap().len();
    for p in 0..n_prims {
        let normal = j["meshes"][0]["primitives"][p]["attributes"]["NORMAL"]
            .as_u64()
            .unwrap() as usize;
        let acc = j["accessors"][normal].clone();
        let mut view = j["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize].clone();
        view["byteStride"] = 12.into();
        view.as_object_mut().unwrap().remove("target");
        let views = j["bufferViews"].as_array_mut().unwrap();
        views.push(view);
        let view_index = views.len() - 1;
        let accessors = j["accessors"].as_array_mut().unwrap();
        accessors.push(serde_json::json!({
            "bufferView": view_index, "byteOffset": acc.get("byteOffset").cloned().unwrap_or(0.into()),
            "componentType": 5126, "count": acc["count"], "type": "VEC2"
        }));
        let uv_index = accessors.len() - 1;
        j["meshes"][0]["primitives"][p]["attributes"]["TEXCOORD_0"] = uv_index.into();
    }
    j
}

/// Fits a rig to `gltf` for `clip` (as `sinew fit` does) as `dir/rig.json`, then runs the
/// `sinew` binary's `deform` on it into `dir/out` with the extra `args`, which must succeed;
/// returns `dir/out`.
pub fn fit_and_deform(
    gltf: &std::path::Path,
    clip: &str,
    dir: &std::path::Path,
    args: &[&str],
) -> std::path::PathBuf {
    let rig = dir.join("rig.json");
    sinew::fit::fit_gltf(gltf, Some(clip), &rig)
        .unwrap_or_else(|e| panic!("{} fits: {e}", gltf.display()));
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args([
            "deform",
            rig.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Generalized winding number of a closed triangle mesh around `p`: 1 inside, 0 outside (the
/// sum of the solid angles of its triangles, Van Oosterom & Strackee, over 4π, in f64). An
/// inside test independent of the library's own.
pub fn winding_number(vertices: &[glam::Vec3], triangles: &[[u32; 3]], p: glam::Vec3) -> f64 {
    let p = p.as_dvec3();
    let mut total = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3() - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        total += 2.0 * num.atan2(den);
    }
    total / (4.0 * std::f64::consts::PI)
}

/// A leg's skeleton: thigh (segment 0) hanging from the origin, shank (segment 1) below the
/// knee at y = -1, no rest rotation, limits ±2 rad.
pub fn thigh_and_shank() -> sinew::body::Skeleton {
    let seg = |name: &str, parent, t: glam::Vec3| sinew::body::Segment {
        name: name.into(),
        parent,
        rest_translation: t,
        rest_rotation: glam::Quat::IDENTITY,
        limits_min: glam::Vec3::splat(-2.0),
        limits_max: glam::Vec3::splat(2.0),
    };
    sinew::body::Skeleton {
        segments: vec![
            seg("thigh", None, glam::Vec3::ZERO),
            seg("shank", Some(0), glam::Vec3::new(0.0, -1.0, 0.0)),
        ],
    }
}
