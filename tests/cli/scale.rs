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
