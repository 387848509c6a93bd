//! Memory estimates of the minimum-cycle-basis methods, the memory the machine has, and the
//! choice `--mcb-method auto` makes from them.
//!
//! Horton's method keeps the basis as dense GF(2) vectors: d cycles of k bits, d = k − g the
//! dimension of the cycle space (the walls one vertex). Measured peak RSS (`/usr/bin/time -v
//! hyperstat analyze gN.json --no-theorems --loops mcb --mcb-method horton`, packings from
//! `hyperstat generate --grains N`), less the same run without the basis (`--no-theorems`):
//!
//! | g | k | d·k/8 (MB) | Horton's extra (MB) | ratio |
//! |---|---|---|---|---|
//! | 10 000 | 19 937 | 24.8 | 34.0 | 1.37 |
//! | 30 000 | 59 887 | 224 | 249 | 1.11 |
//! | 60 000 | 119 852 | 897 | 947 | 1.06 |
//! | 100 000 | 199 803 | 2 493 | 2 750 | 1.10 |
//!
//! so [`horton_bytes`] is 1.25 · d·k/8 above the rest of the analysis, which is about 1 KB per
//! grain (89 MB at 10⁵) plus 16 MB. At 10⁶ grains that is about 310 GB (the run was killed at
//! 24 GB). The planar method (Gomory–Hu of the dual) needs little beyond the faces (2.2 MB more
//! at 10⁴; its time, quadratic, is what limits it); the local method about 1 KB per grain in
//! all (100 MB at 10⁵, 956 MB at 10⁶).
//!
//! Available memory: `MemAvailable` of `/proc/meminfo` (else `sysconf(_SC_AVPHYS_PAGES)`), the
//! smaller with a cgroup v2 limit (`memory.max − memory.current`) when one is set; the
//! environment variable `HYPERSTAT_MEMORY` (bytes) overrides it (a shared machine, tests).

use super::McbMethod;
use crate::error::{Error, Result};

/// Bytes of everything but the basis: the packing, contacts, faces, report (measured about
/// 0.9 KB per grain at 10⁵ grains), with a margin.
fn base_bytes(g: usize) -> f64 {
    16e6 + 1000.0 * g as f64
}

/// Estimated peak bytes of an analysis with Horton's basis at g grains and k contacts.
pub fn horton_bytes(g: usize, k: usize) -> f64 {
    let d = k.saturating_sub(g) as f64;
    base_bytes(g) + 1.25 * d * k as f64 / 8.0
}

/// Estimated peak bytes with the planar method (about 300 bytes per contact beyond the rest).
pub fn planar_bytes(g: usize, k: usize) -> f64 {
    base_bytes(g) + 300.0 * k as f64
}

/// Estimated peak bytes with the local method (about 1 KB per grain in all).
pub fn local_bytes(g: usize, k: usize) -> f64 {
    base_bytes(g) + 100.0 * k as f64
}

/// The estimate of a method (`check` runs all three; `auto` is resolved first).
pub fn estimate(method: McbMethod, g: usize, k: usize) -> f64 {
    match method {
        McbMethod::Horton => horton_bytes(g, k),
        McbMethod::Planar => planar_bytes(g, k),
        McbMethod::Local => local_bytes(g, k),
        McbMethod::Check | McbMethod::Auto => horton_bytes(g, k).max(planar_bytes(g, k)),
    }
}

