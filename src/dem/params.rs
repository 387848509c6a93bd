//! DEM parameters: the seed's stiffness presets, damping, time step, masses.

use serde::{Deserialize, Serialize};

/// The 15 stiffness presets of the seed's Table 1: (kⁿ, kᵗ, kʳ) in N/m.
pub const PRESETS: [(f64, f64, f64); 15] = [
    (1.05e5, 3.50e4, 3.50e2),
    (2.10e5, 7.01e4, 7.01e2),
    (4.20e5, 1.40e5, 1.40e3),
    (8.41e5, 2.80e5, 2.80e3),
    (1.68e6, 5.60e5, 5.60e3),
    (3.36e6, 1.12e6, 1.12e4),
    (6.72e6, 2.24e6, 2.24e4),
    (1.34e7, 4.48e6, 4.48e4),
    (2.69e7, 8.97e6, 8.97e4),
    (5.38e7, 1.79e7, 1.79e5),
    (1.08e8, 3.59e7, 3.59e5),
    (2.15e8, 7.17e7, 7.17e5),
    (8.60e8, 2.87e8, 2.87e6),
    (3.44e9, 1.15e9, 1.15e7),
    (1.38e10, 4.59e9, 4.59e7),
];

/// The μ ladder of a sweep: 20 values from 10⁶ down to 10⁻⁹, denser between 10⁻² and 1 where
/// the packing changes (the seed's steps are not listed).
pub const LADDER: [f64; 20] = [
    1e6, 1e3, 10.0, 3.0, 1.0, 0.6, 0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05, 0.035, 0.025, 0.01, 1e-3,
    1e-5, 1e-7, 1e-9,
];

/// Parameters of the DEM model and of a settling stage (one place, serialised into every output).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemParams {
    /// Stiffness preset (1–15) the springs come from.
    pub test: u32,
    /// Normal spring kⁿ (N/m).
    pub kn: f64,
    /// Tangential spring kᵗ (N/m).
    pub kt: f64,
    /// Rolling spring kʳ (N/m: it acts on the rolling displacement R_eff Δθ, the moment is
    /// R_eff times its force).
    pub kr: f64,
    /// Sliding friction μ (Coulomb: |F_t| ≤ μ F_n).
    pub mu: f64,
    /// Rolling friction coefficient μ_r: the rolling force is capped at μ_r F_n, so the moment
    /// at μ_r R_eff F_n (default: μ_r = μ, as the LAMMPS peer).
    pub mu_roll: f64,
    /// Grain density (kg/m³); disks of unit thickness, m = ρ π r² (1 m), I = ½ m r². Default 2650
    /// (the seed gives neither the density nor disk-or-sphere masses).
    pub density: f64,
    /// Nominal smallest radius R_min (m) of the damping and time-step formulas.
    pub r_min: f64,
    /// Damping ratio factor: bⁿ = ζ √(m_min kⁿ), bᵗ = ζ √(m_min kᵗ), bʳ = ζ R_min √(m_min kʳ);
    /// the seed's ζ = 0.1.
    pub zeta: f64,
    /// Time step Δt = dt_factor √(m_min / kⁿ); the seed's 0.1.
    pub dt_factor: f64,
    /// Gravity (m/s²), pointing down.
    pub gravity: f64,
    /// Tilt of gravity (rad) from the downward vertical towards +x: 0 for the box; a tilt θ turns
    /// the floor into a slope of angle θ (used by the physics tests).
    #[serde(default)]
    pub tilt: f64,
    /// Stage ends when ⟨E*⟩ < e_tol, E* = (KE_trans + KE_rot) / (N m̄ g d̄).
    pub e_tol: f64,
    /// ⟨E*⟩ is averaged over this many steps (sampled every `sample` steps).
    pub e_window: u64,
    /// Sampling interval of E* (steps).
    pub sample: u64,
    /// The stage is not ended before this many steps.
    pub min_steps: u64,
    /// Neighbour-list skin (m): pairs closer than r_i + r_j + skin are listed.
    pub skin: f64,
}

impl DemParams {
    /// The parameters of stiffness preset `test` (1–15) at friction `mu`.
    pub fn preset(test: u32, mu: f64) -> Option<DemParams> {
        let (kn, kt, kr) = *PRESETS.get((test as usize).checked_sub(1)?)?;
        Some(DemParams {
            test,
            kn,
            kt,
            kr,
            mu,
            mu_roll: mu,
            density: 2650.0,
            r_min: 1e-4,
            zeta: 0.1,
            dt_factor: 0.1,
            gravity: 9.81,
            tilt: 0.0,
            e_tol: 1e-8,
            e_window: 10_000,
            sample: 100,
            min_steps: 20_000,
            skin: 5e-5,
        })
    }

