use std::path::{Path, PathBuf};
use sinew::fit;

fn horse() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/horse/Horse.gltf")
}

#[test]
fn explore() {
    let dir = std::env::temp_dir().join(format!("sinew-fit-explore-{}", std::process::id()));
    let out = dir.join("horse_rig.json");
    let t = std::time::Instant::now();
    let r = fit::fit_gltf(&horse(), Some("Gallop"), &out).unwrap();
    println!("fit took {:?}", t.elapsed());
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    let rig = sinew::rig::load_rig(&out).unwrap();
    let (_m, rep) = sinew::anchor::build_model(rig.body.clone(), rig.skin(), rig.params);
    for c in &rep.components { println!("{:28} {:9} {:5} {:.3}", c.name, c.kind.as_str(), c.vertices, c.max_distance); }
    println!("failures {} reanchored {} far {:?}", rep.failures.len(), rep.reanchored.len(), rep.far);
}

#[test]
fn explore_inside() {
    let a = sinew::import::load_gltf(&horse()).unwrap();
    let skin = a.skin();
    let s = fit::SkinSurface::new(&skin.positions, &skin.triangles);
    let sk = a.skeleton();
    let w = sk.rest_world();
    println!("skin warnings {:?}", skin.warnings);
    for (i, seg) in sk.segments.iter().enumerate() {
        let p = glam::Vec3::from(w[i].translation);
        println!("{:20} {:.3} winding {:.4} dist {:.3}", seg.name, p, s.winding_number(p.as_dvec3()), s.distance(p));
    }
    for y in [2.9f32, 3.0, 3.05, 3.1, 3.2, 3.3] {
        let p = glam::Vec3::new(0.0, y, 1.656);
        println!("neck probe {p} winding {:.4} dist {:.3}", s.winding_number(p.as_dvec3()), s.distance(p));
    }
}

#[test]
fn explore_euler() {
    let a = sinew::import::load_gltf(&horse()).unwrap();
    let sk = a.skeleton();
    for s in &sk.segments {
        let q = s.rest_rotation;
        let d = sinew::math::euler_deg_from_quat(q);
        let back = sinew::math::quat_from_euler_deg(d);
        let (x, y, z) = q.as_dquat().to_euler(glam::EulerRot::XYZ);
        let d64 = [x.to_degrees() as f32, y.to_degrees() as f32, z.to_degrees() as f32];
        let back64 = sinew::math::quat_from_euler_deg(d64);
        println!("{:20} {:?} err32 {:.2e} err64 {:.2e} |q| {}", s.name, d, q.angle_between(back).to_degrees(), q.angle_between(back64).to_degrees(), q.length());
    }
}

#[test]
fn explore_picture() {
    use glam::Vec3;
    let dir = std::env::temp_dir().join(format!("sinew-fit-pic-{}", std::process::id()));
    let out = dir.join("horse_rig.json");
    fit::fit_gltf(&horse(), Some("Gallop"), &out).unwrap();
    let rig = sinew::rig::load_rig(&out).unwrap();
    let skin = rig.skin();
    let body = &rig.body;
    let w = body.skeleton.rest_world();
    let unit = fit::surface::sphere_points(800);
    let packed = sinew::model::PackedMuscles::new(body);
    let frames = sinew::anchor::rest_slice_frames(body, &packed);
    for (view, (ax, ay)) in [("side", (2usize, 1usize)), ("front", (0, 1)), ("top", (0, 2))] {
        let (wd, ht) = (1200u32, 1000u32);
        let mut img = image::RgbImage::from_pixel(wd, ht, image::Rgb([255, 255, 255]));
        let proj = |p: Vec3| -> (i64, i64) {
            let (x, y) = (p[ax], p[ay]);
            (((x + 3.0) / 7.0 * wd as f32) as i64, (ht as f32 - (y + 0.5) / 6.0 * ht as f32) as i64)
        };
        let mut dot = |img: &mut image::RgbImage, p: Vec3, c: [u8; 3]| {
            let (x, y) = proj(p);
            if x >= 0 && y >= 0 && x < wd as i64 && y < ht as i64 { img.put_pixel(x as u32, y as u32, image::Rgb(c)); }
        };
        for t in &skin.triangles {
            for e in 0..3 {
                let (a, b) = (skin.positions[t[e] as usize], skin.positions[t[(e + 1) % 3] as usize]);
                for k in 0..20 { dot(&mut img, a.lerp(b, k as f32 / 20.0), [190, 190, 190]); }
            }
        }
        for r in &body.rigids {
            let t = w[r.segment] * r.local_transform();
            let c = if r.kind == sinew::body::TissueKind::Bone { [200, 30, 30] } else { [120, 40, 200] };
            for &u in &unit { dot(&mut img, t.transform_point3(u), c); }
        }
        for (m, muscle) in body.muscles.iter().enumerate() {
            let (v, tris) = sinew::body::muscle::drawn_mesh(packed.frames_of(m, &frames), muscle.ring);
            for t in &tris { for e in 0..3 { let (a, b) = (v[t[e] as usize], v[t[(e+1)%3] as usize]); for k in 0..10 { dot(&mut img, a.lerp(b, k as f32/10.0), [20, 140, 40]); } } }
        }
        img.save(format!("/tmp/fitx/view_{view}.png")).unwrap();
    }
}

