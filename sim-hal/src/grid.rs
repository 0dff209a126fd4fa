//! Uniform grid over the arena: robot-robot queries cost a few cells, not the whole swarm.
//!
//! Cells hold singly linked lists, so a rebuild touches only the robots and the cells they were
//! in, never the whole grid. Small swarms skip the cells: testing every pair of twenty robots
//! (190 pairs, no branches) is cheaper than sorting them into cells.

use crate::geometry::Vec2;

const NONE: u32 = u32::MAX;

/// Swarms up to this size find close pairs by testing every pair.
pub(crate) const ALL_PAIRS_UP_TO: usize = 48;
const _: () = assert!(
    ALL_PAIRS_UP_TO <= 64,
    "close robots are kept as a 64-bit set"
);

/// Two robots closer than a query's reach: `i < j`, `rel = pos[j] − pos[i]`, `d2 = |rel|²`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct ClosePair {
    pub(crate) i: u32,
    pub(crate) j: u32,
    pub(crate) rel: Vec2,
    pub(crate) d2: f32,
}

#[derive(Clone, Debug)]
pub(crate) struct Grid {
    origin: f32,
    inv_cell: f32,
    side: usize,
    /// First robot in each cell, or `NONE`.
    head: Vec<u32>,
    /// Next robot in the same cell, or `NONE`.
    next: Vec<u32>,
    cell_of: Vec<u32>,
    /// The pairs [`Grid::close_pairs`] found last: its first `found_len` entries (the buffer keeps
    /// its length between calls in small swarms).
    found: Vec<ClosePair>,
    found_len: usize,
    /// Small swarms: the positions' x and y apart, padded to whole lanes ([`LANES`]) with
    /// robots too far to be close to anyone.
    xs: Vec<f32>,
    ys: Vec<f32>,
}

/// Robots compared at once by the all-pairs test (one SSE vector of f32).
const LANES: usize = 4;
/// Where the padding robots stand: their squared distance to any robot is +∞.
const FAR: f32 = 1e30;

impl Grid {
    /// A square grid of cells at least `cell` wide covering [−extent, extent]².
    pub(crate) fn new(extent: f32, cell: f32) -> Self {
        let side = ((2.0 * extent / cell).floor() as usize).max(1);
        Self {
            origin: -extent,
            inv_cell: side as f32 / (2.0 * extent),
            side,
            head: vec![NONE; side * side],
            next: Vec::new(),
            cell_of: Vec::new(),
            found: Vec::new(),
            found_len: 0,
            xs: Vec::new(),
            ys: Vec::new(),
        }
    }

    #[inline]
    fn coord(&self, v: f32) -> usize {
        let c = ((v - self.origin) * self.inv_cell) as isize;
        c.clamp(0, self.side as isize - 1) as usize
    }

    pub(crate) fn rebuild(&mut self, positions: &[Vec2]) {
        for &c in &self.cell_of {
            self.head[c as usize] = NONE;
        }
        self.cell_of.clear();
        self.next.clear();
        for (i, p) in positions.iter().enumerate() {
            let c = self.coord(p.y) * self.side + self.coord(p.x);
            self.cell_of.push(c as u32);
            self.next.push(self.head[c]);
            self.head[c] = i as u32;
        }
    }

    /// Calls `f` with every robot whose cell meets the square of half-side `reach` around `p`
    /// (a superset of the robots within `reach`), in a fixed order for fixed positions.
    #[inline]
    pub(crate) fn for_each_near(&self, p: Vec2, reach: f32, mut f: impl FnMut(usize)) {
        let (x0, x1) = (self.coord(p.x - reach), self.coord(p.x + reach));
        let (y0, y1) = (self.coord(p.y - reach), self.coord(p.y + reach));
        for cy in y0..=y1 {
            let row = cy * self.side;
            for cell in &self.head[row + x0..=row + x1] {
                let mut i = *cell;
                while i != NONE {
                    f(i as usize);
                    i = self.next[i as usize];
                }
            }
        }
    }
}

