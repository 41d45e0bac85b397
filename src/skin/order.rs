//! Renumbering a skin's welded vertices for memory locality (`Model::with_blends` does it to
//! skins of `model::REORDER_MIN_VERTICES` or more): a breadth-first order over the spring
//! network ([`locality_order`]) and the same skin in that order ([`permute_skin`]).

use super::{Skin, SkinParts};

/// A vertex order with locality: breadth-first (Cuthill–McKee) over the spring network,
/// from a far end of each connected piece, neighbours visited in ascending index.
///
/// The relaxation reads every neighbour's `x_j` for every vertex. In the order a mesh arrives
/// in (a subdivided mesh numbers its new vertices far from their neighbours; a polygonizer
/// sweeps slabs), those reads jump across the whole array and miss the caches once the skin
/// outgrows them. In breadth-first order every neighbour of a vertex of level `L` lies in
/// level `L - 1`, `L` or `L + 1`, so the `x_j` a thread reads stay within about three levels
/// (cross-sections of the skin: a few thousand vertices at a million) of where it is, which
/// fits the per-core cache. Starting from a far end (the last vertex a first search reaches)
/// keeps the levels narrow. Returns `order`: new vertex `k` is old vertex `order[k]`.
pub fn locality_order(skin: &Skin) -> Vec<u32> {
    let n = skin.vertex_count();
    let mut order: Vec<u32> = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    // Scratch for the first (probing) search of each piece.
    let mut probe_seen = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    let bfs = |start: usize,
               seen: &mut [bool],
               out: &mut Vec<u32>,
               queue: &mut std::collections::VecDeque<u32>| {
        seen[start] = true;
        queue.push_back(start as u32);
        while let Some(v) = queue.pop_front() {
            out.push(v);
            for e in skin.ring(v as usize) {
                let j = skin.neighbours[e] as usize;
                if !seen[j] {
                    seen[j] = true;
                    queue.push_back(j as u32);
                }
            }
        }
    };
    let mut probe = Vec::new();
    for root in 0..n {
        if seen[root] {
            continue;
        }
        probe.clear();
        bfs(root, &mut probe_seen, &mut probe, &mut queue);
        let far = *probe.last().expect("the root itself") as usize;
        bfs(far, &mut seen, &mut order, &mut queue);
    }
    order
}

