//! A packing for pages 3 and 4 of the lesson: its analysis (the report of `hyperstat analyze`
//! with the command line's defaults), the drawing data (disks, contacts, face polygons), the
//! loop rows of the augmented system, the certified rank of A₃ with its first m loop rows, and
//! the friction-cone check at a μ with the mobilized contacts.
//!
//! Every number comes from the library: [`crate::analyze::analyze`] (the same call and
//! parameters as `hyperstat analyze [--mu M] [--mu 0.5 --mu-min] --json -`),
//! [`crate::stability::rows`] (the loop rows and their order) and [`crate::exact`] (ranks modulo
//! 2⁶¹ − 1). Cost: one analysis per scene (0.08 s for the 1681-grain scene), one elimination per
//! rank asked for, one analysis with the cone check per μ (0.6–2.3 s for the 1681 grains).

use crate::analyze::{analyze, Analysis};
use crate::exact::modp::{Field, P61};
use crate::params::AnalyzeParams;
use crate::scene::{Format, Packing};
use crate::stability::rows::{remove_rows, LoopChoice, LoopRows};
use serde_json::{json, Value};

/// Contacts whose mobilization |f_t| / (μ f_n) exceeds this are at the cone's edge (the
/// report's `at_cone_edge` uses the same threshold, on contacts carrying more than
/// [`CARRYING`] of the largest normal force).
pub const EDGE: f64 = 1.0 - 1e-6;
/// A contact carries load when its normal force exceeds this fraction of the largest.
pub const CARRYING: f64 = 1e-6;

