//! The per-vertex search. A vertex evaluates the components whose box may hold something nearer
//! than the best distance found so far, nearest box first, and takes the nearest (ties to the
//! lower index). It then gets its virtual anchor there; where a muscle's solve fails, or its
//! anchor would be ill-conditioned ([`MAX_AMPLIFICATION`]), a rigid component holds it
//! instead; and with a blend band it looks for a blend partner across a seam. Each result
//! depends only on its vertex, so vertices run in parallel.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::layout::VertexAnchor;

use super::components::{Components, BOX_SLACK};
use super::{amplification, AnchorOptions, MAX_AMPLIFICATION};
use crate::bvh::box_distance_squared;

/// Anchors each vertex to its components, in parallel, in vertex order.
pub(super) fn anchor_vertices(
    components: &Components,
    positions: &[Vec3],
    options: AnchorOptions,
) -> Vec<VertexResult> {
    let bones = options.bones;
    positions
        .par_iter()
        .enumerate()
        .with_min_len(512)
        .map_init(
            || Vec::with_capacity(components.len()),
            |scratch, (v, &x)| {
                let allowed = bones.map_or(&[][..], |r| r.of(v));
                components.anchor_vertex(x, allowed, options.blend_band, scratch)
            },
        )
        .collect()
}

/// What anchoring decides for one vertex.
#[derive(Clone, Copy, Debug)]
pub(super) struct VertexResult {
    /// The virtual anchor (`Anchoring::anchors`).
    pub(super) anchor: VertexAnchor,
    /// The nearest point on the nearest component, in its parameters (`Anchoring::surface`).
    pub(super) surface: VertexAnchor,
    /// The nearest component, and the distance to it in skin units.
    pub(super) component: u32,
    pub(super) distance: f32,
    /// The smallest residual when the muscle solve failed (the anchor is then the fallback).
    pub(super) failure: Option<f32>,
    /// The amplification of a rejected muscle anchor, and the rigid component used instead.
    pub(super) reanchored: Option<(f32, u32)>,
    /// The blend partner's virtual anchor and its weight.
    pub(super) blend: Option<(VertexAnchor, f32)>,
}

impl Components {
    /// The nearest component to `x` (ties to the lower index), its distance and nearest point,
    /// among the components `allowed` may use (see [`Self::may_hold`]), or among all when it
    /// may use none. `scratch` is reused between vertices.
    pub(super) fn nearest(
        &self,
        x: Vec3,
        allowed: &[u32],
        scratch: &mut Vec<(f32, u32)>,
    ) -> (usize, f32, DVec3) {
        let allowed = self.effective(allowed);
        scratch.clear();
        let mut first = (f32::INFINITY, 0u32);
        for c in (0..self.len()).filter(|&c| self.may_hold(c, allowed)) {
            let lb2 = box_distance_squared(x, self.lo[c], self.hi[c]) * BOX_SLACK;
            scratch.push((lb2, c as u32));
            if lb2 < first.0 {
                first = (lb2, c as u32);
            }
        }
        // The nearest box first: it sets a tight bound for the rest.
        let mut best_c = first.1 as usize;
        let (mut best_d, mut best_p) = self
            .query(best_c, x, f32::INFINITY)
            .unwrap_or((f32::INFINITY, x.as_dvec3()));
        let bound2 = best_d * best_d;
        scratch.retain(|&(lb2, c)| lb2 <= bound2 && c != first.1);
        scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(lb2, c) in scratch.iter() {
            if lb2 > best_d * best_d {
                break;
            }
            let c = c as usize;
            if let Some((d, p)) = self.query(c, x, best_d) {
                if d < best_d || (d == best_d && c < best_c) {
                    (best_c, best_d, best_p) = (c, d, p);
                }
            }
        }
        (best_c, best_d, best_p)
    }

    /// The nearest to `x` of `candidates` (at least one; ties to the earlier).
    fn nearest_of(&self, x: Vec3, candidates: &[usize]) -> Option<usize> {
        let mut best = (f32::INFINITY, *candidates.first()?);
        for &c in candidates {
            if let Some((d, _)) = self.query(c, x, best.0) {
                if d < best.0 {
                    best = (d, c);
                }
            }
        }
        Some(best.1)
    }