/// The robots (bits of the result) whose squared distance to `p`, as `(q − p).norm_squared()`
/// computes it, is below `r2`: positions `xs`, `ys` in whole lanes, at most 64.
#[cfg(target_arch = "x86_64")]
#[inline]
fn close_lanes(xs: &[f32], ys: &[f32], p: Vec2, r2: f32) -> u64 {
    use core::arch::x86_64::{
        _mm_add_ps, _mm_cmplt_ps, _mm_movemask_ps, _mm_mul_ps, _mm_set1_ps, _mm_setr_ps, _mm_sub_ps,
    };
    // SAFETY: SSE is part of every x86_64 target (the intrinsics need no other feature), and
    // no memory is touched but through the slices.
    unsafe {
        let (px, py, r2) = (_mm_set1_ps(p.x), _mm_set1_ps(p.y), _mm_set1_ps(r2));
        let mut close = 0u64;
        for (c, (x, y)) in xs
            .chunks_exact(LANES)
            .zip(ys.chunks_exact(LANES))
            .enumerate()
        {
            let dx = _mm_sub_ps(_mm_setr_ps(x[0], x[1], x[2], x[3]), px);
            let dy = _mm_sub_ps(_mm_setr_ps(y[0], y[1], y[2], y[3]), py);
            let d2 = _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy));
            let bits = _mm_movemask_ps(_mm_cmplt_ps(d2, r2)) as u64;
            close |= bits << (c * LANES);
        }
        close
    }
}

/// [`close_lanes`] one robot at a time, where the vector instructions are not known.
#[cfg(not(target_arch = "x86_64"))]
fn close_lanes(xs: &[f32], ys: &[f32], p: Vec2, r2: f32) -> u64 {
    let mut close = 0u64;
    for (k, (x, y)) in xs.iter().zip(ys).enumerate() {
        let (dx, dy) = (x - p.x, y - p.y);
        close |= ((dx * dx + dy * dy < r2) as u64) << k;
    }
    close
}

impl Grid {
    /// Every pair of robots closer than `reach` (no wider than a cell), ordered by `(i, j)`: the
    /// same pairs, numbers and order whether the swarm is small enough to test every pair or the
    /// grid finds them.
    pub(crate) fn close_pairs(&mut self, pos: &[Vec2], reach: f32) -> &[ClosePair] {
        let n = pos.len();
        let r2 = reach * reach;
        if n <= ALL_PAIRS_UP_TO {
            // The buffer keeps its length between calls, so it is not cleared each time.
            let all = n * n.saturating_sub(1) / 2;
            if self.found.len() < all {
                self.found.resize(all, ClosePair::default());
            }
            // Every robot's squared distance to every other, LANES at a time (the same products
            // and sums as `(q − p).norm_squared()`, so the same numbers): the search costs 183 M
            // instructions instead of 240 M testing the later robots one by one (callgrind,
            // `benches/swarm.rs` on `benches/design-mix.txt`).
            let padded = n.div_ceil(LANES) * LANES;
            self.xs.clear();
            self.ys.clear();
            self.xs.extend(pos.iter().map(|p| p.x));
            self.ys.extend(pos.iter().map(|p| p.y));
            self.xs.resize(padded, FAR);
            self.ys.resize(padded, FAR);
            let mut len = 0;
            for (i, &p) in pos.iter().enumerate() {
                // The close robots, as a bit set: no branch per pair.
                let mut close = close_lanes(&self.xs, &self.ys, p, r2);
                // Only the later ones: each pair once, as (i, j) with i < j.
                close &= u64::MAX.checked_shl(i as u32 + 1).unwrap_or(0);
                while close != 0 {
                    let j = close.trailing_zeros() as usize;
                    close &= close - 1;
                    let rel = pos[j] - p;
                    self.found[len] = ClosePair {
                        i: i as u32,
                        j: j as u32,
                        rel,
                        d2: rel.norm_squared(),
                    };
                    len += 1;
                }
            }
            self.found_len = len;
            return self.found();
        }
        self.rebuild(pos);
        let mut found = core::mem::take(&mut self.found);
        found.clear();
        self.for_each_pair(|a, b| {
            let (i, j) = (a.min(b), a.max(b));
            let rel = pos[j] - pos[i];
            let d2 = rel.norm_squared();
            if d2 < r2 {
                found.push(ClosePair {
                    i: i as u32,
                    j: j as u32,
                    rel,
                    d2,
                });
            }
        });
        found.sort_unstable_by_key(|p| (p.i, p.j));
        self.found_len = found.len();
        self.found = found;
        self.found()
    }

