use glam::{Affine3A, Vec3};
use sinew::anchor::build_model;
use sinew::cpu;
use sinew::model::SkinParams;
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};
fn v(a: [f32; 4]) -> Vec3 { Vec3::new(a[0], a[1], a[2]) }
fn main() {
    let seed: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let frac: f32 = std::env::args().nth(2).unwrap().parse().unwrap();
    let opts = RandomBodyOptions { seed, target_vertices: 4000, ..RandomBodyOptions::default() };
    let (body, skin) = random_body(&opts);
    let params = SkinParams { iterations: 64, tolerance: 0.0, ..SkinParams::default() };
    let (m, rep) = build_model(body, skin, params);
    println!("reanchored {} failures {}", rep.reanchored.len(), rep.failures.len());
    let root = m.body.skeleton.segments.iter().position(|s| s.parent.is_none()).unwrap();
    let mut base = random_pose(&m.body, seed, frac);
    base.angles[root] = Vec3::ZERO;
    let (t, r) = (Vec3::new(0.3, -0.2, 0.5) * m.skin.extent(), Vec3::new(0.2, -0.3, 0.25));
    let mut moved = base.clone(); moved.translations[root] += t; moved.angles[root] += r;
    let seg = &m.body.skeleton.segments[root];
    let rest = Affine3A::from_rotation_translation(seg.rest_rotation, seg.rest_translation);
    let rigid = rest * Affine3A::from_rotation_translation(sinew::math::quat_from_euler_rad(r), t) * rest.inverse();
    for iters in [0u32, 1, 2, 4, 8, 16, 32, 64, 128, 256] {
        let a = cpu::frame(&m, &m.frame_input(&base), Some(iters));
        let b = cpu::frame(&m, &m.frame_input(&moved), Some(iters));
        let (mut wi, mut wd) = (0, 0.0f32);
        for i in 0..a.positions.len() { let d = (rigid.transform_point3(v(a.positions[i])) - v(b.positions[i])).length(); if d > wd { wd = d; wi = i; } }
        let ring: Vec<(f32, f32, f32)> = m.skin.ring(wi).map(|e| { let j = m.skin.neighbours[e] as usize; (m.skin.rest_lengths[e], (v(a.anchors[wi]) - v(a.anchors[j])).length(), (v(a.positions[wi]) - v(a.positions[j])).length()) }).collect();
        println!("iters {iters}: worst {:.2e} rel at {wi} (muscle {} q {:?}) residual {:.2e} ring (rest, anchors, now) {:?}", wd / m.skin.extent(), m.anchors[wi].is_muscle(), m.anchors[wi].q, a.relax.residual, ring);
    }
}
