//! Near pairs of disks with cell lists: the one neighbour search of contact detection and of
//! the DEM.
//!
//! [`near_pairs`] returns every pair (i, j), i < j, whose centres are closer than
//! r_i + r_j + `reach` (with the minimum-image convention along periodic axes), sorted.
//!
//! # Method
//! Disks are split into radius classes (class c holds the radii in (r_max/2^(c+1), r_max/2^c]);
//! each class has its own grid of square cells of side h_c ≥ 2 r_c,max + reach. A disk looks
//! for partners in its own class and in every coarser class, in the 3 × 3 cells around it:
//! since its radius is at most that class's largest, a partner is within one cell. Pairs within
//! a class are taken from the lower index; pairs across classes from the finer disk, so every
//! pair is found once. Cells are kept in a dense array when the grid is compact and in a hash
//! map otherwise, so memory is O(n) whatever the extent of the packing (two tiny grains far
//! apart cost two cells), and a polydisperse packing does not put many small disks in one big
//! cell. Along a periodic axis of length L the grid has ⌊L/h⌋ cells, wrapped.
//!
//! Time O(n + pairs) for a packing without large overlaps (a cell holds O(1) disks of its
//! class), plus an O(pairs log pairs) sort when there is more than one class; memory O(n).
//! Reference: M. P. Allen and D. J. Tildesley, *Computer Simulation of Liquids*, 2nd ed. (2017),
//! §5.3.2; the class grids follow the "multi" neighbour lists of LAMMPS (in 't Veld, Plimpton and
//! Grest, Comput. Phys. Commun. 179 (2008) 320).

use crate::scene::Cell;
use std::collections::HashMap;

/// Radius classes at most (finer disks share the last class).
const MAX_CLASSES: usize = 48;

/// A periodic axis: its length. `None`: bounded (no wrap).
pub type Period = Option<f64>;

struct Grid {
    /// Cell side along x and y (≥ 2 r_max + reach of the class).
    h: [f64; 2],
    /// Number of cells along a periodic axis (wrapped), else `None`.
    wrap: [Option<i64>; 2],
    origin: [f64; 2],
    /// Disks of the class, grouped by cell.
    items: Vec<u32>,
    bins: Bins,
}

enum Bins {
    /// A dense `nx × ny` array of cell starts (`start[c]..start[c + 1]`).
    Dense { nx: i64, ny: i64, start: Vec<u32> },
    /// Occupied cells only.
    Sparse(HashMap<(i64, i64), (u32, u32)>),
}

impl Grid {
    fn cell(&self, x: [f64; 2]) -> (i64, i64) {
        let c = |k: usize| -> i64 {
            let v = ((x[k] - self.origin[k]) / self.h[k]).floor();
            // Saturating cast: coordinates are validated to be finite and bounded.
            let v = v.clamp(-4e18, 4e18) as i64;
            match self.wrap[k] {
                Some(n) => v.rem_euclid(n),
                None => v,
            }
        };
        (c(0), c(1))
    }

    fn build(x: &[[f64; 2]], members: &[u32], side: f64, period: [Period; 2]) -> Grid {
        let mut origin = [0.0; 2];
        let mut h = [side; 2];
        let mut wrap = [None; 2];
        for k in 0..2 {
            match period[k] {
                Some(l) => {
                    let n = ((l / side).floor() as i64).max(1);
                    h[k] = l / n as f64;
                    wrap[k] = Some(n);
                }
                None => {
                    origin[k] = members
                        .iter()
                        .map(|&i| x[i as usize][k])
                        .fold(f64::INFINITY, f64::min);
                }
            }
        }
        let mut g = Grid {
            h,
            wrap,
            origin,
            items: Vec::new(),
            bins: Bins::Sparse(HashMap::new()),
        };
        let keys: Vec<(i64, i64)> = members.iter().map(|&i| g.cell(x[i as usize])).collect();
        let (mut hi_x, mut hi_y) = (0i64, 0i64);
        for &(cx, cy) in &keys {
            hi_x = hi_x.max(cx);
            hi_y = hi_y.max(cy);
        }
        let (nx, ny) = (hi_x + 1, hi_y + 1);
        let compact = (nx as i128) * (ny as i128) <= 4 * members.len() as i128 + 1024;
        if compact {
            let cells = (nx * ny) as usize;
            let mut start = vec![0u32; cells + 1];
            for &(cx, cy) in &keys {
                start[(cy * nx + cx) as usize + 1] += 1;
            }
            for c in 0..cells {
                start[c + 1] += start[c];
            }
            let mut fill = start.clone();
            let mut items = vec![0u32; members.len()];
            for (&i, &(cx, cy)) in members.iter().zip(&keys) {
                let c = (cy * nx + cx) as usize;
                items[fill[c] as usize] = i;
                fill[c] += 1;
            }
            g.items = items;
            g.bins = Bins::Dense { nx, ny, start };
        } else {
            let mut order: Vec<usize> = (0..members.len()).collect();
            order.sort_unstable_by_key(|&k| (keys[k].1, keys[k].0, members[k]));
            let mut map = HashMap::with_capacity(members.len());
            let mut items = Vec::with_capacity(members.len());
            let mut k = 0;
            while k < order.len() {
                let key = keys[order[k]];
                let s = items.len() as u32;
                while k < order.len() && keys[order[k]] == key {
                    items.push(members[order[k]]);
                    k += 1;
                }
                map.insert((key.0, key.1), (s, items.len() as u32));
            }
            g.items = items;
            g.bins = Bins::Sparse(map);
        }
        g
    }

