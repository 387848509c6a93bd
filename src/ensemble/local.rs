//! Local hit-and-run: hit-and-run along the self-stresses of small patches of contacts and
//! along random columns of the null basis, and radial moves about the centre.
//!
//! **Directions.** A patch is a contact and the contacts within `radius` steps of it, a step
//! joining two contacts that share a *local* equality row (a grain's force or torque row: at
//! most [`LOCAL_ROW_MAX`] contacts; the torus' pressure row and the total-normal-force row are
//! *global*). A vector u supported on the patch's unknowns (f_n, f_t and m of its contacts)
//! satisfies every equality row that meets none of them; so u is in the null space of the whole
//! system E exactly when it is in the null space of E's rows that meet the patch, global rows
//! included — a small dense matrix (about 3 rows a grain, 2 or 3 columns a contact), whose
//! right singular vectors of singular value at most [`NULL_TOL`] × the largest are the
//! patch's self-stresses (each checked against the rows it meets: relative residual at most
//! [`DIRECTION_TOL`], or left out and counted). (On a torus a patch vector that does not wrap
//! around the cell has zero virial, so the pressure row holds for it anyway; the total normal
//! force of a box does not.) The pool is every patch's self-stresses, each a few dozen
//! entries: overcomplete (patches overlap), and not always spanning the null space.
//!
//! **The walk.** The state is the network x itself (in F₀ units) with its cone slacks. A sweep
//! moves along every pool direction once, in random order — the chord {x + t u} ∩ set from
//! the slacks of the rows its contacts meet (two a contact, four with moments), a uniform
//! point of it: O(support) a move —, then along [`BASIS_STEPS`] random columns of the
//! orthonormal null basis N, along the [`AXES`] longest axes of the Dikin ellipsoid at x₀
//! (the eigenvectors of Dᵀ diag(s₀⁻²) D with the smallest eigenvalues, D = S N the slack
//! directions: the set's long directions, which local moves cross slowly) and along N Nᵀ [1; 0],
//! the steepest change of Σ f_n (all dense, O(n) each), then makes [`RADIAL_STEPS`] radial moves
//! x ← x₀ + λ (x − x₀) with λ drawn on the chord with density ∝ |λ|^(d−1) (the uniform law's
//! conditional on the line through x₀, in polar coordinates about x₀: it moves the overall
//! scale of the self-stresses, which the uniform law concentrates near the boundary and local
//! moves change only slowly), and recomputes the slacks from x. Every move draws x's new value
//! from the uniform law's conditional on a line chosen independently of x's position on it,
//! so each keeps the uniform law, and so does their composition; the basis columns span the
//! null space, so the chain is irreducible whatever the pool (hit-and-run with coordinate
//! directions); the pool and the radial moves only make it fast. Rounding drift off the affine
//! set is removed by projecting x back (x₀ + N Nᵀ(x − x₀)) whenever the relative equality
//! residual passes [`PROJECT_AT`] after a sweep.
//!
//! Cost of a sweep: O(Σ support) for the pool (about 1.6 · 10⁵ at 1681 grains) and O(n) per
//! basis column or radial move, against O(n d) for a sweep of [`super::chrr`], whose every
//! coordinate is a dense column; no rounding (no Newton steps, no eigendecomposition).
//! The axes cost O(n_rows d² + d³) once. Measured (README): on the 500-grain torus they
//! raised the slowest observable's ESS per minute from 250–410 to 1600–1740; at 1681 grains
//! they cost more per sweep than they gained (89–160 against 160–190).
//! Tried and left out: dense directions spanning what the pool leaves out (eigenvectors of the
//! pool's Gram matrix in N's coordinates): on the 200-grain box and the 500-grain torus they
//! made the loop sums mix no faster per sweep and the sweeps slower.
//! References: R. L. Smith, Oper. Res. 32, 1296 (1984) (hit-and-run); the patch self-stresses
//! play the part of the local moves of force-network-ensemble samplers (S. Tighe, J. Snoeijer,
//! T. Vlugt and M. van Hecke, Soft Matter 6, 2908 (2010)), here exact for any patch by a
//! singular value decomposition.

use super::polytope::Polytope;
use crate::rng::Rng;
use faer::Mat;

