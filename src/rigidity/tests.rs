//! Rigidity counts derived by hand (each test says how), and the generic property test.

use super::model::{Bond, BondKind, End, Framework, Friction};
use super::*;
use crate::ids::ContactId;

const S3: f64 = 1.732_050_807_568_877_2; // √3 (rounded: the geometry is what it is)

/// A framework from centres, radii (all 1 when empty) and bonds (b = None: the ground, with
/// the unit normal `n` from a to it).
fn fw(
    centres: &[[f64; 2]],
    bonds: &[(u32, Option<u32>, [f64; 2], BondKind)],
    friction: Friction,
) -> Framework {
    let radii = vec![1.0; centres.len()];
    let pinned = bonds.iter().any(|b| b.1.is_none());
    Framework {
        friction,
        mu: Some(if friction == Friction::Frictional {
            0.5
        } else {
            0.0
        }),
        centres: centres.to_vec(),
        radii,
        cell: None,
        bonds: bonds
            .iter()
            .enumerate()
            .map(|(k, &(a, b, n, kind))| Bond {
                contact: ContactId::from(k),
                a,
                b: match b {
                    Some(b) => End::Grain { b, shift: [0, 0] },
                    None => End::Ground { d: n, r_other: 0.0 },
                },
                kind,
            })
            .collect(),
        pinned,
        trivial: if pinned { 0 } else { 3 },
        mobilization: vec![None; bonds.len()],
        sliding_rule: String::new(),
    }
}

fn run(f: &Framework) -> Rigidity {
    analyze_framework(f, &RigidityParams::default(), true)
}

fn pins(pairs: &[(u32, u32)]) -> Vec<(u32, Option<u32>, [f64; 2], BondKind)> {
    pairs
        .iter()
        .map(|&(a, b)| (a, Some(b), [0.0, 0.0], BondKind::Pin))
        .collect()
}

/// Both methods give (floppy, independent, redundant, clusters, largest grains).
fn counts(m: &MethodResult) -> (i64, usize, usize, usize, usize) {
    (
        m.floppy_modes,
        m.independent,
        m.redundant,
        m.clusters,
        m.largest.grains,
    )
}

/// Three mutually touching disks, free: 9 freedoms, 3 pins = 6 bars, 3 trivial motions. The
/// three pins are not collinear, so the triangle is rigid: rank 6, floppy 9 − 6 − 3 = 0, no
/// redundancy, one cluster of 3 grains and 3 contacts.
#[test]
fn triangle_is_one_rigid_cluster_with_no_redundancy() {
    let f = fw(
        &[[0.0, 0.0], [2.0, 0.0], [1.0, S3]],
        &pins(&[(0, 1), (1, 2), (0, 2)]),
        Friction::Frictional,
    );
    let r = run(&f);
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (0, 6, 0, 1, 3));
        assert_eq!(m.largest.contacts, 3);
        assert_eq!(m.grain_cluster, vec![0, 0, 0]);
    }
    assert_eq!(r.exact.unwrap().certificate, Some("generic-bound"));
}

