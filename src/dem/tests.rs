//! Physics and determinism tests of the DEM.

use super::params::DemParams;
use super::*;

fn params(zeta: f64, mu: f64) -> DemParams {
    DemParams {
        zeta,
        ..DemParams::preset(1, mu).unwrap()
    }
}

fn two_disks(p: DemParams, gap: f64, speed: f64) -> State {
    let r = 1e-4;
    let mut s = initial(2, 0.01, r, r, 1, p);
    s.x = vec![[0.004, 0.005], [0.004 + 2.0 * r + gap, 0.005]];
    s.x_build = s.x.clone();
    s.v = vec![[speed / 2.0, 0.0], [-speed / 2.0, 0.0]];
    s
}

/// Without damping and gravity, a head-on elastic collision returns the kinetic energy.
#[test]
fn elastic_collision_conserves_energy() {
    let p = DemParams {
        gravity: 0.0,
        ..params(0.0, 0.5)
    };
    let mut s = two_disks(p, 1e-6, 0.1);
    let e0 = s.kinetic();
    let law = Law::of(&s.params);
    let mut touched = false;
    for _ in 0..20_000 {
        s.step(&law);
        touched |= s.pairs.iter().any(|p| p.touching);
        if touched && !s.pairs.iter().any(|p| p.touching) && s.v[0][0] < 0.0 {
            break;
        }
    }
    assert!(touched);
    let e1 = s.kinetic();
    // Velocity Verlet with Δt = 0.1 √(m/k): the energy error is O(Δt²), about 1e-3 here.
    assert!((e1 / e0 - 1.0).abs() < 2e-3, "E1/E0 = {}", e1 / e0);
    assert!(s.v[0][0] < 0.0 && s.v[1][0] > 0.0, "they bounce");
}

/// With the seed's damping the restitution coefficient is that of the linear spring–dashpot,
/// e = exp(−π ζ' / √(1 − ζ'²)), ζ' = bⁿ / (2 √(m_eff kⁿ)) (to 3 %: the force is cut at zero
/// before the overlap closes, no attraction).
#[test]
fn restitution_matches_the_spring_dashpot() {
    let p = DemParams {
        gravity: 0.0,
        ..params(0.1, 0.5)
    };
    let mut s = two_disks(p, 1e-6, 0.1);
    let v0 = s.v[0][0] - s.v[1][0];
    let law = Law::of(&s.params);
    let mut touched = false;
    for _ in 0..20_000 {
        s.step(&law);
        touched |= s.pairs.iter().any(|p| p.touching);
        if touched && !s.pairs.iter().any(|p| p.touching) {
            break;
        }
    }
    let e = -(s.v[0][0] - s.v[1][0]) / v0;
    let m = s.params.m_min();
    let zeta = s.params.bn() / (2.0 * (m / 2.0 * s.params.kn).sqrt());
    let want = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (e / want - 1.0).abs() < 0.03,
        "e = {e}, spring–dashpot {want}"
    );
}

/// A disk resting on the floor settles to the static overlap m g / kⁿ.
#[test]
fn disk_on_the_floor_settles_to_the_static_overlap() {
    let p = params(0.1, 0.5);
    let mut s = initial(1, 0.01, 1e-4, 1e-4, 1, p);
    s.x = vec![[0.005, 1e-4]];
    s.x_build = s.x.clone();
    let law = Law::of(&s.params);
    for _ in 0..200_000 {
        s.step(&law);
    }
    let overlap = s.r[0] - s.x[0][1];
    let want = s.params.m_min() * 9.81 / s.params.kn;
    assert!(
        (overlap / want - 1.0).abs() < 1e-6,
        "overlap {overlap}, m g / k {want}"
    );
}