    /// The blend partner of a vertex at `x` whose nearest component is `c` at `d1` (module
    /// docs): the nearest component with a well-conditioned anchor that moves differently from
    /// `c`, may hold the vertex, and is nearer than `d1 + band`; and its weight.
    fn blend_partner(
        &self,
        x: Vec3,
        c: usize,
        d1: f32,
        allowed: &[u32],
        band: f32,
    ) -> Option<(VertexAnchor, f32)> {
        if band.is_nan() || band <= 0.0 {
            return None;
        }
        let bound = d1 + band;
        // Every candidate within the band, nearest first (ties to the lower index).
        let mut candidates: Vec<(f32, usize)> = (0..self.len())
            .filter(|&c2| !self.move_together(c, c2) && self.may_hold(c2, allowed))
            .filter(|&c2| {
                box_distance_squared(x, self.lo[c2], self.hi[c2]) * BOX_SLACK <= bound * bound
            })
            .filter_map(|c2| self.query(c2, x, bound).map(|(d, _)| (d, c2)))
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // The nearest whose anchor is well-conditioned (a muscle's may not be).
        candidates.into_iter().find_map(|(d2, c2)| {
            let weight = 0.5 * (1.0 - (d2 - d1).max(0.0) / band).clamp(0.0, 1.0);
            if weight.is_nan() || weight <= 0.0 {
                return None;
            }
            match self.parameters(c2, x.as_dvec3()) {
                Ok(a) if a.is_muscle() && amplification(a.q) > MAX_AMPLIFICATION => None,
                Ok(a) => Some((a, weight)),
                Err(_) => None,
            }
        })
    }

    /// Everything anchoring decides for the vertex at `x` whose bones are restricted to
    /// `allowed`: nearest component, anchors, fallback or re-anchoring, blend partner.
    fn anchor_vertex(
        &self,
        x: Vec3,
        allowed: &[u32],
        blend_band: f32,
        scratch: &mut Vec<(f32, u32)>,
    ) -> VertexResult {
        // The same restriction for the nearest component, re-anchoring and the blend partner.
        let allowed = self.effective(allowed);
        let (c, distance, nearest) = self.nearest(x, allowed, scratch);
        let xd = x.as_dvec3();
        let fallback = |p: DVec3| self.rigid_parameters(self.origin_bone(c), p);
        let (anchor, failure, reanchored) = match self.parameters(c, xd) {
            Ok(a) if a.is_muscle() && amplification(a.q) > MAX_AMPLIFICATION => {
                // The muscle's own rigid components that may hold the vertex; else any rigid
                // one that may; else its own all the same; else its first origin bone (a
                // muscle hangs between bones, so its own list holds at least those).
                let own = &self.muscle_rigids[c - self.rigid_count];
                let may: Vec<usize> = own
                    .iter()
                    .copied()
                    .filter(|&r| self.may_hold(r, allowed))
                    .collect();
                let may = if may.is_empty() {
                    (0..self.rigid_count)
                        .filter(|&r| self.may_hold(r, allowed))
                        .collect()
                } else {
                    may
                };
                let r = self
                    .nearest_of(x, if may.is_empty() { own } else { &may })
                    .unwrap_or_else(|| self.origin_bone(c));
                (
                    self.rigid_parameters(r, xd),
                    None,
                    Some((amplification(a.q), r as u32)),
                )
            }
            Ok(a) => (a, None, None),
            Err(e) => (fallback(xd), Some(e), None),
        };
        let surface = self
            .parameters(c, nearest)
            .unwrap_or_else(|_| fallback(nearest));
        // Only a vertex that kept its nearest component's anchor blends.
        let blend = if reanchored.is_none() && failure.is_none() {
            self.blend_partner(x, c, distance, allowed, blend_band)
        } else {
            None
        };
        VertexResult {
            blend,
            anchor,
            surface,
            component: c as u32,
            distance,
            failure,
            reanchored,
        }
    }
}
