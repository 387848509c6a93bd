//! Requests to responses: the embedded pages, the JSON API and uploads.
//!
//! Only the embedded assets ([`crate::lesson::asset`]) and the API are answered; no path is
//! ever mapped to the file system (the files given on the command line are read once at the
//! start and offered by id), so `..` or an absolute path reaches nothing: 404.

use super::state::State;
use crate::lesson::scene::Scene;
use crate::lesson::upload::{clean_name, read_upload, MAX_UPLOAD_BYTES};
use crate::lesson::Query;
use serde_json::{json, Value};
use std::io::Read;

/// A response: status, content type, body.
pub struct Reply {
    /// HTTP status code.
    pub status: u16,
    /// The `Content-Type` header.
    pub content_type: &'static str,
    /// The body.
    pub body: String,
}

impl Reply {
    fn json(status: u16, v: &Value) -> Reply {
        Reply {
            status,
            content_type: "application/json",
            body: v.to_string(),
        }
    }

    /// An error: `{"error": line}`.
    pub fn error(status: u16, line: impl Into<String>) -> Reply {
        Reply::json(status, &json!({ "error": line.into() }))
    }
}

/// Answer `GET path?query`.
pub fn get(state: &State, url: &str) -> Reply {
    let (path, query) = url.split_once('?').unwrap_or((url, ""));
    if let Some((ct, body)) = crate::lesson::asset(path) {
        return Reply {
            status: 200,
            content_type: ct,
            body: body.to_string(),
        };
    }
    let Some(what) = path.strip_prefix("/api/") else {
        return Reply::error(404, format!("not found: {}", clip(path)));
    };
    match what {
        "scenes" => Reply::json(200, &state.list()),
        "ring" => match Query::parse(query).and_then(|q| crate::lesson::ring(&q)) {
            Ok(v) => Reply::json(200, &v),
            Err(e) => Reply::error(400, e.to_string()),
        },
        "ring_operator" => match Query::parse(query).and_then(|q| crate::lesson::ring_operator(&q))
        {
            Ok(v) => Reply::json(200, &v),
            Err(e) => Reply::error(400, e.to_string()),
        },
        "scene" | "rank" | "cone" | "mu_min" => {
            let id = match Query::parse(query) {
                Ok(q) => q.get("id").unwrap_or("").to_string(),
                Err(e) => return Reply::error(400, e.to_string()),
            };
            let Some(entry) = state.get(&id) else {
                return Reply::error(404, format!("parameter `id`: no scene {:?}", clip(&id)));
            };
            match entry.answer(what, query) {
                Ok(v) => Reply::json(200, &v),
                Err(e) => Reply::error(400, e),
            }
        }
        _ => Reply::error(404, format!("not found: {}", clip(path))),
    }
}