/// A ring of G unit disks on axles (each centre held by two bars to the ground through it:
/// v = 0), touching their neighbours with pins. Then only ω moves, and each contact's tangential
/// bar reads r(ω_a + ω_b) = 0: around the ring ω alternates, which closes for even G (the
/// gears turn: one floppy mode, the alternating rotation) and not for odd G (jammed).
/// Bars 2G (axles) + 2G (pins); the normal bars are implied by the axles (G redundant), and for
/// even G one tangential bar more. The generic count (pebble game) sees G + 1 bodies, 4G
/// bars, rank 3G: rigid for both parities — the even ring's gear mode is the disks' geometry.
#[test]
fn ring_on_axles_turns_for_even_g_and_jams_for_odd_g() {
    for g in 3..=8u32 {
        let centres: Vec<[f64; 2]> = (0..g)
            .map(|i| {
                let t = std::f64::consts::TAU * f64::from(i) / f64::from(g);
                let rad = 1.0 / (std::f64::consts::PI / f64::from(g)).sin();
                [rad * t.cos(), rad * t.sin()]
            })
            .collect();
        let mut bonds = Vec::new();
        for i in 0..g {
            bonds.push((i, None, [1.0, 0.0], BondKind::Sliding));
            bonds.push((i, None, [0.0, 1.0], BondKind::Sliding));
        }
        for i in 0..g {
            bonds.push((i, Some((i + 1) % g), [0.0, 0.0], BondKind::Pin));
        }
        let f = fw(&centres, &bonds, Friction::Frictional);
        let r = run(&f);
        let (p, e) = (r.pebble.unwrap(), r.exact.unwrap());
        let g = g as usize;
        assert_eq!(
            (p.floppy_modes, p.independent, p.redundant),
            (0, 3 * g, g),
            "G = {g}"
        );
        let even = g % 2 == 0;
        assert_eq!(e.floppy_modes, i64::from(even), "G = {g}");
        assert_eq!(e.independent, 3 * g - usize::from(even), "G = {g}");
        assert_eq!(e.redundant, g + usize::from(even), "G = {g}");
        let c = r.compare.unwrap();
        assert_eq!(c.extra_floppy, i64::from(even));
        // The odd ring is rigid with the ground in both; the even ring turns, so its grains
        // are rigid with nothing.
        assert_eq!(p.largest.grains, g);
        assert_eq!(e.largest.grains, if even { 0 } else { g }, "G = {g}");
        assert_eq!(
            e.certificate,
            Some(if even { "rational" } else { "generic-bound" })
        );
    }
}

/// A hexagonal patch of 7 unit disks (one in the middle, 6 around, 12 contacts), free. Made of
/// 6 triangles of pins that share edges, it is rigid: rank 3·7 − 3 = 18 of 24 bars, 6 redundant.
/// Frictionless, the bar–joint framework of 7 joints and 12 bars is a triangulated hexagon:
/// rigid, rank 2·7 − 3 = 11, one redundant bar.
#[test]
fn hexagonal_patch_is_rigid_with_six_redundant_bars_or_one_frictionless() {
    let mut centres = vec![[0.0, 0.0]];
    for i in 0..6 {
        let t = std::f64::consts::TAU * f64::from(i) / 6.0;
        centres.push([2.0 * t.cos(), 2.0 * t.sin()]);
    }
    let mut pairs: Vec<(u32, u32)> = (1..=6).map(|i| (0, i)).collect();
    pairs.extend((1..=6).map(|i| (i, i % 6 + 1)));
    let r = run(&fw(&centres, &pins(&pairs), Friction::Frictional));
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (0, 18, 6, 1, 7));
        assert_eq!(m.cluster_list[0].redundant, 6);
        assert_eq!(m.overconstrained, 12);
    }
    let bars: Vec<_> = pairs
        .iter()
        .map(|&(a, b)| (a, Some(b), [0.0, 0.0], BondKind::Frictionless))
        .collect();
    let r = run(&fw(&centres, &bars, Friction::Frictionless));
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (0, 11, 1, 1, 7));
    }
}

/// Two triangles sharing grain 2 (a bow tie of 5 disks, 6 contacts). Frictional: the shared
/// grain is a rigid body, so the two rigid triangles are one cluster of 5: 15 freedoms −
/// 12 bars − 3 = 0 floppy. Frictionless: the classic bar–joint hinge: 10 − 6 − 3 = 1 floppy
/// mode, two clusters of 3 joints sharing the hinge joint. And two triangles joined through a
/// grain X that touches one disk of each: 7 bodies, 8 pins = 16 bars, 21 − 16 − 3 = 2 floppy
/// (X rolls on each), two clusters of 3, X in neither.
#[test]
fn two_clusters_joined_at_one_grain() {
    let c = [
        [0.0, 0.0],
        [2.0, 0.0],
        [1.0, S3],
        [2.0, 2.0 * S3],
        [0.0, 2.0 * S3],
    ];
    let pairs = [(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4)];
    let r = run(&fw(&c, &pins(&pairs), Friction::Frictional));
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (0, 12, 0, 1, 5));
    }
    let bars: Vec<_> = pairs
        .iter()
        .map(|&(a, b)| (a, Some(b), [0.0, 0.0], BondKind::Frictionless))
        .collect();
    let r = run(&fw(&c, &bars, Friction::Frictionless));
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (1, 6, 0, 2, 3));
        assert_eq!(m.contact_cluster, vec![0, 0, 0, 1, 1, 1]);
    }
    assert!(r.compare.unwrap().clusters_agree);
    // Through a hinge grain X (index 6) touching grain 1 of the first and grain 3 of the second.
    let c2 = [
        [0.0, 0.0],
        [2.0, 0.0],
        [1.0, S3],
        [6.0, 0.0],
        [8.0, 0.0],
        [7.0, S3],
        [4.0, 0.0],
    ];
    let pairs2 = [
        (0, 1),
        (1, 2),
        (0, 2),
        (3, 4),
        (4, 5),
        (3, 5),
        (1, 6),
        (6, 3),
    ];
    let r = run(&fw(&c2, &pins(&pairs2), Friction::Frictional));
    for m in [r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap()] {
        assert_eq!(counts(m), (2, 16, 0, 2, 3));
        assert_eq!(m.grain_cluster[6], -1);
        assert_eq!(&m.contact_cluster[6..], &[-1, -1]);
    }
}

