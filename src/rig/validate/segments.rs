//! The segment hierarchy: every segment's name (present and unique), rest pose and joint
//! limits, parents that name segments, and no cycle; the result is the body order, every parent
//! before its children and the file's order otherwise.

use std::collections::HashMap;

use super::{finite, name, Locator};
use crate::error::Result;
use crate::rig::schema::{LimitsDef, SegmentDef};

/// Segments: their fields, their parents and an order with every parent before its children;
/// returns that order (file indices) and segment name -> body index.
pub(super) fn check_segments(
    segments: &[SegmentDef],
    at: &Locator,
) -> Result<(Vec<usize>, HashMap<String, usize>)> {
    if segments.is_empty() {
        return Err(at.err("segments", "a rig needs at least one segment"));
    }
    let by_name = check_segment_fields(segments, at)?;
    let parent = resolve_parents(segments, &by_name, at)?;
    let order = parents_first(segments, &parent, at)?;
    let index = order
        .iter()
        .enumerate()
        .map(|(body, &file)| (segments[file].name.clone(), body))
        .collect();
    Ok((order, index))
}

/// Each segment's name (present, unique), rest pose and limits; returns name -> file index.
fn check_segment_fields<'a>(
    segments: &'a [SegmentDef],
    at: &Locator,
) -> Result<HashMap<&'a str, usize>> {
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, s) in segments.iter().enumerate() {
        let item = format!("segments[{i}]");
        name(&s.name, format_args!("{item}.name"), at)?;
        if let Some(first) = by_name.insert(&s.name, i) {
            return Err(at.err(
                format_args!("{item}.name"),
                format!("\"{}\" is already the name of segments[{first}]", s.name),
            ));
        }
        finite(
            &s.rest.translation,
            format_args!("{item}.rest.translation"),
            at,
        )?;
        finite(
            &s.rest.rotation_deg,
            format_args!("{item}.rest.rotation_deg"),
            at,
        )?;
        if let Some(l) = &s.limits_deg {
            check_limits(l, &item, at)?;
        }
    }
    Ok(by_name)
}

/// A segment's joint limits: finite, `min <= max`, and containing the rest pose.
fn check_limits(l: &LimitsDef, item: &str, at: &Locator) -> Result<()> {
    finite(&l.min, format_args!("{item}.limits_deg.min"), at)?;
    finite(&l.max, format_args!("{item}.limits_deg.max"), at)?;
    for (d, axis) in ["X", "Y", "Z"].iter().enumerate() {
        if l.min[d] > l.max[d] {
            return Err(at.err(
                format_args!("{item}.limits_deg"),
                format!("min {} > max {} for the {axis} angle", l.min[d], l.max[d]),
            ));
        }
        // Anchoring happens at the rest pose (all angles 0); a joint that cannot reach
        // it would be clamped away from the pose the skin was modelled in.
        if l.min[d] > 0.0 || l.max[d] < 0.0 {
            return Err(at.err(
                format_args!("{item}.limits_deg"),
                format!(
                    "the {axis} range [{}, {}] does not contain 0: the rest pose (all angles 0) must be inside the limits",
                    l.min[d], l.max[d]
                ),
            ));
        }
    }
    Ok(())
}

/// Each segment's parent names a segment; returns the parents' file indices.
fn resolve_parents(
    segments: &[SegmentDef],
    by_name: &HashMap<&str, usize>,
    at: &Locator,
) -> Result<Vec<Option<usize>>> {
    let mut parent = Vec::with_capacity(segments.len());
    for (i, s) in segments.iter().enumerate() {
        parent.push(match &s.parent {
            None => None,
            Some(p) => Some(*by_name.get(p.as_str()).ok_or_else(|| {
                at.err(
                    format_args!("segments[{i}].parent"),
                    format!("no segment named \"{p}\""),
                )
            })?),
        });
    }
    Ok(parent)
}

/// The hierarchy has no cycle; returns the file indices with every parent before its children.
fn parents_first(
    segments: &[SegmentDef],
    parent: &[Option<usize>],
    at: &Locator,
) -> Result<Vec<usize>> {
    // Order parents before children, keeping the file's order otherwise: visit segments in file
    // order, emitting a segment's unvisited ancestors first. Meeting a segment that is still on
    // the current ancestor chain means the chain loops.
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        OnChain,
        Done,
    }
    let mut mark = vec![Mark::New; segments.len()];
    let mut order = Vec::with_capacity(segments.len());
    for start in 0..segments.len() {
        let mut chain = Vec::new();
        let mut s = Some(start);
        while let Some(i) = s {
            match mark[i] {
                Mark::Done => break,
                Mark::OnChain => {
                    let from = chain.iter().position(|&c| c == i).unwrap_or(0);
                    let names: Vec<&str> = chain[from..]
                        .iter()
                        .chain([&i])
                        .map(|&c| segments[c].name.as_str())
                        .collect();
                    return Err(at.err(
                        format_args!("segments[{i}].parent"),
                        format!(
                            "the hierarchy has a cycle: {} (each is the parent of the one before)",
                            names.join(" -> ")
                        ),
                    ));
                }
                Mark::New => {
                    mark[i] = Mark::OnChain;
                    chain.push(i);
                    s = parent[i];
                }
            }
        }
        for &c in chain.iter().rev() {
            mark[c] = Mark::Done;
            order.push(c);
        }
    }
    Ok(order)
}
