//! Skin–skin contact (`cpu::contact`, `shaders/contact.wgsl`) against independent truth: the
//! push of one vertex into one triangle worked out by hand (which pairs act, how far, along
//! what), the rest pose as a fixed point on the fitted dev skins, and the GPU twin against
//! the CPU on a posed fox that LBS folds through itself. The bar on the dev clips (crossings
//! no more than LBS's) is in `tests/dev_models.rs`.

use glam::Vec3;
use sinew::compare::fit_model;
use sinew::cpu::contact::{
    contact_pushes, deeper, pair_depth, plane_distance, resolve_contact, triangle_plane,
    ContactGrid,
};
use sinew::layout::{chunk_count, ContactParams, NORMAL_CLASSES};

const THICKNESS: f32 = 0.05;

fn params(vertex_count: u32, triangle_count: u32, stiffness: f32) -> ContactParams {
    let buckets = sinew::skin::contact::table_buckets(triangle_count as usize);
    ContactParams {
        vertex_count,
        triangle_count,
        buckets,
        chunk_count: chunk_count(buckets as usize * NORMAL_CLASSES as usize),
        thickness: THICKNESS,
        memory: 0.5,
        reach: 0.2,
        stiffness,
    }
}

/// The pushes of one contact step on `positions` (vertex normals `normals`), the skin at rest
/// `rest` with vertex rest normals `rest_normals` (`w`: the most a step moves the vertex).
fn pushes(
    p: &ContactParams,
    positions: &[[f32; 4]],
    normals: &[[f32; 4]],
    triangles: &[[u32; 3]],
    rest: &[[f32; 4]],
    rest_normals: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    let mut grid = ContactGrid::new(p);
    let mut push = vec![[0.0f32; 4]; positions.len()];
    contact_pushes(
        p,
        positions,
        normals,
        triangles,
        rest,
        rest_normals,
        &mut grid,
        &mut push,
    );
    assert!(grid.table.iter().all(|&c| c == 0), "the table ends at zero");
    assert_eq!(grid.bounds[0], 0, "the radius is cleared for the next step");
    push
}

/// One triangle in the plane z = 0 (normal +z) and a vertex (index 3) near it, whose normal
/// is `normal`; at rest the vertex was at `rest_p` with rest normal −z.
fn one_pair_at(
    p: [f32; 3],
    normal: [f32; 3],
    rest_p: [f32; 3],
    max_push: f32,
    stiffness: f32,
) -> [f32; 4] {
    let triangle = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
    ];
    let mut positions = triangle.to_vec();
    positions.push([p[0], p[1], p[2], 1.0]);
    let mut rest = triangle.to_vec();
    // w: how deep behind a triangle the vertex is still pushed out.
    rest.push([rest_p[0], rest_p[1], rest_p[2], 0.2]);
    let up = [0.0, 0.0, 1.0, 0.0];
    let normals = [up, up, up, [normal[0], normal[1], normal[2], 0.0]];
    let rest_normals = [
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, -1.0, max_push],
    ];
    let push = pushes(
        &params(4, 1, stiffness),
        &positions,
        &normals,
        &[[0, 1, 2]],
        &rest,
        &rest_normals,
    );
    assert_eq!(
        &push[..3],
        &[[0.0, 0.0, 0.0, 1.0]; 3],
        "the triangle's own corners"
    );
    push[3]
}

/// As `one_pair_at`, the vertex far from the triangle at rest (its gap is the thickness).
fn one_pair(p: [f32; 3], normal: [f32; 3], max_push: f32, stiffness: f32) -> [f32; 4] {
    one_pair_at(p, normal, [0.2, 0.2, -1.0], max_push, stiffness)
}

#[test]
fn a_vertex_that_entered_a_facing_triangle_is_pushed_out_to_its_gap() {
    let down = [0.0, 0.0, -1.0];
    // 0.01 behind the triangle, allowed 0.05 in front: pushed 0.06 along +z.
    let p = one_pair([0.2, 0.2, -0.01], down, 1.0, 1.0);
    assert!(
        p[0] == 0.0 && p[1] == 0.0 && (p[2] - 0.06).abs() < 1e-7,
        "{p:?}"
    );
    assert_eq!(p[3], 1.0, "the weight volume_apply reads");
    // In front but closer than the gap: pushed to the gap.
    let p = one_pair([0.2, 0.2, 0.02], down, 1.0, 1.0);
    assert!((p[2] - 0.03).abs() < 1e-7, "{p:?}");
    // Half the penetration at stiffness 0.5; no more than max_push.
    let p = one_pair([0.2, 0.2, -0.01], down, 1.0, 0.5);
    assert!((p[2] - 0.03).abs() < 1e-7, "{p:?}");
    let p = one_pair([0.2, 0.2, -0.01], down, 0.02, 1.0);
    assert!((p[2] - 0.02).abs() < 1e-7, "{p:?}");
}