/// The same skin with its welded vertices renumbered: new vertex `k` is old vertex `order[k]`
/// (a permutation). Rings stay in ascending (new) neighbour order, triangles are renumbered and
/// sorted by their first new corner (so that `normals` reads nearby triangles too), and the
/// per-vertex triangle lists stay ascending. Warnings describe the input and are kept.
pub fn permute_skin(skin: &Skin, order: &[u32]) -> Skin {
    let n = skin.vertex_count();
    assert_eq!(order.len(), n, "a permutation of the welded vertices");
    let mut new_of_old = vec![u32::MAX; n];
    for (k, &o) in order.iter().enumerate() {
        new_of_old[o as usize] = k as u32;
    }
    assert!(
        new_of_old.iter().all(|&k| k != u32::MAX),
        "order must name every vertex once"
    );

    let positions = order.iter().map(|&o| skin.positions[o as usize]).collect();
    let source_to_vertex = skin
        .source_to_vertex
        .iter()
        .map(|&v| new_of_old[v as usize])
        .collect();

    let mut neighbour_offsets = Vec::with_capacity(n + 1);
    let mut neighbours = Vec::with_capacity(skin.neighbours.len());
    let mut rest_lengths = Vec::with_capacity(skin.rest_lengths.len());
    neighbour_offsets.push(0u32);
    let mut ring: Vec<(u32, f32)> = Vec::new();
    for &o in order {
        ring.clear();
        ring.extend(skin.ring(o as usize).map(|e| {
            (
                new_of_old[skin.neighbours[e] as usize],
                skin.rest_lengths[e],
            )
        }));
        ring.sort_unstable_by_key(|r| r.0);
        for &(j, r) in &ring {
            neighbours.push(j);
            rest_lengths.push(r);
        }
        neighbour_offsets.push(neighbours.len() as u32);
    }

    let mut triangles: Vec<[u32; 3]> = skin
        .triangles
        .iter()
        .map(|t| t.map(|v| new_of_old[v as usize]))
        .collect();
    triangles.sort_by_key(|t| t[0].min(t[1]).min(t[2]));
    Skin::assemble(SkinParts {
        positions,
        triangles,
        source_to_vertex,
        neighbour_offsets,
        neighbours,
        rest_lengths,
        warnings: skin.warnings.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A grid skin renumbered is the same surface: every input vertex lands where it was,
    /// every ring holds the same neighbours (by position) with the same rest lengths, and
    /// `Skin::new` of the renumbered mesh rebuilds exactly the permuted skin.
    #[test]
    fn permuted_skin_is_the_same_network() {
        let w = 23usize;
        let mut p = Vec::new();
        let mut t = Vec::new();
        for y in 0..w {
            for x in 0..w {
                p.push(Vec3::new(x as f32, y as f32, ((x * y) % 5) as f32 * 0.1));
            }
        }
        for y in 0..w - 1 {
            for x in 0..w - 1 {
                let i = (y * w + x) as u32;
                t.push([i, i + 1, i + w as u32]);
                t.push([i + 1, i + w as u32 + 1, i + w as u32]);
            }
        }
        // Scramble the input order so that the curve has work to do.
        let mut rng = crate::math::SplitMix64(7);
        let mut scramble: Vec<usize> = (0..p.len()).collect();
        for i in (1..scramble.len()).rev() {
            scramble.swap(i, rng.below(i + 1));
        }
        let mut pos = vec![Vec3::ZERO; p.len()];
        for (new, &old) in scramble.iter().enumerate() {
            pos[new] = p[old];
        }
        let mut inv = vec![0u32; p.len()];
        for (new, &old) in scramble.iter().enumerate() {
            inv[old] = new as u32;
        }
        let tris: Vec<[u32; 3]> = t.iter().map(|t| t.map(|v| inv[v as usize])).collect();
        let skin = Skin::new(&pos, &tris);

        let order = locality_order(&skin);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..skin.vertex_count() as u32).collect::<Vec<_>>());
        let q = permute_skin(&skin, &order);
        for (s, &v) in q.source_to_vertex.iter().enumerate() {
            assert_eq!(q.positions[v as usize], pos[s]);
        }
        for (k, &o) in order.iter().enumerate() {
            let o = o as usize;
            let mut a: Vec<([u32; 3], u32)> = q
                .ring(k)
                .map(|e| {
                    (
                        q.positions[q.neighbours[e] as usize]
                            .to_array()
                            .map(f32::to_bits),
                        q.rest_lengths[e].to_bits(),
                    )
                })
                .collect();
            let mut b: Vec<([u32; 3], u32)> = skin
                .ring(o)
                .map(|e| {
                    (
                        skin.positions[skin.neighbours[e] as usize]
                            .to_array()
                            .map(f32::to_bits),
                        skin.rest_lengths[e].to_bits(),
                    )
                })
                .collect();
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b, "ring of old vertex {o}");
            assert!(
                q.neighbours[q.ring(k)].windows(2).all(|w| w[0] < w[1]),
                "ascending ring"
            );
        }
        let rebuilt = Skin::new(&q.positions, &q.triangles);
        assert_eq!(rebuilt.neighbour_offsets, q.neighbour_offsets);
        assert_eq!(rebuilt.neighbours, q.neighbours);
        assert_eq!(rebuilt.rest_lengths, q.rest_lengths);
        assert_eq!(rebuilt.triangle_offsets, q.triangle_offsets);
        assert_eq!(rebuilt.vertex_triangles, q.vertex_triangles);
        // Locality: the mean |i - j| over springs drops well below the scrambled order's.
        let spread = |s: &Skin| {
            (0..s.vertex_count())
                .flat_map(|i| s.ring(i).map(move |e| (i, e)))
                .map(|(i, e)| (i as f64 - s.neighbours[e] as f64).abs())
                .sum::<f64>()
                / s.neighbours.len() as f64
        };
        assert!(
            spread(&q) < 0.25 * spread(&skin),
            "{} vs {}",
            spread(&q),
            spread(&skin)
        );
    }
}
