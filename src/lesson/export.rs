//! `hyperstat lesson --out DIR`: the lesson as static files, every API response it can ask
//! for computed ahead, for a classroom without a server.
//!
//! Writes `index.html` (the served page, with `data.js` loaded before the script),
//! `lesson.css`, `lesson.js` and `data.js` (`window.LESSON_DATA = {request: response, …}`: the
//! same request strings the page sends to `hyperstat serve`, answered by the same functions,
//! [`super::ring`] and [`super::scene_request`]). Opened from disk, the page fetches nothing:
//! no server, no network. What is computed: rings G = 3 … 16 for load seeds 1 … 3, each even
//! ring's balanced loads at every β of the slider, and the loads unbalanced (e₀ + 1); for
//! typed loads, each ring's exact solution operator (`ring_operator?g=G`,
//! [`super::operator::RingOperator`]), which the page applies in exact fraction arithmetic; the
//! embedded scene and the two fixtures with every loop-row count, the cone check at every μ of
//! the control, and μ_min.

use super::scene::Scene;
use super::{Query, BETA_RANGE, FIXTURES, LOAD_SEEDS, MU_STEPS, RING_G};
use crate::scene::Format;
use serde_json::{json, Map, Value};
use std::path::Path;

/// The marker in `index.html` where the export loads `data.js`.
pub const DATA_MARKER: &str = "<!-- lesson data -->";

/// The scenes of the static lesson: the embedded one and the fixtures, as (id, scene).
pub fn builtin_scenes() -> crate::Result<Vec<(String, Scene)>> {
    let mut out = Vec::new();
    let opts = crate::scene::ReadOptions::default();
    let p = crate::scene::parse(
        crate::scene::EMBEDDED_NAME,
        crate::scene::EMBEDDED,
        Format::Json,
        &opts,
    )?;
    out.push((
        "embedded".to_string(),
        Scene::new("the embedded 1681-grain scene", p, Some(Format::Json))?,
    ));
    for (id, name, text) in FIXTURES {
        let p = crate::scene::parse(name, text, Format::Json, &opts)?;
        out.push((id.to_string(), Scene::new(name, p, Some(Format::Json))?));
    }
    Ok(out)
}

/// The entry of a scene in the `scenes` list.
pub fn scene_entry(id: &str, s: &Scene) -> Value {
    json!({
        "id": id,
        "name": s.name,
        "grains": s.analysis().network.g,
        "loop_rows": s.loop_rows(),
    })
}

/// The ring requests of the static lesson, as the page writes them: every G and seed, with
/// every β of the slider for even G, and unbalanced (odd G too: its forces still exist).
pub fn ring_requests() -> Vec<String> {
    let mut out = Vec::new();
    for g in RING_G {
        for seed in LOAD_SEEDS {
            out.push(format!("ring?g={g}&seed={seed}"));
            out.push(format!("ring?g={g}&seed={seed}&unbalance=1"));
            if g % 2 == 0 {
                for b in BETA_RANGE {
                    out.push(format!("ring?g={g}&seed={seed}&beta={b}"));
                }
            }
        }
    }
    out
}

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    /// Requests answered ahead.
    pub requests: usize,
    /// Bytes of `data.js`.
    pub data_bytes: usize,
}

/// Write the static lesson to `dir` (created if missing). `progress` hears one line a stage.
pub fn export(dir: &Path, progress: &mut dyn FnMut(&str)) -> crate::Result<Exported> {
    let write = |name: &str, text: &str| -> crate::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| crate::Error::Write {
            file: path.display().to_string(),
            source,
        })
    };
    std::fs::create_dir_all(dir).map_err(|source| crate::Error::Write {
        file: dir.display().to_string(),
        source,
    })?;
    let mut data = Map::new();
    progress("rings G = 3 … 16");
    for r in ring_requests() {
        let q = Query::parse(r.split_once('?').map_or("", |x| x.1))?;
        data.insert(r, super::ring(&q)?);
    }
    for g in RING_G {
        let r = format!("ring_operator?g={g}");
        let q = Query::parse(r.split_once('?').map_or("", |x| x.1))?;
        data.insert(r, super::ring_operator(&q)?);
    }
    progress("the embedded scene and the fixtures");
    let scenes = builtin_scenes()?;
    data.insert(
        "scenes".into(),
        Value::Array(scenes.iter().map(|(id, s)| scene_entry(id, s)).collect()),
    );
    for (id, s) in &scenes {
        progress(&format!("{id}: loop rows, cone checks at 20 μ, μ_min"));
        let mut ask = |what: &str, query: String| -> crate::Result<()> {
            let q = Query::parse(&query)?;
            let key = format!("{what}?{query}");
            data.insert(key, super::scene_request(s, what, &q)?);
            Ok(())
        };
        ask("scene", format!("id={id}"))?;
        for m in 0..=s.loop_rows() {
            ask("rank", format!("id={id}&rows={m}"))?;
        }
        for i in MU_STEPS {
            ask("cone", format!("id={id}&mu={}", super::mu_text(i)))?;
        }
        ask("mu_min", format!("id={id}"))?;
    }
    let requests = data.len();
    let js = format!(
        "// Computed by `hyperstat lesson` ({} {}): every response the page can ask for.\nwindow.LESSON_DATA = {};\n",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION"),
        Value::Object(data)
    );
    write("data.js", &js)?;
    write(
        "index.html",
        &super::INDEX_HTML.replace(DATA_MARKER, r#"<script src="data.js"></script>"#),
    )?;
    write("lesson.css", super::LESSON_CSS)?;
    write("lesson.js", super::LESSON_JS)?;
    Ok(Exported {
        requests,
        data_bytes: js.len(),
    })
}