/// Three unit disks in a line between two walls (x = 0 and x = 6), all pins: 9 freedoms, 8
/// bars. Generically 8 are independent (1 floppy mode), but the four normal bars are all
/// horizontal: v₁ₓ = 0, v₂ₓ = v₁ₓ, v₃ₓ = v₂ₓ, v₃ₓ = 0 have rank 3, so the line carries a
/// self-stress (the compression along it) and the geometry has one floppy mode more: rank 7,
/// floppy 2, redundant 1, and the four contacts on the line are over-constrained only exactly.
#[test]
fn collinear_disks_between_walls_have_one_floppy_mode_more_than_the_count() {
    let c = [[1.0, 1.0], [3.0, 1.0], [5.0, 1.0]];
    let bonds = vec![
        (0, None, [-1.0, 0.0], BondKind::Pin),
        (0, Some(1), [0.0, 0.0], BondKind::Pin),
        (1, Some(2), [0.0, 0.0], BondKind::Pin),
        (2, None, [1.0, 0.0], BondKind::Pin),
    ];
    let r = run(&fw(&c, &bonds, Friction::Frictional));
    let (p, e) = (r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap());
    assert_eq!((p.floppy_modes, p.independent, p.redundant), (1, 8, 0));
    assert_eq!((e.floppy_modes, e.independent, e.redundant), (2, 7, 1));
    assert_eq!(p.overconstrained, 0);
    assert_eq!(e.overconstrained, 4);
    assert_eq!(e.certificate, Some("rational"));
    let cmp = r.compare.unwrap();
    assert_eq!((cmp.extra_floppy, cmp.special_count), (1, 4));
    // Moved off the line by a little, the geometry is generic again.
    let c = [[1.0, 1.0], [3.0, 1.01], [5.0, 1.0]];
    let r = run(&fw(&c, &bonds, Friction::Frictional));
    assert_eq!(r.exact.unwrap().floppy_modes, 1);
}

/// A grain whose contacts all slide has only normal bars, which all pass through its centre:
/// its rotation is free whatever the count says. A disk held by three sliding contacts to the
/// ground: the count sees 3 bars on one body (rigid), the geometry 1 floppy mode (ω).
#[test]
fn a_grain_whose_contacts_all_slide_spins_freely() {
    let c = [[0.0, 0.0]];
    let bonds = vec![
        (0, None, [1.0, 0.0], BondKind::Sliding),
        (0, None, [0.0, 1.0], BondKind::Sliding),
        (0, None, [-0.6, -0.8], BondKind::Sliding),
    ];
    let r = run(&fw(&c, &bonds, Friction::Frictional));
    assert_eq!(r.pebble.unwrap().floppy_modes, 0);
    let e = r.exact.unwrap();
    assert_eq!((e.floppy_modes, e.independent, e.redundant), (1, 2, 1));
}

