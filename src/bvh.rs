//! A bounding-volume hierarchy of axis-aligned boxes over triangles, for nearest-point queries.
//!
//! The tree splits the triangles at the median centroid along the longest axis of their
//! centroids' box, down to leaves of a few triangles. A query walks it nearer child first and
//! skips every box farther away than the best triangle found so far, so it touches a handful
//! of leaves instead of every triangle. The nearest point on one triangle is Ericson's method
//! (*Real-Time Collision Detection*, §5.1.5): find which of the seven Voronoi regions (3
//! vertices, 3 edges, the face) holds the point from six dot products, then project.
//!
//! Anchoring measures mesh bones and the muscles' drawn meshes with it, the fit its surface
//! queries (`fit::surface`), and the contact term the skin's rest gaps (`skin::contact`);
//! f32 throughout, as the skin is.

use glam::Vec3;

use crate::math::Nearest;

/// The nearest point of triangle `abc` to `p` (Ericson, *Real-Time Collision Detection* 5.1.5).
/// Degenerate triangles (zero area) fall back to the nearest of their edges.
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a; // vertex region A
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b; // vertex region B
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3)); // edge AB
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c; // vertex region C
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6)); // edge AC
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))); // edge BC
    }
    let sum = va + vb + vc;
    if sum.is_nan() || sum <= 0.0 {
        // Zero area: the face region is empty, the nearest point is on an edge.
        return [
            closest_on_segment(p, a, b),
            closest_on_segment(p, b, c),
            closest_on_segment(p, a, c),
        ]
        .into_iter()
        .min_by(|x, y| {
            (*x - p)
                .length_squared()
                .total_cmp(&(*y - p).length_squared())
        })
        .unwrap_or(a);
    }
    let denom = 1.0 / sum;
    a + ab * (vb * denom) + ac * (vc * denom) // face
}

/// The nearest point of segment `ab` to `p`.
fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 <= 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
}

/// Squared distance from `p` to the box `[lo, hi]` (zero inside).
#[inline]
pub fn box_distance_squared(p: Vec3, lo: Vec3, hi: Vec3) -> f32 {
    let d = (lo - p).max(p - hi).max(Vec3::ZERO);
    d.length_squared()
}

/// A nearest-point answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the query to `point`, in the mesh's units (skin units at anchoring).
    pub distance: f32,
    /// The nearest point, on triangle `triangle`, in the mesh's (world) frame.
    pub point: Vec3,
    /// Index of the triangle in the input list.
    pub triangle: usize,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Interior: index of the second child (the first is the next node). Leaf: first triangle.
    index: u32,
    /// Triangles in a leaf; 0 for an interior node.
    count: u32,
    /// The node's triangles are `first..first + len` in leaf order (leaf or interior).
    first: u32,
    len: u32,
}

/// Triangles stored in tree order, with the tree.
#[derive(Clone, Debug)]
pub struct TriangleBvh {
    nodes: Vec<Node>,
    /// Corners of each triangle, in leaf order.
    corners: Vec<[Vec3; 3]>,
    /// Input index of each triangle, in leaf order.
    original: Vec<u32>,
}

const LEAF_SIZE: usize = 4;
/// Rounding in the box and triangle distances must never prune the true nearest triangle, so
/// boxes count as this much nearer than computed.
const BOX_SLACK: f32 = 1.0 - 1e-5;

