//! Periodic cells end to end: hand-made lattices on the torus, whose counts and ranks follow
//! from their structure, and the LAMMPS peer's 500-disk packing compressed in a periodic cell
//! (`fixtures/periodic/`, made by `../shared/peers/lammps/periodic/in.torus`), whose contact
//! count, rattlers and pressure tensor LAMMPS printed.

use super::{hyperstat, report};

/// LAMMPS' `compute pressure NULL virial` at the end of the run (STAGE_END line): P, Pxx, Pyy,
/// Pxy in N/m.
const LAMMPS_P: [f64; 4] = [9.99927005868, 10.0590166911, 9.93952342621, -0.161220236541];

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// Euler on the torus: k = g + λ (ε = 0), and the faces alone make a square, nonsingular
/// augmented system on a disordered packing; the counts are LAMMPS' own.
#[test]
fn torus_euler_has_epsilon_zero_and_the_faces_make_a_square_system() {
    for args in [
        vec!["fixtures/periodic/torus-500.dump"],
        vec![
            "fixtures/periodic/torus-500.dump",
            "--lammps-local",
            "fixtures/periodic/torus-500-local.dump",
        ],
        vec!["fixtures/periodic/torus-500.json"],
    ] {
        let r = report(&args);
        let e = &r["euler"];
        assert_eq!(e["topology"], "torus", "{args:?}");
        assert_eq!(e["epsilon"], 0);
        assert_eq!(e["holds"], true);
        // LAMMPS: Npp = 839 contacts, Nratt = 43 grains with fewer than 2 contacts.
        assert_eq!(r["contacts"], 839, "{args:?}");
        assert_eq!(r["rattlers"], 43, "{args:?}");
        let k = e["k"].as_u64().unwrap();
        assert_eq!(k, e["g"].as_u64().unwrap() + e["lambda"].as_u64().unwrap());
        let t = &r["theorems"];
        assert_eq!(t["nonsingular"], true, "{args:?}");
        assert_eq!(t["augmented_rank"]["rank"].as_u64().unwrap(), k);
        assert_eq!(t["dropped_faces"], serde_json::json!([]));
    }
}

/// A chain of six disks wrapped once around the torus is not a cellular embedding: its two
/// faces are annuli that wind around the cell (V − E + F = 2, one winding direction), so
/// Euler's relation on the torus fails (`euler.holds` false, with a reason). The cells the
/// network fills keep `holds`.
#[test]
fn a_chain_around_the_torus_is_not_a_cellular_embedding_and_fails_euler() {
    let r = report(&[CHAIN]);
    let e = &r["euler"];
    assert_eq!(e["topology"], "torus");
    assert_eq!(e["holds"], false, "{e}");
    assert_eq!(e["cellular"], false, "{e}");
    assert_eq!(e["chi_traced"], 2, "{e}");
    assert_eq!(e["winding"], 2, "{e}");
    assert_eq!(e["winding_directions"], 1, "{e}");
    assert!(e["reason"].as_str().unwrap().contains("wind"), "{e}");
    for f in [
        "fixtures/periodic/torus-500.json",
        "fixtures/periodic/square-4x4.json",
    ] {
        let r = report(&[f]);
        assert_eq!(r["euler"]["holds"], true, "{f}");
        assert!(r["euler"]["reason"].is_null(), "{f}");
        assert_eq!(r["euler"]["cellular"], true, "{f}");
        assert_eq!(r["euler"]["winding_directions"], 2, "{f}");
        assert_eq!(r["z_g"]["holds"], true, "{f}");
        assert_eq!(r["faces"]["area_check"]["holds"], true, "{f}");
    }
}

/// The six-disk chain around the torus.
const CHAIN: &str = "fixtures/periodic/chain-6.json";