    /// The disks in cell (cx, cy) (wrapped on periodic axes; empty outside a bounded grid).
    fn at(&self, cx: i64, cy: i64) -> &[u32] {
        let (cx, cy) = (
            self.wrap[0].map_or(cx, |n| cx.rem_euclid(n)),
            self.wrap[1].map_or(cy, |n| cy.rem_euclid(n)),
        );
        match &self.bins {
            Bins::Dense { nx, ny, start } => {
                if cx < 0 || cy < 0 || cx >= *nx || cy >= *ny {
                    return &[];
                }
                let c = (cy * nx + cx) as usize;
                &self.items[start[c] as usize..start[c + 1] as usize]
            }
            Bins::Sparse(m) => match m.get(&(cx, cy)) {
                Some(&(a, b)) => &self.items[a as usize..b as usize],
                None => &[],
            },
        }
    }

    /// The distinct cells of the 3 × 3 block around `c` (fewer when a periodic axis has fewer
    /// than 3 cells, so no disk is visited twice).
    fn block(&self, c: (i64, i64)) -> ([(i64, i64); 9], usize) {
        let span = |k: usize, v: i64| -> ([i64; 3], usize) {
            match self.wrap[k] {
                Some(n) if n < 3 => ([0, 1, 2], n as usize),
                _ => ([v - 1, v, v + 1], 3),
            }
        };
        let (ys, ny) = span(1, c.1);
        let (xs, nx) = span(0, c.0);
        let mut out = [(0, 0); 9];
        let mut m = 0;
        for &cy in &ys[..ny] {
            for &cx in &xs[..nx] {
                out[m] = (cx, cy);
                m += 1;
            }
        }
        (out, m)
    }
}

/// The smallest periodic length that keeps the minimum image unique for a pair search with
/// these radii and reach: every periodic length must exceed 2 (2 r_max + reach).
pub fn min_period(r_max: f64, reach: f64) -> f64 {
    2.0 * (2.0 * r_max + reach)
}