/// On a slope of angle θ a disk sticks when tan θ < μ (sliding and, with μ_r = μ, rolling are
/// both held) and runs away when tan θ > μ.
#[test]
fn disk_on_a_slope_sticks_or_slides_according_to_mu() {
    for (tilt, mu, sticks) in [
        (0.2f64, 0.5, true),
        (0.2, 0.1, false),
        (0.6, 0.5, false),
        (0.4, 0.5, true),
    ] {
        let p = DemParams {
            tilt,
            ..params(0.1, mu)
        };
        let mut s = initial(1, 1.0, 1e-4, 1e-4, 1, p);
        let law = Law::of(&s.params);
        s.x = vec![[
            0.5,
            1e-4 - s.params.m_min() * 9.81 * tilt.cos() / s.params.kn,
        ]];
        s.x_build = s.x.clone();
        for _ in 0..100_000 {
            s.step(&law);
        }
        let speed = s.v[0][0].abs();
        assert_eq!(
            speed < 1e-4,
            sticks,
            "tilt {tilt}, μ {mu}: speed {speed}, tan θ = {}",
            tilt.tan()
        );
    }
}

/// The same seed gives the same bits; a checkpoint (serialise, read back, go on) changes
/// nothing; nor does the neighbour skin (when lists are rebuilt).
#[test]
fn settling_is_deterministic_across_checkpoints_and_skins() {
    let p = params(0.1, 0.5);
    let run = |skin: f64, split: bool| {
        let mut s = initial(120, 0.003, 1e-4, 1.5e-4, 9, DemParams { skin, ..p });
        let law = Law::of(&s.params);
        for _ in 0..3000 {
            s.step(&law);
        }
        if split {
            let json = serde_json::to_string(&s).unwrap();
            s = serde_json::from_str(&json).unwrap();
        }
        for _ in 0..3000 {
            s.step(&law);
        }
        s.hash()
    };
    let a = run(5e-5, false);
    assert_eq!(a, run(5e-5, false));
    assert_eq!(a, run(5e-5, true));
    assert_eq!(a, run(2e-5, false));
}

/// A settled small packing goes through `analyze`, and its contacts carry forces in the cone.
#[test]
fn settled_packing_is_analysable_and_its_forces_lie_in_the_cone() {
    let p = DemParams {
        e_tol: 1e-6,
        ..params(0.1, 0.5)
    };
    let mut s = initial(90, 0.003, 1e-4, 1.5e-4, 4, p);
    let r = settle(&mut s, 400_000, 0, |_| std::ops::ControlFlow::Continue(()));
    assert!(r.settled, "{r:?}");
    let mut pk = s.to_packing(serde_json::Value::Null);
    pk.source = "dem-test".into();
    crate::scene::validate(&pk).unwrap();
    let a = crate::analyze::analyze(pk, None, &crate::analyze::AnalyzeParams::default()).unwrap();
    assert!(a.report.grains > 0);
    for c in &a.network.contacts {
        let f = c.force.unwrap();
        assert!(f.f_n >= 0.0 && f.f_t.abs() <= 0.5 * f.f_n * (1.0 + 1e-12) + 1e-300);
    }
}

/// Threads change nothing: the parallel path (pairs and grains shared out to a team) gives the
/// same bits as the serial scatter, with 2 and 3 threads; and it really ran on another thread
/// (a worker's bit is set), while the serial run used none.
#[test]
fn threads_give_the_same_bits_and_the_threaded_path_runs() {
    let p = params(0.1, 0.5);
    let pk = crate::scene::generate::deposition(&crate::scene::generate::DepositionParams::square(
        2000, 3,
    ));
    let run = |threads: usize| {
        let mut s = State::from_packing(&pk, p).unwrap();
        s.threads = threads;
        let law = Law::of(&s.params);
        for _ in 0..300 {
            s.step(&law);
        }
        assert!(s.pairs.iter().filter(|p| p.touching).count() > 2000);
        (s.hash(), s.take_workers())
    };
    let (serial, none) = run(1);
    assert_eq!(none, 0, "the serial path used a team");
    for t in [2, 3] {
        let (h, workers) = run(t);
        assert_eq!(h, serial, "{t} threads changed the bits");
        assert!(
            workers & !1 != 0,
            "no worker thread computed pairs with {t} threads"
        );
    }
}

