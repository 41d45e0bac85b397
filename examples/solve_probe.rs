//! Measurement script (issues 11/12): variants of the per-frame solve on the CPU reference,
//! on the eight dev clips. VARIANT=base | inter:K | smooth:S | post:M
#![allow(clippy::needless_range_loop)]
use glam::Vec3;
use sinew::assets::DEV_CASES as CASES;
use sinew::compare::{fit_model, fit_model_with, pose_for};
use sinew::cpu;

fn strain(model: &sinew::model::Model, x: &[Vec3]) -> f64 {
    sinew::compare::edge_strain(&model.skin, x).1
}

fn project(m: &sinew::model::Model, a: &[[f32; 4]], n: u32, x: &mut [[f32; 4]]) {
    let mut m2 = m.clone();
    m2.params.volume_projections = n;
    cpu::volume::project_model_volume(&m2, a, x);
}

fn env(name: &str, d: f32) -> f32 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

#[derive(Clone, Copy)]
struct Contact {
    k: u32,
    h: f32,
    depth: f32,
    cos: f32,
    s: f32,
    reproject: bool,
    rest: bool,
    mem: f32,
    edge: bool,
    clamp: f32,
    reach: f32,
    lists: bool,
    cap: usize,
}

fn vnormals(m: &sinew::model::Model, x: &[[f32; 4]]) -> Vec<Vec3> {
    let mut n = vec![[0.0f32; 4]; x.len()];
    cpu::normals(
        x,
        &m.skin.triangles,
        &m.skin.triangle_offsets,
        &m.skin.vertex_triangles,
        &mut n,
    );
    n.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect()
}

/// For vertex v: the deepest violation (h_v - d, triangle normal) among opposing triangles.
fn deepest(
    m: &sinew::model::Model,
    c: &Contact,
    x: &[Vec3],
    nv: &[Vec3],
    v: usize,
    h: f32,
) -> Option<(f32, Vec3, f32)> {
    let (h, depth) = if c.edge {
        let r = m.skin.ring(v);
        let n = r.len().max(1) as f32;
        let e: f32 = r.map(|e| m.skin.rest_lengths[e]).sum::<f32>() / n;
        ((c.h * e).min(h), c.depth * e)
    } else {
        (h, c.depth)
    };
    let mut best: Option<(f32, Vec3, f32)> = None;
    let all: Vec<u32>;
    let list: &[u32] = if c.cap > 0 {
        let mut f: Vec<(f32, u32)> = m
            .skin
            .triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| !t.contains(&(v as u32)))
            .map(|(ti, t)| {
                let [ra, rb, rc] = t.map(|k| m.skin.positions[k as usize]);
                (
                    sinew::math::point_triangle_distance(
                        m.skin.positions[v].to_array(),
                        ra.to_array(),
                        rb.to_array(),
                        rc.to_array(),
                    ),
                    ti as u32,
                )
            })
            .filter(|(d, _)| *d < c.reach)
            .collect();
        f.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        f.truncate(c.cap);
        all = f.into_iter().map(|x| x.1).collect();
        &all
    } else if c.lists {
        &m.clearance_triangles[m.clearance_offsets[v] as usize..m.clearance_offsets[v + 1] as usize]
    } else {
        all = (0..m.skin.triangles.len() as u32).collect();
        &all
    };
    for &ti in list {
        let tri = &m.skin.triangles[ti as usize];
        if tri.contains(&(v as u32)) {
            continue;
        }
        let [ra, rb, rc] = tri.map(|k| m.skin.positions[k as usize]);
        let rn = (rb - ra).cross(rc - ra).normalize_or_zero();
        let rv = m.skin.positions[v];
        let gap0 = sinew::math::point_triangle_distance(
            rv.to_array(),
            ra.to_array(),
            rb.to_array(),
            rc.to_array(),
        );
        let d0 = rn.dot(rv - ra);
        if gap0 >= c.reach {
            continue;
        }
        if gap0 < c.mem && d0 < 0.0 {
            continue;
        }
        let h = if gap0 < c.mem { h.min(gap0) } else { h };
        let [a, b, cc] = tri.map(|k| x[k as usize]);
        let n = (b - a).cross(cc - a);
        let l = n.length();
        if l == 0.0 {
            continue;
        }
        let n = n / l;
        if nv[v].dot(n) > -c.cos {
            continue;
        }
        let d = n.dot(x[v] - a);
        if d >= h || d < -depth {
            continue;
        }
        // inside the prism
        let q = x[v] - d * n;
        let inside = [(a, b), (b, cc), (cc, a)]
            .iter()
            .all(|(p0, p1)| (*p1 - *p0).cross(q - *p0).dot(n) >= 0.0);
        if !inside {
            continue;
        }
        let pen = h - d;
        if best.is_none_or(|bb| pen > bb.0) {
            best = Some((pen, n, d));
        }
    }
    best
}

