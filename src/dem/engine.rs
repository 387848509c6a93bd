//! The one DEM engine under both protocols: the pair pass (serial and threaded), the
//! velocity-Verlet kernels, the neighbour-list history carry, and the state's hash, contact
//! list and consistency checks. [`super::State`] (disks in a box of rigid walls, `settle` and
//! `sweep`) and [`super::jam::Jam`] (a periodic cell with a barostat and FIRE, `jam` and
//! `jam-sweep`) hold their grains the same way and drive this engine with their own protocols;
//! what differs is the boundary, a type: [`Walls`] (the box: no image, the walls added per
//! grain after its pairs) or a [`crate::scene::Cell`] (the minimum image of the cell, from
//! [`crate::scene::Cell::min_image`]).
//!
//! # The pair pass
//! Every grain starts from a seed (gravity in the box, the background damping in the cell),
//! then every pair in canonical order (i < j, sorted) adds its force to both grains; then the
//! boundary's per-grain finish (the box's walls and the second half-kick). Serially this is one
//! scatter loop, O(N + pairs). With a team of t threads ([`super::team`]) the grains are cut in
//! t contiguous shares and the pairs by their first grain: first every member computes its
//! pairs whose second grain lies in a later share ("crossing") into a buffer; then every member,
//! for each of its grains, starts from the seed, adds the crossing pairs that end there (in pair
//! order), then scatters its own pairs in pair order. A grain's contributions arrive in the
//! serial scatter's order, so the result is the same bits for any number of threads (tested).
//! O((N + pairs)/t) per member plus O(crossing pairs); the cell's virial Σ F_n ℓ is summed in
//! pair order from a per-pair buffer (O(pairs) on the calling thread), as the serial loop sums it.

use super::force::{self, contact, History, Law, Side};
use super::params::DemParams;
use super::{team, Inconsistent, Pair};
use crate::scene::{Body, Boundary, Cell, ContactForce, Disk, ListedContact, Packing};

/// The boundary of the box DEM: walls at x = 0, x = width and a floor at y = 0; no image (the
/// walls act per grain, after its pairs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Walls;

/// What a boundary does to a pair: the separation x_j − x_i it uses.
pub(crate) trait Frame: Sync {
    /// The separation a pair of grains `d` = x_j − x_i apart interacts through.
    fn image(&self, d: [f64; 2]) -> [f64; 2];
}

impl Frame for Walls {
    #[inline(always)]
    fn image(&self, d: [f64; 2]) -> [f64; 2] {
        d
    }
}

impl Frame for Cell {
    #[inline(always)]
    fn image(&self, d: [f64; 2]) -> [f64; 2] {
        self.min_image(d).0
    }
}

/// What one pair contributes, computed independently of every other pair.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairOut {
    /// Force on i (j gets the opposite).
    pub f: [f64; 2],
    /// Torque on i and on j.
    pub t: [f64; 2],
    /// F_n ℓ (ℓ the centre distance), when the pass sums the virial; else 0.
    pub virial: f64,
    pub touching: bool,
}

