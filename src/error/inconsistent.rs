//! What is wrong with a DEM checkpoint that parsed as JSON but cannot be resumed from: the
//! `validate` of a settling state ([`crate::dem::State`]), a jamming run ([`crate::dem::jam::Jam`])
//! and a μ-ladder sweep's checkpoint ([`crate::dem::sweep`]). It lives beside the error it is
//! the reason of ([`super::Error::InconsistentCheckpoint`]), so that the error module needs no
//! DEM type (`crate::dem::Inconsistent` is the same type). A value for each check, with what failed;
//! its `Display` is the message the command line prints after `inconsistent checkpoint:`.

use super::Error;

/// Why a checkpoint read back is inconsistent.
#[derive(Debug, thiserror::Error)]
pub enum Inconsistent {
    /// A per-grain vector (`ids`, `x`, `v`, …) without one entry per grain.
    #[error("`{name}` has {len} entries for {grains} grains")]
    Length {
        /// The vector's name.
        name: &'static str,
        /// Its number of entries.
        len: usize,
        /// Number of grains.
        grains: usize,
    },
    /// The run's parameters do not validate.
    #[error("`params`: {0}")]
    Params(Box<Error>),
    /// The box width (m) is not finite and positive.
    #[error("`width` = {0}")]
    Width(f64),
    /// `r`: a radius is not finite and positive.
    #[error("`r`: a radius is not finite and positive")]
    Radius,
    /// A position, velocity or force is not finite.
    #[error("a position, velocity or force is not finite")]
    Motion,
    /// A spin or torque is not finite.
    #[error("a spin or torque is not finite")]
    Spin,
    /// Contact pairs must be sorted with i < j < grains.
    #[error("`pairs`: pair ({i}, {j}) out of order or range")]
    PairOrder {
        /// First grain of the pair.
        i: u32,
        /// Second grain of the pair.
        j: u32,
    },
    /// A pair with a non-finite tangential or rolling history or last force.
    #[error("`pairs`: pair ({i}, {j}) has a non-finite history")]
    PairHistory {
        /// First grain of the pair.
        i: u32,
        /// Second grain of the pair.
        j: u32,
    },
    /// `e_samples`: more samples than the window, or one not finite.
    #[error("`e_samples`: more samples than the window, or not finite")]
    EnergySamples,
    /// `step` exceeds `total_steps`.
    #[error("`step` {step} > `total_steps` {total}")]
    Step {
        /// Steps taken in this stage.
        step: u64,
        /// Steps taken in total.
        total: u64,
    },
    /// The thread count is out of range.
    #[error("{0}")]
    Threads(Box<Error>),
    /// A jamming run: radii for another number of grains.
    #[error("{radii} radii for {grains} grains")]
    Radii {
        /// Number of radii.
        radii: usize,
        /// Number of grains.
        grains: usize,
    },
    /// A jamming run: the cell side (m) is not finite and positive.
    #[error("`l` = {0}")]
    Cell(f64),
    /// A jamming run: a position lies outside the cell.
    #[error("a position lies outside the cell")]
    OutsideCell,
    /// A jamming run: the pressure or a window sum is not finite.
    #[error("the pressure or a window sum is not finite")]
    Window,
    /// FIRE's time step must be positive and its mixing α in [0, 1].
    #[error("`fire`: Δt = {dt}, α = {alpha}")]
    Fire {
        /// FIRE's time step (s).
        dt: f64,
        /// FIRE's mixing α.
        alpha: f64,
    },
    /// A sweep checkpoint: the sweep's parameters do not validate.
    #[error("field `params`: {0}")]
    SweepParams(Box<Error>),
    /// A sweep checkpoint: the current stage is past the end of the ladder.
    #[error("field `stage`: {stage} but the ladder has {stages} stages")]
    Stage {
        /// The checkpoint's stage (stages finished).
        stage: usize,
        /// Stages in the ladder.
        stages: usize,
    },
    /// A sweep checkpoint: the records do not match the finished stages.
    #[error("field `records`: {records} records for {stage} finished stages")]
    Records {
        /// Records in the checkpoint.
        records: usize,
        /// Stages finished.
        stage: usize,
    },
    /// A sweep checkpoint: the settling state has another number of grains.
    #[error("field `state`: {grains} grains, but the sweep has {expected}")]
    StateGrains {
        /// Grains in the state.
        grains: usize,
        /// Grains of the sweep.
        expected: usize,
    },
    /// A sweep checkpoint: the stage's physical time is not finite and non-negative.
    #[error("field `stage_time`: {0}")]
    StageTime(f64),
    /// A sweep checkpoint whose settling state is inconsistent.
    #[error("field `state`: {0}")]
    State(Box<Inconsistent>),
}
