//! Cell-linked neighbour grid, built by counting sort (docs/physics.md).
//!
//! The grid is built at the positions at which the support passes query it: at r^k for the
//! strain rate and the predictor, and again at r* for the density, pressure and corrector
//! passes (`systems/neighbours/grid.rs`). Those queries reach r_e exactly. Only the
//! collision guard queries at positions moved since the build (r^{k+1}, after the
//! corrector); its reach adds a skin that covers a step's displacement, which the time-step
//! control bounds (see `systems/time/time_step.rs`). A second build costs one counting sort,
//! where a skin of DL / 2 on every query would cost (4.5 / 4)^2 = 1.27 times the candidates
//! in each of the four support passes (docs/performance.md, "Where the time goes").
//! Cells are a third of r_e wide, and a query visits, row by row, only the cells that meet
//! the disc of the reach around the particle: far less area outside the disc than a 3 x 3
//! block of reach-wide cells, whose area is 9 / pi times the disc's.
//! The passes that evaluate each pair once for both particles, and the buffer their sums
//! share: `pair_sums.rs`.
//! A row's cells are one contiguous range of the sorted entries. Along a periodic x axis the
//! cells wrap and the neighbour's offset is shifted by the period (minimum image); positions
//! must lie within the period when the grid is built (the periodic wrap runs before each
//! build).

mod pair_sums;

pub use pair_sums::PairSumBuffer;

use bevy_ecs::prelude::*;
use glam::DVec2;

/// The neighbour grid: particle indices sorted by cell, and each cell's range.
#[derive(Resource, Clone, Debug, Default)]
pub struct NeighbourGrid {
    origin: DVec2,
    cell_size: DVec2,
    cells_x: usize,
    cells_y: usize,
    /// Support radius r_e (m): how far a query at the build positions looks.
    re: f64,
    /// How far positions may have moved since the build for `for_each_closer_than` (m).
    skin: f64,
    /// Period along x (m) when x is periodic.
    period_x: Option<f64>,
    /// Support radius squared (m^2): pairs farther apart are not neighbours.
    re2: f64,
    /// `cell_start[c]..cell_start[c + 1]` is cell c's range in `entries`.
    cell_start: Vec<u32>,
    /// Particle indices sorted by cell (stable: by index within a cell).
    entries: Vec<u32>,
    /// Scratch: cell of each particle during a build.
    cell_of: Vec<u32>,
    /// Each particle's slot in `entries`: where [`Self::sum_over_pairs`] keeps its sum.
    slot_of: Vec<u32>,
}

impl NeighbourGrid {
    /// A grid over `[min, max]` for support `re`, whose `for_each_closer_than` queries
    /// allow for positions moved by up to `skin` since the build. With `periodic_x`, the x
    /// extent must be the period, at least 3 supports wide.
    pub fn new(min: DVec2, max: DVec2, re: f64, skin: f64, periodic_x: bool) -> Self {
        let extent = max - min;
        let min_cell = re / CELLS_PER_SUPPORT;
        let cells_x = ((extent.x / min_cell).floor() as usize).max(1);
        let cells_y = ((extent.y / min_cell).floor() as usize).max(1);
        let cell_size = DVec2::new(extent.x / cells_x as f64, extent.y / cells_y as f64);
        Self {
            origin: min,
            cell_size,
            cells_x,
            cells_y,
            re,
            skin,
            period_x: periodic_x.then_some(extent.x),
            re2: re * re,
            cell_start: vec![0; cells_x * cells_y + 1],
            entries: Vec::new(),
            cell_of: Vec::new(),
            slot_of: Vec::new(),
        }
    }

    /// Cell coordinates of a position, clamped to the grid (a particle outside the grid
    /// still gets neighbours; the blow-up guard reports it).
    #[inline(always)]
    fn cell_coords(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell_size;
        let cx = (q.x.max(0.0) as usize).min(self.cells_x - 1);
        let cy = (q.y.max(0.0) as usize).min(self.cells_y - 1);
        (cx, cy)
    }