/// Answer `POST /api/upload?name=FILE` with the file's bytes as the body (at most
/// [`MAX_UPLOAD_BYTES`]; `declared` is the request's Content-Length).
pub fn upload(state: &State, url: &str, declared: Option<usize>, body: &mut dyn Read) -> Reply {
    let (path, query) = url.split_once('?').unwrap_or((url, ""));
    if path != "/api/upload" {
        return Reply::error(404, format!("not found: {}", clip(path)));
    }
    let name = match Query::parse(query) {
        Ok(q) => clean_name(q.get("name").unwrap_or("upload")),
        Err(e) => return Reply::error(400, e.to_string()),
    };
    let too_large = |n: String| {
        Reply::error(
            413,
            format!(
                "{name}: {n} bytes is larger than the {} MiB an upload may have",
                MAX_UPLOAD_BYTES >> 20
            ),
        )
    };
    if let Some(n) = declared.filter(|&n| n > MAX_UPLOAD_BYTES) {
        return too_large(n.to_string());
    }
    let mut bytes = Vec::new();
    if let Err(e) = body
        .take(MAX_UPLOAD_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
    {
        return Reply::error(400, format!("{name}: cannot read the upload: {e}"));
    }
    if bytes.len() > MAX_UPLOAD_BYTES {
        return too_large(format!("more than {MAX_UPLOAD_BYTES}"));
    }
    match read_upload(&name, &bytes).and_then(|(p, f)| Scene::new(&name, p, Some(f))) {
        Ok(scene) => {
            let entry = crate::lesson::export::scene_entry("", &scene);
            let id = state.add_upload(scene);
            let mut v = entry;
            v["id"] = json!(id);
            Reply::json(200, &v)
        }
        Err(e) => Reply::error(400, e.to_string()),
    }
}

/// At most 60 characters of a path, for a message.
fn clip(s: &str) -> String {
    s.chars().take(60).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(r: &Reply) -> String {
        let v: Value = serde_json::from_str(&r.body).unwrap();
        v["error"].as_str().unwrap().to_string()
    }

    #[test]
    fn serve_answers_only_the_assets_and_the_api() {
        let state = State::default();
        for p in [
            "/../Cargo.toml",
            "/etc/passwd",
            "/fixtures/ring4.json",
            "/api/../Cargo.toml",
            "/%2e%2e/Cargo.toml",
            "/src/lib.rs",
            "/lesson.js/../../Cargo.toml",
        ] {
            let r = get(&state, p);
            assert_eq!(r.status, 404, "{p}");
            assert!(!r.body.contains("[package]"), "{p}");
        }
        let r = get(&state, "/lesson.js");
        assert_eq!((r.status, r.body.contains("LESSON_DATA")), (200, true));
        let r = get(&state, "/api/ring?g=3");
        let v: Value = serde_json::from_str(&r.body).unwrap();
        assert_eq!((r.status, &v["det"]), (200, &json!("2")));
        let r = get(&state, "/api/ring?g=x");
        assert_eq!(r.status, 400);
        assert!(error_of(&r).contains("`g`"));
        let r = get(&state, "/api/ring_operator?g=4");
        let v: Value = serde_json::from_str(&r.body).unwrap();
        assert_eq!(
            (r.status, &v["condition"]),
            (200, &json!(["1", "-1", "1", "-1"]))
        );
        assert_eq!(get(&state, "/api/ring_operator?g=65").status, 400);
        assert_eq!(get(&state, "/api/scene?id=nope").status, 404);
    }

    #[test]
    fn serve_bounds_uploads_and_gives_the_readers_one_line_errors() {
        let state = State::default();
        let url = "/api/upload?name=big.json";
        // Declared too large: refused before reading.
        let r = upload(&state, url, Some(MAX_UPLOAD_BYTES + 1), &mut &b"{"[..]);
        assert_eq!(r.status, 413);
        assert!(error_of(&r).starts_with("big.json: 8388609 bytes is larger than the 8 MiB"));
        // Not declared (chunked): reading stops past the bound.
        let big = vec![b' '; MAX_UPLOAD_BYTES + 10];
        let r = upload(&state, url, None, &mut &big[..]);
        assert_eq!(r.status, 413, "{}", r.body);
        // A bad file: the reader's one line, naming it.
        let r = upload(
            &state,
            "/api/upload?name=d/bad.json",
            None,
            &mut &b"{\"a\": "[..],
        );
        assert_eq!(r.status, 400);
        let e = error_of(&r);
        assert!(e.starts_with("bad.json:") && !e.contains('\n'), "{e}");
        // A good one is offered by id.
        let hex = include_bytes!("../../fixtures/hex.json");
        let r = upload(&state, "/api/upload?name=hex.json", None, &mut &hex[..]);
        assert_eq!(r.status, 200, "{}", r.body);
        let v: Value = serde_json::from_str(&r.body).unwrap();
        assert_eq!((&v["id"], &v["grains"]), (&json!("upload-1"), &json!(11)));
        assert_eq!(get(&state, "/api/scene?id=upload-1").status, 200);
    }
}
