//! The lesson: odd and even loops taught in a browser, from the exact code.
//!
//! Four pages (`assets/`: hand-written HTML, CSS and JavaScript, embedded in the binary): Gears
//! (a ring of G disks, its torque matrix, det 2 or 0, the null vector), Loads (exterior torques,
//! the exact tangential forces, the even ring's solvability condition and its family with β as
//! the parameter, α = ½ Σ e), A real packing (faces by parity, Euler's count, a face's row, loop
//! rows added until A₃ is square, with the certified rank) and Friction (the cone check at μ, the
//! mobilized contacts, μ_min).
//!
//! The page solves nothing: every number it shows is a response of this module's API, which
//! calls the library ([`crate::exact::lesson::Lesson`], [`scene::Scene`]). The same requests are
//! answered live by `hyperstat serve` (the `serve` feature, [`crate::serve`]) or ahead of time
//! by [`export::export`] into a `data.js` the static pages read (`hyperstat lesson --out DIR`).
//! Loads typed on the static page cannot be answered ahead; for them `data.js` holds each
//! ring's exact solution operator ([`operator::RingOperator`], built from the library's solves),
//! which the script multiplies with the typed rationals in exact fraction arithmetic.
//!
//! Requests (a path and a query, the same strings in both modes; see [`Query`]):
//! - `ring?g=G&seed=S[&unbalance=1][&beta=B]` and `ring?g=G&loads=E0,E1,…[&beta=B]`: the ring
//!   of `hyperstat loop G --json` (with `--seed S`, or `--loads … --beta B`; `unbalance=1` adds
//!   1 to the seeded e₀);
//! - `ring_operator?g=G`: the exact linear map from loads (and β) to those answers' forces, α and
//!   β ([`operator::RingOperator`]), which the static copy applies to typed loads;
//! - `scenes`: the packings on offer; `scene?id=ID`: the analysis of page 3 (the report of
//!   `hyperstat analyze --json` under `report`);
//! - `rank?id=ID&rows=M`: the certified rank of A₃ with its first M loop rows;
//! - `cone?id=ID&mu=M`: the cone check at μ (`hyperstat analyze --mu M`), the mobilized contacts;
//! - `mu_min?id=ID`: `hyperstat analyze --mu 0.5 --mu-min`'s `mu_min`.

pub mod export;
pub mod operator;
pub mod scene;
pub mod upload;

use crate::exact::lesson::{parse_loads, parse_rational, Lesson};
use serde_json::Value;

/// The pages (one HTML file; the four pages are its sections).
pub const INDEX_HTML: &str = include_str!("assets/index.html");
/// Their style (projector-readable sizes, a colour-blind-safe palette).
pub const LESSON_CSS: &str = include_str!("assets/lesson.css");
/// Their script: controls, drawing, and requests to the API (or to `data.js`).
pub const LESSON_JS: &str = include_str!("assets/lesson.js");

/// The rings the pages offer (G from the control), and that the export computes.
pub const RING_G: std::ops::RangeInclusive<usize> = 3..=16;
/// The load seeds the pages offer.
pub const LOAD_SEEDS: std::ops::RangeInclusive<u64> = 1..=3;
/// The β values of the even ring's slider: integers in this range.
pub const BETA_RANGE: std::ops::RangeInclusive<i64> = -12..=12;
/// The μ values of the friction control: i / 20 for i in this range (0.05 … 1.00).
pub const MU_STEPS: std::ops::RangeInclusive<u32> = 1..=20;

/// μ of step `i` of the friction control, as the page writes it in a request (`0.05`).
pub fn mu_text(i: u32) -> String {
    format!("{:.2}", i as f64 / 20.0)
}

/// The static files of the pages: path → (content type, body). Only these are ever served.
pub fn asset(path: &str) -> Option<(&'static str, &'static str)> {
    match path {
        "/" | "/index.html" => Some(("text/html; charset=utf-8", INDEX_HTML)),
        "/lesson.css" => Some(("text/css; charset=utf-8", LESSON_CSS)),
        "/lesson.js" => Some(("text/javascript; charset=utf-8", LESSON_JS)),
        _ => None,
    }
}

/// The packings every lesson offers besides the embedded one: (id, name, JSON text).
pub const FIXTURES: [(&str, &str, &str); 2] = [
    (
        "dense-200",
        "fixtures/dense-200.json",
        include_str!("../../fixtures/dense-200.json"),
    ),
    (
        "hex",
        "fixtures/hex.json",
        include_str!("../../fixtures/hex.json"),
    ),
];

/// A request's query: `key=value` pairs split at `&`, percent-decoded (`+` is a space).
#[derive(Clone, Debug, Default)]
pub struct Query(Vec<(String, String)>);

/// The longest query accepted (bytes): a ring of 16 grains needs about 200.
pub const MAX_QUERY_BYTES: usize = 4096;

impl Query {
    /// Parse a query string (without the `?`).
    pub fn parse(q: &str) -> crate::Result<Query> {
        crate::error::require(q.len() <= MAX_QUERY_BYTES, "query", || {
            format!("{} bytes; at most {MAX_QUERY_BYTES}", q.len())
        })?;
        let mut v = Vec::new();
        for part in q.split('&').filter(|s| !s.is_empty()) {
            let (k, val) = part.split_once('=').unwrap_or((part, ""));
            v.push((decode(k)?, decode(val)?));
        }
        Ok(Query(v))
    }

