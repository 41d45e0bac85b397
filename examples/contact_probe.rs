//! Measurement script (issue 12's contact term): on the dev clips, the CPU frames with a
//! vertex–triangle contact post-pass (`K` steps; `R`, `T`, `D`, `S`: candidate radius,
//! thickness, depth and stiffness as fractions of the extent; `INTER=n`: inside the
//! relaxation every n iterations) and, with `PROX=h` and `G=g`, the prototype of the volume
//! clearance and LBS blend that `cpu::volume` and `cpu::forward_map` now implement. Prints the
//! most crossings beyond the bind pose before and after, and the largest edge strain.
//! `K=8 R=0.08 D=0.03 S=1 INTER=8 cargo run --release --example contact_probe`
use glam::Vec3;
use rayon::prelude::*;
use sinew::compare::{fit_model, pose_for, Fitted};
use sinew::frame::Frame;
use sinew::model::{FrameInput, Model};
use sinew::quality::{crossings_beyond, Crossing};

use sinew::assets::DEV_CASES as CASES;

/// The library's CPU frame: the one place this script calls `cpu::frame`.
fn cpu_frame(model: &Model, input: &FrameInput, iterations: Option<u32>) -> Frame {
    sinew::cpu::frame(model, input, iterations).expect("the dev models are valid")
}

/// The number in environment variable `name`, `d` when unset or not a number.
fn env(name: &str, d: f32) -> f32 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

/// Per vertex, the triangles it is tested against (`offsets`: where each vertex's run starts
/// in `tris`).
struct Contact {
    offsets: Vec<u32>,
    tris: Vec<u32>,
}

/// The distance from `p` to the triangle `a b c`.
fn dist_point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    sinew::math::point_triangle_distance(p.to_array(), a.to_array(), b.to_array(), c.to_array())
}

/// Per vertex, the triangles in front of it at rest within `radius`, beyond its one-ring.
fn build(model: &Model, radius: f32) -> Contact {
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

/// One contact step: each vertex pushed out along the normal of its deepest candidate
/// violation (closer than `thickness` in front, up to `depth` behind), scaled by `stiffness`.
/// Returns the new positions and how many vertices moved.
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

/// The largest edge strain of the skin at `x`.
fn strain_max(model: &Model, x: &[Vec3]) -> f64 {
    sinew::compare::edge_strain(&model.skin, x).1
}

/// The xyz of each position.
fn vec3s(p: &[[f32; 4]]) -> Vec<Vec3> {
    p.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect()
}

/// The contact post-pass settings: candidate radius `R`, thickness `T` and depth `D` as
/// fractions of the extent, `K` steps of stiffness `S`.
struct Settings {
    rfrac: f32,
    tfrac: f32,
    dfrac: f32,
    iters: usize,
    stiff: f32,
}

impl Settings {
    /// Reads `R`, `T`, `D`, `K` and `S`.
    fn from_env() -> Settings {
        Settings {
            rfrac: env("R", 0.02),
            tfrac: env("T", 0.001),
            dfrac: env("D", 0.02),
            iters: env("K", 8.0) as usize,
            stiff: env("S", 0.5),
        }
    }
}

/// One frame's crossings beyond the bind pose and largest strain, before and after the
/// contact terms, beside LBS's.
struct FrameStats {
    before: usize,
    after: usize,
    lbs_crossings: usize,
    s_before: f64,
    s_after: f64,
    lbs_strain: f64,
    vol: f64,
}

/// The worst of a clip's frames.
#[derive(Default)]
struct Worst {
    wb: usize,
    wa: usize,
    wl: usize,
    sb: f64,
    sa: f64,
    sl: f64,
    vmax: f64,
    worse: usize,
}

impl Worst {
    /// Folds one frame in.
    fn add(&mut self, s: &FrameStats) {
        self.wb = self.wb.max(s.before);
        self.wa = self.wa.max(s.after);
        self.wl = self.wl.max(s.lbs_crossings);
        self.sb = self.sb.max(s.s_before);
        self.sa = self.sa.max(s.s_after);
        self.sl = self.sl.max(s.lbs_strain);
        if s.s_after > s.lbs_strain {
            self.worse += 1;
        }
        self.vmax = self.vmax.max(s.vol.abs());
    }
}

/// One fitted clip with its candidate lists and what its frames are measured against.
struct Case<'a> {
    f: &'a Fitted,
    clip: &'a str,
    settings: &'a Settings,
    extent: f32,
    c: Contact,
    build_s: f32,
    rest_cross: Vec<Crossing>,
    rest_near: Vec<Vec<u32>>,
    v0: f64,
    dur: f32,
}

