//! `hyperstat serve`: the lesson ([`crate::lesson`]) on a local web server.
//!
//! HTTP by [`tiny_http`] (synchronous, no async runtime: a small build), with a fixed pool of
//! worker threads ([`pool`]) each taking the next request; the answers are cached per scene
//! ([`state`]), the routes ([`routes`]) answer only the embedded pages and the API. Bound to
//! `127.0.0.1` unless asked otherwise (`--bind`).

pub mod pool;
pub mod routes;
pub mod state;

use crate::lesson::scene::Scene;
use state::State;
use std::net::SocketAddr;
use std::sync::Arc;

/// Worker threads by default: enough for a classroom's concurrent requests to wait in
/// parallel for the cached answers while one computes.
pub const DEFAULT_THREADS: usize = 8;
/// The most worker threads accepted.
pub const MAX_THREADS: usize = 256;

/// What to serve and where.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// Address to bind (`127.0.0.1`: this machine only).
    pub bind: std::net::IpAddr,
    /// Port (0: any free one).
    pub port: u16,
    /// Worker threads.
    pub threads: usize,
}

/// A running server.
pub struct Server {
    http: Arc<tiny_http::Server>,
    state: Arc<State>,
    threads: usize,
}

impl Server {
    /// Bind and load the scenes: the embedded one, the fixtures, then `files` (each read as
    /// `hyperstat analyze FILE` reads it, its errors returned as they are, offered as
    /// `file-0`, `file-1`, …).
    pub fn bind(opts: &ServeOptions, files: &[std::path::PathBuf]) -> crate::Result<Server> {
        crate::error::require((1..=MAX_THREADS).contains(&opts.threads), "threads", || {
            format!("must be 1 to {MAX_THREADS}, got {}", opts.threads)
        })?;
        let state = State::default();
        for (id, s) in crate::lesson::export::builtin_scenes()? {
            state.add(id, s);
        }
        for (i, f) in files.iter().enumerate() {
            let (p, fmt) = crate::scene::load(f, None, &Default::default())?;
            let name = crate::error::source_of(f);
            state.add(format!("file-{i}"), Scene::new(&name, p, Some(fmt))?);
        }
        let addr = SocketAddr::new(opts.bind, opts.port);
        let http = tiny_http::Server::http(addr).map_err(|e| crate::Error::BadParam {
            name: "port",
            reason: format!("cannot listen on {addr}: {e}"),
        })?;
        Ok(Server {
            http: Arc::new(http),
            state: Arc::new(state),
            threads: opts.threads,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> Option<SocketAddr> {
        self.http.server_addr().to_ip()
    }

    /// Serve on the worker threads until [`pool::Handle::stop`]; returns at once.
    pub fn spawn(self) -> pool::Handle {
        pool::spawn(self.http, self.state, self.threads)
    }
}