/// A jittered triangular lattice patch of about `n` unit disks (neighbour spacing 2, jitter
/// ±`jit`), its nearest-neighbour contacts kept with probability `keep`, the bottom row on the
/// floor (pinned) when `floor`. Every contact a pin (frictional) or a bar (frictionless).
pub(crate) fn lattice(
    n: usize,
    keep: f64,
    jit: f64,
    floor: bool,
    friction: Friction,
    seed: u64,
) -> Framework {
    let mut rng = crate::rng::Rng::new(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    let idx = |i: usize, j: usize| (j * side + i) as u32;
    let mut centres = Vec::new();
    for j in 0..side {
        for i in 0..side {
            let x = 2.0 * i as f64 + if j % 2 == 1 { 1.0 } else { 0.0 };
            let y = S3 * j as f64;
            centres.push([x + rng.range(-jit, jit), y + rng.range(-jit, jit)]);
        }
    }
    let kind = match friction {
        Friction::Frictional => BondKind::Pin,
        Friction::Frictionless => BondKind::Frictionless,
    };
    let mut bonds = Vec::new();
    for j in 0..side {
        for i in 0..side {
            let mut nb = vec![];
            if i + 1 < side {
                nb.push(idx(i + 1, j));
            }
            if j + 1 < side {
                let odd = j % 2 == 1;
                nb.push(idx(i, j + 1));
                if odd && i + 1 < side {
                    nb.push(idx(i + 1, j + 1));
                }
                if !odd && i > 0 {
                    nb.push(idx(i - 1, j + 1));
                }
            }
            for b in nb {
                if rng.uniform() < keep {
                    bonds.push((idx(i, j), Some(b), [0.0, 0.0], kind));
                }
            }
            if floor && j == 0 {
                // In a generic direction: a flat floor's parallel bars are special (a
                // frictionless packing on it slides sideways).
                bonds.push((idx(i, j), None, [rng.range(-0.5, 0.5), -1.0], kind));
            }
        }
    }
    fw(&centres, &bonds, friction)
}

/// On generic networks (jittered lattices, 10² to 10⁴ grains, mean contact numbers from
/// floppy to over-constrained) the exact rank equals the pebble game's count and the exact
/// clusters are the pebble game's components.
#[test]
fn pebble_count_equals_exact_rank_on_generic_networks() {
    let mut cases = 0;
    let mut bounds = 0;
    for (seed, &(n, keep, floor, friction)) in [
        (100, 0.9, true, Friction::Frictional),
        (100, 0.6, false, Friction::Frictional),
        (400, 0.55, true, Friction::Frictional),
        (400, 0.75, true, Friction::Frictionless),
        (900, 0.5, false, Friction::Frictional),
        (900, 0.68, false, Friction::Frictionless),
        (2500, 0.52, true, Friction::Frictional),
        (10_000, 0.5, true, Friction::Frictional),
    ]
    .iter()
    .enumerate()
    {
        let f = lattice(n, keep, 0.05, floor, friction, seed as u64 + 1);
        let r = run(&f);
        let (p, e) = (r.pebble.as_ref().unwrap(), r.exact.as_ref().unwrap());
        assert_eq!(p.independent, e.independent, "n={n} keep={keep}");
        assert_eq!(p.floppy_modes, e.floppy_modes);
        assert_eq!(e.certificate, Some("generic-bound"));
        let c = r.compare.as_ref().unwrap();
        assert!(c.clusters_agree, "n={n} keep={keep}: {c:?}");
        assert_eq!(c.special_count, 0, "n={n} keep={keep}");
        assert_eq!(p.histogram, e.histogram);
        // The game's over-constrained contacts hold the exact ones (equal them unless flagged
        // a bound).
        for (k, (&ps, &es)) in p
            .contact_stressed
            .iter()
            .zip(&e.contact_stressed)
            .enumerate()
        {
            assert!(
                ps || !es,
                "n={n}: contact {k} stressed exactly, not by the game"
            );
            assert!(p.overconstrained_is_bound || ps == es, "n={n}: contact {k}");
        }
        bounds += usize::from(p.overconstrained_is_bound);
        cases += 1;
    }
    assert_eq!(cases, 8);
    eprintln!("{bounds} of {cases} networks with the stressed contacts as a bound");
}

/// The analysis is deterministic: the same framework gives the same labels, twice.
#[test]
fn rigidity_is_deterministic() {
    let f = lattice(900, 0.55, 0.05, true, Friction::Frictional, 7);
    let (a, b) = (run(&f), run(&f));
    let strip = |mut r: Rigidity| {
        for m in [r.pebble.as_mut(), r.exact.as_mut()].into_iter().flatten() {
            m.ms = 0.0;
        }
        r
    };
    assert_eq!(strip(a), strip(b));
}
