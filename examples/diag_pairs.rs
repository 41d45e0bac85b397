use glam::Vec3;
use sinew::app::backend::{BackendChoice, Deformer};
fn main() {
    let m = std::env::args().nth(1).unwrap(); let clip = std::env::args().nth(2).unwrap();
    let path = std::fs::canonicalize(std::path::PathBuf::from("../shared/data").join(&m)).unwrap();
    let dir = std::env::temp_dir().join("diagp"); std::fs::create_dir_all(&dir).unwrap();
    let rp = dir.join("r.json");
    sinew::fit::fit_gltf(&path, Some(&clip), &rp).unwrap();
    let rig = sinew::rig::load_rig(&rp).unwrap();
    let (model, _) = rig.build_model().unwrap();
    let asset = sinew::import::load_gltf(&path).unwrap();
    let skin = &model.skin;
    let dur = asset.clip_duration(&clip).unwrap();
    let mut def = Deformer::new(&model, BackendChoice::Cpu).unwrap();
    let name = |v: u32| { let a = model.anchors[v as usize]; if a.code & sinew::layout::ANCHOR_MUSCLE_BIT != 0 { let s = (a.code & !sinew::layout::ANCHOR_MUSCLE_BIT) as usize; let mi = model.packed.slices[s].muscle as usize; model.body.muscles[mi].name.clone() } else { model.body.rigids[a.code as usize].name.clone() } };
    for k in 0..8 {
        let t = k as f32 / 8.0 * dur;
        let input = model.frame_input(&sinew::compare::pose_for(&asset, &model, &clip, t).unwrap());
        let d = def.frame(&input).unwrap();
        let x: Vec<Vec3> = d.positions.iter().map(|p| Vec3::new(p[0],p[1],p[2])).collect();
        let a: Vec<Vec3> = d.anchors.iter().map(|p| Vec3::new(p[0],p[1],p[2])).collect();
        let lbs = sinew::import::lbs::skin_clip(&asset, &clip, t).unwrap();
        let pairs = sinew::quality::intersecting_pairs(&x, &skin.triangles);
        let pa = sinew::quality::self_intersecting_pairs(&a, &skin.triangles);
        let pl = sinew::quality::self_intersecting_pairs(&lbs, &skin.triangles);
        let mut hist = std::collections::BTreeMap::new();
        for (i,j) in &pairs { let ni = name(skin.triangles[*i as usize][0]); let nj = name(skin.triangles[*j as usize][0]); let key = if ni < nj {(ni,nj)} else {(nj,ni)}; *hist.entry(key).or_insert(0) += 1; }
        println!("frame {k}: sinew {} anchors {} lbs {}", pairs.len(), pa, pl);
        let mut v: Vec<_> = hist.into_iter().collect(); v.sort_by(|a,b| b.1.cmp(&a.1));
        for ((a,b),c) in v.iter().take(6) { println!("    {c:3} {a} / {b}"); }
        let strain = |p: &[Vec3]| { let mut best = (0f32, 0usize, 0usize); for i in 0..p.len() { for e in skin.ring(i) { let j = skin.neighbours[e] as usize; let r = skin.rest_lengths[e]; if j > i && r > 0.0 { let s = ((p[i]-p[j]).length()/r - 1.0).abs(); if s > best.0 { best = (s, i, j); } } } } best };
        let (ss, si, sj) = strain(&x); let (ls, li, lj) = strain(&lbs);
        println!("    strain sinew {ss:.3} at {} / {} (v{si}) | lbs {ls:.3} at {} / {} ", name(si as u32), name(sj as u32), name(li as u32), name(lj as u32));
    }
}
