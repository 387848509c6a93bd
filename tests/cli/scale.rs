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
