//! Who is near whom, computed once per step and read by every sensor.

use crate::geometry::Vec2;
use crate::grid::Grid;
use pfsm_shared::robot::BODY_RADIUS;

/// Another robot as seen from one robot.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Neighbour {
    pub(crate) other: u32,
    /// Other's centre minus this robot's centre.
    pub(crate) rel: Vec2,
    pub(crate) distance: f32,
}

/// For each robot, the robots within `reach`, in id order.
///
/// Line of sight is not part of it: only the range-and-bearing receiver needs it, and only for
/// the few messages that survive the packet loss, so it is decided when asked
/// ([`Neighbourhood::in_sight`]).
#[derive(Clone, Debug)]
pub(crate) struct Neighbourhood {
    grid: Grid,
    reach: f32,
    /// Positions the neighbourhood was built from.
    built_at: Vec<Vec2>,
    start: Vec<u32>,
    entries: Vec<Neighbour>,
    fill: Vec<u32>,
}

/// Bodies [`Neighbourhood::gather_within`] returns (non-overlapping bodies within the proximity
/// rays' reach number at most a dozen; callers scan the neighbours when more are within theirs).
pub(crate) const NEAR_BODIES: usize = 16;

/// Margin kept by [`Neighbourhood::close_pairs_since`] over its worst case, far above rounding.
const DRIFT_SLACK: f32 = 1e-4;

/// Whether a body centred at `centre` stands on the segment 0 → `ab` between two robots: its
/// centre projects inside the segment, closer to the line than a body radius.
///
/// Bodies never overlap, so a body whose projection falls outside the segment is farther than a
/// radius from both ends, and the distance to the line decides; it is computed without branches
/// or division (cross² < r²·|ab|²), as the receiver tests every neighbour.
#[inline]
fn blocks(ab: Vec2, centre: Vec2, radius: f32) -> bool {
    let len2 = ab.norm_squared();
    let along = centre.dot(&ab);
    let cross = ab.perp(&centre);
    (along > 0.0) & (along < len2) & (cross * cross < radius * radius * len2)
}

/// The offsets of a robot's neighbours within a reach ([`Neighbourhood::within`]).
pub(crate) enum Within<'a> {
    Gathered(&'a [Vec2]),
    Listed { near: &'a [Neighbour], reach: f32 },
}

impl Within<'_> {
    pub(crate) fn is_empty(&self) -> bool {
        matches!(self, Within::Gathered([]))
    }

    /// Whether `f` holds for one of the offsets.
    pub(crate) fn any(&self, mut f: impl FnMut(Vec2) -> bool) -> bool {
        match self {
            Within::Gathered(rels) => rels.iter().any(|&rel| f(rel)),
            Within::Listed { near, reach } => near.iter().any(|n| n.distance < *reach && f(n.rel)),
        }
    }

    pub(crate) fn for_each(&self, mut f: impl FnMut(Vec2)) {
        self.any(|rel| {
            f(rel);
            false
        });
    }
}

impl Neighbourhood {
    /// An empty neighbourhood of reach `reach`, found with `grid` (cells at least `reach` wide).
    pub(crate) fn new(grid: Grid, reach: f32) -> Self {
        Neighbourhood {
            grid,
            reach,
            built_at: Vec::new(),
            start: vec![0],
            entries: Vec::new(),
            fill: Vec::new(),
        }
    }

