//! `hyperstat jam`: one packing compressed in a periodic cell (the physics is in
//! `hyperstat::dem::jam`).

use hyperstat::dem::jam::{Jam, JamParams, Phase, Relax};
use hyperstat::dem::jam_sweep::Start;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `jam`.
#[derive(clap::Args)]
pub struct JamArgs {
    /// Number of disks.
    #[arg(long, default_value_t = 500)]
    pub grains: usize,
    /// Sliding friction μ.
    #[arg(long)]
    pub mu: f64,
    /// Target pressure p in N/m (the 2D pressure, force per length; p/kⁿ is reported).
    #[arg(long)]
    pub pressure: f64,
    /// Rolling friction μ_r (default 0: no rolling resistance).
    #[arg(long, default_value_t = 0.0)]
    pub mu_roll: f64,
    /// Stiffness preset (1–15, the seed's Table 1).
    #[arg(long, default_value_t = 1)]
    pub test: u32,
    /// Seed of the random initial placement.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The 1 : 1.4 bidisperse mixture (r = 0.1 mm and 0.14 mm, half each) instead of radii
    /// U[0.1, 0.15] mm.
    #[arg(long)]
    pub bidisperse: bool,
    /// Relative pressure tolerance of the barostat phase.
    #[arg(long, default_value_t = 0.01)]
    pub p_tol: f64,
    /// ⟨E*⟩ that ends the final relaxation.
    #[arg(long, default_value_t = 1e-14)]
    pub e_tol: f64,
    /// Step limit of the whole run.
    #[arg(long, default_value_t = 20_000_000)]
    pub max_steps: u64,
    /// Output packing (native JSON: the periodic cell, the contacts with their forces).
    #[arg(long)]
    pub out: PathBuf,
    /// Threads of the force evaluation (any count gives the same bits).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Relaxation: `damped` (background viscous damping) or `fire` (the FIRE minimiser of
    /// Bitzek et al. 2006, the jamming literature's).
    #[arg(long, value_parser = super::named::<Relax>(Relax::NAMES), default_value = "damped")]
    pub relax: Relax,
    /// FIRE's largest step in units of the contact law's Δt.
    #[arg(long, default_value_t = hyperstat::dem::jam::FIRE_DT_MAX)]
    pub fire_dt_max: f64,
}