/// A sweep stopped mid-stage and resumed from its checkpoint ends with the same packings as an
/// uninterrupted one.
#[test]
fn resumed_sweep_equals_uninterrupted_sweep() {
    use super::sweep::{sweep, SweepParams};
    let base = std::env::temp_dir().join(format!("hyperstat-sweep-{}", std::process::id()));
    let sp = SweepParams {
        ladder: vec![1e6, 0.3],
        n: 120,
        width: 0.003,
        e_tol: 1e-6,
        max_steps: 200_000,
        checkpoint_every: 7_000,
        ..SweepParams::seed_protocol(1)
    };
    let a = base.join("a");
    let ra = sweep(&a, &sp, false, |_| std::ops::ControlFlow::Continue(())).unwrap();
    let b = base.join("b");
    let stopped = sweep(
        &b,
        &SweepParams {
            stop_after: Some(25_000),
            ..sp.clone()
        },
        false,
        |_| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    assert!(stopped.is_empty(), "stopped inside the first stage");
    let rb = sweep(&b, &sp, true, |_| std::ops::ControlFlow::Continue(())).unwrap();
    // Interrupted by its caller (Python's Ctrl-C) at the second checkpoint: an error naming
    // the checkpoint, and the resumed run is the same run.
    let c = base.join("c");
    let mut ticks = 0;
    let stop = sweep(&c, &sp, false, |m| {
        ticks += usize::from(m.contains("checkpoint written"));
        if ticks >= 2 {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    });
    match stop {
        Err(crate::Error::Interrupted { what }) => assert!(what.contains("resume"), "{what}"),
        other => panic!("not interrupted: {:?}", other.map(|r| r.len())),
    }
    let rc = sweep(&c, &sp, true, |_| std::ops::ControlFlow::Continue(())).unwrap();
    assert_eq!(
        ra.iter().map(|r| (r.steps, r.z_mean)).collect::<Vec<_>>(),
        rc.iter().map(|r| (r.steps, r.z_mean)).collect::<Vec<_>>()
    );
    assert_eq!(ra.len(), 2);
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(
            (x.steps, x.z_mean, x.e_star, &x.file),
            (y.steps, y.z_mean, y.e_star, &y.file)
        );
        let fa = std::fs::read_to_string(a.join(&x.file)).unwrap();
        let fb = std::fs::read_to_string(b.join(&y.file)).unwrap();
        let grains = |s: &str| {
            s.lines()
                .filter(|l| l.contains("\"r\":"))
                .map(str::to_string)
                .collect::<Vec<_>>()
        };
        assert_eq!(
            grains(&fa),
            grains(&fb),
            "stage {} packings differ",
            x.stage
        );
    }
    std::fs::remove_dir_all(&base).ok();
}

/// Golden hash: 60 disks dropped and run 20 000 steps (test 1, μ = 0.5, seed 3) give these
/// bits. It pins the integrator, the contact law and the summation order; a deliberate change
/// of any of them changes it: re-bless by printing `s.hash()` and pasting it here.
#[test]
fn golden_hash_of_a_small_settled_packing() {
    let p = params(0.1, 0.5);
    let mut s = initial(60, 0.003, 1e-4, 1.5e-4, 3, p);
    let law = Law::of(&s.params);
    for _ in 0..20_000 {
        s.step(&law);
    }
    assert_eq!(s.hash(), GOLDEN, "re-bless with {:#x}", s.hash());
}

const GOLDEN: u64 = 0x44ae_3a8f_63f4_70bd;

/// `space_order` is a permutation whose bands (height 2 r_max) never go down and whose x never
/// goes down within a band; a state built in space order keeps every grain's id, radius and
/// position (the same grains, stored elsewhere), and on a shuffled packing far fewer pairs
/// cross between two thread shares than in the shuffled order.
#[test]
fn space_order_sorts_bands_upward_and_x_within_a_band() {
    let mut pk = crate::scene::generate::deposition(
        &crate::scene::generate::DepositionParams::square(600, 5),
    );
    let mut rng = crate::rng::Rng::new(3);
    for i in (1..pk.disks.len()).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        pk.disks.swap(i, j);
    }
    let p = params(0.1, 0.5);
    let file = State::from_packing_in(&pk, p, GrainOrder::File).unwrap();
    let space = State::from_packing_in(&pk, p, GrainOrder::Space).unwrap();
    let perm = space_order(&file.x, &file.r);
    let mut seen = perm.clone();
    seen.sort_unstable();
    assert_eq!(seen, (0..file.len()).collect::<Vec<_>>());
    let h = 2.0 * file.r.iter().copied().fold(0.0, f64::max);
    let y0 = file.x.iter().map(|x| x[1]).fold(f64::INFINITY, f64::min);
    let band = |x: [f64; 2]| ((x[1] - y0) / h).floor() as i64;
    for w in space.x.windows(2) {
        let (a, b) = (band(w[0]), band(w[1]));
        assert!(a < b || (a == b && w[0][0] <= w[1][0]), "{w:?}");
    }
    for (k, &i) in perm.iter().enumerate() {
        assert_eq!(space.ids[k], file.ids[i]);
        assert_eq!(space.r[k], file.r[i]);
        assert_eq!(space.x[k], file.x[i]);
    }
    let crossing = |s: &mut State| {
        s.rebuild();
        let half = s.len() / 2;
        s.pairs
            .iter()
            .filter(|q| (q.i as usize) < half && q.j as usize >= half)
            .count()
    };
    let (mut file, mut space) = (file, space);
    let (cf, cs) = (crossing(&mut file), crossing(&mut space));
    assert!(
        cs * 5 < cf,
        "crossing pairs: {cs} in space order, {cf} shuffled"
    );
}