/// Every pair (i, j), i < j, with |x_j − x_i| < r_i + r_j + `reach` (minimum image along the
/// periodic axes), sorted. The caller guarantees finite positions, positive radii, `reach ≥ 0`
/// and periodic lengths above [`min_period`].
pub fn near_pairs(x: &[[f64; 2]], r: &[f64], reach: f64, period: [Period; 2]) -> Vec<(u32, u32)> {
    let n = r.len();
    if n < 2 {
        return Vec::new();
    }
    let r_max = r.iter().copied().fold(0.0f64, f64::max);
    let class_of = |ri: f64| -> usize {
        if 2.0 * ri > r_max {
            return 0;
        }
        let c = (r_max / ri).log2().floor();
        if c.is_finite() && c >= 0.0 {
            (c as usize).min(MAX_CLASSES - 1)
        } else {
            MAX_CLASSES - 1
        }
    };
    let class: Vec<usize> = r.iter().map(|&ri| class_of(ri)).collect();
    let nclass = class.iter().copied().max().unwrap_or(0) + 1;
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); nclass];
    for (i, &c) in class.iter().enumerate() {
        members[c].push(i as u32);
    }
    let grids: Vec<Option<Grid>> = (0..nclass)
        .map(|c| {
            if members[c].is_empty() {
                return None;
            }
            let rc = members[c]
                .iter()
                .map(|&i| r[i as usize])
                .fold(0.0f64, f64::max);
            Some(Grid::build(x, &members[c], 2.0 * rc + reach, period))
        })
        .collect();
    let mut out: Vec<(u32, u32)> = Vec::with_capacity(3 * n);
    let mut near: Vec<u32> = Vec::with_capacity(32);
    for i in 0..n {
        let (xi, ri, ci) = (x[i], r[i], class[i]);
        near.clear();
        for (c, grid) in grids.iter().enumerate().take(ci + 1) {
            let Some(grid) = grid else { continue };
            let (cells, m) = grid.block(grid.cell(xi));
            for &(cx, cy) in &cells[..m] {
                for &j in grid.at(cx, cy) {
                    if c == ci && j as usize <= i {
                        continue;
                    }
                    let xj = x[j as usize];
                    let dx = Cell::min_image_along(xj[0] - xi[0], period[0]);
                    let dy = Cell::min_image_along(xj[1] - xi[1], period[1]);
                    let reach_ij = ri + r[j as usize] + reach;
                    if dx * dx + dy * dy < reach_ij * reach_ij {
                        near.push(j);
                    }
                }
            }
        }
        near.sort_unstable();
        out.extend(near.iter().map(|&j| {
            let (a, b) = (i as u32, j);
            (a.min(b), a.max(b))
        }));
    }
    if nclass > 1 {
        out.sort_unstable();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use proptest::prelude::*;

    fn brute(x: &[[f64; 2]], r: &[f64], reach: f64, period: [Period; 2]) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for i in 0..r.len() {
            for j in i + 1..r.len() {
                let dx = Cell::min_image_along(x[j][0] - x[i][0], period[0]);
                let dy = Cell::min_image_along(x[j][1] - x[i][1], period[1]);
                let s = r[i] + r[j] + reach;
                if dx * dx + dy * dy < s * s {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    fn scene(n: usize, seed: u64, spread: f64, side: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
        let mut rng = Rng::new(seed);
        let r: Vec<f64> = (0..n)
            .map(|_| 0.01 * 2f64.powf(rng.range(-spread, 0.0)))
            .collect();
        let x = (0..n)
            .map(|_| [rng.range(0.0, side), rng.range(0.0, side)])
            .collect();
        (x, r)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The class grids find exactly the pairs of the O(n²) search, sorted, for mono- and
        /// polydisperse disks, bounded and periodic axes.
        #[test]
        fn near_pairs_equal_brute_force(n in 2usize..300, seed in 0u64..10_000, spread in 0.0f64..12.0,
                                        px in proptest::bool::ANY, py in proptest::bool::ANY) {
            let side = 0.3;
            let (x, r) = scene(n, seed, spread, side);
            let period = [px.then_some(side), py.then_some(side)];
            let reach = 0.002;
            prop_assert_eq!(near_pairs(&x, &r, reach, period), brute(&x, &r, reach, period));
        }
    }

    /// Two tiny disks far apart cost two cells, not a grid over their bounding box.
    #[test]
    fn two_tiny_disks_far_apart_need_no_big_grid() {
        let x = vec![[0.0, 0.0], [1e6, 1e6]];
        let r = vec![1e-9, 1e-9];
        assert!(near_pairs(&x, &r, 0.0, [None, None]).is_empty());
        let x = vec![[0.0, 0.0], [2e-9, 0.0], [1e6, 1e6]];
        let r = vec![1e-9, 1.0000001e-9, 1e-9];
        assert_eq!(near_pairs(&x, &r, 0.0, [None, None]), vec![(0, 1)]);
    }

    /// A small periodic cell (fewer than 3 cells across) visits each disk once.
    #[test]
    fn a_cell_two_grids_across_counts_each_pair_once() {
        let side = 0.05;
        let (x, r) = scene(20, 3, 0.0, side);
        let period = [Some(side), Some(side)];
        assert_eq!(near_pairs(&x, &r, 0.0, period), brute(&x, &r, 0.0, period));
    }
}
