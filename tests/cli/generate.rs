//! `hyperstat generate`: the fixtures' deposition at any size, deterministic, checked input.

use super::{hyperstat, root};

/// The default is the embedded scene's packing (the same grains, bit for bit), a seed gives the
/// same file twice, and another seed another packing; the file analyses with ⟨Z⟩ near 4.
#[test]
fn generate_default_is_the_fixture_and_seeds_are_deterministic() {
    let d = std::env::temp_dir().join(format!("hyperstat-generate-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let grains = |p: &std::path::Path| -> serde_json::Value {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["grains"].clone()
    };
    let a = d.join("a.json");
    let out = hyperstat(&["generate", "--out", a.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(grains(&a), grains(&root().join("fixtures/dense-1681.json")));
    let (b, c, e) = (d.join("b.json"), d.join("c.json"), d.join("e.json"));
    for (p, seed) in [(&b, "7"), (&c, "7"), (&e, "8")] {
        let out = hyperstat(&[
            "generate",
            "--grains",
            "3000",
            "--seed",
            seed,
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(out.status.success());
    }
    assert_eq!(std::fs::read(&b).unwrap(), std::fs::read(&c).unwrap());
    assert_ne!(grains(&b), grains(&e));
    let r = super::report(&[b.to_str().unwrap(), "--no-theorems"]);
    assert_eq!(
        r["grains"].as_u64().unwrap() + r["rattlers"].as_u64().unwrap(),
        3000
    );
    let z = r["z_mean"].as_f64().unwrap();
    assert!((3.8..4.1).contains(&z), "{z}");
    assert_eq!(r["euler"]["holds"], true);
}

/// Out-of-range sizes, radii and widths: one line naming the flag, exit 2.
#[test]
fn generate_refuses_bad_parameters() {
    for (args, flag) in [
        (vec!["--grains", "0"], "grains"),
        (vec!["--grains", "100000000"], "grains"),
        (vec!["--r-min", "2e-4"], "r-min"),
        (vec!["--r-max", "nan"], "r-max"),
        (vec!["--width", "1e-5"], "width"),
        (vec!["--width=-1"], "width"),
        (vec!["--width", "inf"], "width"),
    ] {
        let mut a = vec!["generate", "--out", "/dev/null"];
        a.extend(args.iter());
        let out = hyperstat(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(flag), "{a:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{a:?}: {err}");
    }
}
