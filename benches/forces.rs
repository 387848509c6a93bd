//! Force solves and the friction-cone check on the 1681-grain scene (`cargo bench --bench forces`).
//! Targets (one core): sparse tangential solve under 30 ms, Clarabel check under 200 ms.

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

mod common;

use divan::Bencher;
use hyperstat::analyze::{analyze, AnalyzeParams};
use hyperstat::loops::Loop;
use hyperstat::solve::{cone, forces, SolveParams};
use hyperstat::stability;
use hyperstat::stability::rows::{LoopChoice, LoopRows};

fn main() {
    divan::main();
}

fn setup() -> (hyperstat::analyze::Analysis, Vec<usize>) {
    let p = common::deposition(1681).clone();
    let a = analyze(p, None, &AnalyzeParams::default()).unwrap();
    let keep = LoopRows::build(&a.packing, &a.network, &a.faces, LoopChoice::Faces(None)).rows;
    (a, keep)
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn tangential_sparse_lu_1681(bencher: Bencher) {
    let (a, keep) = setup();
    let loops: Vec<&Loop> = a.faces.loops().into_iter().map(|(_, l)| l).collect();
    let rows: Vec<&Loop> = keep.iter().map(|&i| loops[i]).collect();
    bencher.bench(|| {
        forces::tangential(
            &a.packing,
            &a.network,
            &rows,
            &[],
            None,
            &SolveParams::default(),
            None,
        )
    });
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn normal_forces_1681(bencher: Bencher) {
    let (a, _) = setup();
    let sys = stability::assemble(&a.packing, &a.network);
    let ft = vec![0.0; a.network.k()];
    bencher.bench(|| forces::normal(&sys, &ft, &SolveParams::default()));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn clarabel_cone_check_1681(bencher: Bencher) {
    let (a, _) = setup();
    let sys = stability::assemble(&a.packing, &a.network);
    bencher.bench(|| cone::check(&a.network, &sys, 0.5, None, &cone::ConeParams::default()));
}