/// Buffers derived from the pair list for the parallel pass with `t` members: member k owns the
/// grains `bounds[k]..bounds[k + 1]` (the contiguous shares of [`team::share`]) and the pairs
/// whose first grain is one of them, `pair_bounds[k]..pair_bounds[k + 1]` (the pairs are sorted
/// by their first grain). A pair whose second grain belongs to a later member "crosses": `cross`
/// lists them in pair order (member k's are `cross_start[k]..cross_start[k + 1]`), and for each
/// grain g the crossing pairs that end at it are `in_cross[in_start[g]..in_start[g + 1]]`
/// (indices into `cross`, increasing). Never compared or saved.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    pub valid: bool,
    /// The team size these buffers were made for.
    t: usize,
    bounds: Vec<usize>,
    pair_bounds: Vec<usize>,
    cross: Vec<u32>,
    cross_start: Vec<usize>,
    /// The crossing pairs' outputs (same order as `cross`).
    cross_out: Vec<PairOut>,
    in_start: Vec<u32>,
    in_cross: Vec<u32>,
    /// Per pair: its virial F_n ℓ of the last parallel pass that sums it (0 when apart).
    virial: Vec<f64>,
    /// Bit k set when team member k computed pair forces since the last take.
    pub workers: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl PartialEq for Scratch {
    /// Scratch is not state.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Scratch {
    /// Rebuild the buffers for `pairs` over `n` grains and a team of `t`: O(n + pairs).
    fn refresh(&mut self, pairs: &[Pair], n: usize, t: usize) {
        let sc = self;
        sc.t = t;
        sc.bounds = (0..=t)
            .map(|k| {
                if k == t {
                    n
                } else {
                    team::share(n, k, t).start
                }
            })
            .collect();
        sc.pair_bounds = sc
            .bounds
            .iter()
            .map(|&b| pairs.partition_point(|p| (p.i as usize) < b))
            .collect();
        sc.cross.clear();
        sc.cross_start.clear();
        for k in 0..t {
            sc.cross_start.push(sc.cross.len());
            let end = sc.bounds[k + 1];
            let (lo, hi) = (sc.pair_bounds[k], sc.pair_bounds[k + 1]);
            for (pk, p) in pairs[lo..hi].iter().enumerate() {
                if p.j as usize >= end {
                    sc.cross.push((lo + pk) as u32);
                }
            }
        }
        sc.cross_start.push(sc.cross.len());
        sc.cross_out.clear();
        sc.cross_out.resize(sc.cross.len(), PairOut::default());
        sc.in_start.clear();
        sc.in_start.resize(n + 1, 0);
        for &pk in &sc.cross {
            sc.in_start[pairs[pk as usize].j as usize + 1] += 1;
        }
        for g in 0..n {
            sc.in_start[g + 1] += sc.in_start[g];
        }
        let mut fill = sc.in_start.clone();
        sc.in_cross.clear();
        sc.in_cross.resize(sc.cross.len(), 0);
        for (c, &pk) in sc.cross.iter().enumerate() {
            let j = pairs[pk as usize].j as usize;
            sc.in_cross[fill[j] as usize] = c as u32;
            fill[j] += 1;
        }
        sc.valid = true;
    }
}

/// The grains' motion as the pair pass reads and writes it (one entry per grain in each).
pub(crate) struct Motion<'a> {
    /// Centres (m).
    pub x: &'a [[f64; 2]],
    /// Radii (m).
    pub r: &'a [f64],
    /// Velocities (m/s).
    pub v: &'a mut [[f64; 2]],
    /// Spins (rad/s).
    pub w: &'a mut [f64],
    /// Forces (N), written.
    pub f: &'a mut [[f64; 2]],
    /// Torques (N·m), written.
    pub tq: &'a mut [f64],
}

/// The [`Motion`] of a protocol's state `$s` (`State` and `Jam` name their vectors alike).
macro_rules! motion {
    ($s:expr) => {
        $crate::dem::engine::Motion {
            x: &$s.x,
            r: &$s.r,
            v: &mut $s.v,
            w: &mut $s.w,
            f: &mut $s.f,
            tq: &mut $s.tq,
        }
    };
}
pub(crate) use motion;

/// The [`Held`] of a protocol's state `$s`, for [`check_held`].
macro_rules! held {
    ($s:expr) => {
        $crate::dem::engine::Held {
            r: &$s.r,
            x: &$s.x,
            v: &$s.v,
            f: &$s.f,
            x_build: &$s.x_build,
            w: &$s.w,
            tq: &$s.tq,
            pairs: &$s.pairs,
        }
    };
}
pub(crate) use held;

/// The contact force of pair `p` whose centres are `d` = x_j − x_i apart (through the
/// boundary's image), with the distance; `None` when the disks are apart (the history reset).
/// v and w hold the grains from `off` on (v[g − off] is grain g's). The one place both
/// protocols compute a pair.
#[inline(always)]
pub(crate) fn touch_at(
    law: &Law,
    p: &mut Pair,
    d: [f64; 2],
    v: &[[f64; 2]],
    w: &[f64],
    r: &[f64],
    off: usize,
) -> Option<(force::PairForce, f64)> {
    let (i, j) = (p.i as usize, p.j as usize);
    let [dx, dy] = d;
    let sum = r[i] + r[j];
    let d2 = dx * dx + dy * dy;
    if d2 >= sum * sum {
        // Reset only what holds something: a pair that stays apart costs no store.
        if p.touching || p.h.xi_t.to_bits() != 0 || p.h.xi_r.to_bits() != 0 {
            p.h = History::default();
            p.touching = false;
        }
        return None;
    }
    let d = d2.sqrt();
    let nn = [dx / d, dy / d];
    Some((touching_law(law, p, nn, sum - d, v, w, r, off), d))
}