impl<'a> Case<'a> {
    /// The skin's extent, the candidate lists (timed), the bind pose's crossings, 2-rings and
    /// volume, and the clip's duration.
    fn new(f: &'a Fitted, clip: &'a str, settings: &'a Settings) -> sinew::Result<Case<'a>> {
        let model = &f.model;
        let skin = &model.skin;
        let (lo, hi) = skin.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(l, h), p| (l.min(*p), h.max(*p)),
        );
        let extent = (hi - lo).max_element();
        let t0 = std::time::Instant::now();
        let c = build(model, settings.rfrac * extent);
        let build_s = t0.elapsed().as_secs_f32();
        let rest_cross = sinew::quality::edge_triangle_crossings(&skin.positions, &skin.triangles);
        let rest_near = two_ring_triangles(model);
        let v0 = skin.volume(&skin.positions);
        let dur = f.asset.clip_duration(clip)?;
        Ok(Case {
            f,
            clip,
            settings,
            extent,
            c,
            build_s,
            rest_cross,
            rest_near,
            v0,
            dur,
        })
    }

    /// Crossings beyond the bind pose.
    fn crossings(&self, x: &[Vec3]) -> usize {
        crossings_beyond(&self.rest_cross, x, &self.f.model.skin.triangles)
    }

    /// One contact step on `x` with the case's thickness, depth and stiffness.
    fn step(&self, x: &[Vec3]) -> (Vec<Vec3>, usize) {
        let s = self.settings;
        contact_step(
            &self.c,
            &self.f.model.skin.triangles,
            x,
            s.tfrac * self.extent,
            s.dfrac * self.extent,
            s.stiff,
        )
    }

    /// Deforms and measures eight frames evenly over the clip.
    fn measure(&self) -> sinew::Result<Worst> {
        let mut worst = Worst::default();
        for k in 0..8 {
            let t = k as f32 / 8.0 * self.dur;
            worst.add(&self.frame(k, t)?);
        }
        Ok(worst)
    }

    /// Frame `k` at `t`: the CPU frame (or, with `PROX`, the prototype solve), the contact
    /// terms (`INTER`, then `K` post-pass steps) and the measures before and after them.
    fn frame(&self, k: i32, t: f32) -> sinew::Result<FrameStats> {
        let model = &self.f.model;
        let input = model.frame_input(&pose_for(&self.f.asset, model, self.clip, t)?);
        let mut out = cpu_frame(model, &input, None);
        if let Ok(prox) = std::env::var("PROX") {
            let prox: f32 = prox.parse().unwrap();
            out.positions = self.prox_solve(prox, t, &out.anchors)?;
        }
        let mut x = vec3s(&out.positions);
        let before = self.crossings(&x);
        if std::env::var("STAGES").is_ok() {
            self.print_stages(k, t, &input, &out, &x, before)?;
        }
        let s_before = strain_max(model, &x);
        if let Ok(every) = std::env::var("INTER") {
            let every: u32 = every.parse().unwrap();
            x = self.interleaved(every, &out.anchors);
        }
        for _ in 0..self.settings.iters {
            let (nx, _h) = self.step(&x);
            x = nx;
        }
        let after = self.crossings(&x);
        let s_after = strain_max(model, &x);
        let lbs = sinew::import::lbs::skin_clip(&self.f.asset, self.clip, t)?;
        let lbs_crossings = self.crossings(&lbs);
        let vol = (model.skin.volume(&x) - self.v0) / self.v0;
        Ok(FrameStats {
            before,
            after,
            lbs_crossings,
            s_before,
            s_after,
            lbs_strain: strain_max(model, &lbs),
            vol,
        })
    }

    /// The prototype solve (`PROX=h`, `G=g`): anchors blended towards LBS by `g` times the
    /// vertex's missing glTF weight, relaxed, then (h > 0) the clearance-weighted volume
    /// projections.
    fn prox_solve(&self, prox: f32, t: f32, anchors: &[[f32; 4]]) -> sinew::Result<Vec<[f32; 4]>> {
        let model = &self.f.model;
        let g = env("G", 0.0);
        let lbs = sinew::import::lbs::skin_clip(&self.f.asset, self.clip, t)?;
        let mut anchors = anchors.to_vec();
        for (v, av) in anchors.iter_mut().enumerate() {
            let wmax = self
                .f
                .asset
                .influences
                .of(v)
                .map(|(_, w)| w)
                .fold(0.0, f32::max);
            let gam = (g * (1.0 - wmax)).clamp(0.0, 1.0);
            for (ac, lc) in av.iter_mut().zip(lbs[v].to_array()) {
                *ac += gam * (lc - *ac);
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
                prox_project(
                    model,
                    &mut xs,
                    &anchors,
                    &self.rest_near,
                    prox * self.extent,
                );
            }
        }
        Ok(xs)
    }

