//! `hyperstat settle` and `hyperstat sweep`.

use hyperstat::dem::params::DemParams;
use hyperstat::dem::sweep::{self, SweepParams};
use hyperstat::dem::{settle, State};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `settle`.
#[derive(clap::Args)]
pub struct SettleArgs {
    /// Start from this packing (at rest). Without one: the seed's scene, dropped from a lattice.
    pub file: Option<PathBuf>,
    /// Stiffness preset (1–15, the seed's Table 1).
    #[arg(long, default_value_t = 1)]
    pub test: u32,
    /// Friction coefficient μ (the rolling limit μ_r is μ too unless --mu-roll).
    #[arg(long, default_value_t = 1e6)]
    pub mu: f64,
    /// Rolling friction coefficient μ_r.
    #[arg(long)]
    pub mu_roll: Option<f64>,
    /// Number of disks of the generated scene.
    #[arg(long, default_value_t = 1681)]
    pub n: usize,
    /// Seed of the generated scene.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Threads for the pair forces (the same bits for any count).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Stop unsettled after N steps. Given alone, N is the limit; with --max-time, the larger
    /// of N steps and that physical time; with neither, the larger of 3000000 steps and 0.2 s.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Physical time (s) a stage may run at least (a stiff preset's Δt is small: a fixed step
    /// count would stop it while its disks are still falling): the limit is the larger of
    /// --max-steps (default 3000000) and this many steps. Default 0.2, unless --max-steps is
    /// given alone.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Settling tolerance on ⟨E*⟩.
    #[arg(long, default_value_t = 1e-8)]
    pub e_tol: f64,
    /// Output packing (JSON with contacts and forces).
    #[arg(long, default_value = "settled.json")]
    pub out: PathBuf,
    /// Order the DEM stores the file's grains in: `file` (as given: the bits of earlier runs)
    /// or `space` (bands from the bottom up, by x within a band: faster when the file's order
    /// does not follow space: 1.4x at 10^6 shuffled disks on one thread, 2.5x on two; the same
    /// physics, other rounding). The
    /// output lists the grains in that order, with their ids.
    #[arg(long, value_enum, default_value_t = Order::File)]
    pub order: Order,
}

/// `--order` of `settle`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Order {
    File,
    Space,
}

fn params(test: u32, mu: f64) -> anyhow::Result<DemParams> {
    hyperstat::error::in_range("mu", mu, 0.0, 1e12)?;
    DemParams::preset(test, mu).ok_or_else(|| {
        hyperstat::Error::BadParam {
            name: "test",
            reason: format!("stiffness presets are 1 to 15, got {test}"),
        }
        .into()
    })
}

/// Run `settle`.
pub fn run_settle(a: SettleArgs) -> anyhow::Result<ExitCode> {
    let mut p = params(a.test, a.mu)?;
    p.mu_roll = a.mu_roll.unwrap_or(a.mu);
    p.e_tol = a.e_tol;
    p.validate()?;
    hyperstat::dem::check_threads(a.threads)?;
    if a.file.is_none() {
        hyperstat::dem::check_grains(a.n)?;
    }
    let mut state: State = match &a.file {
        Some(f) => {
            let (pk, _) = hyperstat::scene::load(f, None, &Default::default())?;
            let order = match a.order {
                Order::File => hyperstat::dem::GrainOrder::File,
                Order::Space => hyperstat::dem::GrainOrder::Space,
            };
            State::from_packing_in(&pk, p, order).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: only a packing in a box can be settled (not a periodic cell, an open plane, segment walls or fixed grains)",
                    f.display()
                )
            })?
        }
        None => hyperstat::dem::seed_scene(a.n, a.seed, p),
    };
    state.threads = a.threads;
    let t0 = std::time::Instant::now();
    let mut last = std::time::Instant::now();
    let limit = state.params.step_limit_given(a.max_steps, a.max_time)?;
    let r = settle(&mut state, limit, 20_000, |s| {
        if last.elapsed().as_secs_f64() > 2.0 {
            note!(
                "  step {} ({:.2e} particle-steps/s), E* = {:.3e}",
                s.step,
                s.step as f64 * s.len() as f64 / t0.elapsed().as_secs_f64(),
                s.e_star()
            );
            last = std::time::Instant::now();
        }
        std::ops::ControlFlow::Continue(())
    });
    let (z, g, ratt, k) = sweep::coordination(&state)?;
    let meta = hyperstat::dem::settle_meta("hyperstat settle", a.seed, limit, &r, &state);
    let mut pk = state.to_packing(meta);
    pk.source = a.out.display().to_string();
    std::fs::write(&a.out, hyperstat::scene::json::to_string(&pk)).map_err(|source| {
        hyperstat::Error::Write {
            file: a.out.display().to_string(),
            source,
        }
    })?;
    outln!(
        "{} after {} steps ({:.4} s of physical time, {:.1} s, {:.3e} particle-steps/s): ⟨Z⟩ = {z:.4} over {g} grains, {k} contacts, {ratt} rattlers, fill height {:.3} mm → {}",
        if r.settled { "settled" } else { "NOT settled (step limit)" },
        r.steps,
        r.steps as f64 * state.params.dt(),
        r.wall_time_s,
        r.particle_steps_per_s,
        pk.fill_height() * 1e3,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Stiffness preset (1–15).
    #[arg(long, default_value_t = 1)]
    pub test: u32,
    /// Output folder (default out/test-NN).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue a killed run from its checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// A small scene (300 disks, 4.2 mm box, looser tolerance 1e-6): minutes, not tens of minutes.
    #[arg(long)]
    pub quick: bool,
    /// Number of disks (default 1681).
    #[arg(long)]
    pub n: Option<usize>,
    /// Seed of the initial lattice.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Steps at most per stage (the larger of this and --max-time of physical time).
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Physical time (s) a stage may run at least.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Threads for the pair forces.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Only the first K stages of the ladder.
    #[arg(long)]
    pub stages: Option<usize>,
}

/// Run `sweep`.
pub fn run_sweep(a: SweepArgs) -> anyhow::Result<ExitCode> {
    params(a.test, 1.0)?;
    let sp = SweepParams::with_options(
        a.test,
        &sweep::SweepOptions {
            quick: a.quick,
            n: a.n,
            max_steps: a.max_steps,
            max_time: a.max_time,
            stages: a.stages,
            seed: a.seed,
            threads: a.threads,
        },
    );
    let dir = a
        .out
        .unwrap_or_else(|| PathBuf::from(format!("out/test-{:02}", a.test)));
    note!("sweep: test {} ({} disks, {} stages) in {}; each stage settles until ⟨E*⟩ < {:e} or the larger of {} steps and {} s of physical time", a.test, sp.n, sp.ladder.len(), dir.display(), sp.e_tol, sp.max_steps, sp.max_time);
    let t0 = std::time::Instant::now();
    let records = sweep::sweep(&dir, &sp, a.resume, |m| {
        note!("{m}");
        std::ops::ControlFlow::Continue(())
    })?;
    outln!(
        "sweep test {}: {} stages in {:.1} s; summary in {}",
        a.test,
        records.len(),
        t0.elapsed().as_secs_f64(),
        dir.join("summary.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}
