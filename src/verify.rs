//! The theorem checks of `hyperstat verify`: a packing is analysed with every theorem check
//! on (face loops, and with `mcb` the minimum cycle basis too), and each report is judged. A
//! check fails when Euler's relation or the Z–G identity fails, rank A₃ ≠ g, a single-loop
//! determinant is wrong, a drop certified safe leaves the augmented matrix singular, a square
//! singular matrix has no exact null vector, Horton and the planar basis disagree, or a ring
//! identity (det = 2 for an odd ring, 0 for an even one; the ring's solution satisfies its
//! loads and α = half the load sum) fails at a loop length present.

use crate::analyze::{analyze, AnalyzeParams};
use crate::contact::ContactParams;
use crate::error::Result;
use crate::exact::ring;
use crate::loops::{LoopsMode, McbMethod};
use crate::report::Report;
use crate::scene::{Format, Packing};
use serde::Serialize;

pub use crate::stability::rows::LoopSet;

/// One failed check; its `Display` is the words `verify` prints.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Failure {
    /// k ≠ g + λ − ε (`g_lambda_eps` = g + λ − ε).
    Euler {
        /// The number of contacts k.
        k: usize,
        /// g + λ − ε.
        g_lambda_eps: i64,
    },
    /// The Z–G identity 1/⟨Z⟩ + 1/⟨G⟩ = 1/2 + ε/(2k) does not hold.
    ZgIdentity,
    /// rank A₃ differs from g.
    A3Rank {
        /// rank A₃ found.
        rank: usize,
        /// The rank expected (g).
        expected: usize,
    },
    /// This many single-loop determinants were wrong.
    SingleLoopDets(usize),
    /// A drop certified safe left the augmented matrix singular (face loops only).
    SafeDropSingular,
    /// A square singular augmented matrix without an exact null vector.
    NoNullVector,
    /// Horton's and the planar minimum cycle basis differ.
    McbDisagree,
    /// A ring identity failed at loop length `g`.
    RingIdentities {
        /// The loop length.
        g: usize,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Euler { k, g_lambda_eps } => {
                write!(f, "Euler: k = {k} but g + λ − ε = {g_lambda_eps}")
            }
            Failure::ZgIdentity => f.write_str("Z–G identity"),
            Failure::A3Rank { rank, expected } => write!(f, "rank A₃ = {rank} ≠ g = {expected}"),
            Failure::SingleLoopDets(n) => write!(f, "{n} single-loop determinants"),
            Failure::SafeDropSingular => {
                f.write_str("a safe drop left the augmented matrix singular")
            }
            Failure::NoNullVector => f.write_str("singular, but no exact null vector"),
            Failure::McbDisagree => f.write_str("Horton and the planar basis disagree"),
            Failure::RingIdentities { g } => write!(f, "ring identities at G = {g}"),
        }
    }
}

