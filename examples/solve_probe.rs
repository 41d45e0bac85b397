//! Measurement script (issues 11/12): variants of the per-frame solve on the CPU reference,
//! on the eight dev clips. VARIANT=base | inter:K | smooth:S | post:M
use std::borrow::Cow;
use std::path::Path;

use glam::Vec3;
use sinew::assets::DEV_CASES as CASES;
use sinew::compare::{fit_model, fit_model_with, pose_for, Fitted};
use sinew::cpu;
use sinew::model::{FrameInput, Model};
use sinew::quality::Crossing;

/// The library's CPU frame: the one place this script calls `cpu::frame`.
fn cpu_frame(model: &Model, input: &FrameInput, iterations: Option<u32>) -> sinew::frame::Frame {
    cpu::frame(model, input, iterations).expect("the dev models are valid")
}

/// The largest edge strain of the skin at `x`.
fn strain(model: &Model, x: &[Vec3]) -> f64 {
    sinew::compare::edge_strain(&model.skin, x).1
}

/// `n` volume projections of `x` towards the anchors `a`.
fn project(m: &Model, a: &[[f32; 4]], n: u32, x: &mut [[f32; 4]]) {
    let mut m2 = m.clone();
    m2.params.volume_projections = n;
    cpu::volume::project_model_volume(&m2, a, x);
}

/// The number in environment variable `name`, `d` when unset or not a number.
fn env(name: &str, d: f32) -> f32 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

/// The length of the diagonal of the points' bounding box.
fn diagonal(points: &[Vec3]) -> f32 {
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    (hi - lo).length()
}

/// The solve variant to measure: `VARIANT=kind:arg`.
struct Variant {
    name: String,
    kind: String,
    arg: u32,
}

impl Variant {
    /// Reads `VARIANT` (`base` when unset; the argument is 0 when absent or not a number).
    fn from_env() -> Variant {
        let name = std::env::var("VARIANT").unwrap_or("base".into());
        let (kind, arg) = name.split_once(':').unwrap_or((&name, "0"));
        let kind = kind.to_string();
        let arg: u32 = arg.parse().unwrap_or(0);
        Variant { name, kind, arg }
    }
}

/// Fits the rig (`OVERRIDE` edits the fitted `skin_params`), then refits it when `FRAC` or
/// `SEAMFRAC` give lengths as fractions of the skin's extent.
fn fit_case(path: &Path, clip: &str) -> sinew::Result<Fitted> {
    let mut f = match std::env::var("OVERRIDE") {
        Ok(o) => fit_model_with(path, clip, &o)?,
        Err(_) => fit_model(path, clip)?,
    };
    if let Ok(spec) = std::env::var("FRAC") {
        let e = diagonal(&f.model.skin.positions);
        f = fit_model_with(path, clip, &frac_overrides(&spec, e))?;
    }
    if let Ok(frac) = std::env::var("SEAMFRAC") {
        let e = diagonal(&f.model.skin.positions);
        let sb: f32 = frac.parse().unwrap();
        let ss = env("SEAMSTIFF", 0.1);
        f = fit_model_with(
            path,
            clip,
            &format!("{{\"seam_band\": {}, \"seam_stiffness\": {ss}}}", sb * e),
        )?;
    }
    Ok(f)
}

/// The `skin_params` overrides of `FRAC='contact_thickness=0.01,contact_steps=3'`: lengths as
/// fractions of the extent `e` for names ending in thickness/band/clearance/locality, plain
/// values otherwise.
fn frac_overrides(spec: &str, e: f32) -> String {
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
    format!("{{{}}}", fields.join(", "))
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

impl Contact {
    /// The contact post-pass settings from `K`, `H`, `DEPTH`, ... (lengths as fractions of
    /// `extent` unless `EDGE`, where `H` and `DEPTH` are in mean ring edge lengths).
    fn from_env(extent: f32) -> Contact {
        Contact {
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
        }
    }
}

/// The skin's vertex normals at `x`.
fn vnormals(m: &Model, x: &[[f32; 4]]) -> Vec<Vec3> {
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

/// The triangles vertex v is tested against: the `cap` nearest at rest within `reach`, the
/// model's clearance list (`lists`), or all of them.
fn candidates<'m>(m: &'m Model, c: &Contact, v: usize) -> Cow<'m, [u32]> {
    if c.cap > 0 {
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
        Cow::Owned(f.into_iter().map(|x| x.1).collect())
    } else if c.lists {
        Cow::Borrowed(
            &m.clearance_triangles
                [m.clearance_offsets[v] as usize..m.clearance_offsets[v + 1] as usize],
        )
    } else {
        Cow::Owned((0..m.skin.triangles.len() as u32).collect())
    }
}