#[test]
fn pairs_that_do_not_face_are_beside_or_are_deep_behind_do_not_act() {
    let none = [0.0, 0.0, 0.0, 1.0];
    // The vertex's sheet faces the same way as the triangle's (smooth skin, a neighbour).
    assert_eq!(one_pair([0.2, 0.2, -0.01], [0.0, 0.0, 1.0], 1.0, 1.0), none);
    // Beside the triangle, not over it.
    assert_eq!(
        one_pair([0.9, 0.9, -0.01], [0.0, 0.0, -1.0], 1.0, 1.0),
        none
    );
    // Deeper behind than depth (0.2): there by right.
    assert_eq!(
        one_pair([0.2, 0.2, -0.25], [0.0, 0.0, -1.0], 1.0, 1.0),
        none
    );
    // Farther in front than the gap.
    assert_eq!(one_pair([0.2, 0.2, 0.07], [0.0, 0.0, -1.0], 1.0, 1.0), none);
}

/// What the rest pose remembers: near at rest and in front, the pair may close to its rest
/// gap and no further; near at rest and behind, the vertex belongs there (no pair); a
/// triangle that faced the vertex's way at rest is its own skin (no pair).
#[test]
fn a_pair_near_at_rest_keeps_its_rest_side_and_gap() {
    let down = [0.0, 0.0, -1.0];
    // 0.03 in front at rest: allowed min(0.05, 0.03); now 0.01 in front, pushed 0.02.
    let p = one_pair_at([0.2, 0.2, 0.01], down, [0.2, 0.2, 0.03], 1.0, 1.0);
    assert!((p[2] - 0.02).abs() < 1e-7, "{p:?}");
    // Now 0.04 in front: beyond its rest gap, no push (the thickness alone would push).
    let p = one_pair_at([0.2, 0.2, 0.04], down, [0.2, 0.2, 0.03], 1.0, 1.0);
    assert_eq!(p, [0.0, 0.0, 0.0, 1.0]);
    // 0.03 behind at rest, and behind now: no pair.
    let p = one_pair_at([0.2, 0.2, -0.01], down, [0.2, 0.2, -0.03], 1.0, 1.0);
    assert_eq!(p, [0.0, 0.0, 0.0, 1.0]);
    // Far at rest but there the triangle faced the vertex's way (rest normals +z and +z).
    let triangle = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
    ];
    let mut x = triangle.to_vec();
    x.push([0.2, 0.2, -0.01, 1.0]);
    let mut rest = triangle.to_vec();
    rest.push([0.2, 0.2, -1.0, 0.2]);
    let n = [0.0, 0.0, 1.0, 0.0];
    let push = pushes(
        &params(4, 1, 1.0),
        &x,
        &[n, n, n, [0.0, 0.0, -1.0, 0.0]],
        &[[0, 1, 2]],
        &rest,
        &[n, n, n, [0.0, 0.0, 1.0, 1.0]],
    );
    assert_eq!(push[3], [0.0, 0.0, 0.0, 1.0]);
}

fn as4(p: &[Vec3]) -> Vec<[f32; 4]> {
    p.iter().map(|v| [v.x, v.y, v.z, 1.0]).collect()
}

fn max_move(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (Vec3::from_slice(&p[..3]) - Vec3::from_slice(&q[..3])).length())
        .fold(0.0, f32::max)
}

#[test]
fn the_rest_pose_is_a_fixed_point_on_the_fitted_skins() {
    sinew::require_assets!();
    for (model, clip) in [("fox/Fox.glb", "Run"), ("wolf/Wolf.gltf", "Walk")] {
        let f = fit_model(&sinew::assets::path(model), clip).unwrap();
        let m = &f.model;
        assert!(
            m.contact_steps() > 0 && !m.contact_rest_normals.is_empty(),
            "{model}"
        );
        let rest = as4(&m.skin.positions);
        let mut x = rest.clone();
        resolve_contact(m, &mut x);
        let moved = max_move(&rest, &x);
        assert!(
            moved <= 1e-6 * m.skin.extent(),
            "{model}: the rest pose moved by {moved}"
        );
    }
}

