use sinew::import::load_gltf;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let a = load_gltf(std::path::Path::new(&path)).unwrap();
    for w in &a.warnings { println!("warn: {w}"); }
    let globals = sinew::import::lbs::bind_globals(&a);
    let mut weight = vec![0f32; a.joints.len()];
    for v in 0..a.positions.len() { for (k,w) in a.influences.of(v) { if let Some(&j)=a.skin_joints.get(k as usize){ weight[j]+=w; } } }
    let (lo, hi) = a.positions.iter().fold((glam::Vec3::MAX, glam::Vec3::MIN), |(l,h),p|(l.min(*p),h.max(*p)));
    println!("verts {} box {lo} {hi}", a.positions.len());
    for (i,j) in a.joints.iter().enumerate() {
        let (s,_r,t) = globals[i].to_scale_rotation_translation();
        let mut depth=0; let mut p=j.parent; while let Some(q)=p {depth+=1; p=a.joints[q].parent;}
        println!("{:3} {}{} w={:.1} head=({:.3},{:.3},{:.3}) s=({:.3},{:.3},{:.3}) restS={:.3} skin={:?}", i, "  ".repeat(depth), j.name, weight[i], t.x,t.y,t.z, s.x,s.y,s.z, j.rest.scale.x, j.skin_joint);
    }
    for c in &a.clips { println!("clip {} {:.3}", c.name, c.end); }
}