/// The law of a touching pair `p` with normal `nn` and overlap `delta`, its history and
/// last forces updated: the one tail of [`touch_at`] and [`touching_out`]. v and w hold the
/// grains from `off` on.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn touching_law(
    law: &Law,
    p: &mut Pair,
    nn: [f64; 2],
    delta: f64,
    v: &[[f64; 2]],
    w: &[f64],
    r: &[f64],
    off: usize,
) -> force::PairForce {
    let (i, j) = (p.i as usize, p.j as usize);
    let si = Side {
        v: v[i - off],
        w: w[i - off],
        r: r[i],
    };
    let sj = Side {
        v: v[j - off],
        w: w[j - off],
        r: r[j],
    };
    let pf = contact(law, delta, nn, si, Some(sj), &mut p.h);
    p.last = [pf.f_n, pf.f_t, pf.m];
    p.touching = true;
    pf
}

impl PairOut {
    /// What pair (i, j) with force `pf` at centre distance `dist` contributes (its F_n ℓ
    /// with `VIRIAL`).
    #[inline(always)]
    fn of<const VIRIAL: bool>(pf: &force::PairForce, ri: f64, rj: f64, dist: f64) -> PairOut {
        PairOut {
            f: pf.f,
            t: [ri * pf.f_t + pf.m, rj * pf.f_t - pf.m],
            virial: if VIRIAL { pf.f_n * dist } else { 0.0 },
            touching: true,
        }
    }
}

/// The output of one pair through the boundary `b`, updating its history; v and w hold the
/// grains from `off` on. With `VIRIAL`, its F_n ℓ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_out<B: Frame, const VIRIAL: bool>(
    law: &Law,
    b: &B,
    p: &mut Pair,
    x: &[[f64; 2]],
    v: &[[f64; 2]],
    w: &[f64],
    r: &[f64],
    off: usize,
) -> PairOut {
    let (i, j) = (p.i as usize, p.j as usize);
    let d = b.image([x[j][0] - x[i][0], x[j][1] - x[i][1]]);
    let Some((pf, dist)) = touch_at(law, p, d, v, w, r, off) else {
        return PairOut::default();
    };
    PairOut::of::<VIRIAL>(&pf, r[i], r[j], dist)
}

/// Add pair output `o` to grains i (its force and torque) and j (the opposite force, its
/// torque): the one scatter of both paths.
#[inline(always)]
fn scatter(o: &PairOut, i: usize, j: usize, f: &mut [[f64; 2]], tq: &mut [f64]) {
    f[i][0] += o.f[0];
    f[i][1] += o.f[1];
    f[j][0] -= o.f[0];
    f[j][1] -= o.f[1];
    tq[i] += o.t[0];
    tq[j] += o.t[1];
}

/// How many pairs ahead the serial pair loop prefetches the second grain's data.
const PREFETCH_AHEAD: usize = 16;
/// Grains from which the serial pair loop prefetches (below, the packing stays in cache).
const PREFETCH_FROM: usize = 20_000;
/// How many pairs ahead the pair loops prefetch the pair list itself.
const PAIR_PREFETCH_AHEAD: usize = 64;

/// A hint to bring `t`'s cache line in (x86-64; nothing elsewhere).
#[inline(always)]
fn prefetch<T>(t: &T) {
    // SAFETY: a prefetch reads nothing architecturally (it cannot fault) and SSE is part of
    // the x86-64 baseline.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
            (t as *const T).cast::<i8>(),
        )
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = t;
}

