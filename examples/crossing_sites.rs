//! Measurement script (issues 11 and 12: where sinew's skin crosses itself): per frame of one
//! clip (`FRAMES`, 8), sinew's and LBS's crossings beyond the bind pose, how many mesh hops
//! separate each crossing edge from its triangle (1: a fold between neighbours; 9+: distant
//! skin meeting), and the joint pairs (the dominant glTF joint of the edge's first vertex and
//! of the triangle's) where sinew crosses more than LBS. `FOCUS=Head` lists sinew's crossings
//! within that joint's skin with each vertex's distance from LBS; `VERTS=10,96` prints those
//! vertices' anchors, blend partners and weights; `OVERRIDE` replaces fitted `skin_params`
//! (`sinew::compare::fit_model_with`). On the CPU reference.
//!
//! `MODEL=wolf/Wolf.gltf CLIP=Gallop cargo run --release --example crossing_sites`
use std::collections::hash_map::Entry;
use std::collections::{BTreeMap, HashMap, VecDeque};

use glam::Vec3;
use sinew::backend::{BackendChoice, Deformer};
use sinew::compare::{fit_model, fit_model_with, Fitted};
use sinew::quality::{edge_triangle_crossings, Crossing};
use sinew::skin::Skin;

/// Per joint pair (sorted names), the new crossings of sinew's skin and of LBS's.
type JointPairs = BTreeMap<(String, String), (usize, usize)>;

/// Fits `MODEL`'s rig to `CLIP` (`OVERRIDE` edits the fitted `skin_params`).
fn fit(path: &std::path::Path, clip: &str) -> sinew::Result<Fitted> {
    Ok(match std::env::var("OVERRIDE") {
        Ok(o) => fit_model_with(path, clip, &o)?,
        Err(_) => fit_model(path, clip)?,
    })
}

/// `VERTS`: each listed vertex's anchor and blend partner with their weights, its LBS
/// influences (when the model has them) and its glTF weights.
fn print_verts(f: &Fitted, list: &str) {
    let m = &f.model;
    let name = |c: u32| -> String {
        if c & sinew::layout::ANCHOR_MUSCLE_BIT != 0 {
            format!("muscle-slice {}", c & !sinew::layout::ANCHOR_MUSCLE_BIT)
        } else {
            let r = &m.body.rigids[c as usize];
            format!(
                "{} ({:?}, seg {})",
                r.name, r.kind, m.body.skeleton.segments[r.segment].name
            )
        }
    };
    for v in list.split(',').map(|s| s.parse::<usize>().unwrap()) {
        println!(
            "v{v}: anchor {} w {:.3}; blend {} w {:.3}",
            name(m.anchors[v].code),
            m.anchor_weights[v],
            name(m.blend_anchors[v].code),
            m.blend_weights[v]
        );
        if !m.lbs_influences.is_empty() {
            let i = m.lbs_influences[v];
            println!(
                "     lbs {:?} {:?}",
                i.segments.map(|s| m
                    .body
                    .skeleton
                    .segments
                    .get(s as usize)
                    .map(|x| x.name.clone())),
                i.weights
            );
        }
        let w: Vec<_> = f
            .asset
            .influences
            .of(v)
            .map(|(j, w)| {
                (
                    f.asset.joints[f.asset.skin_joints[j as usize]].name.clone(),
                    w,
                )
            })
            .collect();
        println!("     gltf {w:?}");
    }
}

/// Hop distance from the edge u-v to the triangle t over the mesh graph (99 beyond 8 hops).
fn hops(skin: &Skin, u: u32, v: u32, t: [u32; 3]) -> usize {
    let mut seen = HashMap::new();
    let mut q = VecDeque::new();
    for s in [u, v] {
        seen.insert(s, 0usize);
        q.push_back(s);
    }
    while let Some(a) = q.pop_front() {
        let d = seen[&a];
        if t.contains(&a) {
            return d;
        }
        if d >= 8 {
            continue;
        }
        for e in skin.ring(a as usize) {
            let b = skin.neighbours[e];
            if let Entry::Vacant(e) = seen.entry(b) {
                e.insert(d + 1);
                q.push_back(b);
            }
        }
    }
    99
}

/// One fitted clip and its bind pose's crossings.
struct Sites<'a> {
    f: &'a Fitted,
    clip: &'a str,
    tri: &'a [[u32; 3]],
    rest: Vec<Crossing>,
}

