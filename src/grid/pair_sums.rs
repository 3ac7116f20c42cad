//! Pair sums over the neighbour grid: the support passes whose pair terms are symmetric or
//! antisymmetric in i and j (strain rate, explicit stress term, continuity density,
//! Hamiltonian pressure force) evaluate each pair once, by its lower particle in cell order,
//! and add its terms to both (`sum_over_pairs`): half the kernel evaluations, deterministic
//! for any thread count (bands of rows r_e high, even ones then odd ones in parallel; a
//! fixed order of every sum's terms; docs/performance.md, "Where the time goes").

use super::{CELLS_PER_SUPPORT, MAX_RANGES, NeighbourGrid, floor};
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// The pair sums of [`NeighbourGrid::sum_over_pairs`], one buffer shared by the passes (they
/// run one after another), viewed as each pass's sum type: 56 B per particle, the strain
/// rate's, instead of 112 B for the four passes' own buffers. Allocates only when a view
/// outgrows it.
#[derive(Resource, Debug, Default)]
pub struct PairSumBuffer(Vec<f64>);

impl PairSumBuffer {
    /// `n` sums of type `S` (plain f64 fields), their values left from the last use.
    pub fn view<S: bytemuck::Pod>(&mut self, n: usize) -> &mut [S] {
        let words = n * std::mem::size_of::<S>() / std::mem::size_of::<f64>();
        if self.0.len() < words {
            self.0.resize(words, 0.0);
        }
        bytemuck::cast_slice_mut(&mut self.0[..words])
    }
}

impl NeighbourGrid {
    /// Sums a pair term over every pair closer than r_e, evaluating each pair once:
    /// `pair(i, j, r_ij, r_ij^2)` returns the pair's terms for i and for j, summed from
    /// `S::default()`, which must be zero; particle i's sum is then
    /// [`Self::pair_sum`]`(i, sums)`. Each pair is evaluated by its lower particle in cell
    /// order (which visits the rest of its row, and the rows above within r_e), and only by
    /// one for which `takes_part` holds: it must hold for every particle with a pair whose
    /// terms are needed. As [`Self::for_each_candidate`], `pair` also sees candidates beyond
    /// r_e, whose terms must vanish.
    ///
    /// The sums are kept per slot of the cell order, so that the particles of a band of
    /// rows r_e high are one contiguous range: a band's pairs reach no further than the band
    /// above, so the even bands run in parallel, then the odd ones, each on its own slice.
    /// The order of every sum's terms is fixed by the grid alone: independent of the thread
    /// count. `sums` holds one sum per particle (from [`PairSumBuffer::view`]).
    pub fn sum_over_pairs<S>(
        &self,
        positions: &[DVec2],
        sums: &mut [S],
        takes_part: impl Fn(usize) -> bool + Sync,
        pair: impl Fn(usize, usize, DVec2, f64) -> (S, S) + Sync,
    ) where
        S: Copy + Default + Send + std::ops::AddAssign,
    {
        assert_eq!(sums.len(), self.entries.len(), "one sum per particle");
        // Zeroed in parallel: a serial pass over the sums was a tenth of the passes' gain
        // at 2 threads.
        sums.par_iter_mut()
            .with_min_len(ZEROING_CHUNK)
            .for_each(|s| *s = S::default());
        let bands = self.cells_y.div_ceil(ROWS_PER_BAND);
        for colour in 0..2 {
            if colour < bands {
                let first = self.band_start(colour);
                let sums = &mut sums[first..];
                self.sum_bands(colour, bands, first, sums, positions, &takes_part, &pair);
            }
        }
    }

    /// Particle i's sum from [`Self::sum_over_pairs`] over this build.
    #[inline(always)]
    pub fn pair_sum<S: Copy>(&self, i: usize, sums: &[S]) -> S {
        sums[self.slot_of[i] as usize]
    }

    /// First slot of band b's rows (the particle count past the last band).
    fn band_start(&self, band: usize) -> usize {
        let row = (band * ROWS_PER_BAND).min(self.cells_y);
        self.cell_start[row * self.cells_x] as usize
    }

    /// Bands `first, first + 2, ..` below `end`, whose sums from slot `offset` on are
    /// `sums`: halved until one band is left, each half on its own slice.
    #[allow(clippy::too_many_arguments)]
    fn sum_bands<S>(
        &self,
        first: usize,
        end: usize,
        offset: usize,
        sums: &mut [S],
        positions: &[DVec2],
        takes_part: &(impl Fn(usize) -> bool + Sync),
        pair: &(impl Fn(usize, usize, DVec2, f64) -> (S, S) + Sync),
    ) where
        S: Copy + Default + Send + std::ops::AddAssign,
    {
        if end - first > 2 {
            // Halved where the slots are, so that each half holds about as many particles.
            let half_way = (self.band_start(first) + self.band_start(end)) / 2;
            let (mut lower, mut upper) = (first / 2 + 1, (end - 1 - first % 2) / 2);
            while lower < upper {
                let band = (lower + upper) / 2 * 2 + first % 2;
                if self.band_start(band) < half_way {
                    lower = (lower + upper) / 2 + 1;
                } else {
                    upper = (lower + upper) / 2;
                }
            }
            let middle = lower * 2 + first % 2;
            let split = self.band_start(middle) - offset;
            let (lower, upper) = sums.split_at_mut(split);
            rayon::join(
                || self.sum_bands(first, middle, offset, lower, positions, takes_part, pair),
                || self.sum_bands(middle, end, offset + split, upper, positions, takes_part, pair),
            );
            return;
        }
        // One band: its pairs reach the band above, whose slots follow in `sums`.
        let (start, stop) = (self.band_start(first), self.band_start(first + 1));
        for slot in start..stop {
            let i = self.entries[slot] as usize;
            if !takes_part(i) {
                continue;
            }
            let pi = positions[i];
            let mut ranges = [(0u32, 0u32, 0.0); MAX_RANGES];
            let count = self.ranges_above(slot, pi, &mut ranges);
            let mut own = S::default();
            for &(from, to, shift) in &ranges[..count] {
                let origin = DVec2::new(pi.x - shift, pi.y);
                for s in from as usize..to as usize {
                    let j = self.entries[s] as usize;
                    let rij = positions[j] - origin;
                    let (to_i, to_j) = pair(i, j, rij, rij.length_squared());
                    own += to_i;
                    sums[s - offset] += to_j;
                }
            }
            sums[slot - offset] += own;
        }
    }

