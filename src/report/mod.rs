//! The analysis report: one serde struct (the JSON report, a public interface with stable keys)
//! and its readable text rendering.
//!
//! Stable top-level keys: `format_version`, `input`, `params`, `grains`, `contacts`,
//! `wall_contacts`, `rattlers`, `z_mean`, `components`. Later sections are added beside them,
//! never renamed.

use crate::contact::ContactNetwork;
use crate::params::AnalyzeParams;
use crate::scene::{Format, Packing};
use serde::Serialize;

/// Version of the report's layout.
pub const REPORT_VERSION: u32 = 1;

/// What was read.
#[derive(Clone, Debug, Serialize)]
pub struct InputInfo {
    /// The input file (its path, or the name of an embedded packing).
    pub file: String,
    /// The format it was read as (null when not known).
    pub format: Option<Format>,
    /// Grains in the file, rattlers included.
    pub grains_in_file: usize,
    /// `geometry`, `file`, or `file (grain-grain) + geometry (walls)`.
    pub contacts_source: String,
    /// `box`, `periodic` or `open` (no box, no cell: rigid bodies hold the grains).
    pub boundary: String,
    /// The boundary bodies, each one vertex of the contact graph: the box frame, a cell's
    /// separate walls, the file's rigid bodies (segments, fixed grains).
    pub bodies: Vec<BodyInfo>,
    /// The rule that made the contacts from geometry (`gap` or `overlap`; `listed` when the file
    /// lists every contact).
    pub contact_rule: String,
    /// The periodic cell (`boundary` = `periodic`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell: Option<CellInfo>,
    /// Box width (m).
    pub width: Option<f64>,
    /// Height of the highest grain top above the floor (m).
    pub fill_height: f64,
    /// μ recorded in the file or given with --mu.
    pub mu: Option<f64>,
    /// Whether the contacts carry forces.
    pub has_forces: bool,
    /// What the photoelastic lab reader merged and placed (`meta.pegs` of the packing: listings,
    /// disagreements of the two listings, walls), for format `pegs`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lab: Option<serde_json::Value>,
}

/// A boundary body as the report gives it.
#[derive(Clone, Debug, Serialize)]
pub struct BodyInfo {
    /// Its name (`wall` for the box frame; `bottom`, `top`, … for a cell's walls; the file's
    /// label for a rigid body).
    pub name: String,
    /// `box frame`, `wall`, or `rigid body`.
    pub kind: String,
    /// Line segments and fixed grains it is made of (rigid bodies).
    pub segments: usize,
    /// Grains fixed to it (rigid bodies).
    pub fixed_grains: usize,
    /// Its contacts with the active grains.
    pub contacts: usize,
}

/// A periodic cell as the report gives it.
#[derive(Clone, Debug, Serialize)]
pub struct CellInfo {
    /// Lower-left corner x (m).
    pub x0: f64,
    /// Lower-left corner y (m).
    pub y0: f64,
    /// Side along x (m).
    pub lx: f64,
    /// Side along y (m).
    pub ly: f64,
    /// `xy`, `x` or `y`.
    pub axes: String,
    /// Whether a bounded axis has its upper wall.
    pub lid: bool,
    /// The surface the contact graph is drawn on: `torus`, or a capped cylinder (a sphere).
    pub topology: crate::scene::Topology,
}