impl TriangleBvh {
    /// Builds the tree. Every index must be below `vertices.len()` (callers validate input).
    pub fn new(vertices: &[Vec3], triangles: &[[u32; 3]]) -> TriangleBvh {
        let corners_in: Vec<[Vec3; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| vertices[i as usize]))
            .collect();
        let centroids: Vec<Vec3> = corners_in
            .iter()
            .map(|c| (c[0] + c[1] + c[2]) / 3.0)
            .collect();
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            build(&corners_in, &centroids, &mut order, 0, &mut nodes);
        }
        let corners = order.iter().map(|&i| corners_in[i as usize]).collect();
        TriangleBvh {
            nodes,
            corners,
            original: order,
        }
    }

    /// The number of triangles stored (all the input's, degenerate ones included).
    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }

    /// The box around all triangles, `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.nodes.first().map(|n| (n.lo, n.hi))
    }

    /// The nearest point on any triangle to `p`; `None` only without triangles.
    pub fn nearest(&self, p: Vec3) -> Option<Hit> {
        self.nearest_within(p, f32::INFINITY)
    }

    /// The nearest point on any triangle to `p` if it is at most `max_distance` away (ties at
    /// exactly `max_distance` are returned). Of equally near triangles the first in tree order
    /// wins, which is fixed for a given input.
    pub fn nearest_within(&self, p: Vec3, max_distance: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        // Search a hair beyond the bound (squaring rounds), then hold the answer to the bound.
        let mut best_d2 = if max_distance.is_finite() {
            max_distance * max_distance / BOX_SLACK
        } else {
            f32::INFINITY
        };
        let mut best: Option<(Vec3, u32)> = None;
        // Depth is at most ~log2(n / LEAF_SIZE) + 1 for a median split, far below 64.
        let mut stack = [(0u32, 0.0f32); 64];
        let mut top = 0usize;
        let root = &self.nodes[0];
        stack[0] = (0, box_distance_squared(p, root.lo, root.hi) * BOX_SLACK);
        top += 1;
        while top > 0 {
            top -= 1;
            let (ni, nd2) = stack[top];
            if nd2 > best_d2 {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let start = node.index as usize;
                for t in start..start + node.count as usize {
                    let [a, b, c] = self.corners[t];
                    let q = closest_point_on_triangle(p, a, b, c);
                    let d2 = (q - p).length_squared();
                    if d2 < best_d2 || (best.is_none() && d2 <= best_d2) {
                        best_d2 = d2;
                        best = Some((q, t as u32));
                    }
                }
                continue;
            }
            let (l, r) = (ni + 1, node.index);
            let dl = self.child_distance(p, l);
            let dr = self.child_distance(p, r);
            // Push the farther child first so the nearer is visited next.
            let (near, far) = if dl <= dr {
                ((l, dl), (r, dr))
            } else {
                ((r, dr), (l, dl))
            };
            if far.1 <= best_d2 {
                stack[top] = far;
                top += 1;
            }
            if near.1 <= best_d2 {
                stack[top] = near;
                top += 1;
            }
        }
        best.map(|(point, t)| Hit {
            distance: best_d2.sqrt(),
            point,
            triangle: self.original[t as usize] as usize,
        })
        .filter(|h| h.distance <= max_distance)
    }

    /// How many nodes the tree has (`0..node_count()` are the nodes `k_nearest` asks about).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The input indices of the triangles under node `i`.
    pub fn node_triangles(&self, i: usize) -> &[u32] {
        let n = &self.nodes[i];
        &self.original[n.first as usize..(n.first + n.len) as usize]
    }

    /// The `k` nearest triangles closer than `reach` to `p` that `distance` admits, as
    /// `(distance, input index)`, nearest first and equal distances by index: exactly the first
    /// `k` of what sorting every admitted triangle would give, found without visiting the rest.
    /// `distance(t)` is the distance of input triangle `t` to `p`, `None` where `t` does not
    /// count; it must not be below the true distance (boxes are pruned by it). `skip(i)` may
    /// say that no triangle under node `i` is admitted, so the walk does not go there.
    pub fn k_nearest(
        &self,
        p: Vec3,
        k: usize,
        reach: f32,
        skip: impl Fn(usize) -> bool,
        mut distance: impl FnMut(u32) -> Option<f32>,
    ) -> Vec<(f32, u32)> {
        let mut best: Vec<(f32, u32)> = Vec::with_capacity(k + 1);
        if self.nodes.is_empty() || k == 0 {
            return best;
        }
        let key = |a: &(f32, u32), b: &(f32, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        // A box is opened while it may hold a triangle nearer than the bound: the reach until
        // `k` are found, then the k-th distance (ties included: a lower index may displace it).
        let bound2 = |best: &Vec<(f32, u32)>| {
            let d = if best.len() == k {
                best[k - 1].0
            } else {
                reach
            };
            d * d / BOX_SLACK
        };
        // Nearest box first (best-first): once the nearest box left is beyond the bound, so
        // is every other, and the walk stops.
        let mut open = std::collections::BinaryHeap::new();
        let root = &self.nodes[0];
        open.push(Nearest(
            box_distance_squared(p, root.lo, root.hi) * BOX_SLACK,
            0,
        ));
        while let Some(Nearest(nd2, ni)) = open.pop() {
            if nd2 > bound2(&best) {
                break;
            }
            if skip(ni as usize) {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let start = node.index as usize;
                for &t in &self.original[start..start + node.count as usize] {
                    let Some(d) = distance(t) else { continue };
                    let hit = (d, t);
                    let admitted = if best.len() == k {
                        key(&hit, &best[k - 1]).is_lt()
                    } else {
                        d < reach
                    };
                    if admitted {
                        let at = best.partition_point(|b| key(b, &hit).is_lt());
                        best.insert(at, hit);
                        best.truncate(k);
                    }
                }
                continue;
            }
            let bound = bound2(&best);
            for child in [ni + 1, node.index] {
                let d2 = self.child_distance(p, child);
                if d2 <= bound {
                    open.push(Nearest(d2, child));
                }
            }
        }
        best
    }

    #[inline]
    fn child_distance(&self, p: Vec3, i: u32) -> f32 {
        let n = &self.nodes[i as usize];
        box_distance_squared(p, n.lo, n.hi) * BOX_SLACK
    }
}

