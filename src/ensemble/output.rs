//! The ensemble's files: `forces.csv`, `observables.csv`, `loop_sums.csv`, `summary.json` and
//! two figures, in the output folder: the CSVs written whole, then appended batch by batch;
//! the rest written atomically.

use super::{observed_loops, Prepared, Samples, Summary, OBSERVABLES};
use crate::draw::chart::{chart, Series, PALETTE};
use crate::error::{Error, Result};
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// The figures' file names.
pub const FIGURES: [&str; 2] = ["ensemble_fn_distribution.svg", "ensemble_loop_sums.svg"];

/// `A-B` names of the contacts, unique, both ends as the input names them (see
/// [`crate::contact::ContactNetwork::contact_names`]).
pub fn contact_names(pr: &Prepared) -> Vec<String> {
    pr.network.contact_names(&pr.packing)
}

/// A CSV of numbers: the header through the csv crate (names are quoted as needed), the rows
/// (`chain`, `sample`, then numbers in their shortest round-trip form, by `ryu`: three times
/// faster than `format!` on the millions of numbers of a large run) written directly — the
/// csv crate's per-field records cost ten times more. Rows go sample
/// by sample, chain by chain within a sample (an order that does not depend on where the
/// batches ended, so a run appended batch by batch, or resumed, writes the same bytes as one
/// written at once). With `from` = 0 the file is written whole (header first, atomically);
/// else the rows of samples `from..` are appended to it.
fn write_numeric(path: &Path, head: &[String], rows: &[Vec<Vec<f64>>], from: usize) -> Result<()> {
    let err = |e: String| Error::Write {
        file: path.display().to_string(),
        source: std::io::Error::other(e),
    };
    let mut out = if from == 0 {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(head).map_err(|e| err(e.to_string()))?;
        let bytes = w.into_inner().map_err(|e| err(e.to_string()))?;
        String::from_utf8(bytes).map_err(|e| err(e.to_string()))?
    } else {
        String::new()
    };
    let kept = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut num = ryu::Buffer::new();
    for k in from..kept {
        for (c, chain) in rows.iter().enumerate() {
            let Some(row) = chain.get(k) else { continue };
            let _ = write!(out, "{c},{k}");
            for v in row {
                out.push(',');
                out.push_str(num.format(*v));
            }
            out.push('\n');
        }
    }
    if from == 0 {
        return write_atomic(path, &out);
    }
    if out.is_empty() {
        return Ok(());
    }
    use std::io::Write as _;
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .and_then(|mut f| f.write_all(out.as_bytes()))
        .map_err(|source| Error::Write {
            file: path.display().to_string(),
            source,
        })
}

/// A normalised histogram of `xs / mean`: (bin centre, density) on [0, 6) in 30 bins.
fn density(xs: &[f64]) -> Vec<(f64, f64)> {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    if m.is_nan() || m <= 0.0 {
        return Vec::new();
    }
    let (bins, hi) = (30usize, 6.0);
    let w = hi / bins as f64;
    let mut h = vec![0usize; bins];
    for x in &v {
        let b = (x / m / w) as usize;
        if b < bins {
            h[b] += 1;
        }
    }
    h.iter()
        .enumerate()
        .map(|(b, &c)| ((b as f64 + 0.5) * w, c as f64 / (v.len() as f64 * w)))
        .collect()
}

/// Read the rows `sample < kept` of every chain from a numeric CSV written by [`write`].
fn read_numeric(
    path: &Path,
    chains: usize,
    kept: usize,
    width: usize,
) -> Result<Vec<Vec<Vec<f64>>>> {
    let bad = |line: usize, what: String| Error::BadCheckpoint {
        file: path.display().to_string(),
        reason: crate::error::CheckpointMismatch::Line { line, what },
    };
    let text = crate::scene::read_text(path)?;
    let mut out = vec![Vec::with_capacity(kept); chains];
    // A last line without its newline is an append cut by a kill: its samples come after the
    // checkpoint's, so it is left out.
    let whole = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    for (n, line) in whole.lines().enumerate().skip(1) {
        let mut it = line.split(',');
        let mut int = |what: &str| -> Result<usize> {
            it.next()
                .and_then(|v| v.parse::<usize>().ok())
                .ok_or_else(|| bad(n + 1, format!("field `{what}` is not an index")))
        };
        let (c, k) = (int("chain")?, int("sample")?);
        if c >= chains || k >= kept {
            continue;
        }
        if k != out[c].len() {
            return Err(bad(n + 1, format!("sample {k} of chain {c} out of order")));
        }
        let row: Vec<f64> = it
            .map(|v| v.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| bad(n + 1, e.to_string()))?;
        if row.len() != width {
            return Err(bad(
                n + 1,
                format!("{} values, expected {width}", row.len()),
            ));
        }
        out[c].push(row);
    }
    Ok(out)
}