/// The Z–G identity of the chain fails: 1/⟨Z⟩ + 1/⟨G⟩ = 1/2 + 1/6 = 2/3 against 1/2 + ε/2k =
/// 1/2; the text says ≠ and FAILS, not "holds exactly".
#[test]
fn the_z_g_identity_of_a_chain_around_the_torus_fails() {
    let z = &report(&[CHAIN])["z_g"];
    assert_eq!(z["holds"], false, "{z}");
    assert!(
        (z["lhs"].as_f64().unwrap() - 2.0 / 3.0).abs() < 1e-12,
        "{z}"
    );
    assert!((z["rhs"].as_f64().unwrap() - 0.5).abs() < 1e-12, "{z}");
    let out = hyperstat(&["analyze", CHAIN]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0.666667 ≠ 1/2"), "{text}");
    assert!(!text.contains("holds exactly"), "{text}");
}

/// The chain's force count is over-determined, 2k − (3g − 3 dependent + 1 pressure row) = −4:
/// said in words, never as a negative dimension.
#[test]
fn an_over_determined_force_count_is_said_in_words() {
    let r = report(&[CHAIN, "--forces"]);
    let c = &r["forces"]["counts"];
    assert_eq!(c["affine_dimension_rigid"], -4, "{c}");
    assert_eq!(c["over_determined"], true, "{c}");
    let out = hyperstat(&["analyze", CHAIN, "--forces"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("-4-dimensional"), "{text}");
    assert!(
        text.contains("over-determined: 4 more equations than unknowns"),
        "{text}"
    );
    let r = report(&["fixtures/periodic/torus-500.json", "--forces"]);
    assert_eq!(r["forces"]["counts"]["over_determined"], false);
}

/// Positions only: the contacts of DEM output are its overlaps (the `auto` rule), and the
/// report says so; the gap rule is what a hand-made lattice gets.
#[test]
fn dem_output_gets_the_overlap_rule_and_exact_geometry_the_gap_rule() {
    let r = report(&["fixtures/periodic/torus-500.dump"]);
    assert_eq!(r["input"]["contact_rule"], "overlap");
    assert_eq!(r["params"]["contacts"]["rule"], "auto");
    let r = report(&["fixtures/periodic/square-4x4.json"]);
    assert_eq!(r["input"]["contact_rule"], "gap");
    // Forcing the overlap rule on exactly touching disks leaves no contact at all.
    let out = hyperstat(&[
        "analyze",
        "fixtures/periodic/square-4x4.json",
        "--contact-rule",
        "overlap",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// The pressure of the file's forces, Σ f_n ℓ / 2A, and their stress tensor are LAMMPS' virial
/// pressure; the cone's network satisfies the pressure row and is in torque balance.
#[test]
fn the_stress_of_the_file_forces_is_the_lammps_virial() {
    let r = report(&["fixtures/periodic/torus-500.json", "--mu", "0.1"]);
    let cs = &r["forces"]["cell_stress"];
    assert_eq!(cs["pressure_source"], "file forces");
    assert!(
        close(cs["pressure"].as_f64().unwrap(), LAMMPS_P[0], 1e-9),
        "{cs}"
    );
    let fs: Vec<f64> = cs["file_stress"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(close(fs[0], LAMMPS_P[1], 1e-9), "{fs:?}");
    assert!(close(fs[3], LAMMPS_P[2], 1e-9), "{fs:?}");
    assert!(close(fs[1], LAMMPS_P[3], 1e-8), "{fs:?}");
    assert!(close(fs[2], LAMMPS_P[3], 1e-8), "{fs:?}");
    assert_eq!(r["forces"]["feasible"], "feasible");
    assert!(close(
        cs["network_pressure"].as_f64().unwrap(),
        LAMMPS_P[0],
        1e-9
    ));
    assert!(cs["asymmetry"].as_f64().unwrap() < 1e-6);
    assert_eq!(cs["dropped_force_rows"], 2);
    // The input's own forces lie in the cone at the μ LAMMPS used.
    assert_eq!(r["forces"]["input_in_cone"]["violations"], 0);
}

/// `--pressure` sets the scale: the cone network's pressure is the one given.
#[test]
fn a_given_pressure_sets_the_scale_of_the_network() {
    let r = report(&[
        "fixtures/periodic/torus-500.dump",
        "--mu",
        "0.1",
        "--pressure",
        "250",
    ]);
    let cs = &r["forces"]["cell_stress"];
    assert_eq!(cs["pressure_source"], "given");
    assert!(
        close(cs["network_pressure"].as_f64().unwrap(), 250.0, 1e-9),
        "{cs}"
    );
    let out = hyperstat(&[
        "analyze",
        "fixtures/periodic/torus-500.dump",
        "--pressure=-1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pressure"));
    // A box's weights set its scale: --pressure there would do nothing, so it is refused.
    let out = hyperstat(&["analyze", "fixtures/triangle.json", "--pressure", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("torus"));
}

/// A square lattice of 4 × 4 on the torus is bipartite with no boundary body: the torque rows
/// have one dependency (rank g − 1), one is left out, and with the two winding cycles the
/// system is square and nonsingular. The 3 × 3 lattice is not bipartite (its winding cycles
/// are odd): rank g, and the faces alone make it square.
#[test]
fn a_bipartite_torus_loses_one_torque_rank_and_the_windings_restore_it() {
    let r = report(&["fixtures/periodic/square-4x4.json"]);
    let t = &r["theorems"];
    assert_eq!(r["grains"], 16);
    assert_eq!(r["contacts"], 32);
    assert_eq!(t["a3_rank"]["rank"], 15);
    assert_eq!(t["a3_rank"]["expected"], 15);
    assert_eq!(t["torque_rows_dropped"], 1);
    assert_eq!(t["winding_rows"], 2);
    assert_eq!(t["augmented_rank"]["rows"], 32);
    assert_eq!(t["nonsingular"], true);
    let r = report(&["fixtures/periodic/square-3x3.json"]);
    let t = &r["theorems"];
    assert_eq!(t["a3_rank"]["rank"], 9);
    assert_eq!(t["torque_rows_dropped"], 0);
    assert_eq!(t["winding_rows"], 0);
    assert_eq!(t["nonsingular"], true);
}

/// The triangular lattice on a 4 × 4 torus is a true exception: even with every independent
/// face and both winding cycles the augmented system is singular (the lattice's three contact
/// directions carry a uniform f_t = (a, b, −a − b) with zero torque and zero loop sums), and
/// the report proves it with an exact null vector.
#[test]
fn the_triangular_torus_is_singular_with_an_exact_null_vector() {
    let r = report(&["fixtures/periodic/triangular-4x4.json"]);
    let t = &r["theorems"];
    assert_eq!(r["contacts"], 48);
    assert_eq!(r["euler"]["lambda"], 32);
    assert_eq!(t["nonsingular"], false);
    assert!(t["augmented_rank"]["rank"].as_u64().unwrap() < 48);
    assert_eq!(t["null_vector"]["exact"], true);
}

/// A torus carries no net weight: explicit gravity is refused with one line naming the field.
#[test]
fn gravity_on_a_torus_is_refused() {
    let dir = std::env::temp_dir().join(format!("hs-torus-g-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("g.json");
    let src = std::fs::read_to_string(super::root().join("fixtures/periodic/square-4x4.json"))
        .unwrap()
        .replace("\"gravity\": [0, 0]", "\"gravity\": [0, -9.81]");
    assert!(src.contains("-9.81"));
    std::fs::write(&f, src).unwrap();
    let out = hyperstat(&["analyze", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("gravity") && e.lines().count() == 1, "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A text file's `# box ... periodic xy` line makes the same torus as the JSON cell.
#[test]
fn a_text_box_line_makes_a_periodic_cell() {
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(super::root().join("fixtures/periodic/square-4x4.json")).unwrap(),
    )
    .unwrap();
    let b = &j["boundary"];
    let mut txt = format!("# box 0 {} 0 {} periodic xy\n", b["lx"], b["ly"]);
    for g in j["grains"].as_array().unwrap() {
        txt += &format!("{} {} {}\n", g["x"], g["y"], g["r"]);
    }
    let dir = std::env::temp_dir().join(format!("hs-torus-t-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("sq.txt");
    std::fs::write(&f, txt).unwrap();
    let r = report(&[f.to_str().unwrap()]);
    assert_eq!(r["euler"]["topology"], "torus");
    assert_eq!(r["contacts"], 32);
    assert_eq!(r["theorems"]["nonsingular"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

/// LAMMPS `boundary p f p` (the peer's `in.mixed`: 800 disks settled on a granular floor,
/// periodic in x, μ = 0.5 with rolling resistance) loads with no conversion: a cell periodic in
/// x with the floor as one body, ε = 1, and LAMMPS' own counts (Npp = 1334 pairs, Nfloor = 24
/// floor contacts, 7 rattlers) from positions alone by the overlap rule.
#[test]
fn a_lammps_p_f_p_dump_is_a_cell_with_a_floor() {
    let r = report(&["fixtures/periodic/pfp-800.dump"]);
    assert_eq!(r["input"]["cell"]["axes"], "x");
    assert_eq!(r["input"]["cell"]["lid"], false);
    assert_eq!(r["input"]["contact_rule"], "overlap");
    assert_eq!(r["raw"]["contacts"], 1334 + 24);
    assert_eq!(r["rattlers"], 7);
    let e = &r["euler"];
    assert_eq!(e["epsilon"], 1);
    assert_eq!(e["bodies"], 1);
    assert_eq!(e["chi"], 2);
    assert_eq!(e["holds"], true);
    assert_eq!(r["theorems"]["nonsingular"], true);
}

/// `hyperstat jam` makes a packing `analyze` reads: a torus at the target pressure (the pressure
/// of the written forces is the one the run reports), its forces in the cone at its μ, Euler with
/// ε = 0; bad parameters are one line and exit 2.
#[test]
fn jam_writes_a_periodic_packing_at_its_pressure() {
    let dir = std::env::temp_dir().join(format!("hs-jam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("jam.json");
    let out = hyperstat(&[
        "jam",
        "--grains",
        "60",
        "--mu",
        "0.5",
        "--pressure",
        "20",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("jammed"), "{text}");
    let pk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    let p_run = pk["meta"]["outcome"]["pressure"].as_f64().unwrap();
    assert!((p_run - 20.0).abs() <= 0.01 * 20.0, "{p_run}");
    let r = report(&[f.to_str().unwrap(), "--mu", "0.5"]);
    assert_eq!(r["euler"]["epsilon"], 0);
    assert_eq!(r["euler"]["holds"], true);
    let cs = &r["forces"]["cell_stress"];
    assert_eq!(cs["pressure_source"], "file forces");
    assert!(close(cs["pressure"].as_f64().unwrap(), p_run, 1e-9), "{cs}");
    assert_eq!(r["forces"]["input_in_cone"]["violations"], 0);
    assert_eq!(r["forces"]["feasible"], "feasible");
    let bad = hyperstat(&[
        "jam",
        "--mu",
        "0.5",
        "--pressure=-3",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("pressure"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The minimum cycle basis on periodic cells: Horton counts every boundary body as a vertex (a
/// fuzzer found an index panic on a cell with two walls, `fuzz-horton-crash.dump`); on a torus
/// the basis has k − g + 1 cycles, its rows are chosen greedily, and the planar method is refused.
#[test]
fn minimum_cycle_bases_work_on_periodic_cells() {
    for f in [
        "fixtures/periodic/torus-500.dump",
        "fixtures/periodic/square-4x4.json",
        "fixtures/periodic/pfp-800.dump",
    ] {
        let out = hyperstat(&["verify", f, "--mcb"]);
        assert!(
            out.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
    let r = report(&[
        "fixtures/periodic/torus-500.dump",
        "--loops",
        "mcb",
        "--mcb-method",
        "horton",
    ]);
    let k = r["contacts"].as_u64().unwrap();
    let g = r["grains"].as_u64().unwrap();
    assert_eq!(r["mcb"]["dimension"].as_u64().unwrap(), k - g + 1);
    assert_eq!(r["theorems"]["augmented_rank"]["rows"].as_u64().unwrap(), k);
    let out = hyperstat(&[
        "analyze",
        "fixtures/periodic/fuzz-horton-crash.dump",
        "--format",
        "lammps",
        "--loops",
        "both",
        "--mcb-method",
        "check",
    ]);
    assert!(out.status.code().is_some_and(|c| c <= 2), "{out:?}");
    let out = hyperstat(&[
        "analyze",
        "fixtures/periodic/torus-500.dump",
        "--loops",
        "mcb",
        "--mcb-method",
        "planar",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// `reproduce --jamming --quick`: three ladders per size and seed in a periodic cell, every
/// stage from a fresh state and analysed (Euler on the torus, the cone check of its own forces,
/// both rattler rules), the points over seeds with standard errors, the figures (with error
/// bars), the stage and point tables and the claims table with a source per claim; a second
/// run resumes every ladder from its checkpoint and gives the same stage table, bit for bit.
#[test]
fn reproduce_jamming_writes_figures_claims_and_resumes_to_the_same_bits() {
    let dir = std::env::temp_dir().join(format!("hyperstat-rj-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let run = || {
        let out = hyperstat(&["reproduce", "--jamming", "--quick", "--out", &d]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run();
    let j = dir.join("jamming");
    for f in [
        "jam_fig1_z_vs_mu.svg",
        "jam_fig2_z_minus_zc_vs_p.svg",
        "jam_fig3_nm_vs_mu.svg",
        "jam_fig4_loop_sums_vs_mu.svg",
        "jam_fig5_gibbs_r2_vs_mu.svg",
        "jam_fig7_rigid_cluster_vs_mu_and_p.svg",
        "jam_fig8_generalized_distance_vs_p.svg",
        "report.md",
        "jam_points.csv",
        "n100-seed1/mu-ladder/summary.csv",
        "n48-seed3/pressure-ladder-mu1e-3/summary.csv",
        "n100-seed2/pressure-ladder-mu1e1/summary.csv",
    ] {
        assert!(j.join(f).exists(), "{f}");
    }
    // Error bars: the μ figure draws a bar per point with a standard error.
    let fig1 = std::fs::read_to_string(j.join("jam_fig1_z_vs_mu.svg")).unwrap();
    assert!(fig1.matches("<line").count() > 20, "no error bars");
    let stages = std::fs::read_to_string(j.join("jam_stages.csv")).unwrap();
    let mut r = csv::Reader::from_reader(stages.as_bytes());
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    // 2 sizes × 3 seeds × (5 μ and 2 × 3 pressures: the μ ladder's pressure is not run twice).
    assert_eq!(rows.len(), 66);
    for row in &rows {
        assert_eq!(&row[col("euler_holds")], "true");
        assert_eq!(&row[col("jammed")], "true");
        assert_eq!(&row[col("start")], "fresh");
        assert_eq!(&row[col("relax")], "fire");
        // The packing's own forces lie in its cone.
        assert_eq!(&row[col("cone_violations")], "0");
        // Exact rigidity ran on every stage (a torus: no pebble game).
        let f: f64 = row[col("rigid_largest_fraction")].parse().unwrap();
        assert!((0.0..=1.0).contains(&f), "{f}");
        let _: i64 = row[col("floppy_modes")].parse().unwrap();
        // The frictionless rule removes at least the grains the frictional one does.
        let (g, g1): (usize, usize) = (
            row[col("grains")].parse().unwrap(),
            row[col("grains_d1")].parse().unwrap(),
        );
        assert!(g1 <= g);
    }
    let points = std::fs::read_to_string(j.join("jam_points.csv")).unwrap();
    let mut r = csv::Reader::from_reader(points.as_bytes());
    let h = r.headers().unwrap().clone();
    let pc = |name: &str| h.iter().position(|c| c == name).unwrap();
    let pts: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    // 2 sizes × (5 + 2 × 3) points, each over 3 seeds with a standard error.
    assert_eq!(pts.len(), 22);
    let z = |mu: &str| -> f64 {
        pts.iter()
            .find(|q| {
                &q[pc("size")] == "100" && &q[pc("mu")] == mu && &q[pc("p_over_kn")] == "0.0001"
            })
            .unwrap()[pc("z")]
        .parse()
        .unwrap()
    };
    for q in &pts {
        assert_eq!(&q[pc("seeds")], "3");
        // A standard error over three seeds (zero when all three have the same count).
        let se: f64 = q[pc("z_se")].parse().unwrap();
        assert!(se.is_finite() && se >= 0.0, "{se}");
    }
    assert!(pts
        .iter()
        .any(|q| q[pc("z_se")].parse::<f64>().unwrap() > 0.0));
    // ⟨Z⟩ falls from the smallest μ to the largest.
    assert!(z("0.001") > z("10.0") + 0.5, "{} {}", z("0.001"), z("10.0"));
    let report = std::fs::read_to_string(j.join("report.md")).unwrap();
    let claims = report
        .lines()
        .filter(|l| l.starts_with("| ") && l.ends_with("** |"))
        .count();
    assert_eq!(claims, 8, "{report}");
    assert!(report.contains("rigidity percolates"));
    assert!(report.contains("O'Hern"));
    assert!(report.contains("(finite size)"));
    run();
    assert_eq!(
        std::fs::read_to_string(j.join("jam_stages.csv")).unwrap(),
        stages
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `reproduce --jamming --quick --ensemble N`: the force-network ensemble of every μ-ladder
/// stage beside the DEM's network, one row per μ, each sampled, with the DEM's and the
/// ensemble's mean odd-loop |α| and where the DEM's loop sums fall in the ensemble.
#[test]
fn reproduce_jamming_puts_the_ensemble_beside_the_dem() {
    let dir = std::env::temp_dir().join(format!("hyperstat-rje-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let out = hyperstat(&[
        "reproduce",
        "--jamming",
        "--quick",
        "--ensemble",
        "20",
        "--out",
        &d,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = dir.join("jamming");
    assert!(j.join("jam_fig6_ensemble_vs_dem.svg").exists());
    let text = std::fs::read_to_string(j.join("jam_ensemble.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 5);
    for row in &rows {
        assert_eq!(&row[col("status")], "sampled");
        assert!(row[col("dimension")].parse::<usize>().unwrap() >= 1);
        let e: f64 = row[col("ensemble_abs_alpha_odd")].parse().unwrap();
        let dem: f64 = row[col("dem_abs_alpha_odd")].parse().unwrap();
        assert!(e > 0.0 && dem > 0.0);
        let pct: f64 = row[col("mean_percentile")].parse().unwrap();
        assert!((0.0..=1.0).contains(&pct));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
