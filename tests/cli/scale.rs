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