    /// The pairs the last [`Grid::close_pairs`] found.
    #[inline]
    pub(crate) fn found(&self) -> &[ClosePair] {
        &self.found[..self.found_len]
    }

    /// Calls `f(i, j)` once for every unordered pair of robots in the same or adjacent cells — a
    /// superset of the pairs closer than the cell width — in a fixed order for fixed positions.
    pub(crate) fn for_each_pair(&self, mut f: impl FnMut(usize, usize)) {
        let side = self.side as isize;
        for (i, &c) in self.cell_of.iter().enumerate() {
            // Later robots of the same cell…
            let mut j = self.next[i];
            while j != NONE {
                f(i, j as usize);
                j = self.next[j as usize];
            }
            // …and everyone in half of the eight neighbouring cells, so each pair comes once.
            let (cx, cy) = (
                (c as usize % self.side) as isize,
                (c as usize / self.side) as isize,
            );
            for (dx, dy) in [(1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (cx + dx, cy + dy);
                if nx < 0 || nx >= side || ny >= side {
                    continue;
                }
                let mut j = self.head[(ny * side + nx) as usize];
                while j != NONE {
                    f(i, j as usize);
                    j = self.next[j as usize];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_robot_within_reach() {
        let mut pts: Vec<Vec2> = (0..50)
            .map(|i| {
                Vec2::new(
                    ((i * 37) % 23) as f32 * 0.1 - 1.1,
                    ((i * 11) % 19) as f32 * 0.12 - 1.1,
                )
            })
            .collect();
        let mut g = Grid::new(1.3, 0.125);
        for round in 0..2 {
            g.rebuild(&pts);
            for p in &pts {
                let mut found = vec![];
                g.for_each_near(*p, 0.3, |i| found.push(i));
                for (j, q) in pts.iter().enumerate() {
                    if (*q - *p).norm() <= 0.3 {
                        assert!(found.contains(&j), "round {round}");
                    }
                }
                found.sort_unstable();
                found.dedup();
                assert!(found.len() <= pts.len());
            }
            let mut pairs = vec![];
            g.for_each_pair(|i, j| pairs.push((i.min(j), i.max(j))));
            let n = pairs.len();
            pairs.sort_unstable();
            pairs.dedup();
            assert_eq!(pairs.len(), n, "each pair once");
            for i in 0..pts.len() {
                for j in i + 1..pts.len() {
                    if (pts[i] - pts[j]).norm() < 0.125 {
                        assert!(pairs.binary_search(&(i, j)).is_ok());
                    }
                }
            }
            // Both ways of finding close pairs agree exactly.
            let mut small = Grid::new(1.3, 0.125);
            let mut by_all = vec![];
            let by_grid = small.close_pairs(&pts, 0.125).to_vec();
            for (i, p) in pts.iter().enumerate() {
                for (j, q) in pts.iter().enumerate().skip(i + 1) {
                    let rel = *q - *p;
                    if rel.norm_squared() < 0.125 * 0.125 {
                        by_all.push(ClosePair {
                            i: i as u32,
                            j: j as u32,
                            rel,
                            d2: rel.norm_squared(),
                        });
                    }
                }
            }
            assert_eq!(by_grid, by_all, "round {round}");
            let by_testing_all = small.close_pairs(&pts[..ALL_PAIRS_UP_TO], 0.125).to_vec();
            by_all.retain(|p| (p.j as usize) < ALL_PAIRS_UP_TO);
            assert_eq!(by_testing_all, by_all, "round {round}");
            // Move everything: stale cells must be emptied.
            pts.iter_mut()
                .for_each(|p| *p = Vec2::new(p.y * 0.9, p.x * 0.8));
        }
    }
}