/// The machine report of `hyperstat analyze`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Version of this report's layout ([`REPORT_VERSION`]).
    pub format_version: u32,
    /// The tool that wrote it.
    pub tool: Tool,
    /// What was read.
    pub input: InputInfo,
    /// The parameters of the analysis.
    pub params: AnalyzeParams,
    /// Active grains g (after rattler removal).
    pub grains: usize,
    /// Contacts k of the network, wall contacts included.
    pub contacts: usize,
    /// Grain–grain contacts.
    pub grain_contacts: usize,
    /// Grain–wall contacts.
    pub wall_contacts: usize,
    /// Grains removed as rattlers.
    pub rattlers: usize,
    /// File ids of the rattlers, in removal order.
    pub rattler_ids: Vec<i64>,
    /// ⟨Z⟩ = 2k/g (the seed's definition, wall contacts in k).
    pub z_mean: f64,
    /// Mean contacts per grain, (2 k_gg + k_gw)/g.
    pub mean_degree: f64,
    /// Number of connected components (the wall vertex included; 1 when all is connected).
    pub components: usize,
    /// Grain counts of the components (the wall's first) and the grains off the wall.
    pub component_detail: crate::contact::Components,
    /// Counts before rattler removal.
    pub raw: RawCounts,
    /// Loop statistics (faces, or the minimum cycle basis with `--loops mcb`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loops: Option<crate::loops::LoopsReport>,
    /// Euler's relation k = g + λ − ε, checked with integers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub euler: Option<crate::loops::EulerCheck>,
    /// The Z–G identity that follows from Euler.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z_g: Option<crate::loops::ZgCheck>,
    /// Checks of the faces beyond Euler's count: the signed-area check (`area_check`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faces: Option<FacesReport>,
    /// The minimum cycle basis and its comparison with the faces.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mcb: Option<crate::loops::McbReport>,
    /// The exact theorem checks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theorems: Option<crate::stability::theorems::Theorems>,
    /// Forces: tangential and normal solves, friction-cone feasibility.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forces: Option<crate::solve::report::ForcesReport>,
    /// Loop sums of the input's forces (α, β), from f_t alone and corrected for the moments.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_sums: Option<LoopSumsReport>,
    /// Rigid clusters, floppy modes and over-constrained contacts (`--rigidity`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rigidity: Option<crate::rigidity::Rigidity>,
    /// The file's forces against balance: per-grain residuals, and the nearest balanced
    /// network in the cone (with `nearest`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<crate::solve::measured::Measured>,
    /// Stages left out, each with its reason in one line.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// The `faces` section.
#[derive(Clone, Debug, Serialize)]
pub struct FacesReport {
    /// The faces' signed areas against the region they tile ([`crate::loops::area`]); `None`
    /// where it is not defined (a cell with one periodic axis, a face winding around a torus).
    pub area_check: Option<crate::loops::area::AreaCheck>,
}

/// The `loop_sums` section.
#[derive(Clone, Debug, Serialize)]
pub struct LoopSumsReport {
    /// How α and β are defined and what `corrected` is, in words.
    pub note: &'static str,
    /// Whether the input carries rolling moments.
    pub has_moments: bool,
    /// From the input's f_t as given.
    pub from_ft: crate::stability::moments::LoopSums,
    /// From the moment-free equilibrium closest to it.
    pub corrected: Option<crate::stability::moments::LoopSums>,
}

/// Tool name and version.
#[derive(Clone, Debug, Serialize)]
pub struct Tool {
    /// `hyperstat`.
    pub name: &'static str,
    /// The crate's version.
    pub version: &'static str,
}

/// Counts before rattler removal.
#[derive(Clone, Debug, Serialize)]
pub struct RawCounts {
    /// Number of grains in the file.
    pub grains: usize,
    /// Number of contacts before rattler removal.
    pub contacts: usize,
    /// ⟨Z⟩ = 2k/g before rattler removal.
    pub z_mean: f64,
}

impl Report {
    /// The report of a network.
    pub fn new(
        input: InputInfo,
        params: &AnalyzeParams,
        p: &Packing,
        net: &ContactNetwork,
    ) -> Report {
        let (rg, rk) = net.raw_counts;
        Report {
            format_version: REPORT_VERSION,
            tool: Tool {
                name: "hyperstat",
                version: env!("CARGO_PKG_VERSION"),
            },
            input,
            params: params.clone(),
            grains: net.g,
            contacts: net.k(),
            grain_contacts: net.k() - net.wall_contacts(),
            wall_contacts: net.wall_contacts(),
            rattlers: net.rattlers.len(),
            rattler_ids: net.rattlers.iter().map(|g| p.disks[g.idx()].id).collect(),
            z_mean: net.z_mean(),
            mean_degree: net.mean_degree(),
            components: net.components.count,
            component_detail: net.components.clone(),
            raw: RawCounts {
                grains: rg,
                contacts: rk,
                z_mean: 2.0 * rk as f64 / rg as f64,
            },
            loops: None,
            euler: None,
            z_g: None,
            faces: None,
            mcb: None,
            theorems: None,
            forces: None,
            loop_sums: None,
            rigidity: None,
            measured: None,
            notes: vec![],
        }
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serialises")
    }
}

/// The count of the force networks' affine set in words: its dimension when the count is not
/// negative, else how many equations the count has beyond the unknowns (no dimension below 0 is
/// printed).
pub fn affine_set_words(dimension: i64) -> String {
    if dimension >= 0 {
        format!("force networks form a {dimension}-dimensional affine set")
    } else {
        format!(
            "over-determined: {} more equations than unknowns (a force network exists only if that many of the rows are dependent)",
            -dimension
        )
    }
}