/// A row with more contacts than this is global (left out of the patches' adjacency).
pub const LOCAL_ROW_MAX: usize = 16;
/// Singular values at most this fraction of the largest count as zero in a patch.
pub const NULL_TOL: f64 = 1e-10;
/// A pool direction's largest relative residual against the whole system.
pub const DIRECTION_TOL: f64 = 1e-12;
/// Steps along random columns of the null basis in each sweep.
pub const BASIS_STEPS: usize = 4;
/// Longest axes of the Dikin ellipsoid at x₀ moved along in each sweep.
pub const AXES: usize = 16;
/// Radial moves about x₀ in each sweep.
pub const RADIAL_STEPS: usize = 2;
/// Project x back onto the affine set when its relative residual passes this.
pub const PROJECT_AT: f64 = 1e-12;

/// The pool of sparse directions and, per direction, the cone rows it moves.
#[derive(Clone, Debug)]
pub struct Directions {
    /// Direction p has entries `ent[start[p]..start[p + 1]]` of (unknown, value).
    start: Vec<usize>,
    ent: Vec<(u32, f64)>,
    /// And slack derivatives `rows[rstart[p]..rstart[p + 1]]` of (cone row, d slack / dt).
    rstart: Vec<usize>,
    rows: Vec<(u32, f64)>,
    /// Patch radius, patches, directions left out by the residual check.
    pub radius: usize,
    /// Patches built (at most one around each contact).
    pub patches: usize,
    /// Directions left out by the residual check.
    pub rejected: usize,
    /// The largest relative residual of a kept direction.
    pub max_residual: f64,
    /// The cone slacks of the centre x₀ of the radial moves.
    pub centre_slacks: Vec<f64>,
    /// The longest axes of the Dikin ellipsoid at x₀ (n × a, dense) and their slack
    /// derivatives (cone rows × a).
    pub axes: Mat<f64>,
    axes_slacks: Mat<f64>,
}

impl Directions {
    /// Number of directions in the pool.
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Whether the pool is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Mean number of unknowns a direction moves.
    pub fn mean_support(&self) -> f64 {
        self.ent.len() as f64 / self.len().max(1) as f64
    }

    /// Direction p as (unknown, value) entries.
    pub fn direction(&self, p: usize) -> &[(u32, f64)] {
        &self.ent[self.start[p]..self.start[p + 1]]
    }
}

/// Equality rows by row and by column (deduplicated entries summed).
struct Sparse {
    by_row: Vec<Vec<(usize, f64)>>,
    by_col: Vec<Vec<usize>>,
}

fn sparse(p: &Polytope) -> Sparse {
    let mut by_row = vec![Vec::<(usize, f64)>::new(); p.eq_rows];
    for &(i, j, v) in &p.eq {
        by_row[i].push((j, v));
    }
    for r in &mut by_row {
        r.sort_by_key(|e| e.0);
        let mut out: Vec<(usize, f64)> = Vec::with_capacity(r.len());
        for &(j, v) in r.iter() {
            match out.last_mut() {
                Some(l) if l.0 == j => l.1 += v,
                _ => out.push((j, v)),
            }
        }
        *r = out;
    }
    let mut by_col = vec![Vec::new(); p.n];
    for (i, r) in by_row.iter().enumerate() {
        for &(j, _) in r {
            by_col[j].push(i);
        }
    }
    Sparse { by_row, by_col }
}

