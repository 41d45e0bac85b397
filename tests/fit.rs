use std::path::Path;
use sinew::import;
#[test]
fn explore() {
    let a = import::load_gltf(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/horse/Horse.gltf")).unwrap();
    let sk = a.skeleton();
    let w = sk.rest_world();
    let n = a.joints.len();
    let mut tot = vec![0f32; n];
    let mut dom = vec![Vec::new(); n];
    for v in 0..a.positions.len() {
        let mut best = (0usize, -1f32);
        for (k, wt) in a.influences.of(v) {
            let j = a.skin_joints[k as usize];
            tot[j] += wt;
            if wt > best.1 { best = (j, wt); }
        }
        dom[best.0].push(v);
    }
    let (lo, hi) = sinew::skin::bounding_box(&a.positions).unwrap();
    println!("bbox {lo} {hi} extent {}", (hi-lo).length());
    for j in 0..n {
        let d = &dom[j];
        let c = if d.is_empty() { glam::Vec3::ZERO } else { d.iter().map(|&v| a.positions[v]).sum::<glam::Vec3>() / d.len() as f32 };
        let (l, h) = if d.is_empty() {(glam::Vec3::ZERO, glam::Vec3::ZERO)} else { sinew::skin::bounding_box(&d.iter().map(|&v| a.positions[v]).collect::<Vec<_>>()).unwrap() };
        println!("{j:2} {:18} parent {:?} head {:.3} w {:7.2} dom {:4} cen {:.3} box {:.2}..{:.2} rot {:?}", a.joints[j].name, a.joints[j].parent, w[j].translation, tot[j], d.len(), c, l, h, sinew::math::euler_deg_from_quat(sk.segments[j].rest_rotation));
    }
    for c in &a.clips { println!("clip {} {} {} ch {}", c.name, c.start, c.end, c.channels.len()); }
    let g = a.clip("Gallop").unwrap();
    let mut times: Vec<f32> = g.channels.iter().flat_map(|c| c.times.clone()).collect();
    times.sort_by(|a,b| a.partial_cmp(b).unwrap()); times.dedup();
    println!("gallop times {:?}", times);
    let mut mx = vec![0f32; n];
    for k in 0..=60 { let p = a.pose_at("Gallop", k as f32 * 0.01).unwrap(); for j in 0..n { mx[j] = mx[j].max(p.angles[j].abs().max_element().to_degrees()); } }
    println!("max angle deg {:?}", mx);
}
