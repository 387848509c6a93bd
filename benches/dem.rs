//! DEM particle-steps per second (`cargo bench --bench dem`): the seed's 1681-disk drop (test 1,
//! μ = 10⁶) from 20 000 steps in, and a dense rolling-deposition packing resettling (the regime
//! of the μ ladder) at 1681 and 10⁴ disks with 1 and 2 threads. Divan reports items (particle
//! steps) per second. Side by side with the LAMMPS peer: see the README.

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use divan::counter::ItemsCount;
use divan::Bencher;
use hyperstat::dem::{force::Law, initial, params::DemParams, State};

mod common;

fn main() {
    divan::main();
}

/// 2000 steps of the 1681-disk drop (test 1, μ = 10⁶) from 20 000 steps in.
#[divan::bench(sample_count = 5, sample_size = 1, args = [1, 2])]
fn drop_1681_2000_steps(bencher: Bencher, threads: usize) {
    let p = DemParams::preset(1, 1e6).unwrap();
    let mut s = initial(1681, 0.01, 1e-4, 1.5e-4, 12345, p);
    s.threads = threads;
    let law = Law::of(&s.params);
    for _ in 0..20_000 {
        s.step(&law);
    }
    bencher
        .counter(ItemsCount::new(2000usize * 1681))
        .bench_local(|| {
            for _ in 0..2000 {
                s.step(&law);
            }
        });
}

fn dense(n: usize, threads: usize) -> State {
    let p = DemParams::preset(1, 0.5).unwrap();
    let mut s = State::from_packing(common::deposition(n), p).unwrap();
    s.threads = threads;
    s
}

/// 1000 steps of a dense packing of N disks resettling, with 1 or 2 threads.
#[divan::bench(sample_count = 5, sample_size = 1, consts = [1681, 10_000], args = [1, 2])]
fn dense_1000_steps<const N: usize>(bencher: Bencher, threads: usize) {
    let mut s = dense(N, threads);
    let law = Law::of(&s.params);
    for _ in 0..200 {
        s.step(&law);
    }
    bencher
        .counter(ItemsCount::new(1000usize * N))
        .bench_local(|| {
            for _ in 0..1000 {
                s.step(&law);
            }
        });
}

/// `jam` in a periodic cell: 2000 steps of the compression phase from the random start, at 1681
/// and 10⁴ disks (μ = 0.1, p = 10 N/m; one thread). `run_until` stops at the step cap.
#[divan::bench(sample_count = 5, sample_size = 1, args = [1681, 10_000])]
fn jam_compression_2000_steps(bencher: Bencher, n: usize) {
    use hyperstat::dem::jam::{Jam, JamParams};
    bencher
        .counter(ItemsCount::new(2000usize * n))
        .with_inputs(|| Jam::new(JamParams::new(n, 10.0, 0.1, 1, 1)).unwrap())
        .bench_local_values(|mut j| {
            j.run_until(2000, 0, |_| {});
            j
        });
}
