//! The tetrahedra of `polygonize`'s cubes and the surface piece of each sign pattern.
//!
//! Every cube is cut into six tetrahedra around its main diagonal (the Kuhn triangulation: the
//! tetrahedron of the axis order `(a, b, c)` has the corners `0, e_a, e_a+e_b, e_a+e_b+e_c`).
//! Every cube is cut the same way, so neighbouring cubes split their shared face along the same
//! diagonal and the tetrahedra fit together. Within one tetrahedron the surface crosses three or
//! four of its edges and is one triangle or a quad (two triangles). Because the surface is then
//! the zero set of a function that is linear on each tetrahedron, it is a closed 2-manifold
//! wherever `f > 0` on the box boundary. Triangle winding comes from a table built on the
//! tetrahedron's own corners, so it is consistent everywhere and faces outward (toward
//! increasing `f`).

use std::sync::OnceLock;

use glam::Vec3;

/// A tetrahedron edge as two cube corners (bit 0 = x, bit 1 = y, bit 2 = z), lower corner first.
pub(super) type Edge = (u8, u8);

/// The surface piece of one tetrahedron, by the edges it crosses.
#[derive(Clone, Copy, Debug)]
pub(super) enum Case {
    /// No crossing: the four corners are on one side.
    Empty,
    /// One triangle, outward winding.
    Tri([Edge; 3]),
    /// A quad in outward cyclic order.
    Quad([Edge; 4]),
}

/// The six Kuhn tetrahedra of the unit cube, one per axis order: `0, e_a, e_a+e_b, 7`.
pub(super) const TETS: [[u8; 4]; 6] = [
    [0, 1, 3, 7], // x, y, z
    [0, 1, 5, 7], // x, z, y
    [0, 2, 3, 7], // y, x, z
    [0, 2, 6, 7], // y, z, x
    [0, 4, 5, 7], // z, x, y
    [0, 4, 6, 7], // z, y, x
];

/// For every tetrahedron and every inside-mask of its four corners, the surface piece.
///
/// The winding is fixed on a template: the piece through the *midpoints* of the crossed edges,
/// which is the zero set of the function that is -1 on inside corners, +1 on outside ones and
/// linear in between. That surface is consistently oriented by its gradient, so the winding
/// that faces it from inside to outside is consistent across all tetrahedra, whatever the real
/// roots on the edges.
pub(super) fn case_table() -> &'static [[Case; 16]; 6] {
    static TABLE: OnceLock<[[Case; 16]; 6]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let pos = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32);
        let edge = |a: u8, b: u8| if a < b { (a, b) } else { (b, a) };
        let mid = |e: Edge| (pos(e.0) + pos(e.1)) * 0.5;
        let mut table = [[Case::Empty; 16]; 6];
        for (t, tet) in TETS.iter().enumerate() {
            for (mask, case) in table[t].iter_mut().enumerate() {
                let ins: Vec<u8> = (0..4)
                    .filter(|i| mask >> i & 1 == 1)
                    .map(|i| tet[i])
                    .collect();
                let outs: Vec<u8> = (0..4)
                    .filter(|i| mask >> i & 1 == 0)
                    .map(|i| tet[i])
                    .collect();
                if ins.is_empty() || outs.is_empty() {
                    continue;
                }
                let centroid = |v: &[u8]| v.iter().map(|&c| pos(c)).sum::<Vec3>() / v.len() as f32;
                let outward = centroid(&outs) - centroid(&ins);
                *case = if ins.len() == 2 {
                    let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
                    // Consecutive edges share a corner, so this is the quad's boundary.
                    let mut q = [edge(a, c), edge(a, d), edge(b, d), edge(b, c)];
                    let n = (mid(q[2]) - mid(q[0])).cross(mid(q[3]) - mid(q[1]));
                    if n.dot(outward) < 0.0 {
                        q.reverse();
                    }
                    Case::Quad(q)
                } else {
                    let (apex, base) = if ins.len() == 1 {
                        (ins[0], &outs)
                    } else {
                        (outs[0], &ins)
                    };
                    let mut e = [
                        edge(apex, base[0]),
                        edge(apex, base[1]),
                        edge(apex, base[2]),
                    ];
                    let n = (mid(e[1]) - mid(e[0])).cross(mid(e[2]) - mid(e[0]));
                    if n.dot(outward) < 0.0 {
                        e.swap(1, 2);
                    }
                    Case::Tri(e)
                };
            }
        }
        table
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The six tetrahedra fill the cube (their volumes are 1/6 each and they do not overlap: the
    /// axis order of a point's coordinates names its one tetrahedron).
    #[test]
    fn kuhn_tetrahedra_tile_the_cube() {
        let pos = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32);
        let mut total = 0.0;
        for t in TETS {
            let [a, b, c, d] = t.map(pos);
            let v = (b - a).cross(c - a).dot(d - a).abs() / 6.0;
            assert!((v - 1.0 / 6.0).abs() < 1e-6);
            total += v;
            // Every edge is between coordinate-wise comparable corners.
            for i in 0..4 {
                for j in i + 1..4 {
                    assert_eq!(t[i] & t[j], t[i], "{t:?}");
                }
            }
        }
        assert!((total - 1.0).abs() < 1e-6);
    }
}
