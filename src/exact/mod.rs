//! Exact arithmetic: integer matrices, ranks and null vectors modulo large primes, Bareiss
//! determinants, and null vectors certified over ℚ.
//!
//! Every matrix here is an integer matrix. The torque matrix A₃ has entries r_i; dividing row i
//! by r_i (an exact operation that changes neither rank nor null space) leaves the unsigned
//! incidence matrix, and loop rows are ±1, so the augmented system is a {0, ±1} matrix.
//!
//! Certificates: full rank modulo a prime p proves full rank over ℚ (a nonzero minor mod p is
//! nonzero). A rank deficiency mod p could be an accident of p (p divides every maximal minor), so
//! it is confirmed by a second prime and, for a null vector, by reconstructing it over ℚ and
//! checking `M v = 0` in exact integer arithmetic.

pub mod bareiss;
pub mod dissection;
pub mod lesson;
pub mod modp;
pub mod rational;
pub mod reconstruct;
pub mod ring;
pub mod sparse;

pub use sparse::{Echelon, Halves, IntMatrix};
