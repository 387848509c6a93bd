//! `hyperstat serve` (the lesson on a local web server) and `hyperstat lesson --out DIR` (the
//! same pages as static files).

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Packings to offer besides the embedded scene and the two fixtures (read as `analyze`
    /// reads them; a bad one stops the server before it starts).
    pub files: Vec<PathBuf>,
    /// Port to listen on (0: any free one; the address is printed).
    #[arg(long, default_value_t = 8017)]
    pub port: u16,
    /// Address to listen on: 127.0.0.1 is this machine only; 0.0.0.0 opens it to the network.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Worker threads answering requests.
    #[arg(long, default_value_t = hyperstat::serve::DEFAULT_THREADS)]
    pub threads: usize,
}

/// Run `serve` (until killed).
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let opts = hyperstat::serve::ServeOptions {
        bind: a.bind,
        port: a.port,
        threads: a.threads,
    };
    let server = hyperstat::serve::Server::bind(&opts, &a.files)?;
    match server.addr() {
        Some(addr) => outln!("serving the lesson at http://{addr}/ (Ctrl-C stops it)"),
        None => outln!("serving the lesson"),
    }
    server.spawn().join();
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `lesson`.
#[derive(clap::Args)]
pub struct LessonArgs {
    /// Folder to write index.html, lesson.css, lesson.js and data.js to (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Run `lesson`.
pub fn run_lesson(a: LessonArgs) -> anyhow::Result<ExitCode> {
    let t = std::time::Instant::now();
    // A folder that cannot be written is named with its flag: "--out /proc/x: cannot write: …".
    let e =
        hyperstat::lesson::export::export(&a.out, &mut |s| note!("lesson: {s}")).map_err(|e| {
            match e {
                hyperstat::Error::Write { .. } => anyhow::anyhow!("--out {e}"),
                e => e.into(),
            }
        })?;
    outln!(
        "wrote {} ({} answers ahead, data.js {:.1} MB, {:.1} s); open {}",
        a.out.display(),
        e.requests,
        e.data_bytes as f64 / 1e6,
        t.elapsed().as_secs_f64(),
        a.out.join("index.html").display()
    );
    Ok(ExitCode::SUCCESS)
}