/// The serial pair scatter: every pair in canonical order adds to both its grains' f and tq
/// (which hold their seeds). Returns Σ F_n ℓ over the touching pairs in pair order with
/// `VIRIAL` (else 0). O(pairs). From [`PREFETCH_FROM`] grains the loop prefetches the pairs
/// ahead; below, the packing stays in cache and a loop without the prefetch code runs.
pub(crate) fn pairs_serial<B: Frame, const VIRIAL: bool>(
    law: &Law,
    b: &B,
    pairs: &mut [Pair],
    m: Motion<'_>,
) -> f64 {
    if m.r.len() >= PREFETCH_FROM {
        pairs_serial_in::<B, VIRIAL, true>(law, b, pairs, m)
    } else {
        pairs_by_two::<B, VIRIAL>(law, b, pairs, m)
    }
}

/// The law of a touching pair `p` (grains from 0): normal `nn` = d / |d|, distance `dist` =
/// |d|, r_i + r_j = `sum`; the tail of [`touch_at`] and [`pair_out`], the same operations.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn touching_out<const VIRIAL: bool>(
    law: &Law,
    p: &mut Pair,
    nn: [f64; 2],
    dist: f64,
    sum: f64,
    v: &[[f64; 2]],
    w: &[f64],
    r: &[f64],
) -> PairOut {
    let (i, j) = (p.i as usize, p.j as usize);
    let pf = touching_law(law, p, nn, sum - dist, v, w, r, 0);
    PairOut::of::<VIRIAL>(&pf, r[i], r[j], dist)
}

/// [`pairs_serial`] for a packing in cache, two pairs at a time: when both touch, both roots
/// and normals come first (two independent chains of root and division that the core then
/// overlaps), then both laws, then the two scatters in pair order; otherwise the two pairs one
/// after the other ([`pair_out`]). The same operations per pair and the same order of the
/// additions per grain: the same bits.
#[inline(always)]
fn pairs_by_two<B: Frame, const VIRIAL: bool>(
    law: &Law,
    b: &B,
    pairs: &mut [Pair],
    m: Motion<'_>,
) -> f64 {
    let n = m.r.len();
    let (x, r, v, w) = (&m.x[..n], m.r, &m.v[..n], &m.w[..n]);
    let (f, tq) = (&mut m.f[..n], &mut m.tq[..n]);
    let mut virial = 0.0;
    // The separation through the boundary, |d|² and r_i + r_j of a pair.
    let sep = |p: &Pair| {
        let (i, j) = (p.i as usize, p.j as usize);
        let d = b.image([x[j][0] - x[i][0], x[j][1] - x[i][1]]);
        (d, d[0] * d[0] + d[1] * d[1], r[i] + r[j])
    };
    let mut two = pairs.chunks_exact_mut(2);
    for q in &mut two {
        let (p0, p1) = q.split_at_mut(1);
        let (p0, p1) = (&mut p0[0], &mut p1[0]);
        let ((d0, q0, s0), (d1, q1, s1)) = (sep(p0), sep(p1));
        // Apart as [`touch_at`] decides it (a NaN distance counts as touching there too).
        let apart = |q: f64, s: f64| q >= s * s;
        if !apart(q0, s0) && !apart(q1, s1) {
            let (l0, l1) = (q0.sqrt(), q1.sqrt());
            let (n0, n1) = ([d0[0] / l0, d0[1] / l0], [d1[0] / l1, d1[1] / l1]);
            let o0 = touching_out::<VIRIAL>(law, p0, n0, l0, s0, v, w, r);
            let o1 = touching_out::<VIRIAL>(law, p1, n1, l1, s1, v, w, r);
            scatter(&o0, p0.i as usize, p0.j as usize, f, tq);
            scatter(&o1, p1.i as usize, p1.j as usize, f, tq);
            if VIRIAL {
                virial += o0.virial;
                virial += o1.virial;
            }
        } else {
            for p in [p0, p1] {
                let o = pair_out::<B, VIRIAL>(law, b, p, x, v, w, r, 0);
                if o.touching {
                    scatter(&o, p.i as usize, p.j as usize, f, tq);
                    if VIRIAL {
                        virial += o.virial;
                    }
                }
            }
        }
    }
    for p in two.into_remainder() {
        let o = pair_out::<B, VIRIAL>(law, b, p, x, v, w, r, 0);
        if o.touching {
            scatter(&o, p.i as usize, p.j as usize, f, tq);
            if VIRIAL {
                virial += o.virial;
            }
        }
    }
    virial
}

