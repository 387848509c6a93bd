//! Rigidity at 10³ … 10⁶ grains (`cargo bench --bench rigidity`): the pebble game (the (3, 3)
//! frictional game: every contact a pin, so 2k bars) to 10⁶, and the exact rank (mod two
//! primes, with the random kernel motion and the left-kernel stress; the pebble count runs too,
//! as the certificate's bound) to 10⁵, on the deposition
//! packings of the fixtures. The frictionless (2, 3) game at the same sizes. Targets: the pebble
//! game near-linear in practice (insertion in spatial order keeps the searches local).

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

mod common;

use divan::Bencher;
use hyperstat::rigidity::{analyze, Method, ModelParams, RigidityParams};

fn main() {
    divan::main();
}

fn params(method: Method, mu: Option<f64>) -> RigidityParams {
    RigidityParams {
        model: ModelParams {
            mu,
            ..Default::default()
        },
        method,
        seed: 1,
    }
}

#[divan::bench(args = [1_000, 10_000, 100_000, 1_000_000], sample_count = 3, sample_size = 1)]
fn pebble_frictional(bencher: Bencher, n: usize) {
    let (p, network) = common::network(n);
    let rp = params(Method::Pebble, None);
    bencher.bench(|| analyze(p, &network, &rp));
}

#[divan::bench(args = [1_000, 10_000, 100_000, 1_000_000], sample_count = 3, sample_size = 1)]
fn pebble_frictionless(bencher: Bencher, n: usize) {
    let (p, network) = common::network(n);
    let rp = params(Method::Pebble, Some(0.0));
    bencher.bench(|| analyze(p, &network, &rp));
}

#[divan::bench(args = [1_000, 10_000, 100_000], sample_count = 3, sample_size = 1)]
fn exact_frictional(bencher: Bencher, n: usize) {
    let (p, network) = common::network(n);
    let rp = params(Method::Exact, None);
    bencher.bench(|| analyze(p, &network, &rp));
}

/// The frictional game near isostaticity: the same packings with every other contact (by a
/// fixed hash of its index) made sliding, so the bars come to about 3 per grain — the regime of
/// a packing at large μ (⟨Z⟩ ≈ 3), where free pebbles are scarce and searches reach furthest.
#[divan::bench(args = [1_000, 10_000, 100_000, 1_000_000], sample_count = 3, sample_size = 1)]
fn pebble_frictional_marginal(bencher: Bencher, n: usize) {
    use hyperstat::rigidity::model::Framework;
    use hyperstat::rigidity::{analyze_framework, BondKind};
    let (p, network) = common::network(n);
    let rp = params(Method::Pebble, None);
    let mut fw = Framework::from_network(p, &network, &rp.model);
    for (k, b) in fw.bonds.iter_mut().enumerate() {
        if (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63 == 1 {
            b.kind = BondKind::Sliding;
        }
    }
    eprintln!("(bars per grain {:.3})", fw.bars() as f64 / fw.g() as f64);
    bencher.bench(|| analyze_framework(&fw, &rp, true));
}