/// For vertex v: the deepest violation (h_v - d, triangle normal) among opposing triangles.
fn deepest(
    m: &Model,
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
    for &ti in candidates(m, c, v).iter() {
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

/// Per vertex at `x`, its distance in front of the triangle of its deepest violation (at
/// least 0; `f32::MAX` when none).
fn gaps(m: &Model, c: &Contact, x: &[[f32; 4]]) -> Vec<f32> {
    let xs: Vec<Vec3> = x.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect();
    let nv = vnormals(m, x);
    (0..xs.len())
        .map(|v| match deepest(m, c, &xs, &nv, v, c.h) {
            Some((_, _, d)) => d.max(0.0),
            None => f32::MAX,
        })
        .collect()
}

/// `c.k` contact steps: each pushes every vertex out of its deepest violation.
fn contact_push(m: &Model, c: &Contact, rest_gap: &[f32], x: &mut [[f32; 4]]) {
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
        for (xv, pv) in x.iter_mut().zip(&push) {
            for (xk, pk) in xv.iter_mut().zip(pv.to_array()) {
                *xk += pk;
            }
        }
    }
}

/// One frame's relaxation and volume projection towards its virtual anchors.
struct Solver<'a> {
    m: &'a Model,
    a: &'a [[f32; 4]],
    scratch: Vec<[f32; 4]>,
}

impl Solver<'_> {
    /// `it` iterations of the spring relaxation.
    fn relax(&mut self, x: &mut Vec<[f32; 4]>, it: u32) {
        let m = self.m;
        cpu::relax(
            &m.relax_params,
            self.a,
            m.spring_offsets(),
            &m.springs,
            x,
            &mut self.scratch,
            it,
            m.params.check_every,
        );
    }

    /// `n` volume projections.
    fn project(&self, x: &mut [[f32; 4]], n: u32) {
        project(self.m, self.a, n, x);
    }

    /// `smooth:S`: relax and project, smooth the projection's displacement S times over the
    /// one-ring, apply it to the relaxed skin and project again.
    fn smoothed(&mut self, x: &mut Vec<[f32; 4]>, rounds: u32) {
        let m = self.m;
        let (p, skin) = (&m.params, &m.skin);
        self.relax(x, p.iterations);
        let before = x.clone();
        self.project(x, p.volume_projections);
        let mut d: Vec<Vec3> = x
            .iter()
            .zip(&before)
            .map(|(xi, bi)| Vec3::from_slice(&xi[..3]) - Vec3::from_slice(&bi[..3]))
            .collect();
        for _ in 0..rounds {
            let nd: Vec<Vec3> = (0..d.len())
                .map(|i| {
                    let r = skin.ring(i);
                    let n = r.len() as f32;
                    let s: Vec3 = r.map(|e| d[skin.neighbours[e] as usize]).sum();
                    0.5 * d[i] + 0.5 * s / n.max(1.0)
                })
                .collect();
            d = nd;
        }
        for ((xi, bi), di) in x.iter_mut().zip(&before).zip(&d) {
            let q = Vec3::from_slice(&bi[..3]) + *di;
            *xi = [q.x, q.y, q.z, xi[3]];
        }
        self.project(x, p.volume_projections);
    }
}

/// One frame's skin after and before the contact post-pass.
struct Solved {
    x: Vec<[f32; 4]>,
    before_contact: Vec<[f32; 4]>,
}

/// One frame's measures against the bind pose and the glTF's LBS.
struct FrameStats {
    crossings: usize,
    lbs_crossings: usize,
    vol: f64,
    strain: f64,
    lbs_strain: f64,
}

