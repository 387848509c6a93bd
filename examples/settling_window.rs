//! Does "settled" mean the same at every stiffness? Take the final state of a sweep (its
//! checkpoint), run it on for a further `T` seconds of physical time (default 28 ms: test 1's
//! 10 000-step window), and report what moved: the largest displacement in units of the smallest
//! radius, the change of ⟨Z⟩ and of the contacts, and ⟨E*⟩ over the run.
//! `cargo run --release --example settling_window -- DIR [T]`

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use hyperstat::dem::{force::Law, sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: settling_window DIR [T]")?;
    let t: f64 = std::env::args()
        .nth(2)
        .map(|v| v.parse())
        .transpose()?
        .unwrap_or(0.028);
    let (mut s, stage) = sweep::checkpoint_state(std::path::Path::new(&dir))?;
    let law = Law::of(&s.params);
    let steps = (t / law.dt).ceil() as u64;
    let (z0, g0, r0, k0) = sweep::coordination(&s)?;
    let x0 = s.x.clone();
    let r_min = s.r.iter().copied().fold(f64::INFINITY, f64::min);
    let mut e_sum = 0.0;
    let mut e_max = 0.0f64;
    let mut samples = 0;
    let t0 = std::time::Instant::now();
    for k in 0..steps {
        s.step(&law);
        if k % 100 == 0 {
            let e = s.e_star();
            e_sum += e;
            e_max = e_max.max(e);
            samples += 1;
        }
    }
    let moved =
        s.x.iter()
            .zip(&x0)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .fold(0.0f64, f64::max);
    let (z1, g1, r1, k1) = sweep::coordination(&s)?;
    println!(
        "{dir} (test {}, stage {stage}, μ = {}): {steps} more steps = {t} s of physical time in {:.1} s; \
         largest displacement {:.3e} r_min; ⟨Z⟩ {z0:.4} → {z1:.4}, contacts {k0} → {k1}, grains {g0} → {g1}, \
         rattlers {r0} → {r1}; ⟨E*⟩ over the run {:.2e} (max {:.2e})",
        s.params.test,
        s.params.mu,
        t0.elapsed().as_secs_f64(),
        moved / r_min,
        e_sum / samples.max(1) as f64,
        e_max
    );
    Ok(())
}