/// An FNV-1a hash of a checkpoint's JSON text (pins the checkpoint format in the golden tests).
#[cfg(test)]
fn fnv(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Golden hashes of the μ ladder's use of the box engine (what `sweep` does between stages):
/// 90 disks settled 6 000 steps at μ = 10⁶, then a new stage at μ = 0.3 for 6 000 more; the
/// second stage serially and with 2 threads (the same bits). Re-bless by printing the hash.
#[test]
fn golden_hash_of_a_box_stage_then_a_new_stage() {
    let p = params(0.1, 1e6);
    let mut s = initial(90, 0.003, 1e-4, 1.5e-4, 5, p);
    settle(&mut s, 6000, 0, |_| std::ops::ControlFlow::Continue(()));
    s.new_stage(0.3, 0.3);
    let mut st = s.clone();
    st.threads = 2;
    for s in [&mut s, &mut st] {
        settle(s, 6000, 0, |_| std::ops::ControlFlow::Continue(()));
        assert_eq!(s.hash(), GOLDEN_STAGES, "re-bless with {:#x}", s.hash());
        assert_eq!(s.total_steps, 12_000);
    }
}

const GOLDEN_STAGES: u64 = 0x29f6_6753_4575_253f;

/// A box checkpoint written before the engines were merged reads back, validates, and goes on
/// to the bits the run had then (`fixtures/dem/state-2df0573.json`: 40 disks, 3 000 steps).
#[test]
fn an_old_box_checkpoint_reads_and_resumes_to_the_same_bits() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/dem/state-2df0573.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut s: State = serde_json::from_str(&text).unwrap();
    s.validate().unwrap();
    let law = Law::of(&s.params);
    for _ in 0..3000 {
        s.step(&law);
    }
    assert_eq!(s.hash(), GOLDEN_OLD_STATE, "re-bless with {:#x}", s.hash());
}

const GOLDEN_OLD_STATE: u64 = 0x2309_fae2_9e7c_7763;

/// Writes the fixture of [`an_old_box_checkpoint_reads_and_resumes_to_the_same_bits`] (run once,
/// by hand, on the code whose format it pins).
#[test]
#[ignore]
fn write_old_box_checkpoint_fixture() {
    let p = params(0.1, 0.5);
    let mut s = initial(40, 0.002, 1e-4, 1.5e-4, 8, p);
    let law = Law::of(&s.params);
    for _ in 0..3000 {
        s.step(&law);
    }
    let text = serde_json::to_string(&s).unwrap();
    eprintln!("fnv {:#x}", fnv(&text));
    std::fs::write(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/dem/state-2df0573.json"
        ),
        text,
    )
    .unwrap();
}
