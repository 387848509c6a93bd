//! A run split into one task per chain (`first_chain`, as `hyperstat.dask.ensemble` runs it),
//! put back together: the figures that look at every chain — R̂, the bulk and tail ESS, the
//! contacts' convergence, the `--ess` verdict, the own-forces comparison and the Gibbs fit —
//! computed from the gathered samples, and the chains' counters added up ([`ChainCounts`]).
//!
//! The one-machine run ends through the same function, [`across_chains`], so a combined
//! summary equals the one-machine run's field for field, times aside (tested here and, through
//! Dask, in `python/tests/test_dask.py`). O(k C n log n) for C chains of n samples and k
//! contacts, as the end of a run.

use super::{
    batch_convergence, final_convergence, gibbs_odd, initial_summary, observed_loops,
    own_comparison, AnyChain, BilliardSummary, EnsembleParams, Prepared, Samples, Status, Summary,
    CONE_TOL, EQ_TOL,
};
use crate::error::{require, Result};
use serde::{Deserialize, Serialize};

/// What one chain's run (or a whole run) counted beside its samples, read from its summary
/// (the same JSON keys; the others are ignored): what a merge adds up or takes the largest of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ChainCounts {
    /// Hit-and-run steps whose chord was empty.
    pub empty_chords: usize,
    /// Largest equality residual of a kept sample.
    pub max_eq_residual: f64,
    /// Largest cone violation of a kept sample.
    pub max_cone_violation: f64,
    /// The billiard walk's trajectory counters (`None` for the other walks).
    #[serde(default)]
    pub billiard: Option<BilliardCounts>,
    /// Wall time (s); a merge keeps the longest (the chains ran side by side).
    #[serde(default)]
    pub time_s: f64,
}

/// The billiard walk's counters (the keys of [`BilliardSummary`] they are written to).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BilliardCounts {
    /// Trajectories run.
    pub trajectories: u64,
    /// Trajectories rejected.
    pub rejected: u64,
    /// Reflections, in all trajectories.
    pub reflections: u64,
    /// Rejected trajectories whose end point was outside the cone.
    pub outside: u64,
}

impl BilliardCounts {
    /// The counters of a run's billiard chains (`None` when it has none).
    pub(super) fn of_chains(chains: &[AnyChain]) -> Option<BilliardCounts> {
        let mut out: Option<BilliardCounts> = None;
        for c in chains {
            if let AnyChain::Billiard(c) = c {
                let o = out.get_or_insert_with(BilliardCounts::default);
                o.trajectories += c.trajectories;
                o.rejected += c.rejected;
                o.reflections += c.reflections;
                o.outside += c.outside;
            }
        }
        out
    }

    fn merged(self, o: BilliardCounts) -> BilliardCounts {
        BilliardCounts {
            trajectories: self.trajectories + o.trajectories,
            rejected: self.rejected + o.rejected,
            reflections: self.reflections + o.reflections,
            outside: self.outside + o.outside,
        }
    }
}

impl ChainCounts {
    /// The counters a summary carries.
    pub fn of(s: &Summary) -> ChainCounts {
        ChainCounts {
            empty_chords: s.empty_chords,
            max_eq_residual: s.max_eq_residual,
            max_cone_violation: s.max_cone_violation,
            billiard: s.billiard.map(|b| BilliardCounts {
                trajectories: b.trajectories,
                rejected: b.rejected,
                reflections: b.reflections,
                outside: b.outside,
            }),
            time_s: s.time_s,
        }
    }

    /// Two runs' counters as one run's: sums, and the largest residuals and time.
    pub fn merged(self, o: ChainCounts) -> ChainCounts {
        ChainCounts {
            empty_chords: self.empty_chords + o.empty_chords,
            max_eq_residual: self.max_eq_residual.max(o.max_eq_residual),
            max_cone_violation: self.max_cone_violation.max(o.max_cone_violation),
            billiard: match (self.billiard, o.billiard) {
                (Some(a), Some(b)) => Some(a.merged(b)),
                (a, b) => a.or(b),
            },
            time_s: self.time_s.max(o.time_s),
        }
    }
}

impl Summary {
    /// The billiard walk's counters into its summary (acceptance: the share of trajectories
    /// within the reflection cap).
    pub(super) fn set_billiard_counts(&mut self, c: Option<BilliardCounts>) {
        if let (Some(b), Some(c)) = (self.billiard.as_mut(), c) {
            b.trajectories = c.trajectories;
            b.rejected = c.rejected;
            b.reflections = c.reflections;
            b.outside = c.outside;
            b.reflections_mean = c.reflections as f64 / c.trajectories.max(1) as f64;
            self.acceptance = 1.0 - c.rejected as f64 / c.trajectories.max(1) as f64;
        }
    }
}

