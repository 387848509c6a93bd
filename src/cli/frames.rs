//! `hyperstat analyze DUMP|LAB --frames SPEC [--series CSV] [--series-svg SVG] [--json JSONL]
//! [--jobs N] [--resume]`.

use super::analyze::Args;
use hyperstat::analyze::AnalyzeParams;
use hyperstat::scene::Format;
use hyperstat::scene::{lammps::Trajectory, ReadOptions};
use hyperstat::series::{self, FrameSpec, SeriesRow};
use std::io::Write as _;
use std::process::ExitCode;

/// The frames of the series file already written (complete rows), for `--resume`.
fn done_frames(path: &std::path::Path) -> anyhow::Result<Option<usize>> {
    if !path.exists() {
        return Ok(None);
    }
    let mut r = csv::Reader::from_path(path).map_err(|e| {
        anyhow::anyhow!("{}: cannot read the series to resume: {e}", path.display())
    })?;
    let mut last = None;
    for rec in r.records() {
        let rec = rec.map_err(|e| anyhow::anyhow!("{}: field `frame`: {e}", path.display()))?;
        let f: usize = rec.get(0).and_then(|v| v.parse().ok()).ok_or_else(|| {
            anyhow::anyhow!("{}: field `frame`: not a frame number", path.display())
        })?;
        if last.is_some_and(|l| f <= l) {
            anyhow::bail!(
                "{}: field `frame`: {f} after {} (not the series of one run)",
                path.display(),
                last.unwrap_or(0)
            );
        }
        last = Some(f);
    }
    Ok(last)
}

use hyperstat::draw::rigidity::RigidPoint;

/// (⟨Z⟩, largest rigid fraction by the pebble game, exactly) of every row of a series file.
fn rigid_points_of(path: &std::path::Path) -> anyhow::Result<Vec<RigidPoint>> {
    #[derive(serde::Deserialize)]
    struct Row {
        z_mean: Option<f64>,
        largest_rigid_fraction_pebble: Option<f64>,
        largest_rigid_fraction_exact: Option<f64>,
    }
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read the series: {e}", path.display()))?;
    r.deserialize::<Row>()
        .map(|row| {
            let row = row.map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            Ok((
                row.z_mean,
                row.largest_rigid_fraction_pebble,
                row.largest_rigid_fraction_exact,
            ))
        })
        .collect()
}

/// An output file, appended to when resuming, else truncated.
fn open_output(p: &std::path::Path, append: bool) -> anyhow::Result<std::fs::File> {
    Ok(std::fs::OpenOptions::new()
        .create(true)
        .append(append)
        .write(true)
        .truncate(!append)
        .open(p)
        .map_err(|source| hyperstat::Error::Write {
            file: p.display().to_string(),
            source,
        })?)
}

