//! Measurement script (issue 12's contact term): on the dev clips, the CPU frames with a
//! vertex–triangle contact post-pass (`K` steps; `R`, `T`, `D`, `S`: candidate radius,
//! thickness, depth and stiffness as fractions of the extent; `INTER=n`: inside the
//! relaxation every n iterations) and, with `PROX=h` and `G=g`, the prototype of the volume
//! clearance and LBS blend that `cpu::volume` and `cpu::forward_map` now implement. Prints the
//! most crossings beyond the bind pose before and after, and the largest edge strain.
//! `K=8 R=0.08 D=0.03 S=1 INTER=8 cargo run --release --example contact_probe`
#![allow(
    clippy::needless_range_loop,
    clippy::too_many_arguments,
    clippy::type_complexity
)]
use glam::Vec3;
use rayon::prelude::*;
use sinew::compare::{fit_model, pose_for};

use sinew::assets::DEV_CASES as CASES;

fn env(name: &str, d: f32) -> f32 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

struct Contact {
    offsets: Vec<u32>,
    tris: Vec<u32>,
}

fn dist_point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    sinew::math::point_triangle_distance(p.to_array(), a.to_array(), b.to_array(), c.to_array())
}

fn build(model: &sinew::model::Model, radius: f32) -> Contact {
    let skin = &model.skin;
    let p = &skin.positions;
    let t = &skin.triangles;
    let lists: Vec<Vec<u32>> = (0..p.len())
        .into_par_iter()
        .map(|v| {
            let mut near: Vec<u32> = vec![v as u32];
            for e in skin.ring(v) {
                near.push(skin.neighbours[e]);
            }
            let mut out = vec![];
            for (ti, tri) in t.iter().enumerate() {
                if tri.iter().any(|k| near.contains(k)) {
                    continue;
                }
                let [a, b, c] = tri.map(|k| p[k as usize]);
                let n = (b - a).cross(c - a);
                if n.length() == 0.0 {
                    continue;
                }
                let d0 = n.normalize().dot(p[v] - a);
                if d0 <= 0.0 {
                    continue;
                }
                if dist_point_triangle(p[v], a, b, c) < radius {
                    out.push(ti as u32);
                }
            }
            out
        })
        .collect();
    let mut offsets = vec![0u32];
    let mut tris = vec![];
    for l in lists {
        tris.extend(l);
        offsets.push(tris.len() as u32);
    }
    Contact { offsets, tris }
}

fn contact_step(
    c: &Contact,
    tris: &[[u32; 3]],
    x: &[Vec3],
    thickness: f32,
    depth: f32,
    stiffness: f32,
) -> (Vec<Vec3>, usize) {
    let out: Vec<(Vec3, bool)> = (0..x.len())
        .into_par_iter()
        .map(|v| {
            let mut best = 0.0f32;
            let mut dir = Vec3::ZERO;
            for &ti in &c.tris[c.offsets[v] as usize..c.offsets[v + 1] as usize] {
                let [a, b, cc] = tris[ti as usize].map(|k| x[k as usize]);
                let n = (b - a).cross(cc - a);
                let len = n.length();
                if len == 0.0 {
                    continue;
                }
                let n = n / len;
                let d = n.dot(x[v] - a);
                if d >= thickness || d <= -depth {
                    continue;
                }
                // barycentric of the projection
                let q = x[v] - n * d;
                let wa = (b - q).cross(cc - q).dot(n) / len;
                let wb = (cc - q).cross(a - q).dot(n) / len;
                let wc = 1.0 - wa - wb;
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let pen = thickness - d;
                if pen > best {
                    best = pen;
                    dir = n;
                }
            }
            (x[v] + dir * (best * stiffness), best > 0.0)
        })
        .collect();
    let hits = out.iter().filter(|o| o.1).count();
    (out.into_iter().map(|o| o.0).collect(), hits)
}

fn strain_max(model: &sinew::model::Model, x: &[Vec3]) -> f64 {
    sinew::compare::edge_strain(&model.skin, x).1
}