impl Serialize for Failure {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The verdict on one report.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Check {
    /// The loops judged: faces or the minimum cycle basis.
    pub set: LoopSet,
    /// Whether Euler's relation k = g + λ − ε holds.
    pub euler_holds: bool,
    /// rank A₃ found.
    pub a3_rank: usize,
    /// Single loops whose determinant was checked.
    pub single_loops: usize,
    /// Loop lengths whose ring identities were checked.
    pub ring_identities: usize,
    /// The augmented matrix: rows, columns, rank.
    pub augmented: [usize; 3],
    /// Whether the augmented matrix is nonsingular.
    pub nonsingular: bool,
    /// Every check that failed (empty: the report passes).
    pub failures: Vec<Failure>,
}

impl Check {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// The analysis parameters of the checks: every theorem check on, no forces, one thread. The
/// planar basis needs a planar graph: on a torus the minimum cycle basis is Horton's alone.
pub fn params(packing: &Packing, contacts: ContactParams) -> AnalyzeParams {
    AnalyzeParams {
        contacts,
        allow_disconnected: false,
        loops: LoopsMode::Faces,
        mcb_method: if packing.boundary.topology().is_torus() {
            McbMethod::Horton
        } else {
            McbMethod::Check
        },
        theorems: true,
        forces: false,
        mu: None,
        mu_min: false,
        mu_roll: None,
        mu_roll_min: false,
        pressure: None,
        solve: Default::default(),
        cone: Default::default(),
        threads: 1,
        ..Default::default()
    }
}

/// Analyse `packing` on its face loops (and, with `mcb`, on the minimum cycle basis) and judge
/// each report. Errors are bad input only (a packing that cannot be analysed).
pub fn verify(
    packing: Packing,
    format: Option<Format>,
    contacts: ContactParams,
    mcb: bool,
) -> Result<Vec<Check>> {
    let mut p = params(&packing, contacts);
    let mut out = vec![check(
        &analyze(packing.clone(), format, &p)?.report,
        LoopSet::Faces,
    )];
    if mcb {
        p.loops = LoopsMode::Mcb;
        out.push(check(&analyze(packing, format, &p)?.report, LoopSet::Mcb));
    }
    Ok(out)
}

/// Judge a report made with [`params`] (its Euler, Z–G and theorem sections are required).
pub fn check(r: &Report, set: LoopSet) -> Check {
    let mut fails: Vec<Failure> = Vec::new();
    let e = r.euler.as_ref().expect("euler");
    if !e.holds {
        fails.push(Failure::Euler {
            k: e.k,
            g_lambda_eps: (e.g + e.lambda) as i64 - e.epsilon,
        });
    }
    if !r.z_g.as_ref().is_some_and(|z| z.holds) {
        fails.push(Failure::ZgIdentity);
    }
    let t = r.theorems.as_ref().expect("theorems");
    if !t.a3_rank.holds {
        fails.push(Failure::A3Rank {
            rank: t.a3_rank.rank,
            expected: t.a3_rank.expected,
        });
    }
    if t.single_loop_det.failures > 0 {
        fails.push(Failure::SingleLoopDets(t.single_loop_det.failures));
    }
    // A drop certified safe must give a nonsingular matrix.
    let certified_safe = t
        .safe_drops
        .as_ref()
        .is_some_and(|s| s.rank_with_all_loops == t.augmented_rank.cols && s.relations == 1);
    if set == LoopSet::Faces && certified_safe && !t.nonsingular {
        fails.push(Failure::SafeDropSingular);
    }
    if !t.nonsingular
        && !t.null_vector.as_ref().is_some_and(|n| n.exact)
        && t.augmented_rank.rows == t.augmented_rank.cols
    {
        fails.push(Failure::NoNullVector);
    }
    if let Some(m) = &r.mcb {
        // `None`: Horton alone (a torus), nothing to compare.
        if m.agree == Some(false) {
            fails.push(Failure::McbDisagree);
        }
    }
    // The ring identities for every loop length present.
    let mut identities = 0;
    if let Some(l) = &r.loops {
        for &g in l.stats.histogram.keys().filter(|&&g| g >= 2) {
            identities += 1;
            if !ring_identities_hold(g) {
                fails.push(Failure::RingIdentities { g });
            }
        }
    }
    Check {
        set,
        euler_holds: e.holds,
        a3_rank: t.a3_rank.rank,
        single_loops: t.single_loop_det.checked,
        ring_identities: identities,
        augmented: [
            t.augmented_rank.rows,
            t.augmented_rank.cols,
            t.augmented_rank.rank,
        ],
        nonsingular: t.nonsingular,
        failures: fails,
    }
}

/// The ring identities at loop length `g` (≥ 2): det = 2 for odd g, 0 for even; the ring's
/// solution for sample loads satisfies them and its α is half the load sum.
pub fn ring_identities_hold(g: usize) -> bool {
    let det = ring::ring_determinant(g);
    let e = ring::sample_loads(g, g as u64, true);
    det == (if g % 2 == 1 { 2 } else { 0 }).into()
        && ring::solve_ring(&e)
            .is_some_and(|s| ring::satisfies(&s.f, &e) && s.alpha == ring::half_sum(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The failures print the words `verify` always printed.
    #[test]
    fn failures_keep_their_words() {
        assert_eq!(
            Failure::Euler {
                k: 10,
                g_lambda_eps: 9
            }
            .to_string(),
            "Euler: k = 10 but g + λ − ε = 9"
        );
        assert_eq!(
            Failure::A3Rank {
                rank: 3,
                expected: 4
            }
            .to_string(),
            "rank A₃ = 3 ≠ g = 4"
        );
        assert_eq!(
            Failure::RingIdentities { g: 5 }.to_string(),
            "ring identities at G = 5"
        );
    }

    /// A packing whose theorems hold passes every check, and a report with Euler's relation
    /// broken fails exactly that check.
    #[test]
    fn ring5_passes_and_a_broken_euler_fails() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/ring5.json"))
                .unwrap();
        let p = crate::scene::parse(
            "ring5.json",
            &text,
            Format::Json,
            &crate::scene::ReadOptions::default(),
        )
        .unwrap();
        let checks = verify(
            p.clone(),
            Some(Format::Json),
            ContactParams::default(),
            true,
        )
        .unwrap();
        assert_eq!(checks.len(), 2);
        assert!(checks.iter().all(Check::passed), "{checks:?}");
        let mut r = analyze(
            p.clone(),
            Some(Format::Json),
            &params(&p, Default::default()),
        )
        .unwrap()
        .report;
        r.euler.as_mut().unwrap().holds = false;
        let c = check(&r, LoopSet::Faces);
        assert!(
            matches!(c.failures.as_slice(), [Failure::Euler { .. }]),
            "{c:?}"
        );
    }
}