#[test]
fn the_gpu_contact_is_its_cpu_twin_on_a_folded_fox() {
    sinew::require_assets!();
    let f = fit_model(&sinew::assets::path("fox/Fox.glb"), "Run").unwrap();
    let m = &f.model;
    let extent = m.skin.extent();
    let ctx =
        sinew::gpu::GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    let mut engine = sinew::gpu::Engine::new(&ctx, m).unwrap();
    let duration = f.asset.clip_duration("Run").unwrap();
    let mut moved_most = 0.0f32;
    for k in [2, 5] {
        let t = k as f32 / 8.0 * duration;
        // LBS folds the fox through itself: the contact has work to do.
        let start = as4(&sinew::import::lbs::skin_clip(&f.asset, "Run", t).unwrap());
        let mut cpu = start.clone();
        resolve_contact(m, &mut cpu);
        engine.run_contact(&start).unwrap();
        let gpu = engine.read_back().unwrap().positions;
        let err = max_move(&cpu, &gpu);
        assert!(
            f64::from(err) <= sinew::conformance::CONTACT_BOUND * f64::from(extent),
            "frame {k}: GPU and CPU differ by {err} (extent {extent})"
        );
        moved_most = moved_most.max(max_move(&start, &cpu));
    }
    assert!(
        moved_most > 1e-3 * extent,
        "the contact moved the LBS fox by only {moved_most}"
    );
}

/// Two unit squares 0.1 apart, facing each other (the lower one's normal +z, the upper one's
/// −z): each vertex's rest gap is the other sheet's 0.1; a sheet alone, or a reach below
/// the gap, has none. Its pairs are the other sheet's two triangles with that gap remembered
/// (min(thickness, 0.1)), never its own sheet's (they face its way).
#[test]
fn facing_sheets_are_each_others_gap_and_pairs() {
    let square = |z: f32| {
        [
            Vec3::new(0.0, 0.0, z),
            Vec3::new(1.0, 0.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(0.0, 1.0, z),
        ]
    };
    let mut positions = square(0.0).to_vec();
    positions.extend(square(0.1));
    let triangles = vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]];
    let skin = sinew::skin::Skin::new(&positions, &triangles);
    let gaps = sinew::skin::contact::rest_gaps(&skin, 1.0);
    for (v, g) in gaps.iter().enumerate() {
        assert!((g - 0.1).abs() < 1e-6, "vertex {v}: gap {g}");
    }
    assert!(sinew::skin::contact::rest_gaps(&skin, 0.05)
        .iter()
        .all(|g| g.is_infinite()));
    let alone = sinew::skin::Skin::new(&square(0.0), &[[0, 1, 2], [0, 2, 3]]);
    assert!(sinew::skin::contact::rest_gaps(&alone, 1.0)
        .iter()
        .all(|g| g.is_infinite()));

    // The upper sheet moved down to z = 0.03: each sheet's vertices are pushed out of the
    // other's gap (min(thickness 0.05, rest distance 0.1)) by 0.02, the lower down, the upper
    // up; at rest nothing moves.
    let rest: Vec<[f32; 4]> = positions.iter().map(|p| [p.x, p.y, p.z, 0.2]).collect();
    let mut x = rest.clone();
    for p in &mut x[4..] {
        p[2] = 0.03;
    }
    let up = [0.0, 0.0, 1.0, 0.0];
    let down = [0.0, 0.0, -1.0, 0.0];
    let normals: Vec<[f32; 4]> = (0..8).map(|v| if v < 4 { up } else { down }).collect();
    let rest_normals: Vec<[f32; 4]> = sinew::skin::contact::rest_normals(&skin);
    for (v, n) in rest_normals.iter().enumerate() {
        let want = if v < 4 { 1.0 } else { -1.0 };
        assert_eq!(&n[..3], &[0.0, 0.0, want], "vertex {v}");
        assert_eq!(n[3], 0.25, "a quarter of the shortest edge");
    }
    let p = params(8, 4, 1.0);
    let still = pushes(&p, &rest, &normals, &triangles, &rest, &rest_normals);
    assert!(still.iter().all(|q| q[..3] == [0.0; 3]), "{still:?}");
    let push = pushes(&p, &x, &normals, &triangles, &rest, &rest_normals);
    for (v, q) in push.iter().enumerate() {
        let want = if v < 4 { -0.02 } else { 0.02 };
        assert!(
            q[0] == 0.0 && q[1] == 0.0 && (q[2] - want).abs() < 1e-6,
            "vertex {v}: {q:?}"
        );
    }
}