/// The worst of a clip's frames.
#[derive(Default)]
struct Worst {
    c: usize,
    lc: usize,
    v: f64,
    worse: usize,
    smax: f64,
    lmax: f64,
}

impl Worst {
    /// Folds one frame in.
    fn add(&mut self, s: &FrameStats) {
        self.c = self.c.max(s.crossings);
        self.lc = self.lc.max(s.lbs_crossings);
        if s.vol.abs() > self.v {
            self.v = s.vol.abs();
        }
        self.worse += usize::from(s.strain > s.lbs_strain);
        self.smax = self.smax.max(s.strain);
        self.lmax = self.lmax.max(s.lbs_strain);
    }

    /// The clip's summary line.
    fn print(&self, variant: &str, model: &str, clip: &str) {
        let Worst {
            c: worst_c,
            lc: worst_lc,
            v: worst_v,
            worse,
            smax,
            lmax,
        } = *self;
        println!(
            "{variant:>10} {model:>16} {clip:>7}: crossings {worst_c:4} / {worst_lc:4}  |vol| {:.3} %  strain {smax:.3}/{lmax:.3} worse {worse}",
            100.0 * worst_v
        );
    }
}

/// One fitted clip with what its frames are measured against.
struct Case<'a> {
    f: &'a Fitted,
    clip: &'a str,
    /// The bind pose's crossings.
    rest: Vec<Crossing>,
    v0: f64,
    duration: f32,
    extent: f32,
    contact: Contact,
    rest_gap: Vec<f32>,
}