    /// Rebuilds over `pos`.
    pub(crate) fn rebuild(&mut self, pos: &[Vec2]) {
        let n = pos.len();
        // The close pairs it is built from, ordered by (i, j), stay in the grid.
        let pairs = self.grid.close_pairs(pos, self.reach);
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.start.clear();
        self.start.resize(n + 1, 0);
        for pair in pairs {
            self.start[pair.i as usize + 1] += 1;
            self.start[pair.j as usize + 1] += 1;
        }
        for i in 0..n {
            self.start[i + 1] += self.start[i];
        }
        // Every slot up to `start[n]` is written below: stale ones need no clearing.
        let total = self.start[n] as usize;
        if self.entries.len() < total {
            self.entries.resize(total, Neighbour::default());
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        // Pairs come ordered by (i, j): robot k first meets the pairs (i, k), i < k, in order of
        // i, then the pairs (k, j) in order of j — its list is in id order.
        for pair in pairs {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let distance = pair.d2.sqrt();
            self.entries[self.fill[i] as usize] = Neighbour {
                other: pair.j,
                rel: pair.rel,
                distance,
            };
            self.entries[self.fill[j] as usize] = Neighbour {
                other: pair.i,
                rel: -pair.rel,
                distance,
            };
            self.fill[i] += 1;
            self.fill[j] += 1;
        }
    }

    /// The pairs of robots at `pos` closer than `reach`, ordered by `(i, j)`, pushed onto `out` —
    /// if the robots have moved so little since the last rebuild that every such pair was
    /// already a pair of the neighbourhood (then it returns `true`; the pairs are exactly those
    /// a fresh search would find). Contacts are found this way at a fraction of the cost.
    pub(crate) fn close_pairs_since(
        &self,
        pos: &[Vec2],
        reach: f32,
        out: &mut Vec<(u32, u32)>,
    ) -> bool {
        if pos.len() != self.built_at.len() {
            return false;
        }
        let drift2 = pos
            .iter()
            .zip(&self.built_at)
            .map(|(a, b)| (*a - *b).norm_squared())
            .fold(0.0f32, f32::max);
        // A pair closer than `reach` now was closer than `reach + 2·drift` then.
        let covered = reach + 2.0 * drift2.sqrt() + DRIFT_SLACK < self.reach;
        if !covered {
            return false;
        }
        let r2 = reach * reach;
        for pair in self.grid.found() {
            if (pos[pair.j as usize] - pos[pair.i as usize]).norm_squared() < r2 {
                out.push((pair.i, pair.j));
            }
        }
        true
    }

    /// Neighbours of `robot`.
    #[inline]
    pub(crate) fn of(&self, robot: usize) -> &[Neighbour] {
        &self.entries[self.start[robot] as usize..self.start[robot + 1] as usize]
    }

    /// The offsets of `robot`'s neighbours closer than `reach`, gathered into `buffer` — or, when
    /// more than [`NEAR_BODIES`] are, read from its neighbour list.
    ///
    /// Gathered without a branch per neighbour (each is written to the next free slot, which only
    /// one within reach keeps; the last slot takes any excess): whether a neighbour is within a
    /// sensor's short reach is a coin flip for the branch predictor.
    #[inline]
    pub(crate) fn within<'a>(
        &'a self,
        robot: usize,
        reach: f32,
        buffer: &'a mut [Vec2; NEAR_BODIES + 1],
    ) -> Within<'a> {
        let mut count = 0;
        for n in self.of(robot) {
            buffer[count.min(NEAR_BODIES)] = n.rel;
            count += (n.distance < reach) as usize;
        }
        if count > NEAR_BODIES {
            Within::Listed {
                near: self.of(robot),
                reach,
            }
        } else {
            Within::Gathered(&buffer[..count])
        }
    }

    /// Whether no third body stands on the line between `robot` and its neighbour `n`
    /// (range-and-bearing line of sight), for `n` closer than the neighbourhood's reach minus a
    /// body radius.
    ///
    /// Decided from the robot with the lower id, so the answer is the same both ways. A body
    /// blocking the line lies nearer to that robot than the other end does (bodies never
    /// overlap), so its neighbours hold every candidate.
    pub(crate) fn in_sight(&self, robot: usize, n: &Neighbour) -> bool {
        let (from, rel) = if robot < n.other as usize {
            (robot, n.rel)
        } else {
            (n.other as usize, -n.rel)
        };
        // Every neighbour tested, none skipped early: which ones are nearer than `n` is a coin
        // flip for the branch predictor.
        !self.of(from).iter().fold(false, |blocked, o| {
            blocked | ((o.distance < n.distance) & blocks(rel, o.rel, BODY_RADIUS))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ArenaVector as _;

    /// `n` non-overlapping bodies in a 2.4 m square, from a fixed xorshift sequence.
    fn swarm(n: usize, seed: u64) -> Vec<Vec2> {
        let mut x = seed | 1;
        let mut unit = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut pos: Vec<Vec2> = Vec::new();
        while pos.len() < n {
            let p = Vec2::new(unit() * 2.4 - 1.2, unit() * 2.4 - 1.2);
            if pos
                .iter()
                .all(|q| (*q - p).norm() > 2.0 * BODY_RADIUS + 1e-3)
            {
                pos.push(p);
            }
        }
        pos
    }

    fn distance_to_segment(a: Vec2, b: Vec2, c: Vec2) -> f32 {
        let ab = b - a;
        let t = ((c - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        (a + ab * t - c).norm()
    }

    #[test]
    fn lists_are_everyone_within_reach_in_id_order() {
        for (n, seed) in [(20, 3), (60, 4)] {
            let pos = swarm(n, seed);
            let mut near = Neighbourhood::new(Grid::new(1.3, 0.5), 0.5);
            near.rebuild(&pos);
            for (i, p) in pos.iter().enumerate() {
                let expected: Vec<u32> = (0..n)
                    .filter(|&j| j != i && (pos[j] - *p).norm_squared() < 0.25)
                    .map(|j| j as u32)
                    .collect();
                let got: Vec<u32> = near.of(i).iter().map(|o| o.other).collect();
                assert_eq!(got, expected, "robot {i} of {n}");
            }
        }
    }

    #[test]
    fn within_gives_the_neighbours_in_reach_whether_gathered_or_listed() {
        let pos = swarm(200, 5);
        let mut near = Neighbourhood::new(Grid::new(1.3, 0.75), 0.75);
        near.rebuild(&pos);
        let (mut gathered, mut listed) = (0, 0);
        for robot in 0..pos.len() {
            for reach in [0.1, 0.3, 0.7] {
                let expected: Vec<Vec2> = near
                    .of(robot)
                    .iter()
                    .filter(|n| n.distance < reach)
                    .map(|n| n.rel)
                    .collect();
                let mut buffer = [Vec2::default(); NEAR_BODIES + 1];
                let within = near.within(robot, reach, &mut buffer);
                match within {
                    Within::Gathered(_) => gathered += 1,
                    Within::Listed { .. } => listed += 1,
                }
                let mut got = vec![];
                within.for_each(|rel| got.push(rel));
                assert_eq!(got, expected, "robot {robot}, reach {reach}");
                assert_eq!(within.is_empty(), expected.is_empty());
                assert_eq!(
                    within.any(|rel| rel.x > 0.0),
                    expected.iter().any(|r| r.x > 0.0)
                );
            }
        }
        assert!(
            gathered > 100 && listed > 100,
            "{gathered} gathered, {listed} listed"
        );
    }

    #[test]
    fn sight_is_blocked_exactly_by_bodies_on_the_line() {
        let (mut open, mut blocked) = (0, 0);
        for seed in 1..20 {
            let pos = swarm(40, seed);
            let mut near = Neighbourhood::new(Grid::new(1.3, 0.75), 0.75);
            near.rebuild(&pos);
            for a in 0..pos.len() {
                for n in near.of(a).iter().filter(|n| n.distance < 0.7) {
                    let b = n.other as usize;
                    let hidden = (0..pos.len()).any(|c| {
                        c != a
                            && c != b
                            && distance_to_segment(pos[a], pos[b], pos[c]) < BODY_RADIUS
                    });
                    assert_eq!(near.in_sight(a, n), !hidden, "seed {seed}: {a} sees {b}?");
                    if hidden {
                        blocked += 1;
                    } else {
                        open += 1;
                    }
                }
            }
        }
        assert!(
            open > 100 && blocked > 100,
            "{open} open, {blocked} blocked"
        );
    }

    #[test]
    fn contacts_since_the_last_rebuild_equal_a_fresh_search() {
        let pos = swarm(30, 9);
        let mut near = Neighbourhood::new(Grid::new(1.3, 0.735), 0.735);
        near.rebuild(&pos);
        let mut grid = Grid::new(1.3, 0.2);
        for step in [0.0f32, 0.01, 0.1, 0.3] {
            let moved: Vec<Vec2> = pos
                .iter()
                .enumerate()
                .map(|(i, p)| *p + Vec2::from_angle(i as f32) * step)
                .collect();
            let fresh: Vec<(u32, u32)> = grid
                .close_pairs(&moved, 0.2)
                .iter()
                .map(|p| (p.i, p.j))
                .collect();
            let mut since = vec![];
            let known = near.close_pairs_since(&moved, 0.2, &mut since);
            // 0.2 + 2 × 0.3 is beyond the reach: the neighbourhood cannot vouch for that move.
            assert_eq!(known, step < 0.25, "step {step}");
            if known {
                assert_eq!(since, fresh, "step {step}");
                assert!(!fresh.is_empty());
            }
        }
    }
}