/// Builds the subtree over `order` (triangle indices) and returns its node index. `first` is
/// the position of `order[0]` in the final leaf order.
fn build(
    corners: &[[Vec3; 3]],
    centroids: &[Vec3],
    order: &mut [u32],
    first: usize,
    nodes: &mut Vec<Node>,
) -> u32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for &t in order.iter() {
        for v in corners[t as usize] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        clo = clo.min(centroids[t as usize]);
        chi = chi.max(centroids[t as usize]);
    }
    let me = nodes.len() as u32;
    nodes.push(Node {
        lo,
        hi,
        index: first as u32,
        count: order.len() as u32,
        first: first as u32,
        len: order.len() as u32,
    });
    if order.len() <= LEAF_SIZE {
        return me;
    }
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    // Ties broken by index so the tree is the same on every run.
    order.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis]
            .total_cmp(&centroids[b as usize][axis])
            .then(a.cmp(&b))
    });
    let (left, right) = order.split_at_mut(mid);
    build(corners, centroids, left, first, nodes);
    let r = build(corners, centroids, right, first + mid, nodes);
    nodes[me as usize].index = r;
    nodes[me as usize].count = 0;
    me
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;

    /// Nearest point of a triangle by dense barycentric sampling, refined locally.
    fn brute_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
        let n = 300;
        let point = |u: f64, v: f64| {
            let (u, v) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0 - u.clamp(0.0, 1.0)));
            a.as_dvec3() + (b - a).as_dvec3() * u + (c - a).as_dvec3() * v
        };
        let pd = p.as_dvec3();
        let (mut bu, mut bv, mut best) = (0.0, 0.0, f64::MAX);
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let d = (point(u, v) - pd).length();
                if d < best {
                    (bu, bv, best) = (u, v, d);
                }
            }
        }
        let mut step = 1.0 / n as f64;
        for _ in 0..40 {
            let (cu, cv) = (bu, bv);
            for a in -4..=4 {
                for b in -4..=4 {
                    let (u, v) = (cu + a as f64 * step * 0.5, cv + b as f64 * step * 0.5);
                    let d = (point(u, v) - pd).length();
                    if d < best {
                        (bu, bv, best) =
                            (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0 - u.clamp(0.0, 1.0)), d);
                    }
                }
            }
            step *= 0.5;
        }
        best as f32
    }

    #[test]
    fn closest_point_on_triangle_matches_sampling() {
        let mut rng = SplitMix64(11);
        for _ in 0..60 {
            let [a, b, c] = [0; 3].map(|_| rng.in_unit_ball());
            let p = rng.in_unit_ball() * 1.5;
            let q = closest_point_on_triangle(p, a, b, c);
            let d = (q - p).length();
            let bf = brute_triangle(p, a, b, c);
            assert!(
                d <= bf + 1e-6 && bf - d < 1e-5,
                "ericson {d} vs sampled {bf}"
            );
            // q lies in the triangle: barycentric coordinates in [0, 1].
            let n = (b - a).cross(c - a);
            let area = n.length();
            let bary = [
                (b - q).cross(c - q).dot(n) / (area * area),
                (c - q).cross(a - q).dot(n) / (area * area),
            ];
            assert!(
                bary.iter().all(|&w| (-1e-4..=1.0 + 1e-4).contains(&w)),
                "{bary:?}"
            );
            assert!(((q - a).dot(n) / area).abs() < 1e-5, "q off the plane");
        }
    }

    #[test]
    fn degenerate_triangles_use_their_edges() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::X * 2.0);
        let q = closest_point_on_triangle(Vec3::new(1.5, 1.0, 0.0), a, b, c);
        assert!((q - Vec3::new(1.5, 0.0, 0.0)).length() < 1e-6, "{q}");
        let q = closest_point_on_triangle(Vec3::new(3.0, 0.5, 0.0), a, a, a);
        assert_eq!(q, a);
    }

    /// A subdivided, jittered icosahedron plus loose random triangles.
    fn mesh(rng: &mut SplitMix64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut v = Vec::new();
        let mut t = Vec::new();
        let (n_lat, n_lon) = (30, 60);
        for i in 0..=n_lat {
            for j in 0..n_lon {
                let th = std::f32::consts::PI * i as f32 / n_lat as f32;
                let ph = std::f32::consts::TAU * j as f32 / n_lon as f32;
                let r = 1.0 + 0.05 * rng.range(-1.0, 1.0);
                v.push(Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * r);
            }
        }
        for i in 0..n_lat {
            for j in 0..n_lon {
                let a = (i * n_lon + j) as u32;
                let b = (i * n_lon + (j + 1) % n_lon) as u32;
                let (c, d) = (a + n_lon as u32, b + n_lon as u32);
                t.push([a, b, c]);
                t.push([b, d, c]);
            }
        }
        for _ in 0..300 {
            let base = v.len() as u32;
            let o = rng.in_unit_ball() * 2.0;
            for _ in 0..3 {
                v.push(o + rng.in_unit_ball() * 0.2);
            }
            t.push([base, base + 1, base + 2]);
        }
        (v, t)
    }

    #[test]
    fn bvh_matches_brute_force() {
        let mut rng = SplitMix64(5);
        let (v, t) = mesh(&mut rng);
        let bvh = TriangleBvh::new(&v, &t);
        assert_eq!(bvh.triangle_count(), t.len());
        for _ in 0..2000 {
            let p = rng.in_unit_ball() * 3.0;
            let hit = bvh.nearest(p).unwrap();
            let brute = t
                .iter()
                .map(|tr| {
                    let [a, b, c] = tr.map(|i| v[i as usize]);
                    (closest_point_on_triangle(p, a, b, c) - p).length_squared()
                })
                .fold(f32::INFINITY, f32::min)
                .sqrt();
            assert_eq!(hit.distance, brute, "at {p}");
            // The hit is on the triangle it names, at the distance it reports.
            let [a, b, c] = t[hit.triangle].map(|i| v[i as usize]);
            assert_eq!(closest_point_on_triangle(p, a, b, c), hit.point);
            assert!(
                ((hit.point - p).length() - hit.distance).abs() <= 1e-6 * hit.distance.max(1.0)
            );
            // A bound below the answer finds nothing; one at it finds the same distance.
            assert!(bvh.nearest_within(p, hit.distance * 0.999).is_none());
            assert_eq!(
                bvh.nearest_within(p, hit.distance).map(|h| h.distance),
                Some(hit.distance)
            );
        }
        assert!(TriangleBvh::new(&v, &[]).nearest(Vec3::ZERO).is_none());
    }

    /// `k_nearest` is the first `k` of the brute-force sort of every admitted triangle, with a
    /// filter that drops some triangles and a node skip that is exact (skips a node only when
    /// the filter drops all of it).
    #[test]
    fn k_nearest_is_the_sorted_brute_force() {
        let mut rng = SplitMix64(9);
        let (v, t) = mesh(&mut rng);
        let bvh = TriangleBvh::new(&v, &t);
        let dist = |p: Vec3, i: u32| {
            let [a, b, c] = t[i as usize].map(|k| v[k as usize]);
            (closest_point_on_triangle(p, a, b, c) - p).length()
        };
        // Drop the triangles whose first corner is above the equator; a node goes when all do.
        let dropped = |i: u32| v[t[i as usize][0] as usize].y > 0.0;
        let all_dropped: Vec<bool> = (0..bvh.node_count())
            .map(|n| bvh.node_triangles(n).iter().all(|&i| dropped(i)))
            .collect();
        assert_eq!(bvh.node_triangles(0).len(), t.len());
        let mut skipped_some = false;
        for q in 0..400 {
            let p = rng.in_unit_ball() * 2.5;
            let (k, reach) = ([1, 5, 64, 5000][q % 4], [0.3, 1.0, f32::INFINITY][q % 3]);
            let mut brute: Vec<(f32, u32)> = (0..t.len() as u32)
                .filter(|&i| !dropped(i))
                .map(|i| (dist(p, i), i))
                .filter(|h| h.0 < reach)
                .collect();
            brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            brute.truncate(k);
            let found = bvh.k_nearest(
                p,
                k,
                reach,
                |n| all_dropped[n],
                |i| (!dropped(i)).then(|| dist(p, i)),
            );
            assert_eq!(found, brute, "k {k}, reach {reach} at {p}");
            skipped_some |= all_dropped.iter().any(|&d| d);
        }
        assert!(skipped_some);
        assert!(TriangleBvh::new(&v, &[])
            .k_nearest(Vec3::ZERO, 3, 1.0, |_| false, |_| Some(0.0))
            .is_empty());
    }
}