/// [`pairs_serial`] with (`FAR`) or without the prefetches.
#[inline(always)]
fn pairs_serial_in<B: Frame, const VIRIAL: bool, const FAR: bool>(
    law: &Law,
    b: &B,
    pairs: &mut [Pair],
    m: Motion<'_>,
) -> f64 {
    // Every per-grain slice cut to the same length n, so that one bound check of i and of j
    // serves all of them.
    let n = m.r.len();
    let (x, r, v, w) = (&m.x[..n], m.r, &m.v[..n], &m.w[..n]);
    let (f, tq) = (&mut m.f[..n], &mut m.tq[..n]);
    let mut virial = 0.0;
    for k in 0..pairs.len() {
        // The grains j of the pairs ahead are anywhere in memory: ask for them early (no
        // effect on the arithmetic).
        if FAR {
            if let Some(q) = pairs.get(k + PREFETCH_AHEAD) {
                let j = q.j as usize;
                prefetch(&x[j]);
                prefetch(&v[j]);
                prefetch(&f[j]);
                prefetch(&w[j]);
                prefetch(&r[j]);
                prefetch(&tq[j]);
            }
            if let Some(q) = pairs.get(k + PAIR_PREFETCH_AHEAD) {
                prefetch(q);
            }
        }
        let p = &mut pairs[k];
        let o = pair_out::<B, VIRIAL>(law, b, p, x, v, w, r, 0);
        if o.touching {
            scatter(&o, p.i as usize, p.j as usize, f, tq);
            if VIRIAL {
                virial += o.virial;
            }
        }
    }
    virial
}

/// A member's grains in the parallel pass: its share of v, w, f and tq (grain `first + q` at
/// q), for the boundary's per-grain finish.
pub(crate) struct Share<'a> {
    /// The first grain of the share.
    pub first: usize,
    /// Velocities of the share's grains.
    pub v: &'a mut [[f64; 2]],
    /// Spins of the share's grains.
    pub w: &'a mut [f64],
    /// Forces of the share's grains.
    pub f: &'a mut [[f64; 2]],
    /// Torques of the share's grains.
    pub tq: &'a mut [f64],
}

