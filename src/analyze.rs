//! The `analyze` pipeline: packing → contacts → network → report.

use crate::contact::{self, ContactNetwork};
use crate::error::{Error, Result};
use crate::loops::{self, faces::Faces, horton::Mcb, LoopsMode, McbMethod};
pub use crate::params::AnalyzeParams;
use crate::report::{InputInfo, Report};
use crate::scene::{Boundary, Format, Packing};
use std::collections::BTreeMap;
use std::time::Instant;

/// Everything an analysis computed.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The packing as read.
    pub packing: Packing,
    /// Its contact network after rattler removal.
    pub network: ContactNetwork,
    /// The faces of the network: the elementary loops (λ of them).
    pub faces: Faces,
    /// The minimum cycle basis, when computed.
    pub mcb: Option<Mcb>,
    /// The report (JSON and text summary).
    pub report: Report,
}

/// The boundary bodies with their parts and contacts, for the report.
fn body_info(p: &Packing, net: &ContactNetwork) -> Vec<crate::report::BodyInfo> {
    let nb = p.boundary.bodies().len();
    net.bodies
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let rigid = k.checked_sub(nb).map(|r| &p.rigid[r]);
            crate::report::BodyInfo {
                name: b.name.clone(),
                kind: match (&p.boundary, rigid) {
                    (_, Some(_)) => "rigid body",
                    (Boundary::Box(_), None) => "box frame",
                    _ => "wall",
                }
                .into(),
                segments: rigid.map_or(0, |r| r.segments.len()),
                fixed_grains: rigid.map_or(0, |r| r.grains.len()),
                contacts: net.degree((net.g + k) as u32),
            }
        })
        .collect()
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64() * 1e3)
}

/// The minimum cycle basis with the chosen method; with `Check`, all and whether they agree.
/// `None` when the local method was asked for and a component of the network is not a cellular
/// sphere (with `Check`, that counts as a disagreement). `Auto` runs Horton here; resolve it
/// first with [`loops::memory::resolve`] and, where local declines,
/// [`loops::memory::auto_fallback`] (as [`analyze`] does).
pub fn minimum_cycle_basis(
    network: &ContactNetwork,
    faces: &Faces,
    method: McbMethod,
) -> Option<(Mcb, Option<bool>, BTreeMap<String, f64>)> {
    let mut times = BTreeMap::new();
    match method {
        McbMethod::Planar => {
            let (m, t) = timed(|| loops::planar_mcb::planar_mcb(network, faces));
            times.insert("planar".into(), t);
            Some((m, None, times))
        }
        McbMethod::Horton | McbMethod::Auto => {
            let (m, t) = timed(|| loops::horton::horton(network));
            times.insert("horton".into(), t);
            Some((m, None, times))
        }
        McbMethod::Local => {
            let (m, t) = timed(|| loops::local_mcb::local_mcb(network, faces));
            times.insert("local".into(), t);
            m.map(|m| (m, None, times))
        }
        McbMethod::Check => {
            let (a, ta) = timed(|| loops::planar_mcb::planar_mcb(network, faces));
            let (b, tb) = timed(|| loops::horton::horton(network));
            let (c, tc) = timed(|| loops::local_mcb::local_mcb(network, faces));
            times.insert("planar".into(), ta);
            times.insert("horton".into(), tb);
            times.insert("local".into(), tc);
            let lens = |m: &Mcb| {
                let mut v: Vec<usize> = m.cycles.iter().map(|c| c.len()).collect();
                v.sort_unstable();
                v
            };
            let agree = lens(&a) == lens(&b)
                && a.cycles.len() == a.dimension
                && b.cycles.len() == b.dimension
                && c.is_some_and(|c| lens(&c) == lens(&b) && c.cycles.len() == c.dimension);
            Some((a, Some(agree), times))
        }
    }
}

/// Analyse a validated packing. `format` is recorded in the report.
pub fn analyze(
    packing: Packing,
    format: Option<Format>,
    params: &AnalyzeParams,
) -> Result<Analysis> {
    analyze_checked(packing, format, params, &mut |_| true)
}