/// The checkpoint and the kept samples of a run in `dir`, to resume it.
pub fn read_resume(dir: &Path, pr: &Prepared) -> Result<(super::Checkpoint, Samples)> {
    let path = dir.join("checkpoint.json");
    let text = crate::scene::read_text(&path)?;
    let cp: super::Checkpoint = serde_json::from_str(&text).map_err(|e| Error::BadCheckpoint {
        file: path.display().to_string(),
        reason: crate::error::CheckpointMismatch::NotACheckpoint(e.to_string()),
    })?;
    let k = pr.network.k();
    let loops = observed_loops(pr);
    let width_l = loops.len() + loops.iter().filter(|l| l.len() % 2 == 0).count();
    let chains = cp.chains.min(64);
    let samples = Samples {
        forces: read_numeric(
            &dir.join("forces.csv"),
            chains,
            cp.kept,
            if cp.mu_roll.is_some() { 3 * k } else { 2 * k },
        )?,
        observables: read_numeric(
            &dir.join("observables.csv"),
            chains,
            cp.kept,
            OBSERVABLES.len(),
        )?,
        loop_alpha: read_numeric(&dir.join("loop_sums.csv"), chains, cp.kept, width_l)?,
    };
    Ok((cp, samples))
}

/// `convergence.csv`: a row per contact (named as in `forces.csv`) with its f_n's mean, the
/// Monte-Carlo standard error of that mean, and its rank-normalised R̂, bulk and tail ESS.
fn write_convergence(path: &Path, pr: &Prepared, summary: &Summary) -> Result<()> {
    let err = |e: String| Error::Write {
        file: path.display().to_string(),
        source: std::io::Error::other(e),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "contact",
        "fn_mean",
        "fn_mcse_mean",
        "rhat_rank",
        "ess_bulk",
        "ess_tail",
    ])
    .map_err(|e| err(e.to_string()))?;
    for (name, c) in contact_names(pr).iter().zip(&summary.contact_convergence) {
        let num = |v: f64| ryu::Buffer::new().format(v).to_string();
        w.write_record([
            name.clone(),
            num(c.mean),
            num(c.mcse_mean),
            num(c.rhat_rank),
            num(c.ess_bulk),
            num(c.ess_tail),
        ])
        .map_err(|e| err(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| err(e.to_string()))?;
    write_atomic(
        path,
        &String::from_utf8(bytes).map_err(|e| err(e.to_string()))?,
    )
}

/// Write every file of a run into `dir` (created if needed). `written`: the samples per chain
/// the three CSVs already hold (0: they are written whole; else the later samples are
/// appended, and at the end of a run, when they hold all, only the summary and the figures,
/// which carry the final fits, are rewritten).
pub fn write(
    dir: &Path,
    pr: &Prepared,
    summary: &Summary,
    samples: Option<&Samples>,
    checkpoint: Option<&super::Checkpoint>,
    written: usize,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Write {
        file: dir.display().to_string(),
        source,
    })?;
    let js = serde_json::to_string_pretty(summary).map_err(|e| Error::Write {
        file: dir.join("summary.json").display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(&dir.join("summary.json"), &(js + "\n"))?;
    if !summary.contact_convergence.is_empty() {
        write_convergence(&dir.join("convergence.csv"), pr, summary)?;
    }
    let Some(s) = samples else {
        return Ok(());
    };
    let loops = observed_loops(pr);
    write_sample_files(dir, pr, summary, s, &loops, written)?;
    // The checkpoint last: it never claims rows the files do not hold.
    if let Some(cp) = checkpoint {
        let js = serde_json::to_string(cp).map_err(|e| Error::Write {
            file: dir.join("checkpoint.json").display().to_string(),
            source: std::io::Error::other(e.to_string()),
        })?;
        write_atomic(&dir.join("checkpoint.json"), &js)?;
    }
    write_figures(dir, pr, summary, s, &loops)?;
    Ok(())
}

/// The samples' files: forces.csv, observables.csv and loop_sums.csv (α of every loop, G its
/// length, then β of every even loop); `written` rows per chain are there already.
fn write_sample_files(
    dir: &Path,
    pr: &Prepared,
    summary: &Summary,
    s: &Samples,
    loops: &[&crate::loops::Loop],
    written: usize,
) -> Result<()> {
    let names = contact_names(pr);
    // forces.csv
    let mut head = vec!["chain".to_string(), "sample".to_string()];
    head.extend(names.iter().map(|n| format!("fn:{n}")));
    head.extend(names.iter().map(|n| format!("ft:{n}")));
    if summary.params.mu_roll.is_some() {
        // The rolling moment on the lower body (N m, counter-clockwise positive).
        head.extend(names.iter().map(|n| format!("m:{n}")));
    }
    write_numeric(&dir.join("forces.csv"), &head, &s.forces, written)?;
    // observables.csv
    let mut head = vec!["chain".to_string(), "sample".to_string()];
    head.extend(OBSERVABLES.iter().map(|s| s.to_string()));
    write_numeric(&dir.join("observables.csv"), &head, &s.observables, written)?;
    // loop_sums.csv: α of every loop (G its length), then β of every even loop.
    let mut head = vec!["chain".to_string(), "sample".to_string()];
    head.extend(
        loops
            .iter()
            .enumerate()
            .map(|(i, l)| format!("alpha:{i}:G{}", l.len())),
    );
    head.extend(
        loops
            .iter()
            .enumerate()
            .filter(|(_, l)| l.len() % 2 == 0)
            .map(|(i, l)| format!("beta:{i}:G{}", l.len())),
    );
    write_numeric(&dir.join("loop_sums.csv"), &head, &s.loop_alpha, written)?;
    Ok(())
}

/// The figures: P(f_n/⟨f_n⟩), and the odd-loop |α| with e^(−x), the ensemble beside the file's.
fn write_figures(
    dir: &Path,
    pr: &Prepared,
    summary: &Summary,
    s: &Samples,
    loops: &[&crate::loops::Loop],
) -> Result<()> {
    let k = pr.network.k();
    let fn_all: Vec<f64> = s
        .forces
        .iter()
        .flatten()
        .flat_map(|f| f[..k].to_vec())
        .collect();
    let odd = super::odd_loops(loops);
    let a_all = super::pooled_odd_abs_alpha(loops, s);
    let own = pr
        .network
        .contacts
        .iter()
        .all(|c| c.force.is_some())
        .then(|| {
            let fnv: Vec<f64> = pr
                .network
                .contacts
                .iter()
                .map(|c| c.force.unwrap().f_n)
                .collect();
            let ft: Vec<f64> = pr
                .network
                .contacts
                .iter()
                .map(|c| c.force.unwrap().f_t)
                .collect();
            let a: Vec<f64> = odd
                .iter()
                .map(|&l| crate::stability::moments::alpha_beta(loops[l], &ft).0.abs())
                .collect();
            (fnv, a)
        });
    let mut s1 = vec![Series {
        name: "ensemble".into(),
        colour: PALETTE[0],
        points: density(&fn_all),
    }];
    let mut s2 = vec![Series {
        name: "ensemble".into(),
        colour: PALETTE[0],
        points: density(&a_all),
    }];
    if let Some((f, a)) = &own {
        s1.push(Series {
            name: "the file's network".into(),
            colour: PALETTE[1],
            points: density(f),
        });
        s2.push(Series {
            name: "the file's network".into(),
            colour: PALETTE[1],
            points: density(a),
        });
    }
    s2.push(Series {
        name: "e^(−x)".into(),
        colour: PALETTE[7],
        points: (0..60)
            .map(|i| i as f64 * 0.1)
            .map(|x| (x, (-x).exp()))
            .collect(),
    });
    let mut title = format!(
        "Odd-loop |α| / ⟨|α|⟩ over the ensemble (μ = {})",
        summary.mu
    );
    if let Some(f) = &summary.gibbs_odd {
        let _ = write!(
            title,
            "; Gibbs R² = {:.3} (a Gibbs sample: {:.3})",
            f.r2, f.r2_gibbs_mean
        );
    }
    write_atomic(
        &dir.join(FIGURES[0]),
        &chart(
            &format!("P(f_n / ⟨f_n⟩) over the ensemble (μ = {})", summary.mu),
            "f_n / ⟨f_n⟩",
            "density",
            &s1,
            false,
            true,
            true,
        ),
    )?;
    write_atomic(
        &dir.join(FIGURES[1]),
        &chart(&title, "|α| / ⟨|α|⟩", "density", &s2, false, true, true),
    )?;
    Ok(())
}