/// The readable summary (`hyperstat analyze` prints it).
impl std::fmt::Display for Report {
    fn fmt(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.fmt_input(s)?;
        self.fmt_network(s)?;
        self.fmt_loops(s)?;
        self.fmt_mcb(s)?;
        self.fmt_theorems(s)?;
        self.fmt_forces(s)?;
        self.fmt_measured(s)?;
        if let Some(r) = &self.rigidity {
            write!(s, "{r}")?;
        }
        for n in &self.notes {
            writeln!(s, "note: {n}")?;
        }
        writeln!(s, "verdict     {}", self.verdict())
    }
}

/// The sections of the readable summary, in the order [`Report`]'s `Display` prints them.
impl Report {
    /// The input lines: the file, its cell or box, the contact parameters.
    fn fmt_input(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let i = &self.input;
        writeln!(s, "hyperstat {} — {}", self.tool.version, i.file)?;
        writeln!(
            s,
            "  input       {} grains, format {}, contacts from {} (rule: {}){}",
            i.grains_in_file,
            i.format
                .map_or("?".into(), |f| format!("{f:?}").to_lowercase()),
            i.contacts_source,
            i.contact_rule,
            if i.has_forces { " (with forces)" } else { "" }
        )?;
        if let Some(c) = &i.cell {
            writeln!(
                s,
                "  cell        periodic {}, {:.4} × {:.4} mm from ({:.4}, {:.4}) mm{} — {}",
                c.axes,
                c.lx * 1e3,
                c.ly * 1e3,
                c.x0 * 1e3,
                c.y0 * 1e3,
                match (c.axes.as_str(), c.lid) {
                    ("xy", _) => "",
                    (_, true) => ", walls at both ends of the bounded axis",
                    (_, false) => ", a wall at the lower end of the bounded axis only",
                },
                c.topology
            )?;
        }
        if let Some(w) = i.width {
            writeln!(
                s,
                "  box         width {:.4} mm, fill height {:.4} mm",
                w * 1e3,
                i.fill_height * 1e3
            )?;
        }
        let c = &self.params.contacts;
        writeln!(
            s,
            "  params      gap-tol {} r̄, max-overlap {} r, rattler-min {}",
            c.gap_tol, c.max_overlap, c.rattler_min
        )?;
        Ok(())
    }

    /// The network lines: grains, contacts, ⟨Z⟩, mean degree, components.
    fn fmt_network(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(s, "network")?;
        writeln!(
            s,
            "  grains g    {} (after removing {} rattlers)",
            self.grains, self.rattlers
        )?;
        writeln!(
            s,
            "  contacts k  {} ({} grain–grain, {} grain–wall)",
            self.contacts, self.grain_contacts, self.wall_contacts
        )?;
        writeln!(s, "  ⟨Z⟩ = 2k/g  {:.4}", self.z_mean)?;
        writeln!(
            s,
            "  mean degree {:.4}  ((2 k_gg + k_gw)/g)",
            self.mean_degree
        )?;
        writeln!(
            s,
            "  components  {}{}",
            self.components,
            if self.component_detail.off_wall.is_empty() {
                if self.input.cell.as_ref().is_some_and(|c| c.axes == "xy") {
                    String::new()
                } else {
                    " (every grain connected to the walls)".to_string()
                }
            } else {
                format!(
                    " — {} grains NOT connected to the walls",
                    self.component_detail.off_wall.len()
                )
            }
        )?;
        Ok(())
    }

