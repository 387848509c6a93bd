//! What the scale benchmark (`benches/scale.sh`) runs: `analyze --forces` solves the forces
//! without a friction coefficient (the tangential and normal solves, no cone check).

use super::report;

#[test]
fn forces_flag_solves_the_forces_without_a_cone() {
    let r = report(&["fixtures/dense-200.json", "--forces", "--no-theorems"]);
    let f = &r["forces"];
    assert!(f.is_object(), "no forces section: {r}");
    assert!(f["residual"].as_f64().unwrap() < 1e-8, "{}", f["residual"]);
    assert!(f["cone"].is_null());
    assert!(f["mu"].is_null());
    let plain = report(&["fixtures/dense-200.json", "--no-theorems"]);
    assert!(plain.get("forces").is_none());
}

/// `--cone-time-limit` reaches Clarabel: a limit far below one iteration ends the check with
/// the `MaxTime` verdict (a value, not an error); the default solves the same packing.
#[test]
fn cone_time_limit_stops_clarabel_with_a_verdict() {
    let short = report(&[
        "fixtures/dense-200.json",
        "--mu",
        "1",
        "--no-theorems",
        "--cone-time-limit",
        "0.000001",
    ]);
    let c = &short["forces"]["cone"];
    assert_eq!(c["feasible"], "numerical-trouble", "{c}");
    assert_eq!(c["status"], "MaxTime");
    let plain = report(&["fixtures/dense-200.json", "--mu", "1", "--no-theorems"]);
    assert_ne!(plain["forces"]["cone"]["status"], "MaxTime");
}

/// `--threads 2` splits the drop relation's elimination and changes nothing in the report
/// (times aside): the dense 1681-disk fixture, whose relation has a top cut. `--threads 0` is
/// one line naming the flag, exit 2.
#[test]
fn threads_give_the_same_report() {
    fn untimed(v: &serde_json::Value) -> serde_json::Value {
        match v {
            serde_json::Value::Object(m) => serde_json::Value::Object(
                m.iter()
                    .filter(|(k, _)| {
                        !(k.contains("time") || k.ends_with("_ms") || k.ends_with("_s"))
                    })
                    .map(|(k, x)| (k.clone(), untimed(x)))
                    .collect(),
            ),
            serde_json::Value::Array(a) => {
                serde_json::Value::Array(a.iter().map(untimed).collect())
            }
            x => x.clone(),
        }
    }
    let one = report(&["fixtures/dense-1681.json", "--forces"]);
    let two = report(&["fixtures/dense-1681.json", "--forces", "--threads", "2"]);
    assert!(
        one["theorems"]["safe_drops"].is_object(),
        "{}",
        one["theorems"]
    );
    assert_eq!(untimed(&one), untimed(&two));
    let out = super::hyperstat(&["analyze", "fixtures/dense-1681.json", "--threads", "0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("threads") && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// `hyperstat analyze` with `HYPERSTAT_MEMORY` (bytes) in the environment.
fn analyze_with_memory(memory: &str, args: &[&str]) -> std::process::Output {
    let mut a = vec!["analyze"];
    a.extend_from_slice(args);
    std::process::Command::new(env!("CARGO_BIN_EXE_hyperstat"))
        .args(&a)
        .env("HYPERSTAT_MEMORY", memory)
        .current_dir(super::root())
        .output()
        .expect("run hyperstat")
}

/// `--mcb-method auto` (the default) runs Horton below 2000 grains while its memory estimate
/// fits in half the available memory and the local method past either (`mcb.method` names the
/// one that ran, `params.mcb_method` says `auto`); where local declines (the 3 × 3 square
/// torus, whose cycles around the cell are shorter than its faces) Horton while it fits, else
/// one line naming the flag; an explicit Horton, planar or check whose estimate exceeds the
/// available memory is refused before the basis is built, in one line naming the flag, exit
/// code 2; local is never refused. At 200 grains Horton's estimate is 16.2 MB
/// (`src/loops/memory.rs`), so 10 MB is too little for it and 40 MB enough.
#[test]
fn mcb_auto_picks_what_fits_and_an_explicit_method_that_does_not_fit_is_refused() {
    let f = "fixtures/dense-200.json";
    let json = |memory: &str, extra: &[&str]| -> serde_json::Value {
        let mut a = vec![
            f,
            "--no-theorems",
            "--loops",
            "mcb",
            "--json",
            "-",
            "--quiet",
        ];
        a.extend_from_slice(extra);
        let out = analyze_with_memory(memory, &a);
        assert!(
            out.status.success(),
            "{a:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let small = json("10000000", &[]);
    assert_eq!(small["params"]["mcb_method"], "auto");
    assert_eq!(small["mcb"]["method"], "local");
    let large = json("40000000", &[]);
    assert_eq!(large["mcb"]["method"], "horton");
    assert_eq!(small["mcb"]["stats"], large["mcb"]["stats"]);
    let torus = |memory: &str| {
        analyze_with_memory(
            memory,
            &[
                "fixtures/periodic/square-3x3.json",
                "--no-theorems",
                "--loops",
                "mcb",
                "--json",
                "-",
                "--quiet",
            ],
        )
    };
    let out = torus("40000000");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["mcb"]["method"], "horton");
    let out = torus("1000");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("cannot fall back to Horton"), "{err}");
    assert_eq!(
        json("10000000", &["--mcb-method", "local"])["mcb"]["method"],
        "local"
    );
    for m in ["horton", "planar", "check"] {
        let out = analyze_with_memory(
            "10000000",
            &[f, "--no-theorems", "--loops", "mcb", "--mcb-method", m],
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{m}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{m}: {err}");
        assert!(
            err.contains(&format!("--mcb-method {m} needs about")),
            "{err}"
        );
        assert!(out.stdout.is_empty(), "{m}: printed a report");
    }
}