fn gaps(m: &sinew::model::Model, c: &Contact, x: &[[f32; 4]]) -> Vec<f32> {
    let xs: Vec<Vec3> = x.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect();
    let nv = vnormals(m, x);
    (0..xs.len())
        .map(|v| match deepest(m, c, &xs, &nv, v, c.h) {
            Some((_, _, d)) => d.max(0.0),
            None => f32::MAX,
        })
        .collect()
}

fn contact_push(m: &sinew::model::Model, c: &Contact, rest_gap: &[f32], x: &mut [[f32; 4]]) {
    for _ in 0..c.k {
        let xs: Vec<Vec3> = x.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect();
        let nv = vnormals(m, x);
        let push: Vec<Vec3> = (0..xs.len())
            .map(|v| {
                let h = if c.edge { f32::MAX } else { c.h }.min(rest_gap[v]);
                match deepest(m, c, &xs, &nv, v, h) {
                    Some((pen, n, _)) => {
                        let emin = m
                            .skin
                            .ring(v)
                            .map(|e| m.skin.rest_lengths[e])
                            .fold(f32::MAX, f32::min);
                        c.s * pen.min(c.clamp * emin) * n
                    }
                    None => Vec3::ZERO,
                }
            })
            .collect();
        for v in 0..x.len() {
            for k in 0..3 {
                x[v][k] += push[v][k];
            }
        }
    }
}

