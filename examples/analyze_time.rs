//! The Rust baseline of the Python overhead benchmark (python/bench/bench.py): the library's
//! `analyze` on one packing, timed in a plain Rust process.
//! `cargo run --release --example analyze_time -- FILE REPEATS [mu|-] [theorems|no-theorems]`
//! prints one JSON line: the median and every time (s) of REPEATS calls (the file read once).

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use hyperstat::analyze::{analyze, AnalyzeParams};
use hyperstat::loops::{LoopsMode, McbMethod};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let file = args
        .get(1)
        .map_or("fixtures/dense-1681.json", |s| s.as_str());
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let mu: Option<f64> = args.get(3).and_then(|s| s.parse().ok());
    let theorems = args.get(4).is_none_or(|s| s != "no-theorems");
    let (mut p, format) =
        hyperstat::scene::load(std::path::Path::new(file), None, &Default::default())
            .unwrap_or_else(|e| panic!("{e}"));
    if p.mu.is_none() {
        p.mu = mu;
    }
    let params = AnalyzeParams {
        loops: LoopsMode::Faces,
        mcb_method: McbMethod::Horton,
        theorems,
        mu,
        ..Default::default()
    };
    let mut times = Vec::with_capacity(repeats);
    let mut z = 0.0;
    for _ in 0..repeats {
        let t = std::time::Instant::now();
        let a = analyze(p.clone(), Some(format), &params).unwrap_or_else(|e| panic!("{e}"));
        times.push(t.elapsed().as_secs_f64());
        z = a.report.z_mean;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "{}",
        serde_json::json!({"file": file, "mu": mu, "theorems": theorems, "z_mean": z, "median_s": sorted[repeats / 2], "times_s": times})
    );
}