    /// The loop lines: the faces and their histogram, Euler's relation, the areas, Z–G.
    fn fmt_loops(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(l) = &self.loops {
            writeln!(s, "loops ({})", l.source)?;
            writeln!(
                s,
                "  λ faces     {} ({} loops: {} odd, {} even, {} through the wall; {} degenerate, {} bridges)",
                l.faces, l.stats.count, l.stats.odd, l.stats.even, l.stats.through_wall, l.degenerate, l.bridges
            )?;
            let hist: Vec<String> = l
                .stats
                .histogram
                .iter()
                .map(|(g, n)| format!("{g}:{n}"))
                .collect();
            writeln!(s, "  G histogram {}", hist.join(" "))?;
            writeln!(
                s,
                "  ⟨G⟩         {:.4} (the wall counted as a body; {:.4} grains only)",
                l.stats.mean_grains, l.stats.mean_grains_excluding_wall
            )?;
        }
        if let Some(e) = &self.euler {
            writeln!(
                s,
                "  Euler       k = g + λ − ε: {} = {} + {} − {}  {} ({}, B = {})",
                e.k,
                e.g,
                e.lambda,
                if e.epsilon < 0 {
                    format!("({})", e.epsilon)
                } else {
                    e.epsilon.to_string()
                },
                if e.holds { "holds" } else { "FAILS" },
                e.topology,
                e.bodies
            )?;
            if let Some(r) = &e.reason {
                writeln!(s, "              not Euler's relation on the surface: {r}")?;
            }
        }
        if let Some(a) = self.faces.as_ref().and_then(|f| f.area_check.as_ref()) {
            writeln!(
                s,
                "  areas       faces tiling {}: {} of negative area beyond {} outer; Σ A_f = {:.6e} m²{}  {}",
                a.region,
                a.negative_faces,
                a.outer_faces,
                a.sum,
                a.expected.map_or(String::new(), |e| format!(
                    " against {e:.6e} m² (tolerance {:.1e})",
                    a.tolerance
                )),
                if a.holds { "holds" } else { "FAILS" },
            )?;
        }
        if let Some(z) = &self.z_g {
            writeln!(
                s,
                "  Z–G         1/⟨Z⟩ + 1/⟨G⟩ = {:.6} {} 1/2 + ε/2k = {:.6}  {} (Σ G = {}; large-g form 2⟨G⟩/(⟨G⟩−2) = {:.4}, with grains only {:.4})",
                z.lhs,
                if z.holds { "=" } else { "≠" },
                z.rhs,
                if z.holds { "holds exactly" } else { "FAILS" },
                z.sum_walk_lengths,
                z.z_from_g_large_g,
                z.z_from_g_grains_only
            )?;
        }
        Ok(())
    }

    /// The minimum cycle basis lines.
    fn fmt_mcb(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(m) = &self.mcb {
            let hist: Vec<String> = m
                .stats
                .histogram
                .iter()
                .map(|(g, n)| format!("{g}:{n}"))
                .collect();
            writeln!(s, "minimum cycle basis ({:?})", m.method)?;
            writeln!(
                s,
                "  cycles      {} of dimension {}{}",
                m.stats.count,
                m.dimension,
                if m.complete { "" } else { "  INCOMPLETE" }
            )?;
            writeln!(s, "  histogram   {}", hist.join(" "))?;
            writeln!(
                s,
                "  total       {} ({} shorter than the best face basis, {}); {} cycles are not faces, {} of them through the wall",
                m.stats.total_length, m.shorter_than_faces_by, m.faces_basis_total, m.not_faces, m.not_faces_through_wall
            )?;
            if let Some(a) = m.agree {
                writeln!(
                    s,
                    "  Horton = planar: {}",
                    if a { "agree" } else { "DISAGREE" }
                )?;
            }
            let t: Vec<String> = m
                .time_ms
                .iter()
                .map(|(k, v)| format!("{k} {v:.2} ms"))
                .collect();
            writeln!(s, "  time        {}", t.join(", "))?;
        }
        Ok(())
    }