/// [`analyze`], asking `keep_going(next_stage)` between the stages (contacts, loops, the
/// minimum cycle basis, theorems and forces): `false` stops it with [`Error::Interrupted`]
/// (the Python package's Ctrl-C).
pub fn analyze_checked(
    packing: Packing,
    format: Option<Format>,
    params: &AnalyzeParams,
    keep_going: &mut dyn FnMut(&'static str) -> bool,
) -> Result<Analysis> {
    let source = packing.source.clone();
    let mut stage = |name: &'static str| {
        if keep_going(name) {
            Ok(())
        } else {
            Err(Error::Interrupted {
                what: format!("{source}: analyze, before {name}"),
            })
        }
    };
    params.validate()?;
    check_fits(&packing, params)?;
    stage("contacts")?;
    let (contacts, network, listed) = contacts_and_network(&packing, params)?;
    let input = input_info(&packing, &network, &contacts, listed, format, params);
    let mut report = Report::new(input, params, &packing, &network);
    stage("loops")?;
    let faces = loops::faces::faces(&packing, &network);
    let (euler, z_g) = loops::euler(&network, &faces, packing.boundary.topology());
    let face_loops = loops::face_report(&network, &faces);
    report.euler = Some(euler);
    report.z_g = Some(z_g);
    report.faces = Some(crate::report::FacesReport {
        area_check: loops::area::area_check(&packing, &network, &faces),
    });
    let mut mcb = None;
    if params.loops == LoopsMode::Faces {
        report.loops = Some(face_loops);
    } else {
        stage("the minimum cycle basis")?;
        let (m, method, agree, times) = find_mcb(&packing, &network, &faces, params)?;
        let mr = loops::mcb_report(&packing, &network, &faces, &m, method, agree, times);
        report.loops = Some(if params.loops == LoopsMode::Mcb {
            loops::LoopsReport {
                source: "mcb",
                stats: mr.stats.clone(),
                ..face_loops
            }
        } else {
            face_loops
        });
        report.mcb = Some(mr);
        mcb = Some(m);
    }
    let mu = params.mu.or(packing.mu);
    let has_forces = network.contacts.iter().any(|c| c.force.is_some());
    // A free patch (an open plane without a body) has nothing to hold its loads.
    let free = packing.boundary == Boundary::Open && packing.rigid.is_empty();
    // μ asked for with the rigidity analysis is the rigidity model's: no force solve.
    let mu_for_forces = params.mu.is_some() && params.rigidity.is_none();
    if free && !params.skip_forces && (params.forces || mu_for_forces || params.mu_min) {
        return Err(Error::BadParam {
            name: if mu_for_forces { "mu" } else { "forces" },
            reason: format!(
                "{}: the force solve needs loads and a support, and this frame has no boundary body (an open plane without segments or fixed grains): give its walls, or leave out --mu/--forces/--mu-min",
                packing.source
            ),
        });
    }
    let want_forces = !free && !params.skip_forces && (params.forces || mu.is_some() || has_forces);
    if free && !params.skip_forces && (mu.is_some() || has_forces) {
        report.notes.push(
            "forces: not solved: the frame has no boundary body (an open plane without segments or fixed grains), so no loads are held; rigidity and loops need none".into(),
        );
    }
    if params.theorems || want_forces {
        use crate::stability::rows::{LoopChoice, LoopRows};
        let choice = match (&mcb, params.loops) {
            (Some(m), LoopsMode::Mcb) => LoopChoice::Basis(&m.cycles),
            _ => LoopChoice::Faces(None),
        };
        stage("the loop rows")?;
        let rows = LoopRows::build_on(&packing, &network, &faces, choice, params.threads);
        if params.theorems {
            stage("the theorem checks")?;
            report.theorems = Some(crate::stability::theorems::theorems(
                &packing, &network, &faces, &rows,
            ));
        }
        if want_forces {
            stage("the forces")?;
            let fp = crate::solve::report::ForcesParams {
                mu,
                mu_min: params.mu_min,
                mu_roll: params.mu_roll,
                mu_roll_min: params.mu_roll_min,
                pressure: params.pressure,
                solve: params.solve,
                cone: params.cone,
            };
            // A rank proved over ℚ (by the theorems, or by the drop relation, which runs with
            // `--no-theorems` too) spares the factorisation of a singular matrix.
            let exact_rank = report
                .theorems
                .as_ref()
                .map(|t| &t.augmented_rank)
                .filter(|r| r.exact && r.rows == r.cols)
                .map(|r| r.rank)
                .or(rows.augmented_rank_exact);
            report.forces = Some(crate::solve::report::forces_report(
                &packing, &network, &rows, None, &fp, exact_rank,
            ));
        }
    }
    if has_forces {
        report.loop_sums = Some(loop_sums_report(&network, &faces));
    }
    if has_forces {
        let mu_near = params
            .rigidity
            .and_then(|r| r.model.mu)
            .or(params.mu)
            .or(packing.mu);
        report.measured = crate::solve::measured::measured(
            &packing,
            &network,
            mu_near,
            params.nearest,
            &params.cone,
        );
    }
    if let Some(rp) = &params.rigidity {
        stage("rigidity")?;
        let mut r = crate::rigidity::analyze(&packing, &network, rp);
        r.count_faces(&faces);
        report.rigidity = Some(r);
    }
    Ok(Analysis {
        packing,
        network,
        faces,
        mcb,
        report,
    })
}