/// The parameters of `hyperstat analyze` with its defaults (theorems on, faces), at `mu`,
/// with the μ_min bisection when `mu_min` (it runs beside a cone check, so it needs a μ).
pub fn cli_params(mu: Option<f64>, mu_min: bool) -> AnalyzeParams {
    AnalyzeParams {
        theorems: true,
        mu,
        mu_min,
        threads: 1,
        cone: crate::solve::cone::ConeParams {
            time_limit: 20.0,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// One analysed packing.
pub struct Scene {
    /// Its name on the page (the file name, or the embedded scene's).
    pub name: String,
    /// The format it was read as.
    pub format: Option<Format>,
    analysis: Analysis,
    /// Loop index (into `faces.loops()`) of each loop row, in the augmented system's order.
    rows: Vec<usize>,
    /// The dropped face loop.
    dropped: Option<usize>,
    /// Torque rows left out (a torus' free bipartite components).
    torque_rows_dropped: Vec<usize>,
    /// Column order of the eliminations (nested dissection of the full augmented matrix).
    order: Vec<u32>,
}

impl Scene {
    /// Analyse `packing` as `hyperstat analyze` does.
    pub fn new(name: &str, packing: Packing, format: Option<Format>) -> crate::Result<Scene> {
        let analysis = analyze(packing, format, &cli_params(None, false))?;
        let (rows, dropped, torque_rows_dropped, order) = {
            let a = &analysis;
            let r = LoopRows::build(&a.packing, &a.network, &a.faces, LoopChoice::Faces(None));
            // Extra rows (winding cycles, paths between bodies) are left out of the drawing's
            // rows: their loops are not faces. Their count is in the report (`theorems`).
            let rows: Vec<usize> = r
                .rows
                .iter()
                .copied()
                .filter(|&i| i < r.loops.len())
                .collect();
            let m = r.matrix(&a.network);
            let order = crate::stability::column_order(&a.packing, &a.network, &m);
            (
                rows,
                r.dropped.as_ref().map(|d| d.index),
                r.torque_rows_dropped.clone(),
                order,
            )
        };
        Ok(Scene {
            name: name.to_string(),
            format,
            analysis,
            rows,
            dropped,
            torque_rows_dropped,
            order,
        })
    }

    /// The analysis.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// Number of loop rows of the augmented system.
    pub fn loop_rows(&self) -> usize {
        self.rows.len()
    }

    /// Torque rows (grains) of the augmented system.
    pub fn torque_rows(&self) -> usize {
        self.analysis.network.g - self.torque_rows_dropped.len()
    }

    /// The points of a contact: the centre of its grain `a` and of its other end (a grain's
    /// centre, at its periodic image, or the contact point on a boundary body).
    fn contact_ends(&self, c: usize) -> ([f64; 2], [f64; 2]) {
        let (p, net) = (&self.analysis.packing, &self.analysis.network);
        let nc = &net.contacts[c];
        let da = &p.disks[net.grain[nc.a as usize].idx()];
        let a = [da.x, da.y];
        let b = if (nc.b as usize) < net.g {
            let db = &p.disks[net.grain[nc.b as usize].idx()];
            let (lx, ly) = p.boundary.cell().map_or((0.0, 0.0), |c| (c.lx, c.ly));
            [
                db.x + nc.shift[0] as f64 * lx,
                db.y + nc.shift[1] as f64 * ly,
            ]
        } else {
            let n = nc.normal.unwrap_or([0.0, 0.0]);
            [da.x + da.r * n[0], da.y + da.r * n[1]]
        };
        (a, b)
    }

    /// The polygon of a face loop in the plane: its grains' centres and, at a boundary body,
    /// the contact points of the walk's two contacts. In a periodic cell the walk is unwrapped:
    /// each step along a contact moves to the image of the next grain that the contact touches
    /// (x_b + shift·L from a, x_a − shift·L from b), and past a body to the image of the next
    /// grain nearest the point where the walk left the body; so a face that crosses the cell's
    /// edge is one polygon sticking out of the cell, drawn again one period over by the page.
    /// `None` when the walk does not close (a loop that winds around the torus) or steps along a
    /// grain's contact with its own image (no direction to step in). O(length).
    fn face_polygon(&self, l: &crate::loops::Loop) -> Option<Vec<[f64; 2]>> {
        let (p, net) = (&self.analysis.packing, &self.analysis.network);
        let g = net.g as u32;
        let len = p.boundary.cell().map_or([0.0, 0.0], |c| [c.lx, c.ly]);
        let centre = |v: u32| {
            let d = &p.disks[net.grain[v as usize].idx()];
            [d.x, d.y]
        };
        // Whole periods (an image) and the point of a position at an image.
        let nearest = |from: [f64; 2], to: [f64; 2]| -> [i64; 2] {
            std::array::from_fn(|i| {
                if len[i] > 0.0 {
                    ((from[i] - to[i]) / len[i]).round() as i64
                } else {
                    0
                }
            })
        };
        let at = |x: [f64; 2], img: [i64; 2]| -> [f64; 2] {
            [x[0] + img[0] as f64 * len[0], x[1] + img[1] as f64 * len[1]]
        };
        // Where a grain touches a body: its centre plus r along the contact's normal.
        let on_body = |k: &crate::contact::NetContact| {
            let x = centre(k.a);
            let nrm = k.normal.unwrap_or([0.0, 0.0]);
            let r = p.disks[net.grain[k.a as usize].idx()].r;
            [x[0] + r * nrm[0], x[1] + r * nrm[1]]
        };
        let n = l.len();
        let first = (0..n).find(|&m| l.vertices[m] < g)?;
        let mut img = [0i64; 2];
        let mut pts = Vec::with_capacity(n + 2);
        // The point where the walk last left a body (the next grain's image is the nearest).
        let mut left_body: Option<[f64; 2]> = None;
        for step in 0..n {
            let m = (first + step) % n;
            let v = l.vertices[m];
            let c = &net.contacts[l.contacts[m].idx()];
            if v < g {
                let x = centre(v);
                if let Some(b) = left_body.take() {
                    img = nearest(b, x);
                }
                pts.push(at(x, img));
                if l.vertices[(m + 1) % n] < g {
                    if c.a == c.b {
                        return None;
                    }
                    let sign = if c.a == v { 1 } else { -1 };
                    img = [
                        img[0] + sign * c.shift[0] as i64,
                        img[1] + sign * c.shift[1] as i64,
                    ];
                }
            } else {
                let into = &net.contacts[l.contacts[(m + n - 1) % n].idx()];
                let a = at(on_body(into), img);
                pts.push(a);
                let b = on_body(c);
                let b = at(b, nearest(a, b));
                pts.push(b);
                left_body = Some(b);
            }
        }
        // Closed: back at the first grain's own image.
        let back = left_body.map_or(img, |b| nearest(b, centre(l.vertices[first])));
        (back == [0, 0]).then_some(pts)
    }

    /// The data of page 3 (and the drawing of page 4): the report, disks, contacts, loops with
    /// their polygons, parities and rows, and the loop sums of the file's forces if it has them.
    pub fn page_json(&self) -> Value {
        let (p, net, faces) = (
            &self.analysis.packing,
            &self.analysis.network,
            &self.analysis.faces,
        );
        let g = net.g as u32;
        let active: std::collections::HashSet<usize> = net.grain.iter().map(|v| v.idx()).collect();
        let disks: Vec<Value> = p
            .disks
            .iter()
            .enumerate()
            .map(|(i, d)| json!([d.x, d.y, d.r, d.id, active.contains(&i)]))
            .collect();
        let contacts: Vec<Value> = (0..net.contacts.len())
            .map(|c| {
                let (a, b) = self.contact_ends(c);
                json!([a[0], a[1], b[0], b[1]])
            })
            .collect();
        let mut row_of = vec![None; faces.loops().len()];
        for (j, &i) in self.rows.iter().enumerate() {
            row_of[i] = Some(j);
        }
        let file_ft: Option<Vec<f64>> = self.analysis.report.input.has_forces.then(|| {
            net.contacts
                .iter()
                .map(|c| c.force.map_or(0.0, |f| f.f_t))
                .collect()
        });
        let outer = faces.outer_loops();
        let loops: Vec<Value> = faces
            .loops()
            .iter()
            .enumerate()
            .map(|(i, (face, l))| {
                // Polygon: grain centres, unwrapped across a periodic cell (the images that touch
                // along the walk); at a body, the contact points of the walk's two contacts.
                let polygon = self.face_polygon(l);
                let wrapped = l
                    .contacts
                    .iter()
                    .any(|c| net.contacts[c.idx()].shift != [0, 0]);
                let grains: Vec<Value> = l
                    .vertices
                    .iter()
                    .map(|&v| {
                        if v < g {
                            json!(p.disks[net.grain[v as usize].idx()].id)
                        } else {
                            json!(net.bodies[(v - g) as usize].name)
                        }
                    })
                    .collect();
                let row = crate::stability::loop_row(l);
                let sums = file_ft.as_ref().map(|ft| loop_sums(l, ft));
                json!({
                    "face": face,
                    "length": l.len(),
                    "parity": if l.len() % 2 == 0 { "even" } else { "odd" },
                    "outer": outer[i],
                    "through_wall": l.wall_visits(g) > 0,
                    "grains": grains,
                    "contacts": l.contacts.iter().map(|c| c.0).collect::<Vec<_>>(),
                    "row": row_of[i],
                    "system_row": row_of[i].map(|j| self.torque_rows() + j),
                    "dropped": self.dropped == Some(i),
                    "row_entries": row,
                    "polygon": polygon,
                    "wrapped": wrapped,
                    "file_alpha": sums.map(|s| s.0),
                    "file_beta": sums.map(|s| s.1),
                })
            })
            .collect();
        let report: Value =
            serde_json::from_str(&self.analysis.report.to_json()).unwrap_or(Value::Null);
        json!({
            "name": self.name,
            "report": report,
            "disks": disks,
            "contacts": contacts,
            "loops": loops,
            "torque_rows": self.torque_rows(),
            "loop_rows": self.loop_rows(),
            "columns": net.k(),
            "has_file_forces": file_ft.is_some(),
            "cell": p.boundary.cell().map(|c| json!({
                "x0": c.x0, "y0": c.y0, "lx": c.lx, "ly": c.ly, "periodic": c.periodic,
            })),
        })
    }

    /// The rank of A₃ / r with the first `m` loop rows (0 ≤ m ≤ [`Scene::loop_rows`]), modulo
    /// the prime 2⁶¹ − 1: a lower bound of the rank over ℚ, equal to it (certified) when it
    /// equals the number of rows (a nonzero minor modulo a prime is nonzero over ℚ).
    pub fn rank_json(&self, m: usize) -> crate::Result<Value> {
        crate::error::require(m <= self.rows.len(), "rows", || {
            format!(
                "{}: {m} loop rows asked for, the scene has {}",
                self.name,
                self.rows.len()
            )
        })?;
        let (net, faces) = (&self.analysis.network, &self.analysis.faces);
        let all = faces.loops();
        let loops: Vec<&crate::loops::Loop> = self.rows[..m].iter().map(|&i| all[i].1).collect();
        let mut mat = crate::stability::augmented(net, &loops);
        remove_rows(&mut mat.rows, &self.torque_rows_dropped);
        let t = std::time::Instant::now();
        let rank = mat.echelon(Field::new(P61), Some(&self.order)).rank();
        let rows = mat.rows.len();
        let cols = net.k();
        Ok(json!({
            "loop_rows": m,
            "rows": rows,
            "cols": cols,
            "rank": rank,
            "square": rows == cols,
            "rows_short": cols.saturating_sub(rows),
            "full_row_rank": rank == rows,
            "certified": rank == rows,
            "certificate": if rank == rows {
                "full row rank modulo 2^61-1: a nonzero minor modulo a prime is nonzero over Q"
            } else {
                "rank modulo 2^61-1: a lower bound of the rank over Q"
            },
            "time_ms": t.elapsed().as_secs_f64() * 1e3,
        }))
    }

    /// The friction-cone check at `mu` (`hyperstat analyze --mu M`): the verdict, the report's
    /// `forces` summary, each contact's mobilization and whether it is at the cone's edge, and
    /// each loop's α and β of the network found.
    pub fn cone_json(&self, mu: f64) -> crate::Result<Value> {
        crate::error::in_range("mu", mu, 1e-6, 1e3)?;
        let a = analyze(
            self.analysis.packing.clone(),
            self.format,
            &cli_params(Some(mu), false),
        )?;
        let Some(forces) = a.report.forces.as_ref() else {
            return Ok(json!({"mu": mu, "feasible": null, "note": a.report.notes}));
        };
        let cone = forces.cone.as_ref();
        let (mob, edge, alpha, beta) = match cone.and_then(|c| c.f_n.as_ref().zip(c.f_t.as_ref())) {
            Some((f_n, f_t)) => {
                let mob = mobilization(f_n, f_t, mu);
                let edge: Vec<usize> = (0..mob.len())
                    .filter(|&c| mob[c].is_some_and(|m| m > EDGE))
                    .collect();
                let (al, be): (Vec<f64>, Vec<f64>) = a
                    .faces
                    .loops()
                    .iter()
                    .map(|(_, l)| loop_sums(l, f_t))
                    .unzip();
                (Some(mob), Some(edge), Some(al), Some(be))
            }
            None => (None, None, None, None),
        };
        let summary = serde_json::to_value(forces).unwrap_or(Value::Null);
        Ok(json!({
            "mu": mu,
            "feasible": summary["feasible"],
            "status": summary["status"],
            "max_mobilization": summary["max_mobilization"],
            "at_cone_edge": summary["at_cone_edge"],
            "recheck": cone.map(|c| c.recheck()),
            "mobilization": mob,
            "edge_contacts": edge,
            "loop_alpha": alpha,
            "loop_beta": beta,
        }))
    }

    /// The smallest μ at which the packing can stand: the `mu_min` of `hyperstat analyze
    /// --mu 0.5 --mu-min` (the bisection does not depend on the μ of the check beside it).
    pub fn mu_min_json(&self) -> crate::Result<Value> {
        let a = analyze(
            self.analysis.packing.clone(),
            self.format,
            &cli_params(Some(0.5), true),
        )?;
        let mm = a
            .report
            .forces
            .as_ref()
            .and_then(|f| serde_json::to_value(f).ok())
            .map(|v| v["mu_min"].clone())
            .unwrap_or(Value::Null);
        Ok(json!({ "mu_min": mm }))
    }
}

/// |f_t| / (μ f_n) of each contact carrying load (`None`: it carries less than [`CARRYING`]
/// of the largest normal force), as the report's `max_mobilization` counts them.
pub fn mobilization(f_n: &[f64], f_t: &[f64], mu: f64) -> Vec<Option<f64>> {
    let fmax = f_n.iter().fold(0.0f64, |a, &b| a.max(b));
    f_n.iter()
        .zip(f_t)
        .map(|(&n, &t)| (n > CARRYING * fmax).then(|| t.abs() / (mu * n)))
        .collect()
}

/// α = Σ f_t and β = the alternating sum from the loop's lowest contact id along the walk (the
/// report's `loop_sums` convention) of a loop.
pub fn loop_sums(l: &crate::loops::Loop, f_t: &[f64]) -> (f64, f64) {
    let n = l.len();
    let start = (0..n).min_by_key(|&i| l.contacts[i]).unwrap_or(0);
    let mut alpha = 0.0;
    let mut beta = 0.0;
    for m in 0..n {
        let f = f_t[l.contacts[(start + m) % n].idx()];
        alpha += f;
        beta += if m % 2 == 0 { f } else { -f };
    }
    (alpha, beta)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn embedded() -> Scene {
        let p = crate::scene::parse(
            crate::scene::EMBEDDED_NAME,
            crate::scene::EMBEDDED,
            Format::Json,
            &Default::default(),
        )
        .unwrap();
        Scene::new("embedded", p, Some(Format::Json)).unwrap()
    }

    #[test]
    fn adding_every_loop_row_makes_the_system_square_with_full_rank() {
        let s = embedded();
        let j = s.page_json();
        let (g, lambda) = (
            j["report"]["euler"]["g"].as_u64().unwrap() as usize,
            j["report"]["euler"]["lambda"].as_u64().unwrap() as usize,
        );
        assert_eq!(s.loop_rows(), lambda - 1);
        let none = s.rank_json(0).unwrap();
        assert_eq!(none["rank"], g);
        assert_eq!(none["square"], false);
        let all = s.rank_json(s.loop_rows()).unwrap();
        assert_eq!(all["square"], true);
        assert_eq!(all["rank"], all["cols"]);
        assert_eq!(all["certified"], true);
        assert!(s.rank_json(s.loop_rows() + 1).is_err());
        // Every face loop but the dropped one has a row; the dropped one is the outer face.
        let loops = j["loops"].as_array().unwrap();
        assert_eq!(loops.iter().filter(|l| l["row"].is_null()).count(), 1);
        assert!(loops
            .iter()
            .any(|l| l["dropped"] == true && l["outer"] == true));
    }

    /// The face polygons of a periodic packing, unwrapped across the cell's edges, are drawn
    /// for every face, and their areas add up to the cell's (the faces of a cellular embedding
    /// tile the torus); faces that cross the edge are marked `wrapped`.
    #[test]
    fn every_face_of_a_torus_is_drawn_and_the_faces_tile_the_cell() {
        for (name, text) in [
            (
                "torus-500",
                include_str!("../../fixtures/periodic/torus-500.json"),
            ),
            (
                "square-4x4",
                include_str!("../../fixtures/periodic/square-4x4.json"),
            ),
        ] {
            let p = crate::scene::parse(name, text, Format::Json, &Default::default()).unwrap();
            let cell = *p.boundary.cell().unwrap();
            let s = Scene::new(name, p, Some(Format::Json)).unwrap();
            let j = s.page_json();
            let loops = j["loops"].as_array().unwrap();
            let mut area = 0.0;
            let mut wrapped = 0;
            for l in loops {
                let poly = l["polygon"]
                    .as_array()
                    .unwrap_or_else(|| panic!("{name}: a face without a polygon: {l}"));
                let pts: Vec<[f64; 2]> = poly
                    .iter()
                    .map(|q| [q[0].as_f64().unwrap(), q[1].as_f64().unwrap()])
                    .collect();
                let n = pts.len();
                let twice: f64 = (0..n)
                    .map(|i| pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1])
                    .sum();
                area += twice.abs() / 2.0;
                wrapped += usize::from(l["wrapped"] == true);
            }
            let cell_area = cell.lx * cell.ly;
            assert!(
                ((area - cell_area) / cell_area).abs() < 1e-9,
                "{name}: faces {area} against the cell {cell_area}"
            );
            assert!(wrapped > 0, "{name}: no face crosses the cell's edge");
            assert_eq!(j["cell"]["lx"].as_f64(), Some(cell.lx));
        }
    }

    #[test]
    fn mobilization_counts_match_the_reports_at_cone_edge() {
        let p = crate::scene::parse(
            "dense-200",
            include_str!("../../fixtures/dense-200.json"),
            Format::Json,
            &Default::default(),
        )
        .unwrap();
        let s = Scene::new("dense-200", p, Some(Format::Json)).unwrap();
        let c = s.cone_json(0.9).unwrap();
        assert_eq!(c["feasible"], "feasible");
        assert_eq!(
            c["edge_contacts"].as_array().unwrap().len() as u64,
            c["at_cone_edge"].as_u64().unwrap()
        );
        let max = c["mobilization"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_f64)
            .fold(0.0, f64::max);
        assert_eq!(max, c["max_mobilization"].as_f64().unwrap());
    }
}