fn main() -> sinew::Result<()> {
    let variant = std::env::var("VARIANT").unwrap_or("base".into());
    let (kind, arg) = variant.split_once(':').unwrap_or((&variant, "0"));
    let arg: u32 = arg.parse().unwrap_or(0);
    let only = std::env::var("ONLY").ok();
    let data = sinew::assets::dir();
    for (model, clip) in CASES {
        if let Some(o) = &only {
            if !model.contains(o.as_str()) {
                continue;
            }
        }
        let mut f = match std::env::var("OVERRIDE") {
            Ok(o) => fit_model_with(&data.join(model), clip, &o)?,
            Err(_) => fit_model(&data.join(model), clip)?,
        };
        if let Ok(spec) = std::env::var("FRAC") {
            // FRAC='contact_thickness=0.01,contact_steps=3': lengths as fractions of the extent
            // for names ending in thickness/band/clearance/locality, plain values otherwise.
            let (lo, hi) = f.model.skin.positions.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(l, h), p| (l.min(*p), h.max(*p)),
            );
            let e = (hi - lo).length();
            let fields: Vec<String> = spec
                .split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once('=').unwrap();
                    let v: f32 = v.parse().unwrap();
                    let length = ["thickness", "band", "clearance", "locality"]
                        .iter()
                        .any(|s| k.ends_with(s));
                    if length {
                        format!("\"{k}\": {}", v * e)
                    } else if k.ends_with("steps") || k.ends_with("projections") {
                        format!("\"{k}\": {}", v as u32)
                    } else {
                        format!("\"{k}\": {v}")
                    }
                })
                .collect();
            f = fit_model_with(
                &data.join(model),
                clip,
                &format!("{{{}}}", fields.join(", ")),
            )?;
        }
        if let Ok(frac) = std::env::var("SEAMFRAC") {
            let (lo, hi) = f.model.skin.positions.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(l, h), p| (l.min(*p), h.max(*p)),
            );
            let e = (hi - lo).length();
            let sb: f32 = frac.parse().unwrap();
            let ss = env("SEAMSTIFF", 0.1);
            f = fit_model_with(
                &data.join(model),
                clip,
                &format!("{{\"seam_band\": {}, \"seam_stiffness\": {ss}}}", sb * e),
            )?;
        }
        let m = &f.model;
        let tri = &m.skin.triangles;
        let rest = sinew::quality::edge_triangle_crossings(&m.skin.positions, tri);
        let v0 = m.skin.volume(&m.skin.positions);
        let duration = f.asset.clip_duration(clip)?;
        let extent = {
            let (lo, hi) = m.skin.positions.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(l, h), p| (l.min(*p), h.max(*p)),
            );
            (hi - lo).length()
        };
        let contact = Contact {
            k: env("K", 0.0) as u32,
            h: env("H", 0.005) * if env("EDGE", 0.0) > 0.0 { 1.0 } else { extent },
            depth: env("DEPTH", 0.02) * if env("EDGE", 0.0) > 0.0 { 1.0 } else { extent },
            cos: env("COS", 0.0),
            s: env("S", 1.0),
            reproject: env("REPROJECT", 1.0) > 0.0,
            rest: env("REST", 0.0) > 0.0,
            mem: env("MEM", 0.05) * extent,
            edge: env("EDGE", 0.0) > 0.0,
            clamp: env("CLAMP", 1e9),
            reach: env("REACH", 1e9) * extent,
            lists: env("LISTS", 0.0) > 0.0,
            cap: env("CAP", 0.0) as usize,
        };
        let rest_x: Vec<[f32; 4]> = m
            .skin
            .positions
            .iter()
            .map(|p| [p.x, p.y, p.z, 0.0])
            .collect();
        let rest_gap = if contact.rest {
            gaps(m, &contact, &rest_x)
        } else {
            vec![f32::MAX; rest_x.len()]
        };
        let (mut worst_c, mut worst_lc, mut worst_v, mut worse, mut smax, mut lmax) =
            (0, 0, 0.0f64, 0, 0.0f64, 0.0f64);
        for k in 0..8 {
            let t = k as f32 / 8.0 * duration;
            let input = m.frame_input(&pose_for(&f.asset, m, clip, t)?);
            let mut frames = vec![Default::default(); m.packed.slices.len()];
            let mut a = vec![[0.0f32; 4]; m.vertex_count()];
            cpu::virtual_anchors(m, &input, &mut frames, &mut a);
            let mut x = a.clone();
            let mut scratch = Vec::new();
            let p = &m.params;
            let relax = |x: &mut Vec<[f32; 4]>, s: &mut Vec<[f32; 4]>, it: u32| {
                cpu::relax(
                    &m.relax_params,
                    &a,
                    m.spring_offsets(),
                    &m.springs,
                    x,
                    s,
                    it,
                    p.check_every,
                );
            };
            match kind {
                "inter" => {
                    let k = arg.max(1);
                    let mut done = 0;
                    while done < p.iterations {
                        relax(&mut x, &mut scratch, k.min(p.iterations - done));
                        done += k;
                        project(m, &a, 1, &mut x);
                    }
                    project(m, &a, p.volume_projections, &mut x);
                }
                "smooth" => {
                    relax(&mut x, &mut scratch, p.iterations);
                    let before = x.clone();
                    project(m, &a, p.volume_projections, &mut x);
                    let mut d: Vec<Vec3> = (0..x.len())
                        .map(|i| Vec3::from_slice(&x[i][..3]) - Vec3::from_slice(&before[i][..3]))
                        .collect();
                    for _ in 0..arg {
                        let nd: Vec<Vec3> = (0..d.len())
                            .map(|i| {
                                let r = m.skin.ring(i);
                                let n = r.len() as f32;
                                let s: Vec3 = r.map(|e| d[m.skin.neighbours[e] as usize]).sum();
                                0.5 * d[i] + 0.5 * s / n.max(1.0)
                            })
                            .collect();
                        d = nd;
                    }
                    for i in 0..x.len() {
                        let q = Vec3::from_slice(&before[i][..3]) + d[i];
                        x[i] = [q.x, q.y, q.z, x[i][3]];
                    }
                    project(m, &a, p.volume_projections, &mut x);
                }
                "cinter" => {
                    let k = arg.max(1);
                    let mut done = 0;
                    let one = Contact { k: 1, ..contact };
                    while done < p.iterations {
                        relax(&mut x, &mut scratch, k.min(p.iterations - done));
                        done += k;
                        contact_push(m, &one, &rest_gap, &mut x);
                    }
                    project(m, &a, p.volume_projections, &mut x);
                }
                "frame" => {
                    x = cpu::frame(m, &input, None).positions;
                }
                "post" => {
                    relax(&mut x, &mut scratch, p.iterations);
                    project(m, &a, p.volume_projections, &mut x);
                    relax(&mut x, &mut scratch, arg);
                    project(m, &a, p.volume_projections, &mut x);
                }
                _ => {
                    relax(&mut x, &mut scratch, p.iterations);
                    project(m, &a, p.volume_projections, &mut x);
                }
            }
            let before_contact = x.clone();
            if contact.k > 0 {
                contact_push(m, &contact, &rest_gap, &mut x);
                if contact.reproject {
                    project(m, &a, p.volume_projections, &mut x);
                }
            }
            let xs: Vec<Vec3> = x.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect();
            let lbs = sinew::import::lbs::skin_clip(&f.asset, clip, t)?;
            let c = sinew::quality::crossings_beyond(&rest, &xs, tri);
            let lc = sinew::quality::crossings_beyond(&rest, &lbs, tri);
            let vol = (m.skin.volume(&xs) - v0) / v0;
            let (s, ls) = (strain(m, &xs), strain(m, &lbs));
            if std::env::var("DEBUG").is_ok() && s > ls {
                let skin = &m.skin;
                let mut best = (0.0f32, 0, 0, 0.0f32);
                for i in 0..skin.vertex_count() {
                    for e in skin.ring(i) {
                        let j = skin.neighbours[e] as usize;
                        let st = ((xs[i] - xs[j]).length() / skin.rest_lengths[e] - 1.0).abs();
                        if st > best.0 {
                            best = (st, i, j, skin.rest_lengths[e]);
                        }
                    }
                }
                let (_, i, j, l0) = best;
                let mv = |k: usize| {
                    (Vec3::from_slice(&x[k][..3]) - Vec3::from_slice(&before_contact[k][..3]))
                        .length()
                        / l0
                };
                let lst = ((lbs[i] - lbs[j]).length() / l0 - 1.0).abs();
                println!("   frame {k}: worst edge {i}-{j} strain {:.3} (lbs {:.3}) rest len {:.4} (extent {:.3}) contact moved {:.3} {:.3} edge lengths", best.0, lst, l0, extent, mv(i), mv(j));
            }
            worst_c = worst_c.max(c);
            worst_lc = worst_lc.max(lc);
            if vol.abs() > worst_v {
                worst_v = vol.abs();
            }
            worse += usize::from(s > ls);
            smax = smax.max(s);
            lmax = lmax.max(ls);
        }
        println!(
            "{variant:>10} {model:>16} {clip:>7}: crossings {worst_c:4} / {worst_lc:4}  |vol| {:.3} %  strain {smax:.3}/{lmax:.3} worse {worse}",
            100.0 * worst_v
        );
    }
    Ok(())
}