impl<'a> Sites<'a> {
    /// The bind pose's crossings.
    fn new(f: &'a Fitted, clip: &'a str) -> Sites<'a> {
        let tri = &f.model.skin.triangles;
        let rest = edge_triangle_crossings(&f.model.skin.positions, tri);
        Sites { f, clip, tri, rest }
    }

    /// The glTF joint with the largest weight on vertex v.
    fn dominant(&self, v: u32) -> String {
        let f = self.f;
        let (j, _) = f
            .asset
            .influences
            .of(v as usize)
            .fold(
                (0u16, -1.0f32),
                |b, (j, w)| if w > b.1 { (j, w) } else { b },
            );
        f.asset.joints[f.asset.skin_joints[j as usize]].name.clone()
    }

    /// The crossings of `p` that the bind pose does not have.
    fn new_crossings(&self, p: &[Vec3]) -> Vec<Crossing> {
        edge_triangle_crossings(p, self.tri)
            .into_iter()
            .filter(|c| self.rest.binary_search(c).is_err())
            .collect()
    }

    /// Frame `k` at `t`: the crossing counts, the hop histogram, (`FOCUS`) the focus joint's
    /// crossings, and the joint pairs where sinew crosses more than LBS.
    fn frame(&self, deformer: &mut Deformer, k: usize, t: f32) -> sinew::Result<()> {
        let f = self.f;
        let input = f
            .model
            .frame_input(&sinew::compare::pose_for(&f.asset, &f.model, self.clip, t)?);
        let d = deformer.frame(&input)?;
        let sinew_p: Vec<Vec3> = d
            .positions
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let lbs_p = sinew::import::lbs::skin_clip(&f.asset, self.clip, t)?;
        let (groups, tot) = self.joint_pairs(&sinew_p, &lbs_p);
        println!("frame {k}: sinew {} lbs {}", tot.0, tot.1);
        let hist = self.hop_histogram(&sinew_p, &lbs_p);
        println!(
            "   hops 1..9+: sinew {:?} lbs {:?}",
            &hist[0][1..],
            &hist[1][1..]
        );
        if let Ok(focus) = std::env::var("FOCUS") {
            self.print_focus(&focus, &sinew_p, &lbs_p);
        }
        for ((a, b), (s, l)) in groups {
            if s > l {
                println!("   {a:>24} x {b:<24} sinew {s:3} lbs {l:3}");
            }
        }
        Ok(())
    }

    /// The new crossings of sinew's skin and of LBS's per joint pair (the dominant joints of
    /// the edge's first vertex and of the triangle's), and in all.
    fn joint_pairs(&self, sinew_p: &[Vec3], lbs_p: &[Vec3]) -> (JointPairs, (usize, usize)) {
        let tri = self.tri;
        let mut groups = JointPairs::new();
        let mut tot = (0, 0);
        for (which, p) in [(0, sinew_p), (1, lbs_p)] {
            for c in self.new_crossings(p) {
                let ((u, _v), t) = c;
                let a = self.dominant(u);
                let b = self.dominant(tri[t as usize][0]);
                let key = if a <= b { (a, b) } else { (b, a) };
                let e = groups.entry(key).or_default();
                if which == 0 {
                    e.0 += 1;
                    tot.0 += 1;
                } else {
                    e.1 += 1;
                    tot.1 += 1;
                }
            }
        }
        (groups, tot)
    }

    /// Per skin (sinew's, LBS's), how many new crossings lie h hops from their triangle, at
    /// index h (9: 9 or more).
    fn hop_histogram(&self, sinew_p: &[Vec3], lbs_p: &[Vec3]) -> [[usize; 10]; 2] {
        let skin = &self.f.model.skin;
        let mut hist = [[0usize; 10]; 2];
        for (h_which, p) in hist.iter_mut().zip([sinew_p, lbs_p]) {
            for c in self.new_crossings(p) {
                let ((u, v), t) = c;
                let h = hops(skin, u, v, self.tri[t as usize]).min(9);
                h_which[h] += 1;
            }
        }
        hist
    }

    /// `FOCUS`: sinew's new crossings within the focus joint's skin, with each vertex's
    /// distance from LBS.
    fn print_focus(&self, focus: &str, sinew_p: &[Vec3], lbs_p: &[Vec3]) {
        let tri = self.tri;
        for c in self.new_crossings(sinew_p) {
            let ((u, v), t) = c;
            if self.dominant(u) != focus || self.dominant(tri[t as usize][0]) != focus {
                continue;
            }
            let dev = |i: u32| (sinew_p[i as usize] - lbs_p[i as usize]).length();
            let r = self.f.model.skin.positions[u as usize];
            println!(
                "      edge {u}-{v} tri {:?} rest {:.3?} dev edge {:.4} {:.4} tri {:.4} {:.4} {:.4}",
                tri[t as usize], r, dev(u), dev(v),
                dev(tri[t as usize][0]), dev(tri[t as usize][1]), dev(tri[t as usize][2])
            );
        }
    }
}

fn main() -> sinew::Result<()> {
    let model = std::env::var("MODEL").unwrap_or("wolf/Wolf.gltf".into());
    let clip = std::env::var("CLIP").unwrap_or("Gallop".into());
    let path = sinew::assets::dir().join(&model);
    let f = fit(&path, &clip)?;
    let sites = Sites::new(&f, &clip);
    if let Ok(list) = std::env::var("VERTS") {
        print_verts(&f, &list);
    }
    let frames: usize = std::env::var("FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let duration = f.asset.clip_duration(&clip)?;
    let mut deformer = Deformer::new(&f.model, BackendChoice::Cpu)?;
    for k in 0..frames {
        let t = k as f32 / frames as f32 * duration;
        sites.frame(&mut deformer, k, t)?;
    }
    Ok(())
}