    /// `STAGES`: frame `k`'s crossings and strain at each stage (anchors, relaxed without the
    /// volume term, the frame, LBS).
    fn print_stages(
        &self,
        k: i32,
        t: f32,
        input: &FrameInput,
        out: &Frame,
        x: &[Vec3],
        before: usize,
    ) -> sinew::Result<()> {
        let model = &self.f.model;
        let a = vec3s(&out.anchors);
        let mut m2 = model.clone();
        m2.params.volume_projections = 0;
        let o2 = cpu_frame(&m2, input, None);
        let r = vec3s(&o2.positions);
        let lbs = sinew::import::lbs::skin_clip(&self.f.asset, self.clip, t)?;
        println!("  frame {k}: anchors {} relaxed {} +volume {before} lbs {}  strain A {:.2} R {:.2} V {:.2} L {:.2}",
            self.crossings(&a),
            self.crossings(&r),
            self.crossings(&lbs),
            strain_max(model,&a), strain_max(model,&r), strain_max(model,x), strain_max(model,&lbs));
        Ok(())
    }

    /// `INTER=n`: the relaxation from `anchors` with a contact step every `n` iterations, then
    /// (unless `NOVOL`) the model's volume projections.
    fn interleaved(&self, every: u32, anchors: &[[f32; 4]]) -> Vec<Vec3> {
        let model = &self.f.model;
        let skin = &model.skin;
        let anchors = anchors.to_vec();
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
            let xv = vec3s(&xs);
            let (nx, _) = self.step(&xv);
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
        vec3s(&xs)
    }

    /// The clip's summary line.
    fn print(&self, model_path: &str, worst: &Worst) {
        let Worst {
            wb,
            wa,
            wl,
            sb,
            sa,
            sl,
            vmax,
            worse,
        } = *worst;
        let (clip, build_s, c, skin) = (self.clip, self.build_s, &self.c, &self.f.model.skin);
        println!(
            "{model_path} {clip}: V {} list {} ({:.1}/v, {build_s:.1}s) crossings {wb} -> {wa} (LBS {wl}) strain {sb:.2} -> {sa:.2} (LBS {sl:.2}) worse-frames {worse} |vol| {:.3} %",
            skin.vertex_count(),
            c.tris.len(),
            c.tris.len() as f32 / skin.vertex_count() as f32,
            100.0 * vmax
        );
    }
}

fn main() -> sinew::Result<()> {
    let data = sinew::assets::dir();
    let settings = Settings::from_env();
    let only = std::env::var("ONLY").unwrap_or_default();
    for (model_path, clip) in CASES {
        if !only.is_empty() && !model_path.contains(&only) {
            continue;
        }
        let f = fit_model(&data.join(model_path), clip)?;
        let case = Case::new(&f, clip, &settings)?;
        let worst = case.measure()?;
        case.print(model_path, &worst);
    }
    Ok(())
}

/// Per vertex, the vertices of its 2-ring, sorted (triangles touching them are excluded from proximity).
fn two_ring_triangles(model: &Model) -> Vec<Vec<u32>> {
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

/// One volume projection of `x` towards the rest volume, each vertex's share weighted by its
/// distance from its anchor (up to `locality`) and its clearance to the triangles beyond its
/// 2-ring (from h/2 to 3h/2).
fn prox_project(m: &Model, x: &mut [[f32; 4]], anc: &[[f32; 4]], near: &[Vec<u32>], h: f32) {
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
    for (xi, (g, w)) in xv.iter().zip(&res) {
        let gi = Vec3::from(*g);
        vol += ((*xi - o).dot(gi)) as f64;
        den += (w * gi.length_squared()) as f64;
    }
    let vol = vol / 3.0;
    if den <= 0.0 {
        return;
    }
    let lam = (m.volume_params.rest_volume as f64 - vol) / den;
    for (xi, (g, w)) in x.iter_mut().zip(&res) {
        for (xc, gc) in xi.iter_mut().zip(g) {
            *xc += (lam * (w * gc) as f64) as f32;
        }
    }
}