    /// Check every parameter: stiffnesses, density, lengths, factors and tolerances finite and
    /// positive (μ, μ_r, the tilt and the damping may be 0), windows consistent.
    pub fn validate(&self) -> crate::error::Result<()> {
        use crate::error::{in_range, in_range_open, require};
        require((1..=15).contains(&self.test), "test", || {
            format!("stiffness presets are 1 to 15, got {}", self.test)
        })?;
        for (name, v) in [("kn", self.kn), ("kt", self.kt), ("kr", self.kr)] {
            in_range_open(name, v, 0.0, 1e30)?;
        }
        in_range("mu", self.mu, 0.0, 1e12)?;
        in_range("mu-roll", self.mu_roll, 0.0, 1e12)?;
        in_range_open("density", self.density, 0.0, 1e30)?;
        in_range_open("r-min", self.r_min, 1e-100, 1e100)?;
        in_range("zeta", self.zeta, 0.0, 1e3)?;
        in_range_open("dt-factor", self.dt_factor, 0.0, 1.0)?;
        in_range("gravity", self.gravity, 0.0, 1e30)?;
        in_range(
            "tilt",
            self.tilt,
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
        )?;
        in_range_open("e-tol", self.e_tol, 0.0, 1e6)?;
        in_range_open("skin", self.skin, 0.0, 1e100)?;
        require(
            self.sample > 0 && self.e_window >= self.sample,
            "e-window",
            || {
                format!(
                    "the E* window ({} steps) must hold at least one sample (every {} steps)",
                    self.e_window, self.sample
                )
            },
        )?;
        Ok(())
    }

    /// The step limit of a stage: the larger of `max_steps` and `max_time` seconds of physical
    /// time. Δt ∝ (kⁿ)^(−1/2), so a fixed step count gives a stiff preset less physical time:
    /// test 15 (kⁿ = 1.38·10¹⁰ N/m, Δt = 7.8 ns) would be cut off after 23 ms at 3·10⁶ steps,
    /// while its disks are still falling; 0.2 s of physical time is 2.6·10⁷ steps there.
    pub fn step_limit(&self, max_steps: u64, max_time: f64) -> u64 {
        let by_time = (max_time / self.dt()).ceil();
        if by_time.is_finite() && by_time > 0.0 {
            max_steps.max(by_time.min(u64::MAX as f64) as u64)
        } else {
            max_steps
        }
    }

    /// The step limit of `settle` from what the user gave: a step count given alone is the
    /// limit; otherwise the larger of the count (default [`super::sweep::DEFAULT_MAX_STEPS`])
    /// and the steps of the physical time (default [`super::sweep::DEFAULT_MAX_TIME`], 0 to
    /// 10⁶ s). The command line's `settle` and Python's `hyperstat.settle` both use it.
    pub fn step_limit_given(
        &self,
        max_steps: Option<u64>,
        max_time: Option<f64>,
    ) -> crate::error::Result<u64> {
        let time = match (max_steps, max_time) {
            (Some(_), None) => 0.0,
            (_, t) => t.unwrap_or(super::sweep::DEFAULT_MAX_TIME),
        };
        crate::error::in_range("max-time", time, 0.0, 1e6)?;
        Ok(self.step_limit(max_steps.unwrap_or(super::sweep::DEFAULT_MAX_STEPS), time))
    }

    /// m_min = ρ π R_min² (kg).
    pub fn m_min(&self) -> f64 {
        self.density * std::f64::consts::PI * self.r_min * self.r_min
    }

    /// Δt (s).
    pub fn dt(&self) -> f64 {
        self.dt_factor * (self.m_min() / self.kn).sqrt()
    }

    /// bⁿ (kg/s).
    pub fn bn(&self) -> f64 {
        self.zeta * (self.m_min() * self.kn).sqrt()
    }

    /// bᵗ (kg/s).
    pub fn bt(&self) -> f64 {
        self.zeta * (self.m_min() * self.kt).sqrt()
    }

    /// The rolling dashpot as a force per rolling velocity, bʳ / R_min = ζ √(m_min kʳ) (kg/s):
    /// the seed's bʳ = ζ R_min √(m_min kʳ) damps a moment, this damps the rolling force.
    pub fn br_force(&self) -> f64 {
        self.zeta * (self.m_min() * self.kr).sqrt()
    }
}