impl<'a> Case<'a> {
    /// The bind pose's crossings and volume, the clip's duration, the contact settings and
    /// (`REST`) the bind pose's gaps.
    fn new(f: &'a Fitted, clip: &'a str) -> sinew::Result<Case<'a>> {
        let m = &f.model;
        let tri = &m.skin.triangles;
        let rest = sinew::quality::edge_triangle_crossings(&m.skin.positions, tri);
        let v0 = m.skin.volume(&m.skin.positions);
        let duration = f.asset.clip_duration(clip)?;
        let extent = diagonal(&m.skin.positions);
        let contact = Contact::from_env(extent);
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
        Ok(Case {
            f,
            clip,
            rest,
            v0,
            duration,
            extent,
            contact,
            rest_gap,
        })
    }

    /// Solves and measures eight frames evenly over the clip.
    fn measure(&self, variant: &Variant) -> sinew::Result<Worst> {
        let mut worst = Worst::default();
        for k in 0..8 {
            let t = k as f32 / 8.0 * self.duration;
            let Solved { x, before_contact } = self.solve(variant, t)?;
            let stats = self.frame_stats(k, t, &x, &before_contact)?;
            worst.add(&stats);
        }
        Ok(worst)
    }

    /// The frame at `t`: virtual anchors, the variant's solve, then the contact post-pass
    /// (`K` steps). Returns the skin after and before the post-pass.
    fn solve(&self, variant: &Variant, t: f32) -> sinew::Result<Solved> {
        let m = &self.f.model;
        let input = m.frame_input(&pose_for(&self.f.asset, m, self.clip, t)?);
        let mut frames = vec![Default::default(); m.packed.slices.len()];
        let mut a = vec![[0.0f32; 4]; m.vertex_count()];
        cpu::virtual_anchors(m, &input, &mut frames, &mut a);
        let mut x = a.clone();
        let mut solver = Solver {
            m,
            a: &a,
            scratch: Vec::new(),
        };
        self.solve_variant(&mut solver, variant, &input, &mut x);
        let before_contact = x.clone();
        if self.contact.k > 0 {
            contact_push(m, &self.contact, &self.rest_gap, &mut x);
            if self.contact.reproject {
                solver.project(&mut x, m.params.volume_projections);
            }
        }
        Ok(Solved { x, before_contact })
    }

    /// The variant's relaxation and volume projection of `x` (the anchors on entry).
    fn solve_variant(
        &self,
        solver: &mut Solver,
        variant: &Variant,
        input: &FrameInput,
        x: &mut Vec<[f32; 4]>,
    ) {
        let m = &self.f.model;
        let p = &m.params;
        let arg = variant.arg;
        match variant.kind.as_str() {
            "inter" => {
                let k = arg.max(1);
                let mut done = 0;
                while done < p.iterations {
                    solver.relax(x, k.min(p.iterations - done));
                    done += k;
                    solver.project(x, 1);
                }
                solver.project(x, p.volume_projections);
            }
            "smooth" => solver.smoothed(x, arg),
            "cinter" => {
                let k = arg.max(1);
                let mut done = 0;
                let one = Contact {
                    k: 1,
                    ..self.contact
                };
                while done < p.iterations {
                    solver.relax(x, k.min(p.iterations - done));
                    done += k;
                    contact_push(m, &one, &self.rest_gap, x);
                }
                solver.project(x, p.volume_projections);
            }
            "frame" => {
                *x = cpu_frame(m, input, None).positions;
            }
            "post" => {
                solver.relax(x, p.iterations);
                solver.project(x, p.volume_projections);
                solver.relax(x, arg);
                solver.project(x, p.volume_projections);
            }
            _ => {
                solver.relax(x, p.iterations);
                solver.project(x, p.volume_projections);
            }
        }
    }

    /// Frame `k`'s crossings, volume change and strain beside LBS's (`DEBUG`: prints its worst
    /// edge when its strain exceeds LBS's).
    fn frame_stats(
        &self,
        k: i32,
        t: f32,
        x: &[[f32; 4]],
        before_contact: &[[f32; 4]],
    ) -> sinew::Result<FrameStats> {
        let m = &self.f.model;
        let tri = &m.skin.triangles;
        let xs: Vec<Vec3> = x.iter().map(|q| Vec3::new(q[0], q[1], q[2])).collect();
        let lbs = sinew::import::lbs::skin_clip(&self.f.asset, self.clip, t)?;
        let c = sinew::quality::crossings_beyond(&self.rest, &xs, tri);
        let lc = sinew::quality::crossings_beyond(&self.rest, &lbs, tri);
        let vol = (m.skin.volume(&xs) - self.v0) / self.v0;
        let (s, ls) = (strain(m, &xs), strain(m, &lbs));
        if std::env::var("DEBUG").is_ok() && s > ls {
            self.print_worst_edge(k, &xs, &lbs, x, before_contact);
        }
        Ok(FrameStats {
            crossings: c,
            lbs_crossings: lc,
            vol,
            strain: s,
            lbs_strain: ls,
        })
    }

    /// Frame `k`'s most strained edge: its strain and LBS's, its rest length, and how far the
    /// contact post-pass moved its ends (in rest lengths).
    fn print_worst_edge(
        &self,
        k: i32,
        xs: &[Vec3],
        lbs: &[Vec3],
        x: &[[f32; 4]],
        before_contact: &[[f32; 4]],
    ) {
        let skin = &self.f.model.skin;
        let mut best = (0.0f32, 0, 0, 0.0f32);
        for (i, &xi) in xs.iter().enumerate() {
            for e in skin.ring(i) {
                let j = skin.neighbours[e] as usize;
                let st = ((xi - xs[j]).length() / skin.rest_lengths[e] - 1.0).abs();
                if st > best.0 {
                    best = (st, i, j, skin.rest_lengths[e]);
                }
            }
        }
        let (_, i, j, l0) = best;
        let mv = |k: usize| {
            (Vec3::from_slice(&x[k][..3]) - Vec3::from_slice(&before_contact[k][..3])).length() / l0
        };
        let lst = ((lbs[i] - lbs[j]).length() / l0 - 1.0).abs();
        let extent = self.extent;
        println!("   frame {k}: worst edge {i}-{j} strain {:.3} (lbs {:.3}) rest len {:.4} (extent {:.3}) contact moved {:.3} {:.3} edge lengths", best.0, lst, l0, extent, mv(i), mv(j));
    }
}

fn main() -> sinew::Result<()> {
    let variant = Variant::from_env();
    let only = std::env::var("ONLY").ok();
    let data = sinew::assets::dir();
    for (model, clip) in CASES {
        if let Some(o) = &only {
            if !model.contains(o.as_str()) {
                continue;
            }
        }
        let f = fit_case(&data.join(model), clip)?;
        let case = Case::new(&f, clip)?;
        case.measure(&variant)?.print(&variant.name, model, clip);
    }
    Ok(())
}
