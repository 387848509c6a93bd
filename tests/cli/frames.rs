//! `analyze --frames`: every frame of a LAMMPS trajectory, streamed, in order, the same for any
//! number of jobs, resumable; each frame's report equals `analyze` of that frame alone.

use super::{hyperstat, root};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hyperstat-frames-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const DUMP: &str = "fixtures/trajectory/settle-300.dump";

/// The series has one row per chosen frame, in order; a row of a frame whose disks are still
/// in flight says why; the same file with 1 and 3 jobs.
#[test]
fn series_is_in_frame_order_and_the_same_for_any_job_count() {
    let d = tmp("series");
    let (s1, s3) = (d.join("s1.csv"), d.join("s3.csv"));
    for (s, jobs) in [(&s1, "1"), (&s3, "3")] {
        let out = hyperstat(&[
            "analyze",
            DUMP,
            "--frames",
            "all",
            "--series",
            s.to_str().unwrap(),
            "--jobs",
            jobs,
            "--allow-disconnected",
            "--quiet",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let a = std::fs::read_to_string(&s1).unwrap();
    assert_eq!(a, std::fs::read_to_string(&s3).unwrap());
    let mut r = csv::Reader::from_path(&s1).unwrap();
    let head = r.headers().unwrap().clone();
    assert_eq!(&head[0], "frame");
    assert_eq!(&head[1], "timestep");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 26);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0].parse::<usize>().unwrap(), k);
        assert_eq!(row[1].parse::<i64>().unwrap(), 4000 * k as i64);
    }
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    assert!(rows[0][col("status")].contains("no grain is left"));
    assert_eq!(&rows[25][col("status")], "ok");
    // The loop columns add up to λ.
    let last = &rows[25];
    let lambda: usize = last[col("lambda")].parse().unwrap();
    let sum: usize = [
        "loops_3",
        "loops_4",
        "loops_5",
        "loops_6",
        "loops_7",
        "loops_8",
        "loops_9",
        "loops_other",
    ]
    .iter()
    .map(|c| last[col(c)].parse::<usize>().unwrap())
    .sum();
    assert_eq!(sum, lambda);
}

/// A chosen frame's JSON line equals the report of that frame analysed alone (the last frame:
/// what `analyze DUMP` reads), wall-clock times aside.
#[test]
fn a_frames_report_equals_the_single_frame_report() {
    let d = tmp("json");
    let j = d.join("frames.jsonl");
    let out = hyperstat(&[
        "analyze",
        DUMP,
        "--frames",
        "21:26:2",
        "--json",
        j.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&j)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "frames 21, 23, 25");
    let single = super::report(&[DUMP]);
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| !k.starts_with("time"));
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let (mut a, mut b) = (lines[2].clone(), single);
    strip(&mut a);
    strip(&mut b);
    assert_eq!(a, b);
}

/// A run stopped after some frames resumes after the last row of its series and ends with the
/// file of an uninterrupted run.
#[test]
fn resumed_series_equals_uninterrupted_series() {
    let d = tmp("resume");
    let (full, part) = (d.join("full.csv"), d.join("part.csv"));
    let run = |spec: &str, path: &std::path::Path, resume: bool| {
        let mut a = vec![
            "analyze",
            DUMP,
            "--frames",
            spec,
            "--series",
            path.to_str().unwrap(),
            "--allow-disconnected",
            "--no-theorems",
        ];
        if resume {
            a.push("--resume");
        }
        let out = hyperstat(&a);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run("0:20:2", &full, false);
    run("0:9:2", &part, false);
    run("0:20:2", &part, true);
    assert_eq!(
        std::fs::read_to_string(&full).unwrap(),
        std::fs::read_to_string(&part).unwrap()
    );
}

/// Bad specs, a truncated trajectory, a series file of another run: one line, exit 2.
#[test]
fn bad_frames_input_is_one_line_and_exit_2() {
    let d = tmp("bad");
    let text = std::fs::read_to_string(root().join(DUMP)).unwrap();
    let cut = d.join("cut.dump");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let other = d.join("other.csv");
    std::fs::write(&other, "frame,timestep\n5,0\n3,0\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--frames".into(), "3:1".into()], "frames"),
        (vec!["--frames".into(), "a".into()], "frames"),
        (
            vec!["--frames".into(), "all".into(), "--jobs".into(), "0".into()],
            "jobs",
        ),
        (vec!["--series".into(), "x.csv".into()], "--frames"),
        (
            vec!["--frames".into(), "all".into(), "--resume".into()],
            "--series",
        ),
        (
            vec![
                "--frames".into(),
                "all".into(),
                "--series".into(),
                other.display().to_string(),
                "--resume".into(),
            ],
            "not the series of one run",
        ),
    ];
    for (extra, want) in cases {
        let mut a: Vec<String> = vec!["analyze".into(), DUMP.into()];
        a.extend(extra);
        let args: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        let out = hyperstat(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
    // A line of 2 MiB (no newline): refused, memory bounded.
    let long = d.join("long.dump");
    std::fs::write(&long, format!("ITEM: TIMESTEP\n{}", "7".repeat(2 << 20))).unwrap();
    let out = hyperstat(&["analyze", long.to_str().unwrap(), "--frames", "all"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("longer than 1 MiB"));
    let out = hyperstat(&[
        "analyze",
        cut.to_str().unwrap(),
        "--frames",
        "all",
        "--allow-disconnected",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cut.dump"), "{err}");
}

/// A lab series (`fixtures/lab`, three frames counted by hand in `rigidity.rs`) goes through
/// `--frames` like a trajectory: one row a frame named by its `frame` value, the largest rigid
/// fraction of each method (frame 2's gears: rigid by the count, floppy exactly), and the chart
/// of that fraction against ⟨Z⟩ with one point a frame and method, redrawn whole on a resume.
#[test]
fn lab_series_gives_rigid_fraction_against_z_per_frame() {
    let d = tmp("lab");
    let (s, svg) = (d.join("s.csv"), d.join("s.svg"));
    let run = |spec: &str, resume: bool| {
        let mut args = vec![
            "analyze",
            "fixtures/lab",
            "--frames",
            spec,
            "--rigidity",
            "--mu",
            "0.5",
            "--no-theorems",
            "--series",
            s.to_str().unwrap(),
            "--series-svg",
            svg.to_str().unwrap(),
            "--quiet",
        ];
        if resume {
            args.push("--resume");
        }
        let out = hyperstat(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let check = || {
        let mut r = csv::Reader::from_path(&s).unwrap();
        let head = r.headers().unwrap().clone();
        let col = |name: &str| head.iter().position(|h| h == name).unwrap();
        let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        let get = |c: &str| {
            rows.iter()
                .map(|r| r[col(c)].to_string())
                .collect::<Vec<_>>()
        };
        assert_eq!(get("source"), ["frame 1", "frame 2", "frame 3"]);
        assert_eq!(get("z_mean")[..2], ["2.5", "2.5"]);
        assert_eq!(get("largest_rigid_fraction_pebble"), ["1.0", "1.0", "1.0"]);
        assert_eq!(get("largest_rigid_fraction_exact"), ["1.0", "0.0", "1.0"]);
        let chart = std::fs::read_to_string(&svg).unwrap();
        assert_eq!(chart.matches(r#"r="3.5""#).count(), 6, "{chart}");
    };
    run("all", false);
    check();
    run("0:2", false);
    run("all", true);
    check();
    // The chart needs the rigidity section.
    let out = hyperstat(&[
        "analyze",
        "fixtures/lab",
        "--frames",
        "all",
        "--series-svg",
        "x.svg",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rigidity"));
}