/// The figures of a finished run that look at every chain, written into `summary`: the
/// observables' statistics and R̂/ESS, the contacts' convergence and verdict, the counters
/// (`counts`, of all chains), the sample checks, the own-forces comparison and the Gibbs fit.
pub fn across_chains(
    summary: &mut Summary,
    pr: &Prepared,
    params: &EnsembleParams,
    counts: &ChainCounts,
    samples: &Samples,
) {
    let net = &pr.network;
    let k = net.k();
    let (stats, ess_min, _) = batch_convergence(summary, pr, samples, k);
    summary.ess = stats;
    summary.ess_min = ess_min;
    summary.status = Status::Sampled;
    summary.chains = samples.forces.len();
    summary.samples = samples.forces.first().map_or(0, |c| c.len());
    summary.empty_chords = counts.empty_chords;
    summary.set_billiard_counts(counts.billiard);
    final_convergence(summary, pr, samples, params);
    summary.max_eq_residual = counts.max_eq_residual;
    summary.max_cone_violation = counts.max_cone_violation;
    summary.samples_checked =
        counts.max_eq_residual <= EQ_TOL && counts.max_cone_violation <= CONE_TOL;
    let loops = observed_loops(pr);
    // The packing's own forces, when the file has them.
    if net.contacts.iter().all(|c| c.force.is_some()) {
        let unknowns = if params.mu_roll.is_some() { 3 } else { 2 };
        summary.own = Some(own_comparison(pr, params, unknowns, &loops, samples));
    }
    summary.gibbs_odd = gibbs_odd(net, &loops, samples, summary.own.is_some());
}

/// The parameters of the whole run that `part` (a chain's, `first_chain` `Some(c)`) is a
/// part of, with `chains` chains.
fn whole(part: &EnsembleParams, chains: usize) -> Result<EnsembleParams> {
    let mut p = part.clone();
    p.chains = chains;
    p.first_chain = None;
    require(part.ess.is_none(), "ess", || {
        "a run split into one task per chain cannot stop on the ESS (it looks at every chain)"
            .to_string()
    })?;
    p.validate()?;
    Ok(p)
}

/// The runs of chains 0, 1, … (each `chains` 1 and `first_chain` its index, in that order, in
/// `parts`) as the one run of all of them: its summary (that of a one-machine run with the
/// same parameters, times aside: the longest chain's) and its samples.
pub fn combine(pr: &Prepared, parts: Vec<(Summary, Samples)>) -> Result<(Summary, Samples)> {
    let first = parts.first().map(|p| &p.0);
    require(first.is_some(), "chains", || {
        "no chain to combine".to_string()
    })?;
    let mut summary = first.expect("checked").clone();
    let params = whole(&summary.params, parts.len())?;
    let mut counts: Option<ChainCounts> = None;
    let mut samples = Samples {
        forces: Vec::new(),
        observables: Vec::new(),
        loop_alpha: Vec::new(),
    };
    for (c, (s, x)) in parts.into_iter().enumerate() {
        require(
            s.status == Status::Sampled
                && s.params.first_chain == Some(c as u64)
                && x.forces.len() == 1,
            "chains",
            || format!("part {c} is not the sampled run of chain {c} alone"),
        )?;
        let n = ChainCounts::of(&s);
        counts = Some(counts.map_or(n, |a| a.merged(n)));
        samples.forces.extend(x.forces);
        samples.observables.extend(x.observables);
        samples.loop_alpha.extend(x.loop_alpha);
    }
    let counts = counts.expect("one part at least");
    across_chains(&mut summary, pr, &params, &counts, &samples);
    summary.time_s = counts.time_s;
    summary.params = params;
    Ok((summary, samples))
}

/// The keys of a summary's JSON that [`across_chains`] writes (and `billiard`'s counters).
const ACROSS_KEYS: &[&str] = &[
    "status",
    "chains",
    "samples",
    "acceptance",
    "empty_chords",
    "ess",
    "ess_min",
    "rhat_max",
    "rhat_fn_max",
    "rhat_fn_contact",
    "rhat_fn_contact_name",
    "ess_reached",
    "rhat_rank_max",
    "ess_bulk_min",
    "ess_tail_min",
    "rhat_rank_fn_max",
    "rhat_rank_fn_contact_name",
    "ess_bulk_fn_min",
    "ess_bulk_fn_contact_name",
    "ess_tail_fn_min",
    "converged",
    "max_eq_residual",
    "max_cone_violation",
    "samples_checked",
    "own",
    "gibbs_odd",
    "time_s",
    "params",
];

