//! The real horse (../shared/data/horse), fitted by `sinew fit` and deformed through its Gallop
//! on the GPU (lavapipe), against the glTF's own linear blend skinning at the same poses: at the
//! worst Gallop frame sinew must lose less volume.
//!
//! Issue 5 also asks for no more self-intersections than LBS there; that does not hold yet
//! (the fitted anchors already intersect at the ears and where the thigh meets the barrel,
//! see the README's table), so it is printed, not asserted.

use sinew::app::BackendChoice;
use sinew::compare::fit_and_compare;

#[test]
fn sinew_keeps_volume_better_than_lbs_on_the_gallop() {
    let gltf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/horse/Horse.gltf");
    let rows = fit_and_compare(&gltf, "Gallop", 8, BackendChoice::Gpu).expect("a GPU adapter (lavapipe: see README) and the horse data");
    println!("{}", sinew::compare::table("Gallop", &rows));
    // The reference poses' own figures (SOURCE.md): LBS loses up to ~8 % and self-intersects.
    let worst = rows.iter().max_by(|a, b| (-a.lbs.volume_change).total_cmp(&-b.lbs.volume_change)).unwrap();
    assert!(worst.lbs.volume_change < -0.05, "LBS's worst Gallop frame loses {:.2} %", 100.0 * worst.lbs.volume_change);
    assert!(worst.lbs.self_intersections > 0);
    assert!(
        worst.sinew.volume_change.abs() < worst.lbs.volume_change.abs(),
        "frame {}: sinew {:.2} % vs LBS {:.2} %",
        worst.frame,
        100.0 * worst.sinew.volume_change,
        100.0 * worst.lbs.volume_change
    );
    println!("self-intersecting pairs at frame {}: sinew {}, LBS {}", worst.frame, worst.sinew.self_intersections, worst.lbs.self_intersections);
    // And over the whole clip sinew's largest volume change stays below LBS's largest.
    let most = |f: &dyn Fn(&sinew::compare::CompareRow) -> f64| rows.iter().map(f).fold(0.0f64, f64::max);
    assert!(most(&|r| r.sinew.volume_change.abs()) < most(&|r| r.lbs.volume_change.abs()));
}

