use sinew::anchor::build_model;
use sinew::model::SkinParams;
use sinew::testgen::{random_body, RandomBodyOptions};

#[test]
fn stats() {
    for (seed, n) in [(12u64, 400usize), (13, 2000), (41, 2000), (21, 20000)] {
        let (body, skin) = random_body(&RandomBodyOptions { seed, target_vertices: n, ..Default::default() });
        let (model, _) = build_model(body, skin, SkinParams::default());
        let mut st: Vec<(f32, usize)> = model.anchors.iter().enumerate().filter(|(_, a)| a.is_muscle()).map(|(i, a)| ((a.q[0] * a.q[1]).abs(), i)).collect();
        st.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
        let nm = st.len();
        let over = |x: f32| st.iter().filter(|v| v.0 > x).count();
        eprintln!("seed {seed}: {} vertices, {nm} muscle anchors, |st|>10: {}, >100: {}, >1000: {}, max {:?}", model.vertex_count(), over(10.0), over(100.0), over(1000.0), st.first());
        for &(_, i) in st.iter().take(3) {
            let a = model.anchors[i];
            let k = a.index() as usize;
            let sl = &model.packed.slices[k];
            let sl1 = &model.packed.slices[k + 1];
            eprintln!("   q {:?} slice {k} a0,b0 {:?} next {:?}", a.q, &sl.rest_twist_end[..2], &sl1.rest_twist_end[..2]);
        }
    }
}

#[test]
fn rest_cpu() {
    for (seed, n) in [(12u64, 400usize), (13, 2000), (41, 2000), (21, 20000), (1, 3000), (2, 3000)] {
        let (body, skin) = random_body(&RandomBodyOptions { seed, target_vertices: n, ..Default::default() });
        let (model, _) = build_model(body, skin, SkinParams::default());
        let input = model.frame_input(&sinew::body::Pose::rest(model.body.skeleton.len()));
        let out = sinew::cpu::frame(&model, &input, None);
        let ext = model.skin.extent() as f64;
        let err = sinew::conformance::max_point_error(&out.anchors, &model.rest_positions);
        let perr = sinew::conformance::max_point_error(&out.positions, &model.rest_positions);
        eprintln!("seed {seed}: rest anchors off by {:.2e} extent, positions {:.2e} extent", err / ext, perr / ext);
    }
}

#[test]
fn slice_diff() {
    let ctx = sinew::gpu::GpuContext::new().unwrap();
    let (body, skin) = random_body(&RandomBodyOptions { seed: 12, target_vertices: 400, ..Default::default() });
    let (model, _) = build_model(body, skin, SkinParams::default());
    let input = model.frame_input(&sinew::testgen::random_pose(&model.body, 12 * 31, 0.6));
    let p = &model.packed;
    let mut f = vec![sinew::layout::SliceFrame::default(); p.slices.len()];
    sinew::cpu::slice_frames(&input.segment_world, &p.muscles, &p.slices, &mut f);
    let mut e = sinew::gpu::Engine::new(&ctx, &model).unwrap();
    e.run_slice_frames(&input).unwrap();
    let g = e.read_slice_frames().unwrap();
    let mut n = [0usize; 6];
    for (i, (a, b)) in f.iter().zip(&g).enumerate() {
        let sl = &p.slices[i];
        let d = |x: &[f32; 4], y: &[f32; 4]| (0..4).map(|k| (x[k] - y[k]).abs()).fold(0.0f32, f32::max);
        let dc = d(&a.center, &b.center); let dx = d(&a.x_axis, &b.x_axis); let dy = d(&a.y_axis, &b.y_axis);
        let dk = (0..4).map(|c| d(&a.corners[c], &b.corners[c])).fold(0.0f32, f32::max);
        for (j, v) in [dc, dx, dy, dk].iter().enumerate() { if *v > 0.0 { n[j] += 1; } }
        if i < 12 || dk > 1e-7 { eprintln!("slice {i}: twist {} end {} | center {dc:e} (a {:e}) x {dx:e} y {dy:e} corners {dk:e}", sl.rest_twist_end[2], sl.rest_twist_end[3], (a.center[3]-b.center[3]).abs()); }
    }
    eprintln!("nonzero: center {} x {} y {} corners {} of {}", n[0], n[1], n[2], n[3], f.len());
}
