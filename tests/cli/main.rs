//! End-to-end tests of the `hyperstat` binary and of the fixtures.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod adversarial;
mod boundaries;
mod ensemble;
mod examples;
mod frames;
mod fuzz_replay;
mod generate;
mod imports;
mod periodic;
mod rigidity;
mod scale;
mod shard;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn hyperstat(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hyperstat"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run hyperstat")
}

fn report(args: &[&str]) -> serde_json::Value {
    json_of("analyze", args)
}

/// The JSON report of `hyperstat CMD ARGS --json - --quiet` (which must succeed).
fn json_of(cmd: &str, args: &[&str]) -> serde_json::Value {
    let mut a = vec![cmd];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--json", "-", "--quiet"]);
    let out = hyperstat(&a);
    assert!(
        out.status.success(),
        "hyperstat {a:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("report is JSON")
}

/// Parse a CSV the tool wrote with a CSV reader: its header must be `columns`, every record must
/// have that many fields; returns the records.
fn check_csv(path: &Path, columns: &[&str]) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(h, columns, "{}: header", path.display());
    let recs: Vec<csv::StringRecord> = r
        .records()
        .map(|x| x.unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .collect();
    for rec in &recs {
        assert_eq!(
            rec.len(),
            columns.len(),
            "{}: ragged row {rec:?}",
            path.display()
        );
    }
    recs
}

/// Every bad fixture gives its message, naming the file, with exit code 2 and no panic.
#[test]
fn bad_fixtures_give_their_message_and_exit_2() {
    let table = std::fs::read_to_string(root().join("fixtures/bad/expected.tsv")).unwrap();
    let mut n = 0;
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let (file, expected) = line.split_once('\t').expect("file<TAB>message");
        let path = format!("fixtures/bad/{file}");
        let out = hyperstat(&["analyze", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{file}: exit code, stderr {err}"
        );
        assert!(
            err.contains(&path),
            "{file}: message does not name the file: {err}"
        );
        assert!(
            err.contains(expected),
            "{file}: expected {expected:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{file}: panic: {err}");
        n += 1;
    }
    assert!(n >= 20, "only {n} bad fixtures");
    // Every bad fixture is in the table.
    let listed = table.lines().filter(|l| !l.starts_with('#')).count();
    let files = std::fs::read_dir(root().join("fixtures/bad"))
        .unwrap()
        .count()
        - 1;
    assert_eq!(listed, files, "a bad fixture without an expected message");
}

#[test]
fn unreadable_file_exits_2_with_its_name() {
    let out = hyperstat(&["analyze", "fixtures/no-such-file.json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("fixtures/no-such-file.json: cannot read"),
        "{err}"
    );
    // The cause is said once (not repeated by the error chain).
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

#[test]
fn bad_parameter_exits_2() {
    let out = hyperstat(&["analyze", "fixtures/triangle.json", "--gap-tol=-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("gap-tol"));
    let out = hyperstat(&["analyze", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Hand-counted fixtures: (file, g, k, wall contacts).
#[test]
fn hand_counted_fixtures_have_their_counts() {
    for (file, g, k, kw) in [
        ("fixtures/triangle.json", 3, 5, 2),
        ("fixtures/ring4.json", 4, 6, 2),
        ("fixtures/ring5.json", 5, 7, 2),
        ("fixtures/hex.json", 11, 28, 8),
        ("fixtures/corner.json", 2, 4, 3),
        ("fixtures/hex.dump", 11, 28, 8),
    ] {
        let r = report(&[file]);
        assert_eq!(r["grains"], g, "{file} g");
        assert_eq!(r["contacts"], k, "{file} k");
        assert_eq!(r["wall_contacts"], kw, "{file} wall contacts");
        assert_eq!(r["rattlers"], 0, "{file} rattlers");
        assert_eq!(r["components"], 1, "{file} components");
        let z = r["z_mean"].as_f64().unwrap();
        assert!((z - 2.0 * k as f64 / g as f64).abs() < 1e-12);
    }
}

#[test]
fn report_has_the_stable_keys() {
    let r = report(&["fixtures/triangle.json"]);
    for key in [
        "format_version",
        "input",
        "params",
        "grains",
        "contacts",
        "wall_contacts",
        "rattlers",
        "z_mean",
        "components",
    ] {
        assert!(r.get(key).is_some(), "missing key {key}");
    }
}

/// The embedded default scene is the 1681-grain fixture.
#[test]
fn embedded_scene_equals_the_dense_fixture() {
    let a = report(&[]);
    let b = report(&["fixtures/dense-1681.json"]);
    assert_eq!(a["grains"], 1681);
    for key in ["grains", "contacts", "wall_contacts", "rattlers", "z_mean"] {
        assert_eq!(a[key], b[key], "{key}");
    }
}

/// A LAMMPS dump (columns in another order, extra columns) and its `dump local` contact list
/// give the same network as the JSON file.
#[test]
fn lammps_dump_reads_like_json() {
    let json = report(&["fixtures/dense-1681.json"]);
    let dump = report(&["fixtures/dense-1681.dump"]);
    let local = report(&[
        "fixtures/dense-1681.dump",
        "--lammps-local",
        "fixtures/dense-1681-local.dump",
    ]);
    for key in ["grains", "contacts", "wall_contacts", "rattlers"] {
        assert_eq!(json[key], dump[key], "{key} dump");
        assert_eq!(json[key], local[key], "{key} local");
    }
    assert_eq!(
        local["input"]["contacts_source"],
        "file (grain-grain) + geometry (walls)"
    );
}

#[test]
fn text_format_reads_with_box_flag_and_header() {
    let dir = std::env::temp_dir().join(format!("hyperstat-text-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("tri.csv");
    let h = 3f64.sqrt() * 1e-3;
    std::fs::write(
        &f,
        format!(
            "x,y,r\n0.004,0.001,0.001\n0.006,0.001,0.001\n0.005,{},0.001\n",
            1e-3 + h
        ),
    )
    .unwrap();
    let r = report(&[f.to_str().unwrap(), "--box", "0,0.01,0,open"]);
    assert_eq!(r["contacts"], 5);
    let f2 = dir.join("tri.xyr");
    std::fs::write(
        &f2,
        format!(
            "# box 0 0.01 0 open\n0.004 0.001 0.001\n0.006 0.001 0.001\n0.005 {} 0.001\n",
            1e-3 + h
        ),
    )
    .unwrap();
    assert_eq!(report(&[f2.to_str().unwrap()])["contacts"], 5);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rattler_min_one_removes_only_isolated_grains() {
    let dir = std::env::temp_dir().join(format!("hyperstat-ratt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A triangle on the floor, a tower of two grains on top of its apex, and a lone grain.
    let h = 3f64.sqrt() * 1e-3;
    let top = 1e-3 + h;
    let f = dir.join("ratt.json");
    std::fs::write(
        &f,
        format!(
            r#"{{"format": "hyperstat-packing", "version": 1, "boundary": {{"type": "box", "xmin": 0, "xmax": 0.02, "ymin": 0}},
            "grains": [{{"id": 1, "x": 0.004, "y": 0.001, "r": 0.001}}, {{"id": 2, "x": 0.006, "y": 0.001, "r": 0.001}},
                       {{"id": 3, "x": 0.005, "y": {top}, "r": 0.001}}, {{"id": 4, "x": 0.005, "y": {}, "r": 0.001}},
                       {{"id": 5, "x": 0.005, "y": {}, "r": 0.001}}, {{"id": 6, "x": 0.015, "y": 0.005, "r": 0.001}}]}}"#,
            top + 2e-3,
            top + 4e-3
        ),
    )
    .unwrap();
    let p = f.to_str().unwrap();
    let r2 = report(&[p]);
    assert_eq!(r2["rattlers"], 3);
    assert_eq!(r2["rattler_ids"], serde_json::json!([5, 4, 6]));
    assert_eq!(r2["grains"], 3);
    let r1 = report(&[p, "--rattler-min", "1"]);
    assert_eq!(r1["rattlers"], 1);
    assert_eq!(r1["rattler_ids"], serde_json::json!([6]));
    assert_eq!(r1["grains"], 5);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn disconnected_packing_is_reported_with_allow_disconnected() {
    let r = report(&["fixtures/bad/disconnected.json", "--allow-disconnected"]);
    assert_eq!(r["components"], 2);
    assert_eq!(
        r["component_detail"]["off_wall"],
        serde_json::json!([4, 5, 6])
    );
    assert_eq!(r["component_detail"]["sizes"], serde_json::json!([3, 3]));
}

fn schema() -> (boon::Schemas, boon::SchemaIndex) {
    let mut schemas = boon::Schemas::new();
    let mut compiler = boon::Compiler::new();
    let path = root().join("schema/hyperstat-packing.schema.json");
    let idx = compiler
        .compile(path.to_str().unwrap(), &mut schemas)
        .expect("schema compiles");
    (schemas, idx)
}

fn json_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

/// The JSON Schema accepts every good fixture and what the writer writes.
#[test]
fn schema_accepts_every_good_fixture() {
    let (schemas, idx) = schema();
    let mut files = json_files(&root().join("fixtures"));
    files.extend(json_files(&root().join("fixtures/periodic")));
    assert!(files.len() >= 10);
    for f in files {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        if let Err(e) = schemas.validate(&v, idx) {
            panic!("{}: {e}", f.display());
        }
    }
}

/// The schema rejects what the reader rejects for its shape.
#[test]
fn schema_rejects_bad_shapes() {
    let (schemas, idx) = schema();
    for name in [
        "version-9.json",
        "wrong-format.json",
        "negative-radius.json",
        "unknown-field.json",
        "unknown-wall.json",
    ] {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(root().join("fixtures/bad").join(name)).unwrap(),
        )
        .unwrap();
        assert!(
            schemas.validate(&v, idx).is_err(),
            "{name} passes the schema"
        );
    }
}

/// Writing a packing and reading it back gives the same disks, bit for bit.
#[test]
fn json_round_trip_is_exact() {
    use hyperstat::scene;
    let (p, _) = scene::load(
        &root().join("fixtures/dense-1681.json"),
        None,
        &Default::default(),
    )
    .unwrap();
    let s = scene::json::to_string(&p);
    let q = scene::parse("roundtrip", &s, scene::Format::Json, &Default::default()).unwrap();
    assert_eq!(p.disks, q.disks);
    assert_eq!(p.boundary, q.boundary);
}

/// The committed fixtures are what the generator makes (re-bless with
/// `cargo run --release --example make_fixtures`).
#[test]
fn dense_fixture_is_reproduced_by_its_generator() {
    use hyperstat::scene::{self, generate};
    let p = generate::deposition(&generate::DepositionParams::default());
    let (f, _) = scene::load(
        &root().join("fixtures/dense-1681.json"),
        None,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(p.len(), f.len());
    let differ: Vec<usize> = (0..p.len()).filter(|&k| p.disks[k] != f.disks[k]).collect();
    assert!(
        differ.is_empty(),
        "{} disks differ, first: {:?} vs {:?}",
        differ.len(),
        p.disks[differ[0]],
        f.disks[differ[0]]
    );
}

/// Faces, Euler and the minimum cycle basis (both algorithms, compared) on every fixture.
#[test]
fn loops_and_euler_on_every_fixture() {
    for f in json_files(&root().join("fixtures")) {
        let file = f.to_str().unwrap();
        let r = report(&[
            file,
            "--loops",
            "both",
            "--mcb-method",
            "check",
            "--rattler-min",
            "0",
        ]);
        assert_eq!(r["euler"]["holds"], true, "{file}");
        assert_eq!(r["euler"]["lambda"], r["loops"]["faces"], "{file}");
        assert_eq!(r["z_g"]["holds"], true, "{file}");
        assert_eq!(r["faces"]["area_check"]["holds"], true, "{file}");
        assert_eq!(r["mcb"]["agree"], true, "{file}");
        assert_eq!(r["mcb"]["complete"], true, "{file}");
        for key in [
            "count",
            "histogram",
            "odd",
            "even",
            "through_wall",
            "mean_grains",
        ] {
            assert!(r["loops"].get(key).is_some(), "{file}: loops.{key}");
        }
        let (k, g, l) = (
            r["euler"]["k"].as_u64().unwrap(),
            r["euler"]["g"].as_u64().unwrap(),
            r["euler"]["lambda"].as_u64().unwrap(),
        );
        assert_eq!(k + 1, g + l, "{file}");
    }
}

#[test]
fn svg_of_loops_is_written() {
    let path = std::env::temp_dir().join(format!("hyperstat-loops-{}.svg", std::process::id()));
    let out = hyperstat(&[
        "analyze",
        "fixtures/hex.json",
        "--svg",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    // One polygon per loop but the outer face's (λ faces, every one a simple cycle here).
    let r = report(&["fixtures/hex.json"]);
    assert_eq!(r["loops"]["count"], r["loops"]["faces"]);
    let lambda = r["euler"]["lambda"].as_u64().unwrap() as usize;
    assert_eq!(svg.matches("<polygon").count(), lambda - 1);
    assert!(
        svg.contains(hyperstat::draw::packing::ODD) && svg.contains(hyperstat::draw::packing::WALL)
    );
    // It says what it wrote; the legend names only what is drawn (no winding faces here, and
    // on the torus no boundary body).
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains(&format!("wrote {}: ", path.display()))
            && said.contains("faces coloured by parity"),
        "{said}"
    );
    assert!(svg.contains("through a boundary body") && !svg.contains("winds around"));
    let out = hyperstat(&[
        "analyze",
        "fixtures/periodic/square-4x4.json",
        "--svg",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(!svg.contains("through a boundary body"), "{svg}");
    std::fs::remove_file(&path).ok();
}

/// `hyperstat verify` passes on every fixture, with the face loops and with the minimum cycle
/// basis; singular cases are reported with an exact null vector.
#[test]
fn verify_passes_on_every_fixture() {
    let mut args: Vec<String> = vec!["verify".into(), "--mcb".into()];
    args.extend(
        json_files(&root().join("fixtures"))
            .iter()
            .map(|p| p.to_str().unwrap().to_string()),
    );
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = hyperstat(&a);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!text.contains("FAIL"));
    assert!(
        text.contains("hex.json [faces]") && text.contains("singular, exact null vector reported")
    );
}

/// The hexagonal patch is singular for every dropped face, and the report says so with an exact
/// null vector that touches every grain.
#[test]
fn hex_patch_is_singular_with_an_exact_null_vector() {
    let r = report(&["fixtures/hex.json"]);
    let t = &r["theorems"];
    let k = r["contacts"].as_u64().unwrap();
    assert_eq!(t["nonsingular"], false);
    assert_eq!(t["safe_drops"]["count"], 0);
    // Two relations among the face rows: one short of k, so no single drop helps.
    assert_eq!(t["safe_drops"]["rank_with_all_loops"], k - 1);
    assert_eq!(t["safe_drops"]["relations"], 2);
    assert_eq!(t["null_vector"]["exact"], true);
    let how = t["null_vector"]["reconstruction"].as_str().unwrap();
    assert!(how == "one prime" || how == "crt", "{how}");
    assert_eq!(
        t["null_vector"]["grains"].as_array().unwrap().len() as u64,
        r["grains"].as_u64().unwrap()
    );
    let r = report(&["fixtures/dense-1681.json"]);
    let t = &r["theorems"];
    assert_eq!(t["nonsingular"], true);
    assert_eq!(t["a3_rank"]["rank"], r["grains"]);
    assert_eq!(t["augmented_rank"]["rank"], r["contacts"]);
    assert_eq!(t["drop_safety"], "proven");
    assert_eq!(t["dropped"]["outer"], true);
    assert_eq!(t["single_loop_det"]["failures"], 0);
    for key in [
        "a3_rank",
        "augmented_rank",
        "nonsingular",
        "safe_drops",
        "single_loop_det",
    ] {
        assert!(t.get(key).is_some(), "theorems.{key}");
    }
    assert!(t["single_loop_det"].get("checked").is_some());
}

#[test]
fn loop_command_teaches_odd_and_even() {
    for (g, det, parity) in [
        (5, "2", "odd"),
        (6, "0", "even"),
        (1001, "2", "odd"),
        (1000, "0", "even"),
    ] {
        let out = hyperstat(&["loop", &g.to_string(), "--json", "-"]);
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["det"], det, "G = {g}");
        assert_eq!(v["parity"], parity);
        assert_eq!(v["null_space_checked"], true);
        assert_eq!(v["alpha"], v["half_sum_of_loads"]);
        assert_eq!(v["beta_free"], g % 2 == 0);
    }
    let out = hyperstat(&["loop", "6"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("alternating vector") && text.contains("β is free"));
    assert_eq!(hyperstat(&["loop", "1"]).status.code(), Some(2));
}

/// `analyze --mu 0.5` gives forces with residuals and a feasibility verdict on every fixture.
#[test]
fn forces_section_on_every_fixture() {
    for f in json_files(&root().join("fixtures")) {
        let file = f.to_str().unwrap();
        let r = report(&[file, "--mu", "0.5"]);
        let fr = &r["forces"];
        for key in [
            "method",
            "residual",
            "condition",
            "feasible",
            "status",
            "max_mobilization",
            "mu_min",
        ] {
            assert!(fr.get(key).is_some(), "{file}: forces.{key}");
        }
        assert_eq!(fr["model"], "rigid");
        let feasible = fr["feasible"].as_str().unwrap();
        assert!(
            ["feasible", "infeasible", "almost", "numerical-trouble"].contains(&feasible),
            "{file}: {feasible}"
        );
    }
    let out = hyperstat(&["analyze", "fixtures/triangle.json", "--mu=-1"]);
    assert_eq!(out.status.code(), Some(2));
}

/// The speed–accuracy benchmark writes its CSV, chart and failure table.
#[test]
fn bench_quick_writes_the_chart_and_the_failure_table() {
    let dir = std::env::temp_dir().join(format!("hyperstat-bench-{}", std::process::id()));
    let out = hyperstat(&["bench", "--quick", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let recs = check_csv(
        &dir.join("speed_accuracy.csv"),
        &[
            "method",
            "grains",
            "unknowns",
            "time_s",
            "error",
            "error_kind",
            "status",
        ],
    );
    assert!(recs.len() > 20);
    let failures = check_csv(
        &dir.join("failures.csv"),
        &["scenario", "method", "status", "error", "detail"],
    );
    // Scenario names with commas ("even ring, G = 1000") survive as one field.
    assert!(failures.iter().any(|r| r[0].contains(", G = ")));
    let csv = std::fs::read_to_string(dir.join("speed_accuracy.csv")).unwrap();
    for m in [
        "exact",
        "sparse-lu",
        "dense-lu",
        "dense-qr",
        "clarabel-1e-8",
    ] {
        assert!(csv.contains(&format!("\n{m},")), "no {m} rows");
    }
    // Every non-exact method agrees with the exact solution where it was computed.
    for line in csv.lines().skip(1).filter(|l| {
        l.contains("vs-exact") && l.contains("Solved") && !l.starts_with("clarabel-1e-4")
    }) {
        let err: f64 = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes())
            .records()
            .next()
            .unwrap()
            .unwrap()[4]
            .parse()
            .unwrap();
        assert!(err < 1e-8, "{line}");
    }
    let md = std::fs::read_to_string(dir.join("failures.md")).unwrap();
    // The singular cases are never reported as solved by a floating-point method.
    for line in md
        .lines()
        .filter(|l| l.contains("(singular)") || l.contains("hex patch"))
    {
        assert!(!line.contains("| Solved |"), "{line}");
    }
    assert!(std::fs::read_to_string(dir.join("speed_accuracy.svg"))
        .unwrap()
        .contains("<circle"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `settle` and `sweep` write packings that `analyze` reads; a bad preset is exit 2.
#[test]
fn settle_and_sweep_write_analysable_packings() {
    let dir = std::env::temp_dir().join(format!("hyperstat-dem-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("s.json");
    let o = hyperstat(&[
        "settle",
        "--n",
        "150",
        "--mu",
        "0.5",
        "--e-tol",
        "1e-6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = report(&[out.to_str().unwrap(), "--mu", "0.5"]);
    assert_eq!(r["input"]["contacts_source"], "file");
    assert_eq!(r["input"]["has_forces"], true);
    assert_eq!(r["euler"]["holds"], true);
    // `--order space` stores (and writes) the grains in bands from the bottom up, by x within a
    // band: the same ids, and y never a band lower than the grain before.
    let out2 = dir.join("s2.json");
    let o = hyperstat(&[
        "settle",
        out.to_str().unwrap(),
        "--order",
        "space",
        "--mu",
        "0.5",
        "--e-tol",
        "1e-6",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let grains = |f: &std::path::Path| -> Vec<(i64, f64, f64)> {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        v["grains"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| {
                (
                    g["id"].as_i64().unwrap(),
                    g["y"].as_f64().unwrap(),
                    g["r"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let (a, b) = (grains(&out), grains(&out2));
    let ids = |g: &[(i64, f64, f64)]| {
        let mut v: Vec<i64> = g.iter().map(|t| t.0).collect();
        v.sort_unstable();
        v
    };
    assert_eq!(ids(&a), ids(&b));
    assert_ne!(
        a.iter().map(|t| t.0).collect::<Vec<_>>(),
        b.iter().map(|t| t.0).collect::<Vec<_>>(),
        "the order did not change"
    );
    let h = 2.0 * b.iter().map(|t| t.2).fold(0.0, f64::max);
    // Bands of the input (the settle barely moves a settled packing: a band's slack).
    for w in b.windows(2) {
        assert!(w[1].1 > w[0].1 - 2.0 * h, "{w:?}");
    }
    let sw = dir.join("sweep");
    let o = hyperstat(&[
        "sweep",
        "--quick",
        "--stages",
        "2",
        "--n",
        "150",
        "--out",
        sw.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let recs = check_csv(&sw.join("summary.csv"), SUMMARY_COLUMNS);
    assert_eq!(recs.len(), 2);
    assert!(sw.join("checkpoint.json").exists());
    let file_col = SUMMARY_COLUMNS.iter().position(|c| *c == "file").unwrap();
    let first = recs[0][file_col].to_string();
    let r = report(&[sw.join(first).to_str().unwrap()]);
    assert!(r["grains"].as_u64().unwrap() > 100);
    assert_eq!(
        hyperstat(&["sweep", "--test", "16", "--out", sw.to_str().unwrap()])
            .status
            .code(),
        Some(2)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `settle --max-steps N` alone stops after N steps (it ran 71 028, 0.2 s of physical time,
/// while the time floor of `--max-time` won); with `--max-time` given too, the larger of both.
#[test]
fn settle_max_steps_alone_is_the_step_limit() {
    let dir = std::env::temp_dir().join(format!("hyperstat-steps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("s.json");
    let meta = |args: &[&str]| {
        let mut all = vec!["settle", "--n", "40", "--out", out.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = hyperstat(&all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        (
            v["meta"]["steps"].as_u64(),
            v["meta"]["step_limit"].as_u64(),
        )
    };
    assert_eq!(meta(&["--max-steps", "300"]), (Some(300), Some(300)));
    // 1 ms is 356 steps of test 1's Δt = 2.816 µs: the larger wins.
    assert_eq!(
        meta(&["--max-steps", "300", "--max-time", "0.001"]),
        (Some(356), Some(356))
    );
    assert_eq!(
        meta(&["--max-steps", "400", "--max-time", "0.001"]),
        (Some(400), Some(400))
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The columns of a sweep's `summary.csv`.
const SUMMARY_COLUMNS: &[&str] = &[
    "stage",
    "mu",
    "z_mean",
    "grains",
    "rattlers",
    "contacts",
    "e_star",
    "steps",
    "settled",
    "time_s",
    "particle_steps_per_s",
    "fill_height_m",
    "file",
    "sim_time_s",
    "step_limit",
];

/// The quick reproduction writes the eight figures (and 2b), their data and the claims table.
#[test]
fn reproduce_quick_writes_figures_and_claims() {
    let dir = std::env::temp_dir().join(format!("hyperstat-repro-{}", std::process::id()));
    let out = hyperstat(&["reproduce", "--quick", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (f, cols) in [
        (
            "fig1_z_vs_mu",
            &["test", "mu", "z_mean", "rattler_fraction"][..],
        ),
        (
            "fig2_z_vs_kn",
            &["test", "kn", "z_mean", "rattler_fraction"],
        ),
        (
            "fig2b_rattlers_vs_kn",
            &["test", "kn", "z_mean", "rattler_fraction"],
        ),
        ("fig3_zmax_minus_z", &["test", "mu", "zmax_minus_z"]),
        (
            "fig4_loop_sums_vs_mu",
            &["mu", "abs_alpha_odd", "abs_alpha_even", "abs_beta_even"],
        ),
        (
            "fig5_odd_loop_sums_mu1e-5",
            &["x_over_mean", "density", "gibbs"],
        ),
        (
            "fig6_r2_vs_mu",
            &[
                "mu",
                "kind",
                "r2",
                "r2_gibbs_mean",
                "r2_gibbs_sd",
                "r2_gaussian",
                "excess_kurtosis",
            ],
        ),
        ("fig7_loop_lengths", &["mu", "G", "count"]),
        (
            "fig8_rigid_cluster_vs_mu",
            &[
                "test",
                "mu",
                "z_mean",
                "sliding_fraction",
                "largest_rigid_fraction_pebble",
                "largest_rigid_fraction_exact",
                "floppy_pebble",
                "floppy_exact",
                "largest_rigid_fraction_frictionless_pebble",
                "largest_rigid_fraction_frictionless_exact",
                "floppy_frictionless_exact",
            ],
        ),
    ] {
        assert!(dir.join(format!("{f}.svg")).exists(), "{f}.svg");
        assert!(
            !check_csv(&dir.join(format!("{f}.csv")), cols).is_empty(),
            "{f}.csv is empty"
        );
    }
    for t in 1..=3 {
        check_csv(
            &dir.join(format!("mu-ladder/test-{t:02}/summary.csv")),
            SUMMARY_COLUMNS,
        );
    }
    // Table 1: one row per preset of the quick kⁿ sweep (tests 1–12), its physical time the
    // steps times Δt.
    let t1 = check_csv(
        &dir.join("table1.csv"),
        &[
            "test",
            "kn",
            "dt_s",
            "drop_steps",
            "drop_sim_time_s",
            "drop_wall_s",
            "drop_settled",
            "mu10_steps",
            "mu10_sim_time_s",
            "mu10_wall_s",
            "mu10_settled",
            "z_mean",
            "grains",
            "rattlers",
            "rattler_fraction",
        ],
    );
    assert_eq!(t1.len(), 12);
    for r in &t1 {
        let (dt, steps, sim): (f64, f64, f64) = (
            r[2].parse().unwrap(),
            r[3].parse().unwrap(),
            r[4].parse().unwrap(),
        );
        assert!((steps * dt / sim - 1.0).abs() < 1e-9, "{r:?}");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Table 1"));
    assert!(!md.contains("| no data |"), "{md}");
    let verdicts = md
        .lines()
        .filter(|l| {
            l.ends_with("| holds |") || l.ends_with("| partly |") || l.ends_with("| does not |")
        })
        .count();
    assert_eq!(verdicts, 7, "{md}");
    // ⟨Z⟩ rises as μ falls (the seed's central result, in any mode).
    let csv = std::fs::read_to_string(dir.join("fig1_z_vs_mu.csv")).unwrap();
    let t1: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("1,"))
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[1].parse().unwrap(), v[2].parse().unwrap())
        })
        .collect();
    assert!(t1.last().unwrap().1 > t1.first().unwrap().1 + 0.3, "{t1:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The hexagonal patch is singular for every drop: its rank (27 of 28) and its two relations
/// are proved exact with one prime, by exact null vectors over Q, so the second prime is not run.
#[test]
fn a_singular_hex_patch_has_its_rank_proved_exact_with_one_prime() {
    let r = report(&["fixtures/hex.json"]);
    let t = &r["theorems"];
    let a = &t["augmented_rank"];
    assert_eq!(
        (a["rank"].as_u64(), a["cols"].as_u64()),
        (Some(27), Some(28))
    );
    assert_eq!(a["exact"], true);
    assert_eq!(a["primes"], serde_json::json!(["2^61-1"]));
    assert!(
        a["certificate"]
            .as_str()
            .unwrap()
            .starts_with("rank 27 over Q"),
        "{a}"
    );
    let s = &t["safe_drops"];
    assert_eq!(
        (s["rank_with_all_loops"].as_u64(), s["relations"].as_u64()),
        (Some(27), Some(2))
    );
    assert_eq!(s["rank_exact"], true);
    assert_eq!(t["null_vector"]["exact"], true);
    assert_eq!(t["a3_rank"]["exact"], true);
}

/// A rank deficiency proved over ℚ (by the theorems, or by the drop relation with
/// `--no-theorems`) is the tangential solve's verdict: `singular` without a floating-point
/// factorisation (time 0), the rank in `exact_rank` (before, the factorisation of this exactly
/// singular matrix called it `ill-conditioned`, κ ≈ 3.5e17). With a basis' rows and no
/// theorems no rank is known and the factorisation runs; a nonsingular matrix is factorised
/// with the rank given.
#[test]
fn a_rank_proved_below_k_is_the_tangential_verdict_without_a_factorisation() {
    for extra in [None, Some("--no-theorems")] {
        let mut args = vec!["fixtures/hex.json", "--forces"];
        args.extend(extra);
        let r = report(&args);
        let t = &r["forces"]["tangential"];
        assert_eq!(t["exact_rank"], 27, "{extra:?} {t}");
        assert_eq!(t["status"], "singular", "{t}");
        assert_eq!(t["time_s"], 0.0, "{t}");
    }
    let r = report(&[
        "fixtures/hex.json",
        "--forces",
        "--no-theorems",
        "--loops",
        "mcb",
    ]);
    let t = &r["forces"]["tangential"];
    assert!(t["exact_rank"].is_null(), "{t}");
    assert!(t["time_s"].as_f64().unwrap() > 0.0, "{t}");
    assert_eq!(t["status"], "solved", "{t}");
    let r = report(&["fixtures/dense-200.json", "--forces"]);
    let t = &r["forces"]["tangential"];
    assert_eq!(t["status"], "solved", "{t}");
    assert_eq!(
        t["exact_rank"], r["theorems"]["augmented_rank"]["cols"],
        "{t}"
    );
}

/// Without the theorem checks the drop is still proven safe (or the report says why not), so
/// skipping checks never makes the force solve singular.
#[test]
fn no_theorems_still_drops_a_proven_safe_loop() {
    for (file, safety) in [
        ("fixtures/triangle.json", "proven"),
        ("fixtures/dense-200.json", "proven"),
        ("fixtures/hex.json", "no-safe-drop"),
    ] {
        let r = report(&[file, "--mu", "0.5", "--no-theorems"]);
        assert!(r.get("theorems").is_none());
        let t = &r["forces"]["tangential"];
        assert_eq!(t["drop_safety"], safety, "{file}");
        if safety == "proven" {
            assert_eq!(t["status"], "solved", "{file}");
            let with = report(&[file, "--mu", "0.5"]);
            assert_eq!(with["theorems"]["dropped"], t["dropped"], "{file}");
            assert_eq!(with["theorems"]["nonsingular"], true, "{file}");
        } else {
            assert_ne!(t["status"], "solved", "{file}");
        }
    }
}

/// The text report ends with one verdict line: what holds, what fails, and the cone's verdict;
/// it says FAILS where a check fails (the chain around the torus), and a singular system with
/// its exact null vector is a result, not a failure (the hexagonal patch).
#[test]
fn the_text_report_ends_with_one_verdict_line() {
    let last = |args: &[&str]| {
        let out = hyperstat(args);
        assert!(out.status.success(), "{args:?}");
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        text.lines().last().unwrap().to_string()
    };
    assert_eq!(
        last(&["analyze", "--mu", "0.5"]),
        "verdict     holds: Euler, Z–G, areas, rank A₃, single loops, augmented system nonsingular; forces: stands at μ = 0.5 [rigid]"
    );
    assert_eq!(
        last(&["analyze", "fixtures/periodic/chain-6.json"]),
        "verdict     holds: rank A₃, single loops, augmented system nonsingular; FAILS: Euler, Z–G"
    );
    let hex = last(&["analyze", "fixtures/hex.json"]);
    assert!(
        hex.ends_with("augmented system singular (exact null vector)") && !hex.contains("FAILS"),
        "{hex}"
    );
    assert_eq!(
        last(&["analyze", "fixtures/hex.json", "--no-theorems"]),
        "verdict     holds: Euler, Z–G, areas"
    );
}

/// A soft packing's grains overlap the walls: the faces' wall points are the centres' feet on
/// the walls, so the areas still tile the box exactly (with centre + r n they did not: Σ A_f
/// exceeded width × height by 1.4e-4 on this LAMMPS packing).
#[test]
fn faces_of_a_packing_overlapping_its_walls_tile_the_box() {
    let r = report(&["fixtures/cone/almost-300-mu1e6.json"]);
    let a = &r["faces"]["area_check"];
    assert_eq!(a["holds"], true, "{a}");
    let (sum, expected) = (a["sum"].as_f64().unwrap(), a["expected"].as_f64().unwrap());
    assert!((sum - expected).abs() <= 1e-12 * expected, "{a}");
}