/// The pool of patch self-stresses of radius `radius` (module docs). O(k s³) for patches of
/// s unknowns.
pub fn directions(p: &Polytope, radius: usize) -> Directions {
    let (k, n) = (p.k, p.n);
    let per = n / k.max(1); // unknowns a contact: 2, or 3 with moments
    let sp = sparse(p);
    let adj = contact_adjacency(&sp, k);
    let rows_of = cone_rows_of(p);
    let row_norm: Vec<f64> = sp
        .by_row
        .iter()
        .map(|r| r.iter().map(|e| e.1.abs()).sum())
        .collect();
    let mut out = Directions {
        start: vec![0],
        ent: Vec::new(),
        rstart: vec![0],
        rows: Vec::new(),
        radius,
        patches: 0,
        rejected: 0,
        max_residual: 0.0,
        centre_slacks: p.slacks(&p.x0),
        axes: Mat::zeros(n, 0),
        axes_slacks: Mat::zeros(p.ineq.len(), 0),
    };
    let mut mark = vec![usize::MAX; k];
    let mut col_at = vec![usize::MAX; n];
    let mut seen = vec![0usize; p.ineq.len()];
    let mut resid = vec![0.0f64; p.eq_rows];
    for seed in 0..k {
        let mut patch = ball(&adj, &mut mark, seed, radius);
        patch.sort_unstable();
        let cols: Vec<usize> = (0..per)
            .flat_map(|t| patch.iter().map(move |&c| t * k + c))
            .collect();
        for (a, &j) in cols.iter().enumerate() {
            col_at[j] = a;
        }
        let mut rows: Vec<usize> = cols.iter().flat_map(|&j| sp.by_col[j].clone()).collect();
        rows.sort_unstable();
        rows.dedup();
        out.patches += 1;
        let null = patch_null_space(&sp, &rows, &cols, &col_at);
        for u in null {
            // Check against the whole system: E u over the rows it meets.
            let unorm = u.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let worst = residual(&sp, &row_norm, &rows, &cols, &u, unorm, &mut resid);
            if worst.is_nan() || worst > DIRECTION_TOL || unorm == 0.0 {
                out.rejected += 1;
                continue;
            }
            out.max_residual = out.max_residual.max(worst);
            let stamp = out.len() + 1;
            let mut touched = Vec::new();
            for (a, &j) in cols.iter().enumerate() {
                if u[a] != 0.0 {
                    out.ent.push((j as u32, u[a]));
                    for &i in &rows_of[j] {
                        if seen[i] != stamp {
                            seen[i] = stamp;
                            touched.push(i);
                        }
                    }
                }
            }
            touched.sort_unstable();
            let val = |jj: usize| {
                if col_at[jj] == usize::MAX {
                    0.0
                } else {
                    u[col_at[jj]]
                }
            };
            for i in touched {
                let [(j1, v1), (j2, v2)] = p.ineq[i];
                out.rows.push((i as u32, v1 * val(j1) + v2 * val(j2)));
            }
            out.start.push(out.ent.len());
            out.rstart.push(out.rows.len());
        }
        for &j in &cols {
            col_at[j] = usize::MAX;
        }
    }
    long_axes(p, &mut out);
    out
}

