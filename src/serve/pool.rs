//! The worker threads: each takes the next request from the listener and answers it.

use super::routes::{self, Reply};
use super::state::State;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// The running workers.
pub struct Handle {
    http: Arc<tiny_http::Server>,
    stop: Arc<AtomicBool>,
    workers: Vec<JoinHandle<()>>,
}

impl Handle {
    /// Stop the workers (each finishes its request) and wait for them.
    pub fn stop(self) {
        self.stop.store(true, Ordering::SeqCst);
        for _ in &self.workers {
            self.http.unblock();
        }
        for w in self.workers {
            let _ = w.join();
        }
    }

    /// Wait for the workers (they run until stopped: for the command line, forever).
    pub fn join(self) {
        for w in self.workers {
            let _ = w.join();
        }
    }
}

/// Start `threads` workers on `http`.
pub fn spawn(http: Arc<tiny_http::Server>, state: Arc<State>, threads: usize) -> Handle {
    let stop = Arc::new(AtomicBool::new(false));
    let workers = (0..threads)
        .map(|_| {
            let (http, state, stop) = (http.clone(), state.clone(), stop.clone());
            std::thread::spawn(move || {
                while !stop.load(Ordering::SeqCst) {
                    match http.recv() {
                        Ok(rq) => answer(&state, rq),
                        Err(_) => break,
                    }
                }
            })
        })
        .collect();
    Handle {
        http,
        stop,
        workers,
    }
}

/// Answer one request (a failed write to a client that went away is ignored).
fn answer(state: &State, mut rq: tiny_http::Request) {
    let url = rq.url().to_string();
    let reply = match rq.method() {
        tiny_http::Method::Get | tiny_http::Method::Head => {
            // A computation's panic (a bug) is a 500 for this request, not a dead worker.
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| routes::get(state, &url)))
                .unwrap_or_else(|_| Reply::error(500, "internal error"))
        }
        tiny_http::Method::Post => {
            let declared = rq.body_length();
            let st = state;
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                routes::upload(st, &url, declared, rq.as_reader())
            }))
            .unwrap_or_else(|_| Reply::error(500, "internal error"))
        }
        _ => Reply::error(405, "only GET and POST"),
    };
    let headers = [
        ("Content-Type", reply.content_type),
        // Nothing from elsewhere: scripts, styles, images and requests from this server only.
        (
            "Content-Security-Policy",
            "default-src 'self'; img-src 'self' data:; style-src 'self'",
        ),
        ("Cache-Control", "no-store"),
        ("X-Content-Type-Options", "nosniff"),
    ];
    let mut resp = tiny_http::Response::from_string(reply.body).with_status_code(reply.status);
    for (k, v) in headers {
        if let Ok(h) = tiny_http::Header::from_bytes(k.as_bytes(), v.as_bytes()) {
            resp = resp.with_header(h);
        }
    }
    let _ = rq.respond(resp);
}