/// The checks of `params` against the packing: the planar MCB methods need a planar graph,
/// `--pressure` a packing without boundary bodies.
fn check_fits(packing: &Packing, params: &AnalyzeParams) -> Result<()> {
    if params.loops != LoopsMode::Faces
        && matches!(params.mcb_method, McbMethod::Planar | McbMethod::Check)
        && packing.boundary.topology().is_torus()
    {
        return Err(Error::BadParam {
            name: "mcb-method",
            reason: format!(
                "{}: the planar method (and so check) needs a planar contact graph, and a torus' is not; use --mcb-method horton or local",
                packing.source
            ),
        });
    }
    if params.pressure.is_some() && !packing.bodies().is_empty() {
        return Err(Error::BadParam {
            name: "pressure",
            reason: format!(
                "{}: --pressure sets the scale of a torus' forces (a cell periodic along x and y); this packing has boundary bodies, whose weights set the scale",
                packing.source
            ),
        });
    }
    Ok(())
}

/// The contacts (listed in the file or detected) and their network, with whether they were
/// listed; an error when no grain is left or some are off the walls (unless allowed).
fn contacts_and_network(
    packing: &Packing,
    params: &AnalyzeParams,
) -> Result<(Vec<contact::Contact>, ContactNetwork, bool)> {
    let listed = packing.contacts.is_some();
    let contacts = if listed {
        contact::from_listed(packing, &params.contacts)?
    } else {
        contact::detect(packing, &params.contacts)?
    };
    let network = ContactNetwork::build(packing, &contacts, &params.contacts);
    if network.g == 0 {
        return Err(Error::NothingLeft {
            file: packing.source.clone(),
            rattler_min: params.contacts.rattler_min,
        });
    }
    if !network.components.off_wall.is_empty() && !params.allow_disconnected {
        return Err(Error::Disconnected {
            file: packing.source.clone(),
            grains: network.g,
            off_wall: network.components.off_wall.len(),
            components: network.components.count,
            example: network.components.off_wall[0],
        });
    }
    Ok((contacts, network, listed))
}

