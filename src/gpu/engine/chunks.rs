//! Springs past one storage binding: the relaxation's springs (slot-major blocks,
//! `cpu::relax::SpringBlocks`) are split into *chunks* of whole blocks, each in a buffer of its
//! own no larger than `max_storage_buffer_binding_size` (and `max_buffer_size`). Every relax
//! iteration then dispatches once per chunk, over the chunk's vertices only: invocation `k`
//! relaxes vertex `first_vertex + k` and reads its springs at `block.x - spring_base`. A skin
//! whose springs fit one binding has one chunk, and the relaxation is the unchunked one; with
//! several, each vertex still runs the same statements on the same springs in the same order,
//! so the result is the same bit for bit (tests/gpu_conformance/ holds that).
//!
//! On lavapipe (128 MiB bindings) this is what lets a 4M-vertex skin relax on the GPU: its
//! springs take ~350 MB, every other buffer under 100 MB.

use std::ops::Range;

use crate::cpu::relax::LANES;
use crate::error::{Error, Result};
use crate::layout::{RelaxChunk, Spring};

/// Splits the blocks (`[first spring, slots]` each, as `SpringBlocks::gpu_layout` lays them
/// out, consecutive) into runs whose springs take at most `limit_bytes` each. At least one
/// chunk, even for no blocks.
pub(super) fn spring_chunks(blocks: &[[u32; 2]], limit_bytes: u64) -> Result<Vec<Range<usize>>> {
    let spring_bytes = std::mem::size_of::<Spring>() as u64;
    let block_bytes = |b: &[u32; 2]| b[1] as u64 * LANES as u64 * spring_bytes;
    let mut chunks = Vec::new();
    let (mut start, mut bytes) = (0usize, 0u64);
    for (k, b) in blocks.iter().enumerate() {
        let need = block_bytes(b);
        if need > limit_bytes {
            return Err(Error::Limit {
                what: format!(
                    "the springs of vertices {}..{} ({} springs each, blocks of {LANES})",
                    k * LANES,
                    (k + 1) * LANES,
                    b[1]
                ),
                needed: need,
                limit: "max_storage_buffer_binding_size",
                available: limit_bytes,
                advice: "give the skin's vertices fewer neighbours, or use --backend cpu".into(),
            });
        }
        if bytes + need > limit_bytes && k > start {
            chunks.push(start..k);
            (start, bytes) = (k, 0);
        }
        bytes += need;
    }
    chunks.push(start..blocks.len());
    Ok(chunks)
}

/// The uniform of one chunk: its vertices and where its springs start in the whole layout.
pub(super) fn chunk_params(blocks: &[[u32; 2]], chunk: &Range<usize>, vertices: u32) -> RelaxChunk {
    RelaxChunk {
        first_vertex: (chunk.start * LANES) as u32,
        vertex_end: ((chunk.end * LANES) as u32).min(vertices),
        spring_base: blocks.get(chunk.start).map_or(0, |b| b[0]),
        _pad: 0,
    }
}

/// The springs of `chunk` out of the whole slot-major layout.
pub(super) fn chunk_springs<'a>(
    blocks: &[[u32; 2]],
    springs: &'a [Spring],
    chunk: &Range<usize>,
) -> &'a [Spring] {
    let first = blocks.get(chunk.start).map_or(0, |b| b[0] as usize);
    let end = chunk.clone().last().map_or(first, |k| {
        (blocks[k][0] + blocks[k][1] * LANES as u32) as usize
    });
    &springs[first..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_every_block_once_within_the_limit() {
        // Blocks of 1..=5 slots: 96 bytes per slot (8 lanes x 12 bytes).
        let mut blocks = Vec::new();
        let mut first = 0u32;
        for k in 0..40u32 {
            let slots = 1 + k % 5;
            blocks.push([first, slots]);
            first += slots * LANES as u32;
        }
        let springs = vec![<Spring as bytemuck::Zeroable>::zeroed(); first as usize];
        for limit in [480u64, 1000, 5000, u64::MAX] {
            let chunks = spring_chunks(&blocks, limit).unwrap();
            assert_eq!(chunks.first().unwrap().start, 0);
            assert_eq!(chunks.last().unwrap().end, blocks.len());
            assert!(chunks.windows(2).all(|w| w[0].end == w[1].start));
            let mut total = 0;
            for c in &chunks {
                let s = chunk_springs(&blocks, &springs, c);
                assert!(s.len() as u64 * 12 <= limit, "{c:?}: {} springs", s.len());
                total += s.len();
                let p = chunk_params(&blocks, c, 40 * LANES as u32 - 3);
                assert_eq!(p.first_vertex as usize, c.start * LANES);
                assert_eq!(p.spring_base, blocks[c.start][0]);
            }
            assert_eq!(total, springs.len());
            // Greedy: no two neighbours could have been one chunk.
            for w in chunks.windows(2) {
                let joined = w[0].start..w[1].end;
                assert!(chunk_springs(&blocks, &springs, &joined).len() as u64 * 12 > limit);
            }
        }
        assert_eq!(spring_chunks(&blocks, u64::MAX).unwrap().len(), 1);
        let last = spring_chunks(&blocks, 1000).unwrap();
        let p = chunk_params(&blocks, last.last().unwrap(), 40 * LANES as u32 - 3);
        assert_eq!(
            p.vertex_end,
            40 * LANES as u32 - 3,
            "the last chunk ends at the skin"
        );
        assert!(matches!(
            spring_chunks(&blocks, 400),
            Err(Error::Limit { .. })
        ));
        assert_eq!(spring_chunks(&[], 100).unwrap(), vec![0..0]);
    }
}