/// Run `analyze --frames`.
pub fn run(a: &Args, opts: &ReadOptions, params: &AnalyzeParams) -> anyhow::Result<ExitCode> {
    let (file, spec) = checked_flags(a, params)?;
    let name = hyperstat::error::source_of(file);
    let shard = a
        .shard
        .as_deref()
        .map(hyperstat::shard::Shard::parse)
        .transpose()?;
    if let Some(inputs) = &a.merge {
        return merge(a, inputs, &name, &spec, params, shard.is_some());
    }
    if shard.is_some() && a.series.is_none() {
        anyhow::bail!("--shard writes its rows to --series PATH (and PATH.shard.json for --merge)");
    }
    let (frames, format) = frame_source(a, opts, file, &name, shard.is_some())?;
    let resume_after = match (&a.series, a.resume) {
        (Some(p), true) => done_frames(p)?,
        _ => None,
    };
    let mut series = match &a.series {
        Some(p) => Some(
            csv::WriterBuilder::new()
                .has_headers(resume_after.is_none())
                .from_writer(open_output(p, resume_after.is_some())?),
        ),
        None => None,
    };
    let mut jsonl: Option<Box<dyn std::io::Write>> = match &a.json {
        None => None,
        Some(p) if p.as_os_str() == "-" => Some(Box::new(std::io::stdout())),
        Some(p) => Some(Box::new(open_output(p, resume_after.is_some())?)),
    };
    // A shard: the frames it owns, each read by seeking to it; its manifest once it is done.
    let sharded = match shard {
        Some(sh) => Some(shard_plan(a, file, &name, &spec, sh, params, resume_after)?),
        None => None,
    };
    let Some(spec) = resumed_spec(spec, resume_after, sharded.is_some(), &name) else {
        return Ok(ExitCode::SUCCESS);
    };
    let t0 = std::time::Instant::now();
    let (mut done, mut ok) = (0usize, 0usize);
    let mut last_note = std::time::Instant::now();
    let series_path = a.series.clone();
    let mut points: Vec<SeriesRow> = Vec::new();
    let mut emit = |r: series::FrameResult| -> hyperstat::Result<()> {
        let mut row = SeriesRow::of(r.frame, r.timestep, r.grains_in_file, &r.report);
        row.source = r.label.clone();
        if a.series_svg.is_some() {
            points.push(row.clone());
        }
        done += 1;
        ok += usize::from(r.report.is_ok());
        let wfail = |e: String| hyperstat::Error::Write {
            file: series_path
                .as_ref()
                .map_or("series".into(), |p| p.display().to_string()),
            source: std::io::Error::other(e),
        };
        if let Some(w) = &mut series {
            w.serialize(&row).map_err(|e| wfail(e.to_string()))?;
            w.flush().map_err(|e| wfail(e.to_string()))?;
        }
        if let (Some(w), Ok(rep)) = (&mut jsonl, &r.report) {
            let line = serde_json::to_string(rep).map_err(|e| wfail(e.to_string()))?;
            writeln!(w, "{line}").map_err(|e| wfail(e.to_string()))?;
        }
        if last_note.elapsed().as_secs_f64() > 1.0 || !a.quiet {
            note!("{}", frame_note(&row, &r));
            last_note = std::time::Instant::now();
        }
        Ok(())
    };
    let read = match &sharded {
        Some((_, _, own, starts)) => {
            let frames = own
                .iter()
                .map(|&k| (k, hyperstat::shard::read_frame(file, starts[k], opts)));
            series::run_frames(frames, format, params, a.jobs, &mut emit)?;
            starts.len()
        }
        None => series::run(frames, spec, format, params, a.jobs, &mut emit)?,
    };
    if let Some(w) = &mut jsonl {
        w.flush()?;
    }
    drop(series);
    if let Some((m, mp, _, _)) = &sharded {
        hyperstat::output::write_atomic(mp, &serde_json::to_string_pretty(m)?)?;
    }
    if let Some(svg) = &a.series_svg {
        write_series_svg(a, svg, &name, resume_after, &points)?;
    }
    let msg = format!(
        "{name}: {read} frames read, {done} analysed ({ok} with a contact network) in {:.2} s on {} job(s){}",
        t0.elapsed().as_secs_f64(),
        a.jobs,
        a.series
            .as_ref()
            .map_or(String::new(), |p| format!("; series in {}", p.display()))
    );
    if a.json.as_ref().is_some_and(|p| p.as_os_str() == "-") {
        note!("{msg}");
    } else {
        outln!("{msg}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The flags of `--frames` checked against each other: the file and the frames chosen.
fn checked_flags<'a>(
    a: &'a Args,
    params: &AnalyzeParams,
) -> anyhow::Result<(&'a std::path::PathBuf, FrameSpec)> {
    let Some(file) = &a.file else {
        anyhow::bail!(
            "--frames needs a LAMMPS dump or a lab series (the embedded scene has one frame)"
        );
    };
    let Some(text) = &a.frames else {
        anyhow::bail!(
            "--series, --series-svg, --jobs and --resume go with --frames (a multi-frame LAMMPS dump or a lab series)"
        );
    };
    if a.series_svg.is_some() && params.rigidity.is_none() {
        anyhow::bail!("--series-svg draws the largest rigid cluster against ⟨Z⟩: add --rigidity");
    }
    let spec = FrameSpec::parse(text)?;
    hyperstat::error::require((1..=256).contains(&a.jobs), "jobs", || {
        format!("1 to 256 workers, got {}", a.jobs)
    })?;
    if a.resume && a.series.is_none() {
        anyhow::bail!("--resume continues a --series file; give --series PATH");
    }
    if a.write_forces.is_some() || a.svg.is_some() {
        anyhow::bail!("--write-forces and --svg are for one packing, not --frames");
    }
    Ok((file, spec))
}

/// `--merge`: the shards' series merged into `--series`.
fn merge(
    a: &Args,
    inputs: &[std::path::PathBuf],
    name: &str,
    spec: &FrameSpec,
    params: &AnalyzeParams,
    sharded: bool,
) -> anyhow::Result<ExitCode> {
    if sharded || a.resume || a.json.is_some() || a.series_svg.is_some() {
        anyhow::bail!(
            "--merge only merges shard series: without --shard, --resume, --json and --series-svg"
        );
    }
    let Some(out) = &a.series else {
        anyhow::bail!("--merge writes the merged series to --series PATH");
    };
    let m = hyperstat::shard::merge_series(inputs, out, name, spec, params)?;
    outln!(
        "{name}: {} shards merged, {} rows of {} frames in the file; series in {}",
        m.shards,
        m.rows,
        m.frames_in_file,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The frames to read: a lab series (PeGS layout), else a LAMMPS dump (none when sharded: a
/// shard seeks to its own frames), and their format.
#[allow(clippy::type_complexity)]
fn frame_source<'a>(
    a: &Args,
    opts: &'a ReadOptions,
    file: &std::path::Path,
    name: &str,
    sharded: bool,
) -> anyhow::Result<(
    Box<dyn Iterator<Item = hyperstat::Result<hyperstat::scene::Packing>> + Send + 'a>,
    Format,
)> {
    // A lab series (PeGS layout), else a LAMMPS dump.
    let lab = match a.input.format {
        None | Some(Format::Pegs) => {
            hyperstat::scene::pegs::series(file, opts.pegs.contacts.as_deref())?
        }
        Some(_) => None,
    };
    Ok(match lab {
        Some(_) if sharded => {
            anyhow::bail!("--shard splits LAMMPS dumps (a lab series: one task per folder)")
        }
        Some(list) => {
            if opts.pegs.frame.is_some() {
                anyhow::bail!("--frame reads one frame; --frames chooses among the series");
            }
            note!("{name}: a lab series of {} frame(s)", list.len());
            (Box::new(series::lab_frames(list, opts)), Format::Pegs)
        }
        None if a.input.format.is_some_and(|f| f != Format::Lammps) => {
            anyhow::bail!(
                "--frames reads LAMMPS dumps (--format lammps) and lab series (--format pegs)"
            )
        }
        None if sharded => (Box::new(std::iter::empty()), Format::Lammps),
        None => {
            let content = hyperstat::scene::read_text_stream(file)?;
            (
                Box::new(Trajectory::new(name, content, opts)?),
                Format::Lammps,
            )
        }
    })
}

/// A shard's plan: its manifest, the manifest's path, the frames it still owns and where every
/// frame of the file starts.
type ShardPlan = (
    hyperstat::shard::SeriesManifest,
    std::path::PathBuf,
    Vec<usize>,
    Vec<hyperstat::shard::FrameStart>,
);

/// The plan of shard `sh` (an earlier manifest removed), with a note of its frames.
fn shard_plan(
    a: &Args,
    file: &std::path::Path,
    name: &str,
    spec: &FrameSpec,
    sh: hyperstat::shard::Shard,
    params: &AnalyzeParams,
    resume_after: Option<usize>,
) -> anyhow::Result<ShardPlan> {
    let mp = hyperstat::shard::manifest_path(a.series.as_deref().unwrap_or(file));
    // A manifest from an earlier run must not outlive the rows it described.
    let _ = std::fs::remove_file(&mp);
    let starts = hyperstat::shard::frame_starts(file)?;
    let m = hyperstat::shard::SeriesManifest::new(name, spec, sh, starts.len(), params);
    let own: Vec<usize> = m
        .rows
        .iter()
        .copied()
        .filter(|&k| resume_after.is_none_or(|l| k > l))
        .collect();
    note!(
        "{name}: shard {sh}: {} of the {} frames in the file{}",
        m.rows.len(),
        starts.len(),
        if own.len() < m.rows.len() {
            format!(", {} left after the series' last frame", own.len())
        } else {
            String::new()
        }
    );
    Ok((m, mp, own, starts))
}

/// The frames left to analyse after a resume (from the first chosen frame after the series'
/// last), the spec itself when not resuming or sharded; `None` (with a note) when every chosen
/// frame is in the series already.
fn resumed_spec(
    spec: FrameSpec,
    resume_after: Option<usize>,
    sharded: bool,
    name: &str,
) -> Option<FrameSpec> {
    Some(match resume_after {
        _ if sharded => spec,
        Some(last) if spec.stop.is_some_and(|b| last + 1 >= b) => {
            note!("{}: every chosen frame is in the series already", name);
            return None;
        }
        Some(last) => {
            // The first chosen frame after `last`.
            let mut start = last + 1;
            while !spec.contains(start) {
                start += 1;
            }
            note!("resuming after frame {last} (from frame {start})");
            FrameSpec { start, ..spec }
        }
        None => spec,
    })
}

/// The progress note of an analysed frame: its label or timestep, and its network or status.
fn frame_note(row: &SeriesRow, r: &series::FrameResult) -> String {
    format!(
        "frame {} ({}): {}",
        row.frame,
        match (&row.source, row.timestep) {
            (Some(s), _) => s.clone(),
            (None, Some(t)) => format!("timestep {t}"),
            (None, None) => "timestep ?".into(),
        },
        match (&r.report, row.z_mean) {
            (Ok(_), Some(z)) => format!(
                "g {} k {} ⟨Z⟩ {z:.4} λ {}",
                row.grains.unwrap_or(0),
                row.contacts.unwrap_or(0),
                row.lambda.unwrap_or(0)
            ),
            _ => row.status.to_string(),
        }
    )
}

/// `--series-svg`: the largest rigid cluster against ⟨Z⟩ of every frame (after a resume, the
/// series file's rows).
fn write_series_svg(
    a: &Args,
    svg: &std::path::Path,
    name: &str,
    resume_after: Option<usize>,
    points: &[SeriesRow],
) -> anyhow::Result<()> {
    // Resuming: the frames of the earlier run are in the series file, not in memory.
    let rows = match (&a.series, resume_after) {
        (Some(p), Some(_)) => rigid_points_of(p)?,
        _ => points
            .iter()
            .map(|r| {
                (
                    r.z_mean,
                    r.largest_rigid_fraction_pebble,
                    r.largest_rigid_fraction_exact,
                )
            })
            .collect(),
    };
    let chart = hyperstat::draw::rigidity::fraction_against_z(name, &rows);
    std::fs::write(svg, chart).map_err(|source| hyperstat::Error::Write {
        file: svg.display().to_string(),
        source,
    })?;
    note!("largest rigid cluster against ⟨Z⟩ in {}", svg.display());
    Ok(())
}
