//! # hyperstat
//!
//! Exact and numerical analysis of 2D packings of rigid frictional disks.
//!
//! ## Pipeline
//! Data flows one way:
//! [`scene`] (read and validate a packing; or [`dem`] makes one) → [`contact`] (cell lists,
//! contacts, rattlers, the graph with each boundary body as one vertex) → [`loops`] (faces of the
//! physical embedding and the outer face, minimum cycle basis, Euler) → [`stability`] (A₁, A₂,
//! A₃, the loop rows with their proven-safe drop, moments, the exact theorem checks) →
//! [`exact`] (ranks mod p, Bareiss, exact null vectors) and [`solve`] (floating-point force
//! solves, friction-cone feasibility with Clarabel, every verdict re-checked) → [`stats`] (fits)
//! → [`analyze`] and [`report`] (the JSON report and its text summary). Beside the pipeline:
//! [`params`] (the parameters of an analysis: it gathers the `*Params` of the stages it
//! imports), [`rigidity`] (rigid clusters and floppy modes), [`ensemble`] (the force-network
//! ensemble), [`series`] and [`shard`] (trajectories, job arrays), [`lesson`] and `serve` (the
//! browser lesson), [`draw`] (SVG charts and packings),
//! [`output`] (CSV and atomic files), [`reproduce`] (the seed's protocol), [`names`] (option
//! names without a command-line dependency).

//! ## The stability system
//! A₁ f_n + A₂ f_t = w (2g force equations, w the weights to support), A₃ f_t = 0 (g torque
//! equations; A₃ has r_i where grain i touches contact c, so A₃/r is the unsigned incidence
//! matrix), with |f_t| ≤ μ f_n, f_n ≥ 0. One extra row per loop — α = Σ f_t (odd loops),
//! β = Σ (−1)ⁿ f_t (even loops) — makes the torque system square (k × k after dropping one of the
//! λ faces). With contact moments: A₃ f_t + C M = 0, C the signed incidence, |M| ≤ μ_r R_eff f_n.
//!
//! ## The objects
//! A packing is g disks (centre, radius) held by boundaries: a box of four rigid walls, which
//! count as **one** vertex of the contact graph ("wall"), rigid bodies of segments and fixed
//! grains (one vertex each), or a periodic cell. Its k contacts are the edges (a grain touching
//! two walls has two parallel edges to the wall vertex); its faces are the elementary loops, λ
//! of them. Euler's relation reads `k = g + λ − ε` with ε = 1 on the sphere (a box, the wall
//! vertex on the far side) and ε = 0 on the torus (a cell periodic along both axes); the other
//! cases are in [`loops`].
//! ⟨Z⟩ = 2k/g counts wall contacts in k, as the source paper does.
//!
//! ## Units and signs
//! SI throughout. For a contact of grain `i` with body `j`, `n` points from `i` to `j` and
//! `t` is `n` turned by +90°; the force on `i` is `−f_n n + f_t t` (compression `f_n ≥ 0`) and
//! its torque on `i` is `+r_i f_t` (counter-clockwise positive). See [`scene`].
//!
//! ## Errors and outcomes
//! Bad input is an [`Error`] naming the file and the field. Mathematical outcomes (a
//! disconnected network with `--allow-disconnected`, a failed theorem check) are values in the
//! report.

#![warn(missing_docs)]

pub mod alloc;
pub mod analyze;
pub mod contact;
pub mod dem;
pub mod draw;
pub mod ensemble;
pub mod error;
pub mod exact;
pub mod failure_table;
#[doc(hidden)]
pub mod harness;
pub mod ids;
pub mod lesson;
pub mod loops;
pub mod names;
pub mod output;
pub mod params;
pub mod report;
pub mod reproduce;
pub mod rigidity;
pub mod rng;
pub mod scene;
pub mod series;
#[cfg(feature = "serve")]
pub mod serve;
pub mod shard;
pub mod solve;
pub mod speed_accuracy;
pub mod stability;
pub mod stats;
pub mod verify;

pub use error::{Error, Result};