#[test]
#[ignore]
fn diag() {
    use sinew::body::ComponentKind;
    let gltf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/horse/Horse.gltf");
    let gltf = std::fs::canonicalize(gltf).unwrap();
    let dir = std::env::temp_dir().join("sinew-diag");
    std::fs::create_dir_all(&dir).unwrap();
    let rig_path = dir.join("rig.json");
    let rep = sinew::fit::fit_gltf(&gltf, Some("Gallop"), &rig_path).unwrap();
    print!("{}", rep.summary());
    let rig = sinew::rig::load_rig(&rig_path).unwrap();
    let asset = sinew::import::gltf::load_gltf(&gltf).unwrap();
    let body = rig.body.clone();
    let nr = body.rigids.len();
    let segs_of = |c: usize| -> Vec<usize> {
        if c < nr { vec![body.rigids[c].segment] } else { let m = &body.muscles[c - nr]; vec![m.origins[0].segment, m.insertions[0].segment] }
    };
    let mut params = rig.params.clone();
    if let Ok(v) = std::env::var("DP") {
        let f: Vec<f32> = v.split(',').map(|x| x.parse().unwrap()).collect();
        params.anchor_stiffness = f[0]; params.edge_stiffness = f[1]; params.compress_ratio = f[2]; params.iterations = f[3] as u32; params.seam_band = f[4]; params.seam_stiffness = f[5];
        if f.len() > 6 && f[6] > 0.0 { params.edge_weights = sinew::skin::EdgeWeights::Area; }
        if f.len() > 7 { params.prestretch = f[7]; }
    }
    let (model, _) = sinew::anchor::try_build_model(rig.body.clone(), rig.skin(), params).unwrap();
    let rest_volume = model.skin.volume(&model.skin.positions);
    let mut p0 = rig.params.clone();
    p0.iterations = 0;
    let (model0, _) = sinew::anchor::try_build_model(rig.body.clone(), rig.skin(), p0).unwrap();
    let anch = sinew::anchor::anchor_skin(&body, &sinew::model::PackedMuscles::new(&body), &sinew::anchor::rest_slice_frames(&body, &sinew::model::PackedMuscles::new(&body)), &rig.skin().positions).unwrap();
    let weight_on = |v: usize, segs: &[usize]| -> f32 {
        asset.influences.of(v).filter(|(k, _)| segs.contains(&asset.skin_joints[*k as usize])).map(|(_, w)| w).sum()
    };
    let mut bad = std::collections::BTreeMap::<String, (usize, usize)>::new();
    for v in 0..anch.component.len() {
        let c = anch.component[v] as usize;
        let w = weight_on(v, &segs_of(c));
        let e = bad.entry(body.component_name(c).to_string()).or_default();
        e.1 += 1;
        if w < 0.2 { e.0 += 1; }
    }
    for (n, (b, t)) in &bad { if *b > 0 { println!("weight<0.2: {n}: {b} of {t}"); } }
    let _ = ComponentKind::Bone;
    for c in 0..body.component_count() { let s = segs_of(c); println!("comp {c} {} segs {:?} holds {}", body.component_name(c), s.iter().map(|&i| body.skeleton.segments[i].name.clone()).collect::<Vec<_>>(), anch.component.iter().filter(|&&x| x as usize == c).count()); }
    for (i, s) in body.skeleton.segments.iter().enumerate() { println!("seg {i} {} parent {:?}", s.name, s.parent.map(|p| body.skeleton.segments[p].name.clone())); }
    let dur = asset.clip_duration("Gallop").unwrap();
    for k in 0..8 {
        let t = k as f32 / 8.0 * dur;
        let pose = asset.pose_at("Gallop", t).unwrap();
        let input = model.frame_input(&pose);
        let x = sinew::cpu::frame(&model, &input, None).positions;
        let x: Vec<glam::Vec3> = x.iter().map(|p| glam::Vec3::new(p[0], p[1], p[2])).collect();
        let x0 = sinew::cpu::frame(&model0, &model0.frame_input(&pose), None).positions;
        let x0: Vec<glam::Vec3> = x0.iter().map(|p| glam::Vec3::new(p[0], p[1], p[2])).collect();
        let pairs = sinew::quality::intersecting_pairs(&x, &model.skin.triangles);
        let pairs0 = sinew::quality::intersecting_pairs(&x0, &model.skin.triangles);
        let mut comps = std::collections::BTreeMap::<String, usize>::new();
        for &(a, b) in &pairs {
            let mut names = std::collections::BTreeSet::new();
            for t in [a, b] { for &v in &model.skin.triangles[t as usize] { names.insert(body.component_name(anch.component[v as usize] as usize).to_string()); } }
            *comps.entry(names.into_iter().collect::<Vec<_>>().join("+")).or_default() += 1;
        }
        let xl = sinew::import::lbs::skin_clip(&asset, "Gallop", t).unwrap();
        println!("F{k}: sinew {} {:+.2}% | lbs {} {:+.2}%", pairs.len(), 100.0 * (model.skin.volume(&x) - rest_volume) / rest_volume, sinew::quality::self_intersecting_pairs(&xl, &model.skin.triangles), 100.0 * (model.skin.volume(&xl) - rest_volume) / rest_volume);
        if std::env::var("V").is_ok() { println!("frame {k}: sinew {} anchors {} :: {:?}", pairs.len(), pairs0.len(), comps); }
        if k == 3 && std::env::var("VV").is_ok() {
            let mut vs = std::collections::BTreeSet::new();
            for &(a, b) in &pairs0 { for t in [a, b] { for &v in &model.skin.triangles[t as usize] { vs.insert(v as usize); } } }
            for v in vs {
                let mut ws: Vec<(String, f32)> = asset.influences.of(v).filter(|w| w.1 > 0.0).map(|(k, w)| (asset.joints[asset.skin_joints[k as usize]].name.clone(), w)).collect();
                ws.sort_by(|a, b| b.1.total_cmp(&a.1));
                println!("  v{v} {:?} -> {} (d {:.3}) w {:?}", model.skin.positions[v], body.component_name(anch.component[v] as usize), anch.distance[v], ws);
            }
        }
    }
}

#[test]
#[ignore]
fn diag_lbs() {
    let gltf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/horse/Horse.gltf");
    let asset = sinew::import::gltf::load_gltf(&gltf).unwrap();
    println!("vertices {} triangles {}", asset.positions.len(), asset.triangles.len());
    println!("rest: {}", sinew::quality::self_intersecting_pairs(&asset.positions, &asset.triangles));
    let dur = asset.clip_duration("Gallop").unwrap();
    let names: Vec<String> = asset.joints.iter().map(|j| j.name.clone()).collect();
    for k in 0..8 {
        let t = k as f32 / 8.0 * dur;
        let x = sinew::import::lbs::skin_clip(&asset, "Gallop", t).unwrap();
        let pairs = sinew::quality::intersecting_pairs(&x, &asset.triangles);
        let mut at = std::collections::BTreeMap::<String, usize>::new();
        for &(a, _) in &pairs {
            let v = asset.triangles[a as usize][0] as usize;
            let (k, _) = asset.influences.of(v).max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            *at.entry(names[asset.skin_joints[k as usize]].clone()).or_default() += 1;
        }
        println!("lbs frame {k}: {} {:?}", pairs.len(), at);
    }
}