/// The contacts' adjacency through local equilibrium rows (rows of at most `LOCAL_ROW_MAX`
/// contacts), sorted.
fn contact_adjacency(sp: &Sparse, k: usize) -> Vec<Vec<usize>> {
    let contacts_of = |row: &[(usize, f64)]| -> Vec<usize> {
        let mut c: Vec<usize> = row.iter().map(|&(j, _)| j % k).collect();
        c.sort_unstable();
        c.dedup();
        c
    };
    // Contact adjacency through local rows.
    let mut adj = vec![Vec::<usize>::new(); k];
    for r in &sp.by_row {
        let cs = contacts_of(r);
        if cs.len() > LOCAL_ROW_MAX {
            continue;
        }
        for &a in &cs {
            adj[a].extend(cs.iter().copied().filter(|&b| b != a));
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// The cone rows of each unknown.
fn cone_rows_of(p: &Polytope) -> Vec<Vec<usize>> {
    let n = p.n;
    let mut rows_of = vec![Vec::<usize>::new(); n];
    for (i, r) in p.ineq.iter().enumerate() {
        for &(j, _) in r {
            rows_of[j].push(i);
        }
    }
    rows_of
}

/// The ball of `radius` steps around the seed, in BFS order (`mark` stamped with the seed).
fn ball(adj: &[Vec<usize>], mark: &mut [usize], seed: usize, radius: usize) -> Vec<usize> {
    let mut patch = vec![seed];
    mark[seed] = seed;
    let mut front = 0;
    for _ in 0..radius {
        let end = patch.len();
        for q in front..end {
            for &b in &adj[patch[q]] {
                if mark[b] != seed {
                    mark[b] = seed;
                    patch.push(b);
                }
            }
        }
        front = end;
    }
    patch
}

/// A basis of the null space of the patch's rows restricted to its columns (`col_at`: each
/// unknown's column in the patch): the unit vectors when no row meets it, none when the SVD
/// fails.
fn patch_null_space(
    sp: &Sparse,
    rows: &[usize],
    cols: &[usize],
    col_at: &[usize],
) -> Vec<Vec<f64>> {
    let mut m = Mat::<f64>::zeros(rows.len(), cols.len());
    for (a, &i) in rows.iter().enumerate() {
        for &(j, v) in &sp.by_row[i] {
            if col_at[j] != usize::MAX {
                m[(a, col_at[j])] = v;
            }
        }
    }
    if rows.is_empty() {
        (0..cols.len())
            .map(|a| (0..cols.len()).map(|b| f64::from(a == b)).collect())
            .collect()
    } else {
        match m.svd() {
            Ok(svd) => {
                let s = svd.S();
                let size = rows.len().min(cols.len());
                let smax = (0..size).map(|i| s[i].abs()).fold(0.0f64, f64::max);
                let v = svd.V();
                (0..cols.len())
                    .filter(|&j| j >= size || s[j].abs() <= NULL_TOL * smax)
                    .map(|j| (0..cols.len()).map(|a| v[(a, j)]).collect())
                    .collect()
            }
            Err(_) => Vec::new(),
        }
    }
}

/// The largest residual of direction `u` (on the patch's columns) over the rows it meets, each
/// relative to the row's norm times |u|∞ (`resid`: scratch, by row).
fn residual(
    sp: &Sparse,
    row_norm: &[f64],
    rows: &[usize],
    cols: &[usize],
    u: &[f64],
    unorm: f64,
    resid: &mut [f64],
) -> f64 {
    let mut worst = 0.0f64;
    for &i in rows {
        resid[i] = 0.0;
    }
    for (a, &j) in cols.iter().enumerate() {
        for &i in &sp.by_col[j] {
            let v = sp.by_row[i]
                .binary_search_by_key(&j, |e| e.0)
                .map(|q| sp.by_row[i][q].1)
                .unwrap_or(0.0);
            resid[i] += v * u[a];
        }
    }
    for &i in rows {
        worst = worst.max(resid[i].abs() / (row_norm[i] * unorm).max(f64::MIN_POSITIVE));
    }
    worst
}

/// The [`AXES`] longest axes of the Dikin ellipsoid at x₀: with D = S N the slack directions
/// of the null basis and s₀ the slacks of x₀, the eigenvectors of H = Dᵀ diag(s₀⁻²) D with the
/// smallest eigenvalues; N times them. O(n_rows d² + d³) once.
fn long_axes(p: &Polytope, dirs: &mut Directions) {
    let d = p.dim();
    let a = AXES.min(d);
    if a == 0 {
        return;
    }
    let s0 = &dirs.centre_slacks;
    let w = Mat::<f64>::from_fn(p.ineq.len(), d, |i, j| {
        let [(a, u), (b, v)] = p.ineq[i];
        (u * p.basis[(a, j)] + v * p.basis[(b, j)]) / s0[i].max(f64::MIN_POSITIVE)
    });
    let h = w.transpose() * &w;
    let Ok(e) = h.self_adjoint_eigen(faer::Side::Lower) else {
        return;
    };
    let mut idx: Vec<usize> = (0..d).collect();
    idx.sort_by(|&i, &j| e.S()[i].total_cmp(&e.S()[j]));
    let u = e.U();
    // The last column: the direction of steepest change of Σ f_n on the set, Nᵀ [1; 0]
    // (normalised), which local moves change slowly.
    let mut g: Vec<f64> = (0..d)
        .map(|j| (0..p.k).map(|i| p.basis[(i, j)]).sum::<f64>())
        .collect();
    let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    let extra = usize::from(gn > 0.0);
    if gn > 0.0 {
        g.iter_mut().for_each(|x| *x /= gn);
    }
    let v = Mat::<f64>::from_fn(
        d,
        a + extra,
        |i, c| if c < a { u[(i, idx[c])] } else { g[i] },
    );
    dirs.axes = &p.basis * &v;
    dirs.axes_slacks = Mat::from_fn(p.ineq.len(), a + extra, |i, c| {
        let [(j1, v1), (j2, v2)] = p.ineq[i];
        v1 * dirs.axes[(j1, c)] + v2 * dirs.axes[(j2, c)]
    });
}

/// One chain of the local walk: the network x and its random stream (the slacks and the pool
/// order are derived).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Chain {
    /// The chain's current point: (f_n, f_t) / F₀ (the polytope's unknowns).
    pub x: Vec<f64>,
    rng: Rng,
    #[serde(skip)]
    s: Vec<f64>,
    #[serde(skip)]
    order: Vec<u32>,
}

/// The chord {t : s + t a ≥ 0 on every listed row}: (lo, hi).
#[inline(always)]
fn chord(rows: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (a, si) in rows {
        let q = -si / a;
        let up = if a > 0.0 { q } else { f64::NEG_INFINITY };
        let down = if a < 0.0 { q } else { f64::INFINITY };
        lo = if up > lo { up } else { lo };
        hi = if down < hi { down } else { hi };
    }
    (lo, hi)
}

impl Chain {
    /// A chain started from a dispersed point: from x₀ along a random direction of the null
    /// space, a uniform fraction (up to 0.9) of the way to the boundary.
    pub fn start(p: &Polytope, seed: u64, chain: u64) -> Chain {
        // "LOCAL": other streams than the coordinate walk's.
        let rng = Rng::new(super::chain_seed(seed, chain, 0x4C4F_4341_4C00_0000));
        let mut c = Chain {
            x: p.x0.clone(),
            rng,
            s: Vec::new(),
            order: Vec::new(),
        };
        c.s = p.slacks(&c.x);
        let (u, a) = c.random_direction(p);
        let (_, hi) = chord(a.iter().zip(&c.s).map(|(&a, &s)| (a, s)));
        let t = if hi.is_finite() {
            0.9 * c.rng.uniform() * hi
        } else {
            0.0
        };
        for (xi, ui) in c.x.iter_mut().zip(&u) {
            *xi += t * ui;
        }
        c.s = p.slacks(&c.x).into_iter().map(|v| v.max(0.0)).collect();
        c
    }

    /// A chain read back from a checkpoint (its slacks recomputed). `None` when its size does
    /// not fit the set, a value is not finite, or x is not in the set (off the affine set by
    /// more than 10⁻⁹ relative, or outside the cone by more than 10⁻⁹ of its largest entry).
    pub fn restored(mut self, p: &Polytope) -> Option<Chain> {
        if self.x.len() != p.n || !self.x.iter().all(|v| v.is_finite()) {
            return None;
        }
        let s = p.slacks(&self.x);
        let xmax = self.x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if p.residual(&self.x) > 1e-9 || s.iter().any(|&v| v < -1e-9 * xmax) {
            return None;
        }
        self.s = s.into_iter().map(|v| v.max(0.0)).collect();
        Some(self)
    }

    /// A uniformly random unit direction N g / |g| of the null space and its slack derivatives.
    fn random_direction(&mut self, p: &Polytope) -> (Vec<f64>, Vec<f64>) {
        let d = p.dim();
        let g: Vec<f64> = (0..d).map(|_| self.rng.normal()).collect();
        let norm = g
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let mut u = vec![0.0; p.n];
        for (j, gj) in g.iter().enumerate() {
            let col = p.basis.col(j);
            let c = gj / norm;
            for (ui, &b) in u.iter_mut().zip(col.iter()) {
                *ui += c * b;
            }
        }
        let a = p.slacks(&u);
        (u, a)
    }

    /// One sweep (module docs). Returns the number of moves whose chord was empty or
    /// unbounded (0 on a bounded set).
    pub fn sweep(&mut self, p: &Polytope, dirs: &Directions) -> usize {
        let np = dirs.len();
        // The order starts from the identity every sweep, so that a chain read back from a
        // checkpoint (which does not store it) continues exactly as an uninterrupted one.
        self.order.clear();
        self.order.extend(0..np as u32);
        for i in (1..np).rev() {
            let j = self.rng.below(i as u64 + 1) as usize;
            self.order.swap(i, j);
        }
        let mut bad = 0;
        for idx in 0..np {
            let q = self.order[idx] as usize;
            let rows = &dirs.rows[dirs.rstart[q]..dirs.rstart[q + 1]];
            let s = &self.s;
            let (lo, hi) = chord(rows.iter().map(|&(i, a)| (a, s[i as usize])));
            if !(lo.is_finite() && hi.is_finite()) || hi < lo {
                bad += 1;
                continue;
            }
            let t = lo + (hi - lo) * self.rng.uniform();
            for &(j, v) in dirs.direction(q) {
                self.x[j as usize] += t * v;
            }
            for &(i, a) in rows {
                let si = &mut self.s[i as usize];
                *si = (*si + t * a).max(0.0);
            }
        }
        // Steps along random columns of the orthonormal null basis N: they span the null
        // space, so the chain is irreducible whatever the pool.
        let d = p.dim();
        for _ in 0..BASIS_STEPS.min(d) {
            let j = self.rng.below(d as u64) as usize;
            let u: Vec<f64> = p.basis.col(j).iter().copied().collect();
            let a = p.slacks(&u);
            bad += usize::from(!self.dense_step(&u, &a));
        }
        for c in 0..dirs.axes.ncols() {
            let u: Vec<f64> = dirs.axes.col(c).iter().copied().collect();
            let a: Vec<f64> = dirs.axes_slacks.col(c).iter().copied().collect();
            bad += usize::from(!self.dense_step(&u, &a));
        }
        for _ in 0..RADIAL_STEPS {
            bad += usize::from(!self.radial_step(p, &dirs.centre_slacks));
        }
        if p.residual(&self.x) > PROJECT_AT {
            self.project(p);
        }
        self.s = p.slacks(&self.x).into_iter().map(|v| v.max(0.0)).collect();
        bad
    }

    /// Hit-and-run along the dense direction `u` with slack derivatives `a`; false (x kept)
    /// when the chord is empty or unbounded.
    fn dense_step(&mut self, u: &[f64], a: &[f64]) -> bool {
        let (lo, hi) = chord(a.iter().zip(&self.s).map(|(&a, &s)| (a, s)));
        if !(lo.is_finite() && hi.is_finite()) || hi < lo {
            return false;
        }
        let t = lo + (hi - lo) * self.rng.uniform();
        for (xi, ui) in self.x.iter_mut().zip(u) {
            *xi += t * ui;
        }
        for (si, ai) in self.s.iter_mut().zip(a) {
            *si = (*si + t * ai).max(0.0);
        }
        true
    }

    /// The radial (breathing) move about x₀: x ← x₀ + λ (x − x₀), λ drawn on the chord with
    /// density ∝ |λ|^(d−1) — the uniform law's conditional on the line through x₀ and x, in
    /// polar coordinates about x₀ (module docs). O(n). False when the chord is unbounded or
    /// empty (x is kept).
    fn radial_step(&mut self, p: &Polytope, s0: &[f64]) -> bool {
        let (lo, hi) = chord(self.s.iter().zip(s0).map(|(&s, &s0)| (s - s0, s0)));
        if !(lo.is_finite() && hi.is_finite() && lo < 0.0 && hi > 0.0) {
            return false;
        }
        let d = p.dim() as f64;
        // P(λ < 0) = |lo|^d / (|lo|^d + hi^d), in logarithms.
        let p_neg = 1.0 / (1.0 + (d * (hi.ln() - (-lo).ln())).exp());
        let side = if self.rng.uniform() < p_neg { lo } else { hi };
        let lam = side * self.rng.uniform().max(f64::MIN_POSITIVE).powf(1.0 / d);
        for (xi, &ci) in self.x.iter_mut().zip(&p.x0) {
            *xi = ci + lam * (*xi - ci);
        }
        for (si, &ci) in self.s.iter_mut().zip(s0) {
            *si = (ci + lam * (*si - ci)).max(0.0);
        }
        true
    }

    /// x ← x₀ + N Nᵀ (x − x₀).
    fn project(&mut self, p: &Polytope) {
        let dx: Vec<f64> = self.x.iter().zip(&p.x0).map(|(a, b)| a - b).collect();
        let mut x = p.x0.clone();
        for j in 0..p.dim() {
            let col = p.basis.col(j);
            let c: f64 = col.iter().zip(&dx).map(|(a, b)| a * b).sum();
            for (xi, &b) in x.iter_mut().zip(col.iter()) {
                *xi += c * b;
            }
        }
        self.x = x;
    }
}

#[cfg(test)]
mod tests {
    use super::super::polytope::{from_parts, from_parts_with, Built};
    use super::*;

    fn ready(b: Built) -> Polytope {
        let Built::Ready(p) = b else {
            panic!("not built")
        };
        *p
    }

    fn draws(p: &Polytope, chains: u64, n: usize, thin: usize, seed: u64) -> Vec<Vec<f64>> {
        let dirs = directions(p, 2);
        let mut out = Vec::new();
        for c in 0..chains {
            let mut ch = Chain::start(p, seed, c);
            for _ in 0..20 {
                ch.sweep(p, &dirs);
            }
            for _ in 0..n {
                for _ in 0..thin {
                    assert_eq!(ch.sweep(p, &dirs), 0);
                }
                out.push(ch.x.clone());
            }
        }
        out
    }

    /// Two contacts, f_n1 + f_n2 = 2 and f_t2 = 0, μ = 0.3 (the triangle of the coordinate
    /// walk's test): the pool holds its self-stresses, every draw is on the affine set to
    /// [`PROJECT_AT`] and in the cone, and the draws pass the same χ² test on
    /// the four cells {f_n1 ≤ 1, > 1} × {f_t1 > 0, ≤ 0} (1/8, 1/8, 3/8, 3/8; 3 degrees of
    /// freedom, critical value 16.27 at a false-alarm rate of 10⁻³; fixed seed).
    #[test]
    fn local_walk_samples_a_triangle_uniformly() {
        let eq = vec![(0, 0, 1.0), (0, 1, 1.0), (1, 3, 1.0)];
        let p = ready(from_parts(2, 0.3, eq, vec![2.0, 0.0], 1.0));
        assert!(!directions(&p, 2).is_empty());
        let x = draws(&p, 4, 1500, 2, 5);
        let n = x.len() as f64;
        let mut cells = [0usize; 4];
        for v in &x {
            assert!(p.residual(v) <= PROJECT_AT && v[3].abs() < 1e-12, "{v:?}");
            assert!(v[2].abs() <= 0.3 * v[0] + 1e-12 && v[0] <= 2.0 + 1e-12);
            cells[usize::from(v[0] > 1.0) * 2 + usize::from(v[2] <= 0.0)] += 1;
        }
        let expect = [0.125, 0.125, 0.375, 0.375];
        let chi2: f64 = cells
            .iter()
            .zip(expect)
            .map(|(&o, p)| (o as f64 - p * n).powi(2) / (p * n))
            .sum();
        assert!(chi2 < 16.27, "χ² = {chi2}, {cells:?}");
    }

    /// One contact with f_n = 1, μ = 0.5 and μ_r = 0.2: the rectangle f_t ∈ [−0.5, 0.5] × m ∈
    /// [−0.2, 0.2]; the 2 × 2 cells split at f_t = 0.25 and m = 0.1 hold 9/16, 3/16, 3/16, 1/16
    /// (χ², 3 degrees of freedom, 16.27 at 10⁻³; fixed seed).
    #[test]
    fn local_walk_samples_a_rolling_rectangle_uniformly() {
        let p = ready(from_parts_with(
            1,
            0.5,
            Some(0.2),
            vec![(0, 0, 1.0)],
            vec![1.0],
            1.0,
        ));
        let x = draws(&p, 4, 2000, 2, 17);
        let n = x.len() as f64;
        let mut h = [0usize; 4];
        for v in &x {
            assert!(v[1].abs() <= 0.5 * v[0] + 1e-12 && v[2].abs() <= 0.2 * v[0] + 1e-12);
            h[usize::from(v[1] > 0.25) * 2 + usize::from(v[2] > 0.1)] += 1;
        }
        let p = [9.0 / 16.0, 3.0 / 16.0, 3.0 / 16.0, 1.0 / 16.0];
        let chi2: f64 = h
            .iter()
            .zip(p)
            .map(|(&o, p)| (o as f64 - n * p).powi(2) / (n * p))
            .sum();
        assert!(chi2 < 16.27, "χ² = {chi2}, {h:?}");
    }

    /// Every pool direction of a real packing is a self-stress of the whole system:
    /// ‖E u‖∞ ≤ 10⁻¹² ‖E‖ ‖u‖ over every equality row, computed from the polytope's triplets
    /// (not the patch matrices), and moves only its patch (fewer than 200 unknowns). Two
    /// packings: the LAMMPS torus (its pressure row is global, but a self-stress that does not
    /// wrap around the cell has zero virial, so the row holds for every patch vector anyway)
    /// and the 200-grain box with the total normal force fixed (a global row that patch
    /// vectors must be made to satisfy). The pool is not empty and no direction was rejected.
    #[test]
    fn pool_directions_are_self_stresses_of_the_whole_system() {
        use super::super::testing::{fixture as load, fixture_set};
        let build = |pr: &super::super::Prepared, mu: f64, total: Option<f64>| {
            fixture_set(pr, mu, total, super::super::polytope::Null::Dense)
        };
        let torus = load("fixtures/periodic/torus-500.json");
        let boxed = load("fixtures/dense-200.json");
        let free = build(&boxed, 1.0, None);
        let fixed = free.max_total_fn.unwrap() * free.scale * 0.7;
        for p in [build(&torus, 0.5, None), build(&boxed, 1.0, Some(fixed))] {
            let dirs = directions(&p, 2);
            assert!(dirs.len() > 50 && dirs.rejected == 0, "{}", dirs.len());
            let mut norm = vec![0.0f64; p.eq_rows];
            for &(i, _, v) in &p.eq {
                norm[i] += v.abs();
            }
            for q in 0..dirs.len() {
                let u = dirs.direction(q);
                assert!(!u.is_empty() && u.len() < 200);
                let mut full = vec![0.0; p.n];
                for &(j, v) in u {
                    full[j as usize] = v;
                }
                let un = full.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let mut r = vec![0.0; p.eq_rows];
                for &(i, j, v) in &p.eq {
                    r[i] += v * full[j];
                }
                for (i, ri) in r.iter().enumerate() {
                    assert!(
                        ri.abs() <= 1e-12 * norm[i] * un,
                        "direction {q}, row {i}: {ri}"
                    );
                }
            }
        }
    }

    /// A 12-dimensional cube: 12 contacts with f_n = 1 fixed, each f_t uniform on [−μ, μ]
    /// independently (μ = 0.5). The largest |f_t|/μ — the cube's "radius", which the radial
    /// moves act on — has P(max ≤ a) = a¹², so P(max ≤ 0.9) = 0.2824 and P(max ≤ 0.95) = 0.5404;
    /// a χ² test on the three cells (2 degrees of freedom, critical value 13.82 at 10⁻³; fixed
    /// seed) and the mean |f_t| = μ/2 within four standard errors.
    #[test]
    fn local_walk_samples_a_cube_uniformly() {
        let k = 12;
        let eq: Vec<(usize, usize, f64)> = (0..k).map(|c| (c, c, 1.0)).collect();
        let p = ready(from_parts(k, 0.5, eq, vec![1.0; k], 1.0));
        assert_eq!(p.dim(), k);
        let x = draws(&p, 4, 1500, 2, 23);
        let n = x.len() as f64;
        let mut cells = [0usize; 3];
        let mut sum = 0.0;
        for v in &x {
            let m = (0..k).map(|c| v[k + c].abs() / 0.5).fold(0.0f64, f64::max);
            assert!(m <= 1.0 + 1e-12);
            cells[usize::from(m > 0.9) + usize::from(m > 0.95)] += 1;
            sum += (0..k).map(|c| v[k + c].abs()).sum::<f64>();
        }
        let (a, b) = (0.9f64.powi(12), 0.95f64.powi(12));
        let expect = [a, b - a, 1.0 - b];
        let chi2: f64 = cells
            .iter()
            .zip(expect)
            .map(|(&o, q)| (o as f64 - q * n).powi(2) / (q * n))
            .sum();
        assert!(chi2 < 13.82, "χ² = {chi2}, {cells:?}");
        // |f_t| uniform on [0, μ]: mean μ/2, sd μ/√12 per value; the 12 are independent.
        let mean = sum / (n * k as f64);
        let se = 0.5 / 12f64.sqrt() / (n * k as f64).sqrt();
        assert!((mean - 0.25).abs() < 4.0 * se * 2.0, "{mean}");
    }

    /// A 39-dimensional simplex: 40 contacts with f_t = 0 and Σ f_n = 1 (a global row, so the
    /// pool is empty and the basis columns, the axes and the radial moves do all the work).
    /// Uniform on it, min f_n has P(min > t) = (1 − 40 t)³⁹: with t₁ = 0.25/1600 and
    /// t₂ = 1/1600 the three cells hold 1 − (1 − 40t₁)³⁹, then up to t₂, then the rest (χ²,
    /// 2 degrees of freedom, 13.82 at 10⁻³; fixed seed).
    #[test]
    fn local_walk_samples_a_simplex_uniformly() {
        let k = 40;
        let mut eq: Vec<(usize, usize, f64)> = (0..k).map(|c| (c, k + c, 1.0)).collect();
        eq.extend((0..k).map(|c| (k, c, 1.0)));
        let mut rhs = vec![0.0; k];
        rhs.push(1.0);
        let p = ready(from_parts(k, 0.5, eq, rhs, 1.0));
        assert_eq!(p.dim(), k - 1);
        let x = draws(&p, 4, 1500, 3, 29);
        let n = x.len() as f64;
        let (t1, t2) = (0.25 / 1600.0, 1.0 / 1600.0);
        let mut cells = [0usize; 3];
        for v in &x {
            let m = v[..k].iter().fold(f64::INFINITY, |a, b| a.min(*b));
            cells[usize::from(m > t1) + usize::from(m > t2)] += 1;
        }
        let cdf = |t: f64| 1.0 - (1.0 - 40.0 * t).powi(39);
        let expect = [cdf(t1), cdf(t2) - cdf(t1), 1.0 - cdf(t2)];
        let chi2: f64 = cells
            .iter()
            .zip(expect)
            .map(|(&o, q)| (o as f64 - q * n).powi(2) / (q * n))
            .sum();
        assert!(chi2 < 13.82, "χ² = {chi2}, {cells:?}, expected {expect:?}");
    }
}