/// The parallel pass (see the module docs) with a team of `t`: `seed(i, v_i, w_i)` is grain
/// i's starting force and torque, `finish(k, share)` runs on member k after its pairs (the
/// box's walls and kick). Returns Σ F_n ℓ in pair order with `VIRIAL` (else 0). The same bits
/// as [`pairs_serial`] after the same seeds.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pairs_parallel<B, S, G, const VIRIAL: bool>(
    law: &Law,
    b: &B,
    sc: &mut Scratch,
    t: usize,
    pairs: &mut [Pair],
    m: Motion<'_>,
    seed: &S,
    finish: &G,
) -> f64
where
    B: Frame,
    S: Fn(usize, [f64; 2], f64) -> ([f64; 2], f64) + Sync,
    G: Fn(usize, Share<'_>) + Sync,
{
    use std::sync::atomic::Ordering;
    let n = m.r.len();
    if !sc.valid || sc.t != t || sc.in_start.len() != n + 1 {
        sc.refresh(pairs, n, t);
    }
    let team = team::team(t);
    if VIRIAL {
        sc.virial.clear();
        sc.virial.resize(pairs.len(), 0.0);
    }
    let workers = &sc.workers;
    let (bounds, pair_bounds, cross, cross_start) =
        (&sc.bounds, &sc.pair_bounds, &sc.cross, &sc.cross_start);
    let pairs = team::parts_at(pairs, pair_bounds);
    let (x, r) = (m.x, m.r);
    {
        let (v, w) = (&*m.v, &*m.w);
        let outs = team::parts_at(&mut sc.cross_out, cross_start);
        team.run(&|k| {
            if k > 0 {
                workers.fetch_or(1 << (k % 64), Ordering::Relaxed);
            }
            let mut ps = pairs[k].lock().unwrap_or_else(|e| e.into_inner());
            let mut os = outs[k].lock().unwrap_or_else(|e| e.into_inner());
            let first = pair_bounds[k];
            for (o, &pk) in os
                .iter_mut()
                .zip(&cross[cross_start[k]..cross_start[k + 1]])
            {
                *o = pair_out::<B, VIRIAL>(law, b, &mut ps[pk as usize - first], x, v, w, r, 0);
            }
        });
    }
    let (cross_out, in_start, in_cross) = (&sc.cross_out, &sc.in_start, &sc.in_cross);
    let virs = team::parts_at(&mut sc.virial, if VIRIAL { pair_bounds } else { &[] });
    let fs = team::parts_at(m.f, bounds);
    let tqs = team::parts_at(m.tq, bounds);
    let vs = team::parts_at(m.v, bounds);
    let ws = team::parts_at(m.w, bounds);
    team.run(&|k| {
        let (first, end) = (bounds[k], bounds[k + 1]);
        let mut ps = pairs[k].lock().unwrap_or_else(|e| e.into_inner());
        let mut f = fs[k].lock().unwrap_or_else(|e| e.into_inner());
        let mut tq = tqs[k].lock().unwrap_or_else(|e| e.into_inner());
        let mut v = vs[k].lock().unwrap_or_else(|e| e.into_inner());
        let mut w = ws[k].lock().unwrap_or_else(|e| e.into_inner());
        let mut vir = virs
            .get(k)
            .filter(|_| VIRIAL)
            .map(|m| m.lock().unwrap_or_else(|e| e.into_inner()));
        for q in 0..f.len() {
            let i = first + q;
            let (mut acc, mut tt) = seed(i, v[q], w[q]);
            for &c in &in_cross[in_start[i] as usize..in_start[i + 1] as usize] {
                let o = &cross_out[c as usize];
                if o.touching {
                    acc[0] -= o.f[0];
                    acc[1] -= o.f[1];
                    tt += o.t[1];
                }
            }
            f[q] = acc;
            tq[q] = tt;
        }
        // The member's own pairs in pair order; `next` walks its crossing pairs.
        let mine = &cross[cross_start[k]..cross_start[k + 1]];
        let mut next = 0;
        let p0 = pair_bounds[k];
        for idx in 0..ps.len() {
            if let Some(q) = ps.get(idx + PREFETCH_AHEAD) {
                let j = q.j as usize;
                if j < end {
                    prefetch(&x[j]);
                    prefetch(&v[j - first]);
                    prefetch(&f[j - first]);
                    prefetch(&w[j - first]);
                    prefetch(&r[j]);
                    prefetch(&tq[j - first]);
                }
            }
            if let Some(q) = ps.get(idx + PAIR_PREFETCH_AHEAD) {
                prefetch(q);
            }
            let p = &mut ps[idx];
            let (i, j) = (p.i as usize - first, p.j as usize);
            let o = if mine.get(next) == Some(&((p0 + idx) as u32)) {
                let o = cross_out[cross_start[k] + next];
                next += 1;
                if o.touching {
                    f[i][0] += o.f[0];
                    f[i][1] += o.f[1];
                    tq[i] += o.t[0];
                }
                o
            } else {
                let o = pair_out::<B, VIRIAL>(law, b, p, x, &v, &w, r, first);
                if o.touching {
                    scatter(&o, i, j - first, &mut f, &mut tq);
                }
                o
            };
            if let Some(vir) = vir.as_mut() {
                vir[idx] = o.virial;
            }
        }
        debug_assert_eq!(next, mine.len());
        finish(
            k,
            Share {
                first,
                v: &mut v,
                w: &mut w,
                f: &mut f,
                tq: &mut tq,
            },
        );
    });
    if !VIRIAL {
        return 0.0;
    }
    // In pair order, as the serial loop (a pair apart adds 0: the sum is never −0).
    let mut virial = 0.0;
    for &e in &sc.virial {
        virial += e;
    }
    virial
}

/// The mass of a disk of radius r and unit thickness, ρπr².
#[inline(always)]
pub(crate) fn disk_mass(density: f64, r: f64) -> f64 {
    density * std::f64::consts::PI * r * r
}

/// Half a kick of velocity Verlet for one disk of mass m and radius r (I = m r²/2): every
/// force pass and both half-kicks of both protocols use this one expression (or
/// [`half_kick_inv`] with the same [`inv_inertia`]), so the paths agree to the bit.
#[inline(always)]
pub(crate) fn half_kick(
    dt: f64,
    m: f64,
    r: f64,
    f: [f64; 2],
    t: f64,
    v: &mut [f64; 2],
    w: &mut f64,
) {
    half_kick_inv(dt, m, inv_inertia(m, r), f, t, v, w);
}

/// The inverse moment of inertia 2 / (m r²) of a disk of mass m and radius r.
#[inline(always)]
pub(crate) fn inv_inertia(m: f64, r: f64) -> f64 {
    2.0 / (m * r * r)
}

/// [`half_kick`] with the disk's [`inv_inertia`] given.
#[inline(always)]
pub(crate) fn half_kick_inv(
    dt: f64,
    m: f64,
    inv_i: f64,
    f: [f64; 2],
    t: f64,
    v: &mut [f64; 2],
    w: &mut f64,
) {
    v[0] += 0.5 * dt * f[0] / m;
    v[1] += 0.5 * dt * f[1] / m;
    *w += 0.5 * dt * t * inv_i;
}

/// Per grain its radius and its [`inv_inertia`] at the density `density`, so that the
/// half-kicks divide once per grain less (a cache: an entry whose radius is not the grain's is
/// computed afresh, and all of them when the density or the number of grains changed). Never
/// compared or saved.
#[derive(Clone, Debug, Default)]
pub(crate) struct InvInertia {
    density: f64,
    /// [r, 2 / (m r²)] per grain.
    pub c: Vec<[f64; 2]>,
}

impl PartialEq for InvInertia {
    /// A cache is not state.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl InvInertia {
    /// One entry per radius of `r` at `density`: O(1) when it has them, else O(N).
    pub(crate) fn fit(&mut self, density: f64, r: &[f64]) {
        if self.c.len() != r.len() || self.density.to_bits() != density.to_bits() {
            self.density = density;
            self.c = r
                .iter()
                .map(|&ri| [ri, inv_inertia(disk_mass(density, ri), ri)])
                .collect();
        }
    }
}

/// The [`inv_inertia`] of a grain of radius r and mass m from its cache entry `c` (made
/// afresh when it holds another radius).
#[inline(always)]
pub(crate) fn cached_inv_inertia(c: &mut [f64; 2], m: f64, r: f64) -> f64 {
    if c[0].to_bits() != r.to_bits() {
        *c = [r, inv_inertia(m, r)];
    }
    c[1]
}

/// The drift of velocity Verlet: x ← x + Δt v.
#[inline(always)]
pub(crate) fn drift(dt: f64, v: [f64; 2], x: &mut [f64; 2]) {
    x[0] += dt * v[0];
    x[1] += dt * v[1];
}

/// The new neighbour list `near` (sorted pairs) with the history of every pair that `old`
/// (sorted) listed too. O(|old| + |near|).
pub(crate) fn carry_histories(old: Vec<Pair>, near: Vec<(u32, u32)>) -> Vec<Pair> {
    let mut oi = 0usize;
    let mut pairs = Vec::with_capacity(near.len());
    for (i, j) in near {
        while oi < old.len() && (old[oi].i, old[oi].j) < (i, j) {
            oi += 1;
        }
        if oi < old.len() && (old[oi].i, old[oi].j) == (i, j) {
            pairs.push(old[oi]);
        } else {
            pairs.push(Pair {
                i,
                j,
                ..Default::default()
            });
        }
    }
    pairs
}

/// An FNV-1a hash of the bits of `head` (e.g. the cell side), then every grain's x, v and ω:
/// pins determinism in tests. O(N).
pub(crate) fn hash(head: &[f64], x: &[[f64; 2]], v: &[[f64; 2]], w: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for &e in head {
        eat(e);
    }
    for i in 0..x.len() {
        eat(x[i][0]);
        eat(x[i][1]);
        eat(v[i][0]);
        eat(v[i][1]);
        eat(w[i]);
    }
    h
}

/// The disks of a packing: grain i has id `id(i)`, centre x[i] and radius r[i].
pub(crate) fn disks(id: impl Fn(usize) -> i64, x: &[[f64; 2]], r: &[f64]) -> Vec<Disk> {
    (0..r.len())
        .map(|i| Disk {
            id: id(i),
            x: x[i][0],
            y: x[i][1],
            r: r[i],
            mass: None,
        })
        .collect()
}

/// A packing of the DEM's grains (`source` names the protocol): the boundary, gravity, the
/// friction and density of `p`, the disks and their listed contacts with forces.
pub(crate) fn packing(
    source: &str,
    boundary: Boundary,
    gravity: [f64; 2],
    p: &DemParams,
    disks: Vec<Disk>,
    contacts: Vec<ListedContact>,
    meta: serde_json::Value,
) -> Packing {
    Packing {
        source: source.into(),
        disks,
        boundary,
        gravity,
        mu: Some(p.mu),
        mu_roll: Some(p.mu_roll),
        density: Some(p.density),
        contacts: Some(contacts),
        walls_listed: true,
        rigid: Vec::new(),
        contacts_file: None,
        meta,
    }
}

/// Every touching pair as a listed contact with its last forces (f_n, f_t, moment).
pub(crate) fn pair_contacts(pairs: &[Pair]) -> Vec<ListedContact> {
    pairs
        .iter()
        .filter(|p| p.touching)
        .map(|p| ListedContact {
            i: crate::ids::GrainId(p.i),
            j: Body::Grain(crate::ids::GrainId(p.j)),
            force: Some(ContactForce {
                f_n: p.last[0],
                f_t: p.last[1],
                moment: p.last[2],
            }),
        })
        .collect()
}

/// What both protocols hold per grain and per pair, for their consistency checks.
pub(crate) struct Held<'a> {
    /// Radii.
    pub r: &'a [f64],
    /// Centres, velocities, forces and the centres of the last list build.
    pub x: &'a [[f64; 2]],
    /// Velocities.
    pub v: &'a [[f64; 2]],
    /// Forces.
    pub f: &'a [[f64; 2]],
    /// Centres at the last neighbour-list build.
    pub x_build: &'a [[f64; 2]],
    /// Spins.
    pub w: &'a [f64],
    /// Torques.
    pub tq: &'a [f64],
    /// The neighbour pairs.
    pub pairs: &'a [Pair],
}