/// [`combine`] on the chains' summaries as JSON (each chain's `summary.json`, as Python's
/// workers return them) and their samples gathered (`samples`: every chain, in order): the
/// whole run's summary as JSON. `part_params` are the parameters of chain 0's run.
pub fn combine_json(
    pr: &Prepared,
    part_params: &EnsembleParams,
    summaries: &[serde_json::Value],
    samples: &Samples,
) -> Result<serde_json::Value> {
    let bad = |c: usize, why: String| crate::Error::BadParam {
        name: "chains",
        reason: format!("part {c}: {why}"),
    };
    require(
        !summaries.is_empty() && summaries.len() == samples.forces.len(),
        "chains",
        || {
            format!(
                "{} summaries for {} chains of samples",
                summaries.len(),
                samples.forces.len()
            )
        },
    )?;
    let params = whole(part_params, summaries.len())?;
    let mut counts: Option<ChainCounts> = None;
    for (c, s) in summaries.iter().enumerate() {
        let status = s.get("status").and_then(|v| v.as_str());
        let first = s.pointer("/params/first_chain").and_then(|v| v.as_u64());
        if status != Some("sampled") || first != Some(c as u64) {
            return Err(bad(c, format!("not the sampled run of chain {c} alone")));
        }
        let n: ChainCounts =
            serde_json::from_value(s.clone()).map_err(|e| bad(c, e.to_string()))?;
        counts = Some(counts.map_or(n, |a| a.merged(n)));
    }
    let counts = counts.expect("one summary at least");
    let (g, k) = (pr.network.g, pr.network.k());
    let unknowns = if params.mu_roll.is_some() { 3 } else { 2 };
    let mut scratch = initial_summary(&params, g, k, unknowns, None);
    if counts.billiard.is_some() {
        scratch.billiard = Some(BilliardSummary::default());
    }
    across_chains(&mut scratch, pr, &params, &counts, samples);
    scratch.time_s = counts.time_s;
    scratch.params = params;
    let new = serde_json::to_value(&scratch).map_err(|e| bad(0, e.to_string()))?;
    let mut out = summaries[0].clone();
    for key in ACROSS_KEYS {
        out[*key] = new[*key].clone();
    }
    let billiard = out.get_mut("billiard").filter(|b| b.is_object());
    if let (Some(b), Some(nb)) = (billiard, new.get("billiard")) {
        for key in [
            "trajectories",
            "rejected",
            "reflections",
            "reflections_mean",
            "outside",
        ] {
            b[key] = nb[key].clone();
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::{prepare, sample, Walk};
    use super::*;

    fn torus() -> Prepared {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/periodic/torus-500.json");
        let (packing, _) =
            crate::scene::load(&path, None, &crate::scene::ReadOptions::default()).unwrap();
        prepare(packing, &crate::contact::ContactParams::default()).unwrap()
    }

    fn params(walk: Walk) -> EnsembleParams {
        let mut p = EnsembleParams::new(0.5);
        p.walk = walk;
        p.samples = 12;
        p.batch = 5;
        p.burn = 3;
        p.chains = 3;
        p.seed = 11;
        p
    }

    /// The summary without its clocks, as JSON.
    fn unclocked(s: &Summary) -> serde_json::Value {
        let mut v = serde_json::to_value(s).unwrap();
        for key in ["time_s", "time_setup_s"] {
            v[key] = serde_json::Value::Null;
        }
        v
    }

    /// Three runs of one chain each, combined, are the three-chain run: the same summary
    /// (every key but the clocks, R̂ and ESS included) and the same samples, with both walks
    /// that keep counters (billiard) or do not (chrr); the JSON path gives the same summary.
    #[test]
    fn chains_run_apart_and_combined_are_the_one_run() {
        let pr = torus();
        for walk in [Walk::Billiard, Walk::Chrr] {
            let p = params(walk);
            let (whole, xs) = sample(&pr, &p, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
            let xs = xs.unwrap();
            let parts: Vec<(Summary, Samples)> = (0..3)
                .map(|c| {
                    let mut q = p.clone();
                    q.chains = 1;
                    q.first_chain = Some(c);
                    let (s, x) = sample(&pr, &q, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
                    (s, x.unwrap())
                })
                .collect();
            let jsons: Vec<serde_json::Value> = parts
                .iter()
                .map(|(s, _)| serde_json::to_value(s).unwrap())
                .collect();
            let part_params = parts[0].0.params.clone();
            let (s, x) = combine(&pr, parts).unwrap();
            assert_eq!(x.forces, xs.forces);
            assert_eq!(x.loop_alpha, xs.loop_alpha);
            assert_eq!(unclocked(&s), unclocked(&whole), "{walk:?}");
            assert!(whole.rhat_rank_max.is_finite());
            let mut j = combine_json(&pr, &part_params, &jsons, &x).unwrap();
            for key in ["time_s", "time_setup_s"] {
                j[key] = serde_json::Value::Null;
            }
            assert_eq!(j, unclocked(&whole), "{walk:?} (JSON)");
        }
    }

    /// Parts out of order, a part of several chains, or an `--ess` stop are refused.
    #[test]
    fn combine_refuses_parts_that_are_not_one_chain_each_in_order() {
        let pr = torus();
        let p = params(Walk::Chrr);
        let run = |c: u64, chains: usize| {
            let mut q = p.clone();
            q.chains = chains;
            q.first_chain = Some(c);
            let (s, x) = sample(&pr, &q, &|_| {}, &mut |_, _, _| Ok(()), None).unwrap();
            (s, x.unwrap())
        };
        assert!(combine(&pr, vec![run(1, 1), run(0, 1)]).is_err());
        assert!(combine(&pr, vec![run(0, 2), run(2, 1)]).is_err());
        assert!(combine(&pr, Vec::new()).is_err());
        let (mut s, x) = run(0, 1);
        s.params.ess = Some(100.0);
        assert!(combine(&pr, vec![(s, x), run(1, 1)]).is_err());
    }
}
