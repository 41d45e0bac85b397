//! Keeping the main surface of a polygonized mesh: its connected components through shared
//! vertices, by union-find, and the largest of them.

use glam::Vec3;

/// The connected component (through shared vertices) with the most triangles, ties to the one
/// seen first; vertices keep their relative order. Polygonizing a shape near the grid's
/// resolution can leave specks apart from the main surface; this keeps the main surface.
pub fn largest_component(vertices: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut parent: Vec<u32> = (0..vertices.len() as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let up = parent[parent[i as usize] as usize];
            parent[i as usize] = up;
            i = up;
        }
        i
    }
    for t in triangles {
        let r0 = find(&mut parent, t[0]);
        for &v in &t[1..] {
            let r = find(&mut parent, v);
            if r != r0 {
                // Union toward the smaller index, so the result does not depend on hashing.
                let (lo, hi) = (r.min(r0), r.max(r0));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut count = vec![0usize; vertices.len()];
    let mut first_seen = vec![usize::MAX; vertices.len()];
    for (ti, t) in triangles.iter().enumerate() {
        let r = find(&mut parent, t[0]) as usize;
        count[r] += 1;
        first_seen[r] = first_seen[r].min(ti);
    }
    let Some(best) = (0..vertices.len())
        .filter(|&r| count[r] > 0)
        .max_by_key(|&r| (count[r], std::cmp::Reverse(first_seen[r])))
    else {
        return (Vec::new(), Vec::new());
    };
    let mut remap = vec![u32::MAX; vertices.len()];
    let mut kept = Vec::new();
    for i in 0..vertices.len() {
        if find(&mut parent, i as u32) as usize == best {
            remap[i] = kept.len() as u32;
            kept.push(vertices[i]);
        }
    }
    let tris = triangles
        .iter()
        .filter(|t| remap[t[0] as usize] != u32::MAX)
        .map(|t| t.map(|i| remap[i as usize]))
        .collect();
    (kept, tris)
}
