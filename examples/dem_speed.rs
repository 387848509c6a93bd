//! Particle-steps per second of the DEM, with T threads: the seed's drop (test 1, μ = 10⁶) of N
//! disks from the lattice (`drop`), or a dense rolling-deposition packing of N disks resettling
//! (`dense`, the regime of the μ ladder), or the same packing with its disks in a random order
//! (`shuffled`: what a file whose grain order does not follow space costs), or that shuffled
//! packing stored in space order (`sorted`: `settle --order space`).
//! `cargo run --release --example dem_speed -- [steps] [threads] [disks] [drop|dense|shuffled|sorted]` (defaults
//! 50 000 steps, 1 thread, 1681 disks, drop).

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use hyperstat::dem::{initial, params::DemParams, settle, State};
use hyperstat::scene::generate;

fn main() {
    let arg = |k: usize, d: u64| -> u64 {
        std::env::args()
            .nth(k)
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (steps, threads, n) = (arg(1, 50_000), arg(2, 1) as usize, arg(3, 1681) as usize);
    let p = DemParams::preset(1, 1e6).unwrap();
    let mode = std::env::args().nth(4).unwrap_or_else(|| "drop".into());
    let width = 0.01 * (n as f64 / 1681.0).sqrt();
    let mut s = if ["dense", "shuffled", "sorted"].contains(&mode.as_str()) {
        let mut pk = generate::deposition(&generate::DepositionParams::square(n, 3));
        if mode != "dense" {
            // Fisher–Yates with a fixed seed.
            let mut rng = hyperstat::rng::Rng::new(7);
            for i in (1..pk.disks.len()).rev() {
                let j = rng.below(i as u64 + 1) as usize;
                pk.disks.swap(i, j);
            }
        }
        let order = if mode == "sorted" {
            hyperstat::dem::GrainOrder::Space
        } else {
            hyperstat::dem::GrainOrder::File
        };
        State::from_packing_in(&pk, p, order).expect("a box")
    } else {
        initial(n, width, 1e-4, 1.5e-4, 12345, p)
    };
    s.threads = threads;
    let r = settle(&mut s, steps, 0, |_| std::ops::ControlFlow::Continue(()));
    println!(
        "{mode}: {} steps of {n} disks, {threads} thread(s): {:.3} s, {:.3e} particle-steps/s, E* = {:.3e}, pairs listed {}, hash {:#x}",
        r.steps,
        r.wall_time_s,
        r.particle_steps_per_s,
        r.e_star_mean,
        s.pairs.len(),
        s.hash()
    );
}
