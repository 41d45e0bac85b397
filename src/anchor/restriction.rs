//! [`BoneRestriction`]: which bones each skin vertex may follow (a rig's glTF skin weights
//! name the joints that move it), and how the component set honours it. A bone may hold a
//! vertex only when the bone's segment is in the vertex's list (an empty list: any bone);
//! stuffing and muscles may hold any vertex; a vertex whose list allows no component at all is
//! anchored as if it had no list.

use super::components::Components;

/// Per skin vertex, the segments whose bones may hold it (stuffing and muscles may hold any
/// vertex), as CSR: `offsets[v]..offsets[v + 1]` into `segments`. An empty list allows every
/// bone; a list of segments without bones (`u32::MAX`, say) allows none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneRestriction {
    /// `vertices + 1` ascending indices into `segments`, starting at 0 and ending at its length.
    pub offsets: Vec<u32>,
    /// Every vertex's segment indices (into `Skeleton::segments`), one list after another.
    pub segments: Vec<u32>,
}

impl BoneRestriction {
    /// From one list of segments per vertex.
    pub fn from_lists(lists: &[Vec<u32>]) -> BoneRestriction {
        let mut r = BoneRestriction {
            offsets: Vec::with_capacity(lists.len() + 1),
            segments: Vec::new(),
        };
        r.offsets.push(0);
        for l in lists {
            r.segments.extend_from_slice(l);
            r.offsets.push(r.segments.len() as u32);
        }
        r
    }

    /// The number of vertices it has lists for.
    pub fn vertex_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The segments whose bones may hold vertex `v` (empty: every bone).
    pub fn of(&self, v: usize) -> &[u32] {
        &self.segments[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

impl Components {
    /// `allowed`, or no restriction (`&[]`) when it allows no component at all.
    pub(super) fn effective<'a>(&self, allowed: &'a [u32]) -> &'a [u32] {
        if (0..self.len()).any(|c| self.may_hold(c, allowed)) {
            allowed
        } else {
            &[]
        }
    }

    /// Whether component `c` may hold a vertex whose bones are restricted to the segments
    /// `allowed` (empty: any bone). Stuffing and muscles may hold any vertex.
    pub(super) fn may_hold(&self, c: usize, allowed: &[u32]) -> bool {
        match self.bone_segment[c] {
            Some(s) => allowed.is_empty() || allowed.contains(&s),
            None => true,
        }
    }
}