    /// The ranges of the pairs that the particle in `slot`, at `p`, evaluates in
    /// [`Self::sum_over_pairs`]: its row from the next slot to the right edge of the disc
    /// of reach r_e (wrapped across a periodic seam), then the rows above as
    /// [`Self::query_ranges`] gives them.
    #[inline(always)]
    fn ranges_above(&self, slot: usize, p: DVec2, ranges: &mut [(u32, u32, f64); MAX_RANGES]) -> usize {
        let q = (p - self.origin) / self.cell_size;
        let reach = self.re / self.cell_size;
        let nx = self.cells_x as f64;
        let row = (q.y.max(0.0) as usize).min(self.cells_y - 1);
        let row_start = row * self.cells_x;
        let hi = floor(q.x + reach.x);
        let mut count = 0;
        let mut push = |from: u32, to: u32, shift: f64| {
            ranges[count] = (from, to, shift);
            count += 1;
        };
        let next = slot as u32 + 1;
        match self.period_x {
            Some(period) if hi >= nx => {
                push(next, self.cell_start[row_start + self.cells_x], 0.0);
                let last = (hi - nx).min(nx - 1.0) as usize;
                push(
                    self.cell_start[row_start],
                    self.cell_start[row_start + last + 1],
                    period,
                );
            }
            _ => {
                let last = hi.clamp(0.0, nx - 1.0) as usize;
                push(next, self.cell_start[row_start + last + 1].max(next), 0.0);
            }
        }
        self.query_ranges_from(p, self.re, row + 1, ranges, count)
    }
}

/// Sums zeroed per rayon task in [`NeighbourGrid::sum_over_pairs`].
const ZEROING_CHUNK: usize = 4096;

/// Rows of a band of [`NeighbourGrid::sum_over_pairs`]: at least the rows a query reaches
/// above its own (cells are at least r_e / CELLS_PER_SUPPORT high).
const ROWS_PER_BAND: usize = CELLS_PER_SUPPORT as usize;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::scatter;

    /// Pair sums evaluated once a pair equal the per-particle sums over the neighbours
    /// (here sum_j (j - i) r_ij and the neighbour count, exact up to the order of the
    /// terms), on an open and a periodic grid, where only the pairs with a flagged particle
    /// count (as the material's pairs in the corrector) and the particles neither flagged
    /// nor with a flagged candidate do not take part.
    #[test]
    fn pair_sums_count_every_pair_once() {
        for periodic in [false, true] {
            let positions = scatter(700, 1.0);
            let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::ONE, 0.1, 0.0, periodic);
            grid.rebuild(&positions);
            let flagged = |i: usize| positions[i].x < 0.5 && !i.is_multiple_of(3);
            let mut counts = Vec::new();
            grid.count_flagged(&mut counts, flagged);
            let term = |i: usize, j: usize, rij: DVec2| DVec2::new((j as f64 - i as f64) * rij.x, 1.0);
            let mut sums = vec![DVec2::ZERO; positions.len()];
            grid.sum_over_pairs(
                &positions,
                &mut sums,
                |i| flagged(i) || grid.any_flagged_candidate(positions[i], &counts),
                |i, j, rij, r2| {
                    if r2 >= 0.01 || !(flagged(i) || flagged(j)) {
                        return (DVec2::ZERO, DVec2::ZERO);
                    }
                    (term(i, j, rij), term(i, j, rij))
                },
            );
            let mut taking_part = 0;
            for (i, &pi) in positions.iter().enumerate() {
                let mut expected = DVec2::ZERO;
                grid.for_each_neighbour(i, pi, &positions, |j, rij, _| {
                    if flagged(i) || flagged(j) {
                        expected += term(i, j, rij);
                    }
                });
                taking_part += usize::from(expected.y > 0.0);
                let found = grid.pair_sum(i, &sums);
                assert_eq!(found.y, expected.y, "particle {i}: neighbour count");
                assert!(
                    (found.x - expected.x).abs() < 1e-9,
                    "particle {i}: {found} against {expected}"
                );
            }
            // Most particles, not all, have a pair that counts.
            assert!(taking_part > 300 && taking_part < 650, "{taking_part} of 700");
        }
    }
}