fn main() -> sinew::Result<()> {
    let data = sinew::assets::dir();
    let rfrac = env("R", 0.02);
    let tfrac = env("T", 0.001);
    let dfrac = env("D", 0.02);
    let iters = env("K", 8.0) as usize;
    let stiff = env("S", 0.5);
    let only = std::env::var("ONLY").unwrap_or_default();
    for (model_path, clip) in CASES {
        if !only.is_empty() && !model_path.contains(&only) {
            continue;
        }
        let f = fit_model(&data.join(model_path), clip)?;
        let model = &f.model;
        let skin = &model.skin;
        let (lo, hi) = skin.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(l, h), p| (l.min(*p), h.max(*p)),
        );
        let extent = (hi - lo).max_element();
        let t0 = std::time::Instant::now();
        let c = build(model, rfrac * extent);
        let build_s = t0.elapsed().as_secs_f32();
        let rest_cross = sinew::quality::edge_triangle_crossings(&skin.positions, &skin.triangles);
        let rest_near = two_ring_triangles(model);
        let v0 = skin.volume(&skin.positions);
        let dur = f.asset.clip_duration(clip)?;
        let mut worse = 0;
        let (mut wb, mut wa, mut wl, mut sb, mut sa, mut sl, mut vmax) =
            (0, 0, 0, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..8 {
            let t = k as f32 / 8.0 * dur;
            let input = model.frame_input(&pose_for(&f.asset, model, clip, t)?);
            let mut out = sinew::cpu::frame(model, &input, None);
            if let Ok(prox) = std::env::var("PROX") {
                let prox: f32 = prox.parse().unwrap();
                let g = env("G", 0.0);
                let lbs = sinew::import::lbs::skin_clip(&f.asset, clip, t)?;
                let mut anchors = out.anchors.clone();
                for v in 0..anchors.len() {
                    let wmax = f.asset.influences.of(v).map(|(_, w)| w).fold(0.0, f32::max);
                    let gam = (g * (1.0 - wmax)).clamp(0.0, 1.0);
                    for c in 0..3 {
                        anchors[v][c] += gam * (lbs[v][c] - anchors[v][c]);
                    }
                }
                let mut xs = anchors.clone();
                let mut scr = Vec::new();
                sinew::cpu::relax(
                    &model.relax_params,
                    &anchors,
                    model.spring_offsets(),
                    &model.springs,
                    &mut xs,
                    &mut scr,
                    model.params.iterations,
                    model.params.check_every,
                );
                if prox > 0.0 {
                    for _ in 0..model.params.volume_projections {
                        prox_project(model, &mut xs, &anchors, &rest_near, prox * extent);
                    }
                }
                out.positions = xs;
            }
            let mut x: Vec<Vec3> = out
                .positions
                .iter()
                .map(|p| Vec3::new(p[0], p[1], p[2]))
                .collect();
            let before = sinew::quality::crossings_beyond(&rest_cross, &x, &skin.triangles);
            if std::env::var("STAGES").is_ok() {
                let a: Vec<Vec3> = out
                    .anchors
                    .iter()
                    .map(|p| Vec3::new(p[0], p[1], p[2]))
                    .collect();
                let mut m2 = model.clone();
                m2.params.volume_projections = 0;
                let o2 = sinew::cpu::frame(&m2, &input, None);
                let r: Vec<Vec3> = o2
                    .positions
                    .iter()
                    .map(|p| Vec3::new(p[0], p[1], p[2]))
                    .collect();
                let lbs = sinew::import::lbs::skin_clip(&f.asset, clip, t)?;
                println!("  frame {k}: anchors {} relaxed {} +volume {before} lbs {}  strain A {:.2} R {:.2} V {:.2} L {:.2}",
                    sinew::quality::crossings_beyond(&rest_cross, &a, &skin.triangles),
                    sinew::quality::crossings_beyond(&rest_cross, &r, &skin.triangles),
                    sinew::quality::crossings_beyond(&rest_cross, &lbs, &skin.triangles),
                    strain_max(model,&a), strain_max(model,&r), strain_max(model,&x), strain_max(model,&lbs));
            }
            let s_before = strain_max(model, &x);
            if let Ok(every) = std::env::var("INTER") {
                let every: u32 = every.parse().unwrap();
                let anchors = out.anchors.clone();
                let mut xs = anchors.clone();
                let mut scr = Vec::new();
                let mut done = 0;
                while done < model.params.iterations {
                    sinew::cpu::relax(
                        &model.relax_params,
                        &anchors,
                        model.spring_offsets(),
                        &model.springs,
                        &mut xs,
                        &mut scr,
                        every,
                        u32::MAX,
                    );
                    done += every;
                    let xv: Vec<Vec3> = xs.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
                    let (nx, _) = contact_step(
                        &c,
                        &skin.triangles,
                        &xv,
                        tfrac * extent,
                        dfrac * extent,
                        stiff,
                    );
                    for (a, b) in xs.iter_mut().zip(&nx) {
                        a[0] = b.x;
                        a[1] = b.y;
                        a[2] = b.z;
                    }
                }
                if std::env::var("NOVOL").is_err() {
                    sinew::cpu::volume::project_volume(
                        &model.volume_params,
                        &anchors,
                        &skin.triangles,
                        &skin.triangle_offsets,
                        &skin.vertex_triangles,
                        &model.clearance_offsets,
                        &model.clearance_triangles,
                        model.params.volume_projections,
                        &mut xs,
                    );
                }
                x = xs.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            }
            for _ in 0..iters {
                let (nx, _h) = contact_step(
                    &c,
                    &skin.triangles,
                    &x,
                    tfrac * extent,
                    dfrac * extent,
                    stiff,
                );
                x = nx;
            }
            let after = sinew::quality::crossings_beyond(&rest_cross, &x, &skin.triangles);
            let s_after = strain_max(model, &x);
            let lbs = sinew::import::lbs::skin_clip(&f.asset, clip, t)?;
            let lc = sinew::quality::crossings_beyond(&rest_cross, &lbs, &skin.triangles);
            let vol = (skin.volume(&x) - v0) / v0;
            wb = wb.max(before);
            wa = wa.max(after);
            wl = wl.max(lc);
            sb = sb.max(s_before);
            sa = sa.max(s_after);
            let lstrain = strain_max(model, &lbs);
            sl = sl.max(lstrain);
            if s_after > lstrain {
                worse += 1;
            }
            vmax = vmax.max(vol.abs());
        }
        println!(
            "{model_path} {clip}: V {} list {} ({:.1}/v, {build_s:.1}s) crossings {wb} -> {wa} (LBS {wl}) strain {sb:.2} -> {sa:.2} (LBS {sl:.2}) worse-frames {worse} |vol| {:.3} %",
            skin.vertex_count(),
            c.tris.len(),
            c.tris.len() as f32 / skin.vertex_count() as f32,
            100.0 * vmax
        );
    }
    Ok(())
}

