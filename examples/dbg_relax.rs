use sinew::anchor::build_model;
use sinew::cpu;
use sinew::creature::Creature;
fn main() {
    let k: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let c = Creature::new(20000);
    let anim = c.animation.clone();
    let (m, _) = build_model(c.body, c.skin, c.params);
    println!("params {:?}", m.params);
    let pose = anim.sample_frame(m.body.skeleton.len(), k);
    let input = m.frame_input(&pose);
    let base = cpu::frame(&m, &input, Some(0));
    let mut x = base.anchors.clone();
    let mut s = Vec::new();
    for it in 0..300 {
        let o = cpu::relax(&m.relax_params, &base.anchors, &m.spring_offsets, &m.springs, &mut x, &mut s, 1, 1);
        if it % 10 == 0 {
            let (mut wi, mut wd) = (0, 0.0f32);
            for i in 0..x.len() { let d = ((x[i][0]-s[i][0]).powi(2)+(x[i][1]-s[i][1]).powi(2)+(x[i][2]-s[i][2]).powi(2)).sqrt(); if d > wd { wd = d; wi = i; } }
            let a = m.anchors[wi];
            let ring: Vec<(f32, f32, f32)> = m.skin.ring(wi).map(|e| { let j = m.skin.neighbours[e] as usize; let d = ((x[wi][0]-x[j][0]).powi(2)+(x[wi][1]-x[j][1]).powi(2)+(x[wi][2]-x[j][2]).powi(2)).sqrt(); let da = ((base.anchors[wi][0]-base.anchors[j][0]).powi(2)+(base.anchors[wi][1]-base.anchors[j][1]).powi(2)+(base.anchors[wi][2]-base.anchors[j][2]).powi(2)).sqrt(); (m.skin.rest_lengths[e], da, d) }).collect();
            println!("it {it} residual {:.3e} at {wi} muscle={} idx={} q={:?} ring(rest,anchor,now) {:?}", o.residual, a.is_muscle(), a.index(), a.q, ring);
        }
    }
}