    /// The exact theorems' lines: rank A₃, single loops, safe drops, the augmented matrix.
    fn fmt_theorems(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(t) = &self.theorems {
            writeln!(s, "theorems (exact)")?;
            let g = self.grains;
            writeln!(
                s,
                "  rank A₃     {} of {}  {}",
                t.a3_rank.rank,
                if t.a3_rank.expected == g {
                    format!("g = {g}")
                } else {
                    format!(
                        "g − {} = {} (bipartite components with no boundary body: one dependent torque row each)",
                        g - t.a3_rank.expected,
                        t.a3_rank.expected
                    )
                },
                if t.a3_rank.holds { "holds" } else { "FAILS" }
            )?;
            let sl = &t.single_loop_det;
            writeln!(
                s,
                "  one loop    det = 2 (odd) / 0 with the alternating null vector (even): {} loops checked ({} odd, {} even), {} failures; {} through the wall skipped",
                sl.checked, sl.odd, sl.even, sl.failures, sl.through_wall_skipped
            )?;
            if let Some(sd) = t
                .safe_drops
                .as_ref()
                .filter(|sd| sd.rank_with_all_loops < t.augmented_rank.cols)
            {
                writeln!(
                    s,
                    "  safe drops  none: rank [A₃; all {} face loops] = {} < k = {} ({} relations), every drop is singular",
                    sd.of, sd.rank_with_all_loops, t.augmented_rank.cols, sd.relations
                )?;
            } else if let Some(sd) = &t.safe_drops {
                writeln!(
                    s,
                    "  safe drops  {} of {} face loops{}",
                    sd.count,
                    sd.of,
                    if sd.unsafe_loops.is_empty() {
                        String::new()
                    } else {
                        format!(
                            " (unsafe: {:?}{})",
                            sd.unsafe_loops,
                            if sd.zeros_exact {
                                ", exact"
                            } else {
                                ", zero modulo two primes"
                            }
                        )
                    }
                )?;
            }
            if t.dropped_faces.len() > 1 {
                writeln!(
                    s,
                    "  dropped     faces {:?} (dependent on the rows before them)",
                    t.dropped_faces
                )?;
            } else if let Some(d) = &t.dropped {
                writeln!(
                    s,
                    "  dropped     loop {} (G = {}{})",
                    d.index,
                    d.length,
                    if d.through_wall {
                        ", through the wall"
                    } else {
                        ""
                    }
                )?;
            }
            let mut what = format!("{} {} rows", t.loop_rows, t.loop_set);
            if t.winding_rows > 0 {
                what += &format!(" ({} winding around the cell)", t.winding_rows);
            }
            if t.body_path_rows > 0 {
                what += &format!(" ({} paths between bodies)", t.body_path_rows);
            }
            if t.torque_rows_dropped > 0 {
                what += &format!(", {} dependent torque rows left out", t.torque_rows_dropped);
            }
            writeln!(
                s,
                "  augmented   [A₃; {}]: {} × {}, rank {}  {}",
                what,
                t.augmented_rank.rows,
                t.augmented_rank.cols,
                t.augmented_rank.rank,
                if t.nonsingular {
                    "nonsingular"
                } else {
                    "SINGULAR"
                }
            )?;
            if let Some(nv) = &t.null_vector {
                writeln!(
                    s,
                    "  null vector {} contacts, grains {:?}, loops {:?}{}",
                    nv.contacts.len(),
                    nv.grains,
                    nv.loops,
                    if nv.exact { " (exact)" } else { " (modulo p)" }
                )?;
            }
            let tm: Vec<String> = t
                .time_ms
                .iter()
                .map(|(k, v)| format!("{k} {v:.2} ms"))
                .collect();
            writeln!(s, "  time        {}", tm.join(", "))?;
        }
        Ok(())
    }

