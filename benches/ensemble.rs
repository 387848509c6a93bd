//! The force-network ensemble (`cargo bench --bench ensemble`): the setup (null basis, interior
//! point, boundedness, rounding) and sweeps of coordinate hit-and-run per second, on the box
//! fixture of 200 grains (d = 186 at μ = 1) and the LAMMPS torus of 500 (d = 308 at μ = 0.1).
//! The local walk's sweeps too, and the billiard walk's setup (sparse set, centre, the
//! facets' cached Gram matrix), trajectories, and its pass over the facets alone. Divan reports sweeps per second for one chain; the README turns
//! them, with the measured autocorrelation times, into effective samples per minute.

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use divan::counter::ItemsCount;
use divan::Bencher;
use hyperstat::ensemble::{billiard, chrr, local, polytope, prepare};
use hyperstat::scene::{self, Format, ReadOptions};

fn main() {
    divan::main();
}

fn load(name: &str) -> hyperstat::ensemble::Prepared {
    let path = format!("{}/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let p = scene::parse(&path, &text, Format::Json, &ReadOptions::default()).unwrap();
    prepare(p, &Default::default()).unwrap()
}

const CASES: [(&str, f64); 2] = [("dense-200.json", 1.0), ("periodic/torus-500.json", 0.1)];

/// Null basis, interior point, boundedness LP and rounding.
#[divan::bench(sample_count = 3, sample_size = 1, args = CASES)]
fn setup(bencher: Bencher, case: (&str, f64)) {
    let pr = load(case.0);
    let sys = hyperstat::stability::assemble_at(&pr.packing, &pr.network, None);
    bencher.bench_local(|| {
        let polytope::Built::Ready(p) =
            polytope::build(&pr.network, &sys, case.1, None, None).unwrap()
        else {
            panic!("not sampleable")
        };
        chrr::round(&p, 60)
    });
}

/// 20 sweeps of one chain.
#[divan::bench(sample_count = 5, sample_size = 1, args = CASES)]
fn sweeps(bencher: Bencher, case: (&str, f64)) {
    let pr = load(case.0);
    let sys = hyperstat::stability::assemble_at(&pr.packing, &pr.network, None);
    let polytope::Built::Ready(p) = polytope::build(&pr.network, &sys, case.1, None, None).unwrap()
    else {
        panic!("not sampleable")
    };
    let r = chrr::round(&p, 60);
    let mut c = chrr::Chain::start(&r, 1, 0);
    bencher.counter(ItemsCount::new(20usize)).bench_local(|| {
        for _ in 0..20 {
            c.sweep(&r);
        }
    });
}

/// 20 sweeps of one chain of the local walk (patch radius 2: every pool direction once, four
/// basis columns, the Dikin axes, the Σ f_n direction and two radial moves a sweep).
#[divan::bench(sample_count = 5, sample_size = 1, args = CASES)]
fn local_sweeps(bencher: Bencher, case: (&str, f64)) {
    let pr = load(case.0);
    let sys = hyperstat::stability::assemble_at(&pr.packing, &pr.network, None);
    let polytope::Built::Ready(p) = polytope::build(&pr.network, &sys, case.1, None, None).unwrap()
    else {
        panic!("not sampleable")
    };
    let dirs = local::directions(&p, 2);
    let mut c = local::Chain::start(&p, 1, 0);
    bencher.counter(ItemsCount::new(20usize)).bench_local(|| {
        for _ in 0..20 {
            c.sweep(&p, &dirs);
        }
    });
}

/// The set without the dense basis (the billiard walk's).
fn sparse(
    pr: &hyperstat::ensemble::Prepared,
    sys: &hyperstat::stability::StabilitySystem,
    mu: f64,
) -> polytope::Polytope {
    match polytope::build_with(&pr.network, sys, mu, None, None, polytope::Null::Sparse).unwrap() {
        polytope::Built::Ready(p) => *p,
        _ => panic!("not sampleable"),
    }
}

/// The billiard walk's setup: the sparse set (interior point, boundedness), the Newton steps
/// to the centre, the facets' Gram matrix.
#[divan::bench(sample_count = 3, sample_size = 1, args = CASES)]
fn billiard_setup(bencher: Bencher, case: (&str, f64)) {
    let pr = load(case.0);
    let sys = hyperstat::stability::assemble_at(&pr.packing, &pr.network, None);
    bencher.bench_local(|| {
        let p = sparse(&pr, &sys, case.1);
        billiard::Billiard::new(&p, billiard::BilliardParams::default(), 60, 1).unwrap()
    });
}

/// 20 trajectories of one chain of the billiard walk (the default length, 3 √d).
#[divan::bench(sample_count = 5, sample_size = 1, args = CASES)]
fn billiard_trajectories(bencher: Bencher, case: (&str, f64)) {
    let pr = load(case.0);
    let sys = hyperstat::stability::assemble_at(&pr.packing, &pr.network, None);
    let p = sparse(&pr, &sys, case.1);
    let b = billiard::Billiard::new(&p, billiard::BilliardParams::default(), 60, 1).unwrap();
    let mut c = billiard::Chain::start(&b, 1, 0);
    bencher.counter(ItemsCount::new(20usize)).bench_local(|| {
        for _ in 0..20 {
            c.sweep(&b);
        }
    });
}

/// One reflection's pass over nf facets ([`hyperstat::ensemble::scan`]), its data in cache:
/// 800 facets (the 200-grain box) and 6672 (the 1681-grain box). Divan counts facets.
#[divan::bench(sample_count = 20, args = [800usize, 6672])]
fn billiard_facet_pass(bencher: Bencher, nf: usize) {
    let mut rng = hyperstat::rng::Rng::new(3);
    let mut s: Vec<f64> = (0..nf).map(|_| rng.uniform()).collect();
    let mut r: Vec<f64> = (0..nf).map(|_| rng.normal()).collect();
    let g: Vec<f64> = (0..nf).map(|_| 1e-3 * rng.normal()).collect();
    bencher.counter(ItemsCount::new(nf)).bench_local(|| {
        divan::black_box(hyperstat::ensemble::scan::step_and_scan(
            &mut s, &mut r, &g, 1e-3, 1e-3,
        ))
    });
}