/// Run `jam`.
pub fn run(a: JamArgs) -> anyhow::Result<ExitCode> {
    let mut p = JamParams::new(a.grains, a.pressure, a.mu, a.test, a.seed);
    p.mu_roll = a.mu_roll;
    p.bidisperse = a.bidisperse;
    p.p_tol = a.p_tol;
    p.e_tol = a.e_tol;
    p.max_steps = a.max_steps;
    p.relax = a.relax;
    p.fire_dt_max = a.fire_dt_max;
    hyperstat::dem::check_threads(a.threads)?;
    let mut jam = Jam::new(p)?;
    jam.threads = a.threads;
    let t0 = std::time::Instant::now();
    let mut last = std::time::Instant::now();
    let out = jam.run(1000, |j| {
        if last.elapsed().as_secs_f64() > 2.0 {
            note!(
                "  step {} ({:?}): P = {:.4e} N/m, φ = {:.4}, ⟨E*⟩ = {:.2e}",
                j.step,
                j.phase,
                j.p,
                j.phi(),
                j.mean_e
            );
            last = std::time::Instant::now();
        }
    });
    let wall = t0.elapsed().as_secs_f64();
    let meta = serde_json::json!({
        "generator": "hyperstat jam",
        "jam": p,
        "outcome": out,
        "wall_time_s": wall,
        "dem": p.dem(),
    });
    let mut pk = jam.to_packing(meta);
    pk.source = a.out.display().to_string();
    let sm = hyperstat::dem::jam::summary(&pk, a.mu)?;
    pk.meta["summary"] = serde_json::to_value(&sm)?;
    hyperstat::output::write_atomic(&a.out, &hyperstat::scene::json::to_string(&pk))?;
    outln!(
        "{} after {} steps ({:.4} s of physical time, {:.1} s): P = {:.6e} N/m ({:.4} of the target{}), p/kⁿ = {:.3e}, φ = {:.4}, ⟨E*⟩ = {:.2e}; ⟨Z⟩ = {:.4} over {} grains ({} rattlers), {} contacts, {} fully mobilized (n_m = {:.4}) → {}",
        match out.phase {
            Phase::Done => "jammed",
            _ => "NOT jammed (step limit)",
        },
        out.steps,
        out.physical_time_s,
        wall,
        out.pressure,
        out.pressure_ratio,
        if out.pressure_reached { "" } else { ", OUTSIDE the tolerance" },
        out.pressure_over_kn,
        out.phi,
        out.e_star,
        sm.z,
        sm.grains,
        sm.rattlers,
        sm.contacts,
        sm.mobilized,
        sm.n_m,
        a.out.display()
    );
    Ok(if out.phase == Phase::Done && out.pressure_reached {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Arguments of `jam-sweep`.
#[derive(clap::Args)]
pub struct JamSweepArgs {
    /// Number of disks.
    #[arg(long, default_value_t = 500)]
    pub grains: usize,
    /// A μ ladder at this pressure (N/m).
    #[arg(long, conflicts_with = "pressures")]
    pub pressure: Option<f64>,
    /// The μ values of the ladder, comma-separated (default 10, 3, 1, 0.3, 0.1, 0.03, 0.01,
    /// 0.003, 0.001).
    #[arg(long, value_delimiter = ',', conflicts_with = "pressures")]
    pub mus: Option<Vec<f64>>,
    /// A pressure ladder (N/m, comma-separated) at --mu.
    #[arg(long, value_delimiter = ',', requires = "mu")]
    pub pressures: Option<Vec<f64>>,
    /// Friction of a pressure ladder.
    #[arg(long)]
    pub mu: Option<f64>,
    /// Rolling friction μ_r (default 0).
    #[arg(long, default_value_t = 0.0)]
    pub mu_roll: f64,
    /// Stiffness preset (1–15).
    #[arg(long, default_value_t = 1)]
    pub test: u32,
    /// Seed of the random initial placement.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The 1 : 1.4 bidisperse mixture.
    #[arg(long)]
    pub bidisperse: bool,
    /// Step limit of each stage.
    #[arg(long, default_value_t = 20_000_000)]
    pub max_steps: u64,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the folder's checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Threads of the force evaluation (any count gives the same bits).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Relaxation: `damped` or `fire` (see `jam --help`).
    #[arg(long, value_parser = super::named::<Relax>(Relax::NAMES), default_value = "damped")]
    pub relax: Relax,
    /// Where each stage starts: `fresh` (its own random state from the seed, as the jamming
    /// literature prepares every point) or `previous` (the last stage's state: cheaper, but
    /// history-dependent, and labelled so in every stage file).
    #[arg(long, value_parser = super::named::<Start>(Start::NAMES), default_value = "fresh")]
    pub start: Start,
}

/// Run `jam-sweep`.
pub fn run_sweep(a: JamSweepArgs) -> anyhow::Result<ExitCode> {
    use hyperstat::dem::jam_sweep::{jam_sweep, JamSweepOptions, JamSweepParams};
    let sp = JamSweepParams::from_options(&JamSweepOptions {
        grains: a.grains,
        pressure: a.pressure,
        mus: a.mus.clone(),
        pressures: a.pressures.clone(),
        mu: a.mu,
        mu_roll: a.mu_roll,
        test: a.test,
        seed: a.seed,
        bidisperse: a.bidisperse,
        max_steps: a.max_steps,
        threads: a.threads,
        relax: a.relax,
        start: a.start,
    })?;
    let t0 = std::time::Instant::now();
    let records = jam_sweep(&a.out, &sp, a.resume, |m| note!("{m}"))?;
    let done = records.len() == sp.stages.len();
    outln!(
        "{} of {} stages in {:.1} s; all jammed: {} → {}",
        records.len(),
        sp.stages.len(),
        t0.elapsed().as_secs_f64(),
        records.iter().all(|r| r.jammed),
        a.out.join("summary.csv").display()
    );
    Ok(if done && records.iter().all(|r| r.jammed) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