    /// The force lines: counts, f_t, f_n, the cones, μ_min, the cell's stress.
    fn fmt_forces(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(f) = &self.forces {
            let t = &f.tangential;
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2e}"));
            writeln!(
                s,
                "forces (model: {}; h = 2k − 3g = {}, with moments 3k − 3g = {}{})",
                f.model,
                f.counts.hyperstaticity_rigid,
                f.counts.hyperstaticity_with_moments,
                if f.counts.dependent_rows + f.counts.pressure_rows > 0 {
                    format!(
                        "; {} dependent rows, {} pressure row: {}",
                        f.counts.dependent_rows,
                        f.counts.pressure_rows,
                        affine_set_words(f.counts.affine_dimension_rigid)
                    )
                } else {
                    String::new()
                }
            )?;
            writeln!(
                s,
                "  f_t         {} from loop sums ({:?}): {:?}, residual {}, condition {}, {:.2} ms{}",
                f.method,
                t.loop_sums,
                t.solution.status,
                opt(f.residual),
                opt(f.condition),
                t.solution.time_s * 1e3,
                match t.exact_rank {
                    Some(r) if r < self.contacts => format!(
                        " (rank {r} of {} proved over Q: not factorised)",
                        self.contacts
                    ),
                    _ => t
                        .vs_input
                        .map_or(String::new(), |d| format!(", vs input f_t {d:.2e}")),
                }
            )?;
            if let Some(n) = &f.normal {
                writeln!(
                    s,
                    "  f_n         {} of A₁ f_n = w − A₂ f_t: {:?}, residual {}, {} tensile, {:.2} ms",
                    n.kind,
                    n.status,
                    opt(n.residual),
                    n.tensile,
                    n.time_s * 1e3
                )?;
            }
            for c in f.cone.iter().chain(f.cone_rigid.iter()) {
                writeln!(
                    s,
                    "  cone [{}{}] μ = {}  {:?} (Clarabel {}), max mobilization {}, {} at the cone's edge, {:.0} ms; {}",
                    c.model,
                    c.mu_roll.map_or(String::new(), |m| format!(", μ_r = {m}")),
                    c.mu,
                    c.feasible,
                    c.status,
                    opt(c.max_mobilization),
                    c.at_cone_edge.map_or("-".into(), |n| n.to_string()),
                    c.time_s * 1e3,
                    c.recheck()
                )?;
            }
            if let Some(c) = &f.cone_fixed_ft {
                writeln!(
                    s,
                    "  cone, f_t fixed by the loop solve (a secondary diagnostic: one f_t of many; the verdict is the cone line above): {:?} (Clarabel {}), max mobilization {}",
                    c.feasible,
                    c.status,
                    opt(c.max_mobilization)
                )?;
            }
            Self::fmt_force_limits(f, s)?;
        }
        Ok(())
    }

    /// The force lines after the cones: μ_min, μ_r,min, the input forces in the cone, the
    /// cell's pressure row and stress.
    fn fmt_force_limits(
        f: &crate::solve::report::ForcesReport,
        s: &mut std::fmt::Formatter<'_>,
    ) -> std::fmt::Result {
        if let Some(m) = &f.mu_min {
            writeln!(
                s,
                "  μ_min       {} [{}] (infeasible below {}, tolerance {}, {} solves, {:.2} s){}",
                m.mu_min.map_or("-".into(), |v| format!("{v:.4e}")),
                m.model,
                m.infeasible_below
                    .map_or("-".into(), |v| format!("{v:.4e}")),
                m.rel_tol,
                m.solves,
                m.time_s,
                m.note.as_ref().map_or(String::new(), |n| format!(" — {n}"))
            )?;
        }
        if let Some(m) = &f.mu_roll_min {
            writeln!(
                s,
                "  μ_r,min     {} [{}] at μ = {} (infeasible below {}, {} solves){}",
                m.mu_min.map_or("-".into(), |v| format!("{v:.4e}")),
                m.model,
                f.mu.unwrap_or(f64::NAN),
                m.infeasible_below
                    .map_or("-".into(), |v| format!("{v:.4e}")),
                m.solves,
                m.note.as_ref().map_or(String::new(), |n| format!(" — {n}"))
            )?;
        }
        if let Some(i) = &f.input_in_cone {
            writeln!(
                s,
                "  input forces in the cone: max mobilization {:.4}, {} violations",
                i.max_mobilization, i.violations
            )?;
        }
        if let Some(cs) = &f.cell_stress {
            writeln!(
                s,
                "  cell        pressure row Σ f_n ℓ = 2 A p with p = {:.4e} N/m ({}), A = {:.4e} m²; {} dependent force rows left out",
                cs.pressure, cs.pressure_source, cs.area, cs.dropped_force_rows
            )?;
            if let (Some(st), Some(n)) = (cs.stress, cs.network) {
                writeln!(
                    s,
                    "  stress      σ of the {} network [xx xy; yx yy] = [{:.4e} {:.4e}; {:.4e} {:.4e}] N/m, tr σ/2 = {:.4e} N/m, |σxy − σyx|/p = {:.1e}",
                    n,
                    st[0],
                    st[1],
                    st[2],
                    st[3],
                    cs.network_pressure.unwrap_or(f64::NAN),
                    cs.asymmetry.unwrap_or(f64::NAN)
                )?;
            }
            if let (Some(st), Some("cone")) = (cs.file_stress, cs.network) {
                writeln!(
                    s,
                    "  stress      σ of the file's forces = [{:.4e} {:.4e}; {:.4e} {:.4e}] N/m",
                    st[0], st[1], st[2], st[3]
                )?;
            }
        }
        Ok(())
    }

    /// The loop sums' lines and the measured forces' balance.
    fn fmt_measured(&self, s: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(l) = &self.loop_sums {
            for ls in std::iter::once(&l.from_ft).chain(l.corrected.iter()) {
                writeln!(
                    s,
                    "loop sums ({:>9}) ⟨α⟩odd {:.3e} N, ⟨α⟩even {:.3e} N, ⟨β⟩even {:.3e} N, ⟨|β|⟩even {:.3e} N ({} odd, {} even loops)",
                    ls.from, ls.alpha_odd, ls.alpha_even, ls.beta_even, ls.abs_beta_even, ls.odd_loops, ls.even_loops
                )?;
            }
        }
        if let Some(m) = &self.measured {
            writeln!(
                s,
                "measured    balance of the file's forces per grain: force residual / load median {:.3}, 90% {:.3}, max {:.3} (grain {}); torque residual / (r load) median {:.3}, max {:.3}; {} of {} grains above 10%",
                m.force_residual.median,
                m.force_residual.p90,
                m.force_residual.max,
                m.force_residual.worst_grain.map_or("-".into(), |g| g.to_string()),
                m.torque_residual.median,
                m.torque_residual.max,
                m.grains_over_10_percent,
                m.grains
            )?;
            if let Some(n) = &m.nearest {
                writeln!(
                    s,
                    "  nearest   balanced network in the cone (μ {}): {} ({}), distance {} of the measured forces, largest change {} of the mean |f|, re-check {}, {} at the cone's edge; {:.1} ms",
                    n.mu.map_or("unknown: f_n ≥ 0 only".into(), |m| m.to_string()),
                    crate::names::name_of(&n.status),
                    n.solver_status,
                    n.relative_distance.map_or("-".into(), |d| format!("{:.3}", d)),
                    n.max_change.map_or("-".into(), |d| format!("{:.3}", d)),
                    n.recheck_residual.map_or("-".into(), |d| format!("{:.1e}", d)),
                    n.at_cone_edge.map_or("-".into(), |d| d.to_string()),
                    n.time_ms
                )?;
            }
        }
        Ok(())
    }
}