    /// Rebuilds the grid from `positions` by counting sort. Allocates only when the particle
    /// count grows.
    pub fn rebuild(&mut self, positions: &[DVec2]) {
        let n = positions.len();
        self.cell_of.resize(n, 0);
        self.entries.resize(n, 0);
        self.slot_of.resize(n, 0);
        self.cell_start.fill(0);
        for (i, &p) in positions.iter().enumerate() {
            let (cx, cy) = self.cell_coords(p);
            let c = cy * self.cells_x + cx;
            self.cell_of[i] = c as u32;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..self.cells_x * self.cells_y {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // Scatter, using cell_start[c] as the running insertion point, then shift back.
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.entries[self.cell_start[c] as usize] = i as u32;
            self.slot_of[i] = self.cell_start[c];
            self.cell_start[c] += 1;
        }
        for c in (1..=self.cells_x * self.cells_y).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }

    /// Particle indices in cell order: the permutation that sorts particles by cell.
    pub fn cell_order(&self) -> &[u32] {
        &self.entries
    }

    /// Calls `f(j, r_ij, r_ij^2)` for every particle `j != i` with |r_ij| < r_e, where
    /// r_ij = r_j - r_i (minimum image along a periodic axis). `positions` are those the grid
    /// was built at, and `pi` is particle i's among them. Neighbours come row by row, bottom
    /// to top, each row left to right (a fixed order: sums are deterministic).
    #[inline(always)]
    pub fn for_each_neighbour(
        &self,
        i: usize,
        pi: DVec2,
        positions: &[DVec2],
        f: impl FnMut(usize, DVec2, f64),
    ) {
        self.for_each_within(i, pi, positions, self.re2, self.re, f);
    }

    /// As [`Self::for_each_neighbour`], for the particles closer than `radius` <= r_e - skin
    /// alone, at `positions` moved by up to the skin since the build: the query visits the
    /// cells within `radius` plus the skin (collisions look about DL / 2 far, after the
    /// corrector has moved the particles).
    #[inline(always)]
    pub fn for_each_closer_than(
        &self,
        radius: f64,
        i: usize,
        pi: DVec2,
        positions: &[DVec2],
        f: impl FnMut(usize, DVec2, f64),
    ) {
        // The query's reach stays within r_e, for which the ranges are sized.
        let radius = radius.min(self.re - self.skin);
        self.for_each_within(i, pi, positions, radius * radius, radius + self.skin, f);
    }

    #[inline(always)]
    fn for_each_within(
        &self,
        i: usize,
        pi: DVec2,
        positions: &[DVec2],
        radius2: f64,
        reach: f64,
        mut f: impl FnMut(usize, DVec2, f64),
    ) {
        self.for_each_candidate_of(i, pi, positions, reach, |j, rij, r2| {
            if r2 < radius2 {
                f(j, rij, r2);
            }
        });
    }

    /// Calls `f(j, r_ij, r_ij^2)` for every candidate `j != i` of the query, in the order of
    /// [`Self::for_each_neighbour`], including those at |r_ij| >= r_e: for loops whose every
    /// term carries a kernel factor (zero from r_e on), so that the extra terms add exact
    /// zeros and the sums are bit for bit those over the neighbours. It skips the distance
    /// test, a branch that mispredicts on about a third of the candidates (docs/performance.md).
    #[inline(always)]
    pub fn for_each_candidate(
        &self,
        i: usize,
        pi: DVec2,
        positions: &[DVec2],
        f: impl FnMut(usize, DVec2, f64),
    ) {
        self.for_each_candidate_of(i, pi, positions, self.re, f);
    }

    /// The one candidate loop: the ranges first, then one flat loop over them, so that `f`
    /// and its sums stay in registers.
    #[inline(always)]
    fn for_each_candidate_of(
        &self,
        i: usize,
        pi: DVec2,
        positions: &[DVec2],
        reach: f64,
        mut f: impl FnMut(usize, DVec2, f64),
    ) {
        let mut ranges = [(0u32, 0u32, 0.0); MAX_RANGES];
        let count = self.query_ranges(pi, reach, &mut ranges);
        for &(start, end, shift) in &ranges[..count] {
            // The range's image of particle i: r_ij = r_j - (r_i - shift e_x).
            let origin = DVec2::new(pi.x - shift, pi.y);
            for &j in &self.entries[start as usize..end as usize] {
                let j = j as usize;
                if j == i {
                    continue;
                }
                let rij = positions[j] - origin;
                f(j, rij, rij.length_squared());
            }
        }
    }

    /// Fills `counts` with the running count, over the particles in cell order, of those
    /// for which `flagged(j)` holds: `counts[k]` of the first k entries, k = 0..=n. Then
    /// [`Self::any_flagged_candidate`] answers for a whole query with one subtraction a
    /// range. Allocates only when the particle count grows.
    pub fn count_flagged(&self, counts: &mut Vec<u32>, flagged: impl Fn(usize) -> bool) {
        counts.resize(self.entries.len() + 1, 0);
        let mut count = 0;
        counts[0] = 0;
        for (k, &j) in self.entries.iter().enumerate() {
            count += u32::from(flagged(j as usize));
            counts[k + 1] = count;
        }
    }

    /// Whether any candidate of a query at `pi` (those of [`Self::for_each_candidate`],
    /// and the particle itself) is flagged in `counts`, from [`Self::count_flagged`] over
    /// this build.
    #[inline(always)]
    pub fn any_flagged_candidate(&self, pi: DVec2, counts: &[u32]) -> bool {
        let mut ranges = [(0u32, 0u32, 0.0); MAX_RANGES];
        let count = self.query_ranges(pi, self.re, &mut ranges);
        ranges[..count]
            .iter()
            .any(|&(start, end, _)| counts[end as usize] != counts[start as usize])
    }

    /// The ranges of `entries` (with their x shifts) whose cells meet the disc of radius
    /// `reach` <= r_e around `p`: per row one range, or two across a periodic
    /// seam. Returns their count.
    #[inline(always)]
    fn query_ranges(&self, p: DVec2, reach: f64, ranges: &mut [(u32, u32, f64); MAX_RANGES]) -> usize {
        self.query_ranges_from(p, reach, 0, ranges, 0)
    }

    /// As [`Self::query_ranges`], for the rows from `from_row` up, stored from
    /// `ranges[count]` on; returns the new count.
    #[inline(always)]
    fn query_ranges_from(
        &self,
        p: DVec2,
        reach: f64,
        from_row: usize,
        ranges: &mut [(u32, u32, f64); MAX_RANGES],
        mut count: usize,
    ) -> usize {
        let q = (p - self.origin) / self.cell_size;
        let reach = reach / self.cell_size;
        let (nx, ny) = (self.cells_x as f64, self.cells_y as f64);
        let first_row = (floor(q.y - reach.y).clamp(0.0, ny - 1.0) as usize).max(from_row);
        let last_row = floor(q.y + reach.y).clamp(0.0, ny - 1.0) as usize;
        for y in first_row..=last_row {
            // The row's half-width inside the disc, from its edge nearest to the particle
            // (in cells: cells need not be square).
            let gap = (y as f64 - q.y).max(q.y - (y + 1) as f64).max(0.0) / reach.y;
            let half = reach.x * (1.0 - gap * gap).max(0.0).sqrt();
            let (lo, hi) = (floor(q.x - half), floor(q.x + half));
            let row = y * self.cells_x;
            let mut push = |first: usize, last: usize, shift: f64| {
                ranges[count] = (
                    self.cell_start[row + first],
                    self.cell_start[row + last + 1],
                    shift,
                );
                count += 1;
            };
            match self.period_x {
                // A query spans at most 2 * CELLS_PER_SUPPORT + 1 = 7 cells and a period (at
                // least 3 supports: scene validation) holds at least 8: the wrapped parts
                // never overlap the middle one.
                Some(period) => {
                    if lo < 0.0 {
                        push((lo + nx).max(0.0) as usize, self.cells_x - 1, -period);
                    }
                    if lo < nx && hi >= 0.0 {
                        push(lo.max(0.0) as usize, hi.min(nx - 1.0) as usize, 0.0);
                    }
                    if hi >= nx {
                        push(0, (hi - nx).min(nx - 1.0) as usize, period);
                    }
                }
                None => {
                    let (lo, hi) = (lo.clamp(0.0, nx - 1.0), hi.clamp(0.0, nx - 1.0));
                    push(lo as usize, hi as usize, 0.0);
                }
            }
        }
        count
    }
}

/// Rows a query visits at most (2 * CELLS_PER_SUPPORT + 1), times the two ranges of a row cut
/// by a periodic seam.
const MAX_RANGES: usize = 2 * (2 * CELLS_PER_SUPPORT as usize + 1);

/// floor(x) for |x| < 2^52 without the libm call of `f64::floor` on baseline x86-64 (no
/// SSE4.1): exact for the cell coordinates it is used on; NaN gives 0.
#[inline(always)]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// Cells per support radius: a query spans 2 * CELLS_PER_SUPPORT + 1 cells at most along each axis.
const CELLS_PER_SUPPORT: f64 = 3.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic pseudo-random sequence (no dependency for a test).
    pub(super) fn scatter(n: usize, size: f64) -> Vec<DVec2> {
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| DVec2::new(next() * size, next() * size)).collect()
    }

    #[test]
    fn finds_exactly_the_brute_force_neighbours() {
        let positions = scatter(500, 1.0);
        let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::ONE, 0.1, 0.02, false);
        grid.rebuild(&positions);
        assert_finds_brute_force_pairs(&grid, &positions, None, None);
    }

    /// Every particle's neighbours from `grid` at `positions` are those within `radius` by
    /// brute force (minimum image along x for a `period`): from `for_each_neighbour` when
    /// `radius` is `None` (the support), else from `for_each_closer_than`.
    fn assert_finds_brute_force_pairs(
        grid: &NeighbourGrid,
        positions: &[DVec2],
        closer_than: Option<f64>,
        period: Option<f64>,
    ) {
        let radius = closer_than.unwrap_or(grid.re);
        for (i, &pi) in positions.iter().enumerate() {
            let mut found = Vec::new();
            match closer_than {
                None => grid.for_each_neighbour(i, pi, positions, |j, _, _| found.push(j)),
                Some(r) => grid.for_each_closer_than(r, i, pi, positions, |j, _, _| found.push(j)),
            }
            found.sort();
            let expected: Vec<usize> = (0..positions.len())
                .filter(|&j| {
                    let mut d = positions[j] - pi;
                    if let Some(period) = period {
                        d.x -= period * (d.x / period).round();
                    }
                    j != i && d.length_squared() < radius * radius
                })
                .collect();
            assert_eq!(found, expected, "particle {i}");
        }
    }

    /// Built at one set of positions and queried, as the collision guard queries, at
    /// positions moved by up to the skin, on a periodic axis: still every pair within the
    /// radius, each once.
    #[test]
    fn finds_every_pair_after_moves_within_the_skin_across_a_periodic_seam() {
        let (re, skin) = (0.1, 0.02);
        let built = scatter(800, 1.0);
        let moved: Vec<DVec2> = built
            .iter()
            .zip(&scatter(1600, 1.0)[800..])
            .map(|(&p, &d)| p + (d - DVec2::splat(0.5)) * skin * std::f64::consts::SQRT_2)
            .collect();
        let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::ONE, re, skin, true);
        grid.rebuild(&built);
        assert_finds_brute_force_pairs(&grid, &moved, Some(re - skin), Some(1.0));
    }

    /// A query has a flagged candidate exactly when the particle itself or one of the
    /// candidates its cells hold is flagged, across a periodic seam too.
    #[test]
    fn flagged_candidates_are_found_by_their_running_count() {
        let positions = scatter(600, 1.0);
        let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::ONE, 0.1, 0.0, true);
        grid.rebuild(&positions);
        let flagged = |j: usize| j.is_multiple_of(37);
        let mut counts = Vec::new();
        grid.count_flagged(&mut counts, flagged);
        for (i, &pi) in positions.iter().enumerate() {
            let mut any = flagged(i);
            grid.for_each_candidate(i, pi, &positions, |j, _, _| any |= flagged(j));
            assert_eq!(grid.any_flagged_candidate(pi, &counts), any, "particle {i}");
        }
    }

    #[test]
    fn periodic_axis_finds_neighbours_across_the_seam_with_shifted_offsets() {
        let positions = vec![DVec2::new(0.01, 0.5), DVec2::new(0.99, 0.5)];
        let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::ONE, 0.05, 0.0, true);
        grid.rebuild(&positions);
        let mut seen = Vec::new();
        grid.for_each_neighbour(0, positions[0], &positions, |j, rij, _| seen.push((j, rij)));
        assert_eq!(seen.len(), 1);
        assert_eq!(seen[0].0, 1);
        assert!((seen[0].1.x + 0.02).abs() < 1e-12);
    }
}