    /// The value of `key`, if given.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The value of `key`, which must be given.
    pub fn need(&self, key: &'static str) -> crate::Result<&str> {
        self.get(key).ok_or_else(|| crate::Error::BadParam {
            name: key,
            reason: "missing from the request".into(),
        })
    }

    /// `key` as a number of type T.
    pub fn number<T: std::str::FromStr>(&self, key: &'static str) -> crate::Result<T> {
        let s = self.need(key)?;
        s.parse().map_err(|_| crate::Error::BadParam {
            name: key,
            reason: format!("{:?} is not a valid number here", clip(s)),
        })
    }
}

/// At most 40 characters of a value, for a message.
fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Percent-decode (and `+` → space); invalid escapes or UTF-8 are an error.
fn decode(s: &str) -> crate::Result<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' => {
                let h = b
                    .get(i + 1..i + 3)
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| crate::Error::BadParam {
                        name: "query",
                        reason: format!("bad percent escape in {:?}", clip(s)),
                    })?;
                out.push(h);
                i += 3;
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).map_err(|_| crate::Error::BadParam {
        name: "query",
        reason: "not UTF-8 after decoding".into(),
    })
}

/// G of a ring request: 2 to 64 (the page draws and tabulates at most 64 grains; this bounds
/// the work of a request).
fn ring_g(q: &Query) -> crate::Result<usize> {
    let g: usize = q.number("g")?;
    crate::error::require((2..=crate::exact::lesson::MAX_G).contains(&g), "g", || {
        format!(
            "a ring has 2 to {} grains, got {g}",
            crate::exact::lesson::MAX_G
        )
    })?;
    crate::error::require(g <= 64, "g", || {
        format!("the lesson shows rings of at most 64 grains, got {g}")
    })?;
    Ok(g)
}

/// `ring_operator?g=G`: the exact solution operator of the ring of G grains
/// ([`operator::RingOperator::to_json`]).
pub fn ring_operator(q: &Query) -> crate::Result<Value> {
    Ok(operator::RingOperator::new(ring_g(q)?)?.to_json())
}

/// `ring?…`: the lesson of a ring ([`Lesson::to_json`], the JSON of `hyperstat loop G
/// --json`), from a seed or from given loads with an optional β.
pub fn ring(q: &Query) -> crate::Result<Value> {
    let g = ring_g(q)?;
    let beta = match q.get("beta") {
        Some(b) => Some(parse_rational(b).ok_or_else(|| crate::Error::BadParam {
            name: "beta",
            reason: format!("{:?} is not a rational (p, p/q or a decimal)", clip(b)),
        })?),
        None => None,
    };
    let lesson = match q.get("loads") {
        Some(text) => {
            let e = parse_loads("loads", text)?;
            crate::error::require(e.len() == g, "loads", || {
                format!("{} values for G = {g} grains (one load per grain)", e.len())
            })?;
            Lesson::with_loads(e, beta)?
        }
        None => {
            let seed: u64 = match q.get("seed") {
                Some(_) => q.number("seed")?,
                None => 1,
            };
            let mut loads = Lesson::new(g, seed)?.loads;
            // `unbalance=1`: e₀ + 1, which breaks an even ring's condition Σ (−1)ⁿ e_n = 0.
            match q.get("unbalance") {
                None | Some("0") => {}
                Some("1") => loads[0] += num_rational::BigRational::from_integer(1.into()),
                Some(v) => {
                    return Err(crate::Error::BadParam {
                        name: "unbalance",
                        reason: format!("{:?}: 0 or 1", clip(v)),
                    })
                }
            }
            Lesson::with_loads(loads, beta)?
        }
    };
    Ok(lesson.to_json())
}

/// A request on one scene: `scene`, `rank`, `cone` or `mu_min` (see the module docs).
pub fn scene_request(s: &scene::Scene, what: &str, q: &Query) -> crate::Result<Value> {
    match what {
        "scene" => Ok(s.page_json()),
        "rank" => s.rank_json(q.number("rows")?),
        "cone" => s.cone_json(q.number("mu")?),
        "mu_min" => s.mu_min_json(),
        _ => Err(crate::Error::BadParam {
            name: "request",
            reason: format!("unknown request {:?}", clip(what)),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_decode_and_bad_ones_name_the_field() {
        let q = Query::parse("g=4&loads=1%2C2,3,2&beta=+1").unwrap();
        assert_eq!(q.get("loads"), Some("1,2,3,2"));
        assert_eq!(q.get("beta"), Some(" 1"));
        let j = ring(&q).unwrap();
        assert_eq!(j["beta"], "1");
        for (bad, field) in [
            ("g=x", "`g`"),
            ("g=200", "`g`"),
            ("g=4&loads=1,2", "`loads`"),
            ("g=4&loads=1,2,3,q", "`loads`"),
            ("g=5&beta=1", "`beta`"),
            ("g=4&beta=1/0", "`beta`"),
            ("g=%zz", "`query`"),
        ] {
            let e = Query::parse(bad)
                .and_then(|q| ring(&q))
                .unwrap_err()
                .to_string();
            assert!(e.contains(field) && !e.contains('\n'), "{bad}: {e}");
        }
        assert!(Query::parse(&"a".repeat(MAX_QUERY_BYTES + 1)).is_err());
    }

    #[test]
    fn only_the_embedded_assets_exist() {
        assert!(asset("/").is_some() && asset("/lesson.js").is_some());
        for p in [
            "/../Cargo.toml",
            "/etc/passwd",
            "/lesson.js/..",
            "//lesson.css",
            "/data.js",
        ] {
            assert!(asset(p).is_none(), "{p}");
        }
    }
}
