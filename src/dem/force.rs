//! The contact law: linear spring–dashpot normal force (no attraction), tangential spring and
//! dashpot with a Coulomb slider, and a rolling spring and dashpot with a Coulomb-like limit
//! (the moment transfer of the modified distinct element method of Iwashita and Oda,
//! J. Eng. Mech. 124 (1998) 285–292).
//!
//! For a pair (i, j), n points from i to j and t = n turned by +90° (the crate's convention).
//! The relative velocity of i with respect to j at the contact is
//! v = (v_i − v_j) + (ω_i r_i + ω_j r_j) t, with v_n = v·n > 0 when approaching.
//! - Normal: F_n = max(0, kⁿ δ + bⁿ v_n), δ the overlap; the force on i is −F_n n.
//! - Tangential: the spring stretch ξ_t (along t, kept across steps) grows by v·t Δt; the trial
//!   force on i is F_t = −kᵗ ξ_t − bᵗ v·t; if |F_t| > μ F_n it is set to ±μ F_n and the spring is
//!   reset to the cone, ξ_t = −F_t / kᵗ. The force on i is F_t t; its torque +r_i F_t on both
//!   grains.
//! - Rolling: the rolling displacement ξ_r grows by R_eff (ω_i − ω_j) Δt, R_eff = r_i r_j/(r_i +
//!   r_j) (r_i for a wall); F_r = −kʳ ξ_r − γʳ R_eff (ω_i − ω_j), capped at μ_r F_n (then
//!   ξ_r = −F_r / kʳ). The moment on i is M = R_eff F_r, on j −M. So the moment scales with
//!   R_eff² per unit relative rotation and is limited to μ_r R_eff F_n: without a limit a rolling
//!   spring could hold any torque, which no contact of two disks can.
//!
//! History (ξ_t, ξ_r) is reset when the contact opens.

use super::params::DemParams;

/// The spring history of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// Tangential spring stretch ξ_t (m), along t.
    pub xi_t: f64,
    /// Rolling displacement ξ_r (m).
    pub xi_r: f64,
}

/// Kinematics of one side of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Side {
    /// Velocity (m/s).
    pub v: [f64; 2],
    /// Angular velocity (rad/s, counter-clockwise positive).
    pub w: f64,
    /// Radius (m).
    pub r: f64,
}

/// The result for grain i (j gets the opposite force and moment, and torque r_j F_t).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on i.
    pub f: [f64; 2],
    /// F_n ≥ 0.
    pub f_n: f64,
    /// F_t along t (on i).
    pub f_t: f64,
    /// Rolling moment on i.
    pub m: f64,
}

/// Damping and stiffness constants used by [`contact`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Law {
    /// Normal stiffness kⁿ (N/m).
    pub kn: f64,
    /// Tangential stiffness kᵗ (N/m).
    pub kt: f64,
    /// Rolling stiffness kʳ (N/m).
    pub kr: f64,
    /// Normal damping bⁿ (N·s/m).
    pub bn: f64,
    /// Tangential damping bᵗ (N·s/m).
    pub bt: f64,
    /// Rolling damping γʳ (N·s/m).
    pub gr: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Rolling friction μ_r.
    pub mu_roll: f64,
    /// Time step Δt (s).
    pub dt: f64,
}

impl Law {
    /// The law of `p`.
    pub fn of(p: &DemParams) -> Law {
        Law {
            kn: p.kn,
            kt: p.kt,
            kr: p.kr,
            bn: p.bn(),
            bt: p.bt(),
            gr: p.br_force(),
            mu: p.mu,
            mu_roll: p.mu_roll,
            dt: p.dt(),
        }
    }
}

/// Marks the path that calls it as unlikely (a call of a `#[cold]` function does: the branch
/// stays a branch), as `std::hint::cold_path` does from Rust 1.95, above the crate's MSRV.
#[cold]
#[inline]
fn cold_path() {}

/// One contact with overlap `delta` > 0 and normal `n` (from i to j). `j = None` is a wall
/// (at rest, infinite mass and radius).
#[inline]
pub fn contact(
    law: &Law,
    delta: f64,
    n: [f64; 2],
    i: Side,
    j: Option<Side>,
    h: &mut History,
) -> PairForce {
    let t = [-n[1], n[0]];
    let (vj, wj, rj) = j.map_or(([0.0, 0.0], 0.0, 0.0), |s| (s.v, s.w, s.r));
    let spin = i.w * i.r + wj * rj;
    let vr = [i.v[0] - vj[0] + spin * t[0], i.v[1] - vj[1] + spin * t[1]];
    let vn = vr[0] * n[0] + vr[1] * n[1];
    let vt = vr[0] * t[0] + vr[1] * t[1];
    let f_n = (law.kn * delta + law.bn * vn).max(0.0);
    h.xi_t += vt * law.dt;
    let mut f_t = -law.kt * h.xi_t - law.bt * vt;
    let cap = law.mu * f_n;
    if f_t.abs() > cap {
        // A branch, not a select: a contact that sticks (every contact at the drop's μ = 10⁶)
        // then skips the division.
        cold_path();
        f_t = cap.copysign(f_t);
        h.xi_t = -f_t / law.kt;
    }
    let r_eff = match j {
        Some(s) => i.r * s.r / (i.r + s.r),
        None => i.r,
    };
    let wrel = i.w - wj;
    h.xi_r += r_eff * wrel * law.dt;
    let mut f_r = -law.kr * h.xi_r - law.gr * r_eff * wrel;
    let rcap = law.mu_roll * f_n;
    if f_r.abs() > rcap {
        cold_path();
        f_r = rcap.copysign(f_r);
        h.xi_r = -f_r / law.kr;
    }
    PairForce {
        f: [-f_n * n[0] + f_t * t[0], -f_n * n[1] + f_t * t[1]],
        f_n,
        f_t,
        m: r_eff * f_r,
    }
}