/// `Ok` when the held state is consistent: one entry per grain (per radius) in every vector
/// (and in each of `more`, named), radii finite and positive, motion and spins finite, pairs
/// sorted with i < j < n and finite. O(N + pairs).
pub(crate) fn check_held(h: Held<'_>, more: &[(&'static str, usize)]) -> Result<(), Inconsistent> {
    let n = h.r.len();
    let lens = [
        ("x", h.x.len()),
        ("v", h.v.len()),
        ("w", h.w.len()),
        ("f", h.f.len()),
        ("tq", h.tq.len()),
        ("x_build", h.x_build.len()),
    ];
    for &(name, len) in more.iter().chain(&lens) {
        if len != n {
            return Err(Inconsistent::Length {
                name,
                len,
                grains: n,
            });
        }
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let flat = |v: &[[f64; 2]]| v.iter().flatten().all(|x| x.is_finite());
    if !(finite(h.r) && h.r.iter().all(|&r| r > 0.0)) {
        return Err(Inconsistent::Radius);
    }
    if !(flat(h.x) && flat(h.v) && flat(h.f) && flat(h.x_build)) {
        return Err(Inconsistent::Motion);
    }
    if !(finite(h.w) && finite(h.tq)) {
        return Err(Inconsistent::Spin);
    }
    let mut prev: Option<(u32, u32)> = None;
    for p in h.pairs {
        if !(p.i < p.j && (p.j as usize) < n && prev.is_none_or(|q| q < (p.i, p.j))) {
            return Err(Inconsistent::PairOrder { i: p.i, j: p.j });
        }
        if !(p.h.xi_t.is_finite() && p.h.xi_r.is_finite() && p.last.iter().all(|v| v.is_finite())) {
            return Err(Inconsistent::PairHistory { i: p.i, j: p.j });
        }
        prev = Some((p.i, p.j));
    }
    Ok(())
}