/// What the report says of its input: the file, the contacts' source and rule, the boundary.
fn input_info(
    packing: &Packing,
    network: &ContactNetwork,
    contacts: &[contact::Contact],
    listed: bool,
    format: Option<Format>,
    params: &AnalyzeParams,
) -> InputInfo {
    InputInfo {
        file: packing.source.clone(),
        format,
        grains_in_file: packing.len(),
        contacts_source: match (listed, packing.walls_listed) {
            (false, _) => "geometry",
            (true, true) => "file",
            (true, false) => "file (grain-grain) + geometry (walls)",
        }
        .into(),
        contact_rule: match (listed, packing.walls_listed) {
            (true, true) => "listed".into(),
            (true, false) => "listed (walls: gap)".into(),
            _ => crate::names::name_of(&contact::rule_used(
                contacts,
                &params.contacts,
                params.contacts.gap_tol * packing.mean_radius(),
            )),
        },
        boundary: match packing.boundary {
            Boundary::Box(_) => "box".into(),
            Boundary::Periodic { .. } => "periodic".into(),
            Boundary::Open => "open".into(),
        },
        bodies: body_info(packing, network),
        cell: packing.boundary.cell().map(|c| crate::report::CellInfo {
            x0: c.x0,
            y0: c.y0,
            lx: c.lx,
            ly: c.ly,
            axes: c.axes_name().into(),
            lid: c.upper_wall,
            topology: packing.boundary.topology(),
        }),
        width: packing.walls().map(|b| b.width()),
        fill_height: packing.fill_height(),
        mu: packing.mu,
        has_forces: contacts.iter().any(|c| c.force.is_some()),
        lab: packing.meta.get("pegs").cloned(),
    }
}

/// A minimum cycle basis found: the basis, its method, the methods' agreement, their times (ms).
type FoundMcb = (Mcb, McbMethod, Option<bool>, BTreeMap<String, f64>);

/// The minimum cycle basis by the method `--mcb-method` resolves to (`auto`: Horton where
/// the local method declines and Horton fits), with the method, the methods' agreement and
/// their times; an error naming why when none applies.
fn find_mcb(
    packing: &Packing,
    network: &ContactNetwork,
    faces: &Faces,
    params: &AnalyzeParams,
) -> Result<FoundMcb> {
    let available = loops::memory::available_bytes();
    let mut method = loops::memory::resolve(params.mcb_method, network.g, network.k(), available)?;
    let mut found = minimum_cycle_basis(network, faces, method);
    if found.is_none() && params.mcb_method == McbMethod::Auto {
        // The local method declined: Horton where it fits.
        if let Some(h) = loops::memory::auto_fallback(network.g, network.k(), available) {
            method = h;
            found = minimum_cycle_basis(network, faces, h);
        }
    }
    let Some((m, agree, times)) = found else {
        return Err(Error::BadParam {
            name: "mcb-method",
            reason: format!(
                "{}: the local method needs every component of the contact graph to be a cellular sphere or torus (its faces tiling it) and, on a torus, no cycle around it shorter than the longest face it needs; this one is not; {}",
                packing.source,
                if params.mcb_method == McbMethod::Auto {
                    format!(
                        "--mcb-method auto cannot fall back to Horton: its estimate ({:.1} GB) exceeds half the available memory",
                        loops::memory::horton_bytes(network.g, network.k()) / 1e9
                    )
                } else {
                    "use --mcb-method horton".to_string()
                }
            ),
        });
    };
    Ok((m, method, agree, times))
}

/// The loop sums of the file's f_t over the face loops, alone and corrected to the
/// moment-free equilibrium closest to them.
fn loop_sums_report(network: &ContactNetwork, faces: &Faces) -> crate::report::LoopSumsReport {
    use crate::stability::moments;
    let loops: Vec<&loops::Loop> = faces.cycles.iter().flatten().collect();
    let ft: Vec<f64> = network
        .contacts
        .iter()
        .map(|c| c.force.map_or(0.0, |f| f.f_t))
        .collect();
    let alone = moments::loop_sums(&loops, &ft, "f_t");
    let corrected =
        moments::corrected_ft(network, &ft).map(|f| moments::loop_sums(&loops, &f, "corrected"));
    let has_moments = network
        .contacts
        .iter()
        .any(|c| c.force.is_some_and(|f| f.moment != 0.0));
    crate::report::LoopSumsReport {
        note: "α = Σ f_t over a loop; β = alternating sum from the loop's lowest contact id, counter-clockwise (statistics of its sign-free |β| too). `corrected`: loop sums of the moment-free equilibrium closest to the input's f_t (its projection onto A₃ f_t = 0); the difference is the moments' contribution.",
        has_moments,
        from_ft: alone,
        corrected,
    }
}