fn meminfo_available() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn sysconf_available() -> Option<u64> {
    // SAFETY: sysconf reads a system constant; it has no preconditions.
    let (pages, size) = unsafe {
        (
            libc::sysconf(libc::_SC_AVPHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    (pages > 0 && size > 0).then(|| pages as u64 * size as u64)
}

fn cgroup_available() -> Option<u64> {
    let max: u64 = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()?
        .trim()
        .parse()
        .ok()?;
    let cur: u64 = std::fs::read_to_string("/sys/fs/cgroup/memory.current")
        .ok()?
        .trim()
        .parse()
        .ok()?;
    Some(max.saturating_sub(cur))
}

/// The memory available to this process in bytes (see the module docs), `None` when it
/// cannot be read.
pub fn available_bytes() -> Option<u64> {
    if let Some(v) = std::env::var("HYPERSTAT_MEMORY")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
    {
        return Some(v.max(0.0) as u64);
    }
    let sys = meminfo_available().or_else(sysconf_available);
    match (sys, cgroup_available()) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// When the local method declines (see [`resolve`]), auto falls back to Horton while Horton's
/// estimate is at most this fraction of the available memory.
pub const AUTO_FRACTION: f64 = 0.5;

/// From this many grains auto runs the local method; below, Horton (the source paper's method,
/// whose basis the fixtures' reports hold: where lengths tie, the two methods can pick other
/// cycles of the same lengths). The local method is linear in memory and faster than Horton at
/// every size measured (`--mcb-method check` on `hyperstat generate` packings, 2026-12-24:
/// 1.6 against 2.4 ms at 300 grains, 12 against 61 ms at 5000, 130 against 648 ms at 2·10⁴),
/// but below a few thousand grains both take milliseconds.
pub const AUTO_LOCAL_FROM: usize = 2000;

/// The method to run for `method` on a network of g grains and k contacts with `available`
/// bytes: `auto` becomes local from [`AUTO_LOCAL_FROM`] grains, or where Horton's estimate is
/// above [`AUTO_FRACTION`] of the available memory; else Horton. Where the local method
/// declines, [`auto_fallback`] gives Horton. An explicit Horton, planar or check whose estimate
/// exceeds the available memory is refused ([`Error::BadParam`] naming `--mcb-method`; local,
/// linear, is never refused).
pub fn resolve(method: McbMethod, g: usize, k: usize, available: Option<u64>) -> Result<McbMethod> {
    let gb = |b: f64| b / 1e9;
    match (method, available) {
        (McbMethod::Auto, a) => Ok(
            if g >= AUTO_LOCAL_FROM || auto_fallback(g, k, a).is_none() {
                McbMethod::Local
            } else {
                McbMethod::Horton
            },
        ),
        (m @ (McbMethod::Horton | McbMethod::Planar | McbMethod::Check), Some(a))
            if estimate(m, g, k) > a as f64 =>
        {
            Err(Error::BadParam {
            name: "mcb-method",
            reason: format!(
                "--mcb-method {} needs about {:.1} GB at {g} grains and {k} contacts, more than the {:.1} GB available: use --mcb-method local (or auto)",
                crate::names::name_of(&m),
                gb(estimate(m, g, k)),
                gb(a as f64)
            ),
            })
        }
        (m, _) => Ok(m),
    }
}

/// Auto's second choice where the local method declines (a component that is not a cellular
/// sphere or torus, or a torus with a cycle around it shorter than the faces the local method
/// needs): Horton when its estimate is at most [`AUTO_FRACTION`] of the available memory (or
/// the memory is unknown), else none (the analysis then says why, naming `--mcb-method`).
pub fn auto_fallback(g: usize, k: usize, available: Option<u64>) -> Option<McbMethod> {
    available
        .is_none_or(|a| horton_bytes(g, k) <= AUTO_FRACTION * a as f64)
        .then_some(McbMethod::Horton)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The estimate reproduces the measured peaks (module docs) within 25 % above and never
    /// below them, and it puts 10⁶ grains far above this machine's memory.
    #[test]
    fn horton_estimate_covers_the_measured_peaks() {
        for (g, k, peak_mb) in [
            (10_000, 19_937, 49.5),
            (30_000, 59_887, 280.7),
            (60_000, 119_852, 1002.3),
            (99_999, 199_803, 2839.2),
        ] {
            let e = horton_bytes(g, k) / 1e6;
            assert!(
                e >= peak_mb && e <= 1.25 * peak_mb,
                "{g}: {e} MB against {peak_mb}"
            );
        }
        assert!(horton_bytes(1_000_000, 2_000_000) > 2e11);
    }

    /// Auto runs Horton below 2000 grains where it fits in half the memory and the local
    /// method past either; where local declines it falls back to Horton only where Horton fits.
    /// An explicit Horton or planar that does not fit is refused naming the flag.
    #[test]
    fn auto_picks_what_fits_and_an_explicit_method_that_does_not_is_refused() {
        let gb = 1u64 << 30;
        let auto = |g, k, a| resolve(McbMethod::Auto, g, k, a).unwrap();
        assert_eq!(auto(1681, 3472, Some(gb)), McbMethod::Horton);
        assert_eq!(auto(1681, 3472, None), McbMethod::Horton);
        assert_eq!(auto(1681, 3472, Some(1000)), McbMethod::Local);
        assert_eq!(auto(5000, 10_000, Some(gb)), McbMethod::Local);
        assert_eq!(auto(1_000_000, 2_000_000, None), McbMethod::Local);
        assert_eq!(auto_fallback(1681, 3472, Some(gb)), Some(McbMethod::Horton));
        assert_eq!(auto_fallback(1_000_000, 2_000_000, Some(22 * gb)), None);
        assert_eq!(
            auto_fallback(1_000_000, 2_000_000, None),
            Some(McbMethod::Horton)
        );
        let e = resolve(McbMethod::Horton, 1_000_000, 2_000_000, Some(22 * gb)).unwrap_err();
        assert!(e.to_string().contains("--mcb-method horton"), "{e}");
        assert!(resolve(McbMethod::Planar, 1681, 3472, Some(1000)).is_err());
        assert_eq!(
            resolve(McbMethod::Local, 1681, 3472, Some(1000)).unwrap(),
            McbMethod::Local
        );
        assert_eq!(
            resolve(McbMethod::Horton, 1681, 3472, Some(gb)).unwrap(),
            McbMethod::Horton
        );
    }
}