/// Per vertex, the vertices of its 2-ring, sorted (triangles touching them are excluded from proximity).
fn two_ring_triangles(model: &sinew::model::Model) -> Vec<Vec<u32>> {
    let skin = &model.skin;
    (0..skin.vertex_count())
        .map(|v| {
            let mut ring = vec![v as u32];
            for e in skin.ring(v) {
                ring.push(skin.neighbours[e]);
            }
            let mut ring2 = ring.clone();
            for &u in &ring {
                for e in skin.ring(u as usize) {
                    ring2.push(skin.neighbours[e]);
                }
            }
            ring2.sort_unstable();
            ring2.dedup();
            ring2
        })
        .collect()
}

fn prox_project(
    m: &sinew::model::Model,
    x: &mut [[f32; 4]],
    anc: &[[f32; 4]],
    near: &[Vec<u32>],
    h: f32,
) {
    let tri = &m.skin.triangles;
    let n = x.len();
    let loc = m.volume_params.locality;
    let xv: Vec<Vec3> = x.iter().map(|a| Vec3::new(a[0], a[1], a[2])).collect();
    let mode = std::env::var("PMODE").unwrap_or_default();
    let res: Vec<([f32; 3], f32)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let a = sinew::cpu::normals::area_vector(
                x,
                tri,
                &m.skin.triangle_offsets,
                &m.skin.vertex_triangles,
                i,
            );
            let g = [a[0] / 6.0, a[1] / 6.0, a[2] / 6.0];
            let nrm = Vec3::from(a).normalize_or_zero();
            let mut best = f32::MAX;
            for t in tri {
                if t.iter().any(|k| near[i].binary_search(k).is_ok()) {
                    continue;
                }
                let [p, q, r] = t.map(|k| xv[k as usize]);
                let d = dist_point_triangle(xv[i], p, q, r);
                if mode == "front" {
                    let c = (p + q + r) / 3.0;
                    if (c - xv[i]).dot(nrm) < 0.0 {
                        continue;
                    }
                }
                best = best.min(d);
            }
            let d = (xv[i] - Vec3::new(anc[i][0], anc[i][1], anc[i][2])).length();
            let wl = if loc > 0.0 && mode != "noloc" {
                (d / loc).min(1.0)
            } else {
                1.0
            };
            let wc = ((best - 0.5 * h) / h).clamp(0.0, 1.0);
            (g, wl * wc)
        })
        .collect();
    let o = xv[0];
    let mut vol = 0.0f64;
    let mut den = 0.0f64;
    for i in 0..n {
        let gi = Vec3::from(res[i].0);
        vol += ((xv[i] - o).dot(gi)) as f64;
        den += (res[i].1 * gi.length_squared()) as f64;
    }
    let vol = vol / 3.0;
    if den <= 0.0 {
        return;
    }
    let lam = (m.volume_params.rest_volume as f64 - vol) / den;
    for i in 0..n {
        for c in 0..3 {
            x[i][c] += (lam * (res[i].1 * res[i].0[c]) as f64) as f32;
        }
    }
}