/// The hash finds every acting pair: one step's pushes on the fox's LBS Run (8 frames; LBS
/// folds it through itself) are, bit for bit, those of the deepest pair over every triangle of
/// the skin (the same pair test, `plane_distance` and `pair_depth`, for each of the 576
/// triangles) — with the
/// model's table and with its 64 buckets at four times the model's thickness (cells four times
/// as wide, more pairs acting).
#[test]
fn the_hash_finds_the_deepest_pair_over_every_triangle() {
    sinew::require_assets!();
    let f = fit_model(&sinew::assets::path("fox/Fox.glb"), "Run").unwrap();
    let m = &f.model;
    let skin = &m.skin;
    let mut crowded = m.contact_params;
    crowded.buckets = 64;
    crowded.chunk_count = chunk_count(64 * NORMAL_CLASSES as usize);
    crowded.thickness *= 4.0;
    crowded.memory *= 4.0;
    crowded.reach *= 4.0;
    let duration = f.asset.clip_duration("Run").unwrap();
    for (p, least) in [(m.contact_params, 1), (crowded, 20)] {
        let mut acting = 0;
        for k in 0..8 {
            let x = as4(
                &sinew::import::lbs::skin_clip(&f.asset, "Run", k as f32 / 8.0 * duration).unwrap(),
            );
            let mut normals = vec![[0.0f32; 4]; x.len()];
            sinew::cpu::normals(
                &x,
                &skin.triangles,
                &skin.triangle_offsets,
                &skin.vertex_triangles,
                &mut normals,
            );
            let got = pushes(
                &p,
                &x,
                &normals,
                &skin.triangles,
                &m.contact_rest,
                &m.contact_rest_normals,
            );
            for (v, got) in got.iter().enumerate() {
                let xv = [x[v][0], x[v][1], x[v][2]];
                let nv = [normals[v][0], normals[v][1], normals[v][2]];
                let rest = m.contact_rest[v];
                let rest_n = m.contact_rest_normals[v];
                let (mut deepest, mut best, mut along) = (0.0f32, u32::MAX, [0.0f32; 3]);
                for (k, tri) in skin.triangles.iter().enumerate() {
                    let [a, b, c] =
                        tri.map(|i| [x[i as usize][0], x[i as usize][1], x[i as usize][2]]);
                    let plane = triangle_plane(a, b, c);
                    let Some(d) = plane_distance(&p, xv, nv, rest[3], plane) else {
                        continue;
                    };
                    let depth = pair_depth(
                        &p,
                        &x,
                        &m.contact_rest,
                        v as u32,
                        xv,
                        d,
                        rest,
                        [rest_n[0], rest_n[1], rest_n[2]],
                        [tri[0], tri[1], tri[2], k as u32],
                        plane,
                    );
                    if deeper(depth, k as u32, deepest, best) {
                        (deepest, best, along) = (depth, k as u32, [plane[0], plane[1], plane[2]]);
                    }
                }
                let s = p.stiffness * deepest.min(rest_n[3]);
                let want = [along[0] * s, along[1] * s, along[2] * s, 1.0];
                assert_eq!(got, &want, "vertex {v} ({p:?})");
                acting += usize::from(deepest > 0.0);
            }
        }
        assert!(
            acting >= least,
            "only {acting} pushes over the clip ({p:?})"
        );
    }
}

/// The rest gaps (found through the skin's BVH, whose nodes are skipped by their normal
/// cones) are those of the plain definition read over every triangle: not containing the
/// vertex or its neighbours, not facing its way at rest, within the reach. On the creature's
/// 1,000-vertex skin, with a reach a fifteenth of its height.
#[test]
fn the_rest_gaps_are_the_brute_force_definition() {
    use sinew::skin::contact::{rest_gaps, SAME_FACING_COS};
    let skin = sinew::creature::Creature::new(1_000).skin;
    let (lo, hi) = skin.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let mut vertex_normals = vec![Vec3::ZERO; skin.vertex_count()];
    let tri_normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|k| skin.positions[k as usize]);
        (b - a).cross(c - a)
    };
    for t in &skin.triangles {
        for &k in t {
            vertex_normals[k as usize] += tri_normal(t);
        }
    }
    let gap_reach = (hi - lo).y / 15.0;
    let gaps = rest_gaps(&skin, gap_reach);
    for v in 0..skin.vertex_count() {
        let x = skin.positions[v];
        let normal = vertex_normals[v].normalize_or_zero();
        let ring: Vec<u32> = skin
            .ring(v)
            .map(|e| skin.neighbours[e])
            .chain([v as u32])
            .collect();
        let other = |t: &[u32; 3]| {
            !t.iter().any(|k| ring.contains(k))
                && normal.dot(tri_normal(t).normalize_or_zero()) <= SAME_FACING_COS
        };
        let distance = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|k| skin.positions[k as usize].to_array());
            sinew::math::point_triangle_distance(x.to_array(), a, b, c)
        };
        let gap = skin
            .triangles
            .iter()
            .filter(|t| other(t))
            .map(distance)
            .filter(|&d| d < gap_reach)
            .fold(f32::INFINITY, f32::min);
        assert_eq!(gaps[v], gap, "vertex {v}");
    }
    assert!(gaps.iter().any(|g| g.is_finite()), "no vertex had a gap");
    assert!(
        gaps.iter().any(|g| g.is_infinite()),
        "every vertex had a gap"
    );
}