impl Report {
    /// The one-line verdict that ends the text report: the checks that ran, split into those
    /// that hold and those that fail (Euler, the Z–G identity, the face areas, rank A₃, the
    /// single loops, the augmented system), then the friction-cone verdict when forces were
    /// checked (the first cone check: the model asked for).
    pub fn verdict(&self) -> String {
        let (mut holds, mut fails): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
        let mut judge = |name: String, ok: bool| {
            if ok {
                holds.push(name)
            } else {
                fails.push(name)
            }
        };
        if let Some(e) = &self.euler {
            judge("Euler".into(), e.holds);
        }
        if let Some(z) = &self.z_g {
            judge("Z–G".into(), z.holds);
        }
        if let Some(a) = self.faces.as_ref().and_then(|f| f.area_check.as_ref()) {
            judge("areas".into(), a.holds);
        }
        if let Some(t) = &self.theorems {
            judge("rank A₃".into(), t.a3_rank.holds);
            judge("single loops".into(), t.single_loop_det.failures == 0);
            let exact_null = t.null_vector.as_ref().is_some_and(|n| n.exact);
            let words = if t.nonsingular {
                "augmented system nonsingular"
            } else if exact_null {
                "augmented system singular (exact null vector)"
            } else {
                "augmented system singular without an exact null vector"
            };
            judge(words.into(), t.nonsingular || exact_null);
        }
        let mut parts = Vec::new();
        if !holds.is_empty() {
            parts.push(format!("holds: {}", holds.join(", ")));
        }
        if !fails.is_empty() {
            parts.push(format!("FAILS: {}", fails.join(", ")));
        }
        let cone = self
            .forces
            .as_ref()
            .and_then(|f| f.cone.as_ref().or(f.cone_rigid.as_ref()));
        if let Some(c) = cone {
            use crate::solve::cone::Feasibility as F;
            let what = match c.feasible {
                F::Feasible => "stands",
                F::Infeasible => "cannot stand",
                F::Almost => "undecided (no re-check passed)",
                F::NumericalTrouble => "undecided (numerical trouble)",
            };
            parts.push(format!("forces: {what} at μ = {} [{}]", c.mu, c.model));
        }
        if parts.is_empty() {
            "nothing checked".into()
        } else {
            parts.join("; ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A negative count is said in words, never as a negative dimension.
    #[test]
    fn an_over_determined_count_is_said_in_words() {
        assert_eq!(
            affine_set_words(3),
            "force networks form a 3-dimensional affine set"
        );
        let w = affine_set_words(-4);
        assert!(w.starts_with("over-determined: 4 more equations"), "{w}");
        assert!(!w.contains("dimensional"), "{w}");
    }
}
