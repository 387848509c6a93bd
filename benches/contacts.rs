//! Contact detection (cell list) and network building at 10³ … 10⁶ grains.
//! `cargo bench --bench contacts`. Target: 10⁶ grains under 1 s on one core.

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

mod common;

use divan::Bencher;
use hyperstat::contact::{self, ContactNetwork, ContactParams};

fn main() {
    divan::main();
}

#[divan::bench(args = [1_000, 10_000, 100_000, 1_000_000], sample_count = 10, sample_size = 1)]
fn detect_contacts(bencher: Bencher, n: usize) {
    let p = common::deposition(n);
    let params = ContactParams::default();
    bencher.bench(|| contact::detect(p, &params).unwrap());
}

#[divan::bench(args = [1_000, 10_000, 100_000, 1_000_000], sample_count = 10, sample_size = 1)]
fn detect_and_build_network(bencher: Bencher, n: usize) {
    let p = common::deposition(n);
    let params = ContactParams::default();
    bencher.bench(|| {
        let c = contact::detect(p, &params).unwrap();
        ContactNetwork::build(p, &c, &params)
    });
}