#[test]
fn explore_gallop() {
    use glam::Vec3;
    let dir = std::env::temp_dir().join(format!("sinew-fit-gal-{}", std::process::id()));
    let out = dir.join("horse_rig.json");
    fit::fit_gltf(&horse(), Some("Gallop"), &out).unwrap();
    let rig = sinew::rig::load_rig(&out).unwrap();
    let asset = sinew::import::load_gltf(&horse()).unwrap();
    let (model, _) = sinew::anchor::build_model(rig.body.clone(), rig.skin(), rig.params);
    let ext = model.skin.extent();
    let v0 = model.skin.volume(&model.skin.positions);
    for k in 0..rig.animation.frame_count() {
        let pose = rig.animation.sample_frame(rig.body.skeleton.len(), k);
        let input = model.frame_input(&pose);
        let o = sinew::cpu::frame(&model, &input, None);
        let pos: Vec<Vec3> = o.positions.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
        let lbs = sinew::import::lbs::skin_clip(&asset, "Gallop", rig.animation.frame_time(k)).unwrap();
        let d: Vec<f32> = pos.iter().zip(&lbs).map(|(a, b)| (*a - *b).length()).collect();
        let mean = d.iter().sum::<f32>() / d.len() as f32;
        let max = d.iter().cloned().fold(0.0, f32::max);
        let vol = model.skin.volume(&pos);
        let vl = model.skin.volume(&lbs);
        println!("frame {k:2}: vs LBS mean {:.4} max {:.4} (x extent); volume {:+.2}% (LBS {:+.2}%) clamps {} iters {}", mean / ext, max / ext, 100.0 * (vol / v0 - 1.0), 100.0 * (vl / v0 - 1.0), input.clamps.len(), o.relax.iterations);
        if k == 6 {
            let (wd, ht) = (1200u32, 1000u32);
            let mut img = image::RgbImage::from_pixel(wd, ht, image::Rgb([255, 255, 255]));
            let proj = |p: Vec3| -> (i64, i64) { (((p.z + 3.0) / 7.0 * wd as f32) as i64, (ht as f32 - (p.y + 0.5) / 6.0 * ht as f32) as i64) };
            for (pts, c) in [(&lbs, [120u8, 120, 255]), (&pos, [200, 30, 30])] {
                for t in &model.skin.triangles { for e in 0..3 { let (a, b) = (pts[t[e] as usize], pts[t[(e+1)%3] as usize]); for s in 0..20 { let (x, y) = proj(a.lerp(b, s as f32/20.0)); if x>=0&&y>=0&&x<wd as i64&&y<ht as i64 { img.put_pixel(x as u32, y as u32, image::Rgb(c)); } } } }
            }
            img.save("/tmp/fitx/gallop6.png").unwrap();
        }
    }
}
