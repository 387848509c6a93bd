//! `hyperstat jam`: one packing compressed in a periodic cell (the physics is in
//! `hyperstat::dem::jam`).

use hyperstat::dem::jam::{Jam, JamParams, Phase};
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
}

/// Run `jam`.
pub fn run(a: JamArgs) -> anyhow::Result<ExitCode> {
    let mut p = JamParams::new(a.grains, a.pressure, a.mu, a.test, a.seed);
    p.mu_roll = a.mu_roll;
    p.bidisperse = a.bidisperse;
    p.p_tol = a.p_tol;
    p.e_tol = a.e_tol;
    p.max_steps = a.max_steps;
    let mut jam = Jam::new(p)?;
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
    std::fs::write(&a.out, hyperstat::scene::json::to_string(&pk)).map_err(|source| {
        hyperstat::Error::Write {
            file: a.out.display().to_string(),
            source,
        }
    })?;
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
