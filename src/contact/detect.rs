//! Contact detection: near pairs from the cell lists of [`super::cells`], gaps and overlaps
//! checked, wall contacts from the box; or the contacts a file lists.

use super::{ContactParams, ContactRule};
use crate::error::{Error, Result};
use crate::ids::GrainId;
use crate::scene::{Body, ContactForce, Packing, Wall};

/// A contact between grain `i` and body `j` (a grain of higher index, or a wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub i: GrainId,
    pub j: Body,
    /// Signed gap (m): negative for an overlap.
    pub gap: f64,
    /// In a periodic cell, the image of `j` that `i` touches: x_j + shift·L (zero otherwise).
    pub shift: [i32; 2],
    /// Forces from the file, in the convention of [`crate::scene`] (oriented from `i`).
    pub force: Option<ContactForce>,
}

fn overlap_error(p: &Packing, i: usize, j: Body, gap: f64, r_small: f64, limit: f64) -> Error {
    Error::Overlap {
        file: p.source.clone(),
        a: p.disks[i].id,
        b: match j {
            Body::Grain(g) => p.disks[g.idx()].id.to_string(),
            Body::Wall(w) => format!("the {} wall", w.name()),
        },
        ratio: -gap / r_small,
        limit,
    }
}

fn wall_contacts(
    p: &Packing,
    i: usize,
    tol: f64,
    params: &ContactParams,
    out: &mut Vec<Contact>,
) -> Result<()> {
    let d = &p.disks[i];
    for w in Wall::ALL {
        if let Some(gap) = p.boundary.gap(d, w) {
            if gap < tol {
                if -gap > params.max_overlap * d.r {
                    return Err(overlap_error(
                        p,
                        i,
                        Body::Wall(w),
                        gap,
                        d.r,
                        params.max_overlap,
                    ));
                }
                out.push(Contact {
                    i: GrainId::from(i),
                    j: Body::Wall(w),
                    gap,
                    shift: [0, 0],
                    force: None,
                });
            }
        }
    }
    Ok(())
}

/// The coordinates must resolve the gap tolerance: their rounding (a few ulps of the largest
/// coordinate) must stay below 1 % of it, or contacts would be decided by rounding.
fn check_resolution(p: &Packing, tol: f64) -> Result<()> {
    if tol <= 0.0 {
        return Ok(());
    }
    let max = p
        .disks
        .iter()
        .map(|d| d.x.abs().max(d.y.abs()) + d.r)
        .fold(0.0f64, f64::max);
    let rounding = 4.0 * f64::EPSILON * max;
    if rounding > 0.01 * tol {
        return Err(Error::Resolution {
            file: p.source.clone(),
            max,
            tol,
            rounding,
        });
    }
    Ok(())
}

/// All contacts of a packing from its geometry: pairs and walls with gap < `gap_tol` r̄, in
/// canonical order (by grain, then partner, then walls). The pairs come from
/// [`super::cells::near_pairs`]. O(n + k) for a packing without large overlaps.
pub fn detect(p: &Packing, params: &ContactParams) -> Result<Vec<Contact>> {
    params.validate()?;
    let n = p.disks.len();
    let tol = params.gap_tol * p.mean_radius();
    check_resolution(p, tol)?;
    check_cell_size(p, tol)?;
    let x: Vec<[f64; 2]> = p.disks.iter().map(|d| [d.x, d.y]).collect();
    let r: Vec<f64> = p.disks.iter().map(|d| d.r).collect();
    let pairs = super::cells::near_pairs(&x, &r, tol, p.boundary.period());
    let mut out = Vec::with_capacity(pairs.len() + n / 4);
    let mut k = 0;
    for i in 0..n {
        let di = &p.disks[i];
        while k < pairs.len() && pairs[k].0 as usize == i {
            let j = pairs[k].1;
            k += 1;
            let dj = &p.disks[j as usize];
            let (d, shift) = p.boundary.min_image([dj.x - di.x, dj.y - di.y]);
            let gap = (d[0] * d[0] + d[1] * d[1]).sqrt() - di.r - dj.r;
            if gap >= tol {
                continue;
            }
            let small = di.r.min(dj.r);
            if -gap > params.max_overlap * small {
                return Err(overlap_error(
                    p,
                    i,
                    Body::Grain(GrainId(j)),
                    gap,
                    small,
                    params.max_overlap,
                ));
            }
            out.push(Contact {
                i: GrainId::from(i),
                j: Body::Grain(GrainId(j)),
                gap,
                shift,
                force: None,
            });
        }
        wall_contacts(p, i, tol, params, &mut out)?;
    }
    if rule_used(&out, params, tol) == ContactRule::Overlap {
        out.retain(|c| c.gap < 0.0);
    }
    Ok(out)
}

/// The rule `detect` applied (see [`ContactRule::Auto`]); `tol` = gap_tol × r̄.
pub fn rule_used(contacts: &[Contact], params: &ContactParams, tol: f64) -> ContactRule {
    match params.rule {
        ContactRule::Auto if contacts.iter().any(|c| c.gap < -tol) => ContactRule::Overlap,
        ContactRule::Auto => ContactRule::Gap,
        r => r,
    }
}

/// A periodic cell must be more than two contact reaches across along each periodic axis
/// (4 r_max + 2 tol): then every pair has one nearest image and the minimum image is the
/// contact's image.
fn check_cell_size(p: &Packing, tol: f64) -> Result<()> {
    let r_max = p.disks.iter().map(|d| d.r).fold(0.0, f64::max);
    let need = super::cells::min_period(r_max, tol);
    for (k, per) in p.boundary.period().iter().enumerate() {
        if let Some(l) = per {
            if *l <= need {
                return Err(Error::BadBox {
                    file: p.source.clone(),
                    reason: format!(
                        "the periodic cell is {l:.3e} m along {}, not more than two contact reaches (4 r_max + 2 tol = {need:.3e} m): a grain could touch two images of another",
                        ["x", "y"][k]
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Signed gap of a grain–body pair and the image shift of `j` (minimum image).
fn gap_of(p: &Packing, i: GrainId, j: Body) -> (f64, [i32; 2]) {
    let di = &p.disks[i.idx()];
    match j {
        Body::Grain(g) => {
            let dj = &p.disks[g.idx()];
            let (d, shift) = p.boundary.min_image([dj.x - di.x, dj.y - di.y]);
            ((d[0] * d[0] + d[1] * d[1]).sqrt() - di.r - dj.r, shift)
        }
        Body::Wall(w) => (p.boundary.gap(di, w).unwrap_or(f64::INFINITY), [0, 0]),
    }
}

/// The contacts the file lists (oriented so that `i < j` for grain pairs, in canonical order),
/// plus the wall contacts from geometry when the list has none of them. Each listed contact is
/// checked against the overlap limit; gaps are recorded but not filtered (the file is trusted).
pub fn from_listed(p: &Packing, params: &ContactParams) -> Result<Vec<Contact>> {
    params.validate()?;
    check_cell_size(p, params.gap_tol * p.mean_radius())?;
    let listed = p.contacts.as_deref().unwrap_or(&[]);
    let mut out = Vec::with_capacity(listed.len() + p.disks.len() / 4);
    for c in listed {
        let (i, j, force) = match c.j {
            // Swapping the ends flips n and t together: fn and ft keep their values, the
            // moment on the new `i` is the opposite one.
            Body::Grain(g) if g < c.i => (
                g,
                Body::Grain(c.i),
                c.force.map(|f| ContactForce {
                    moment: -f.moment,
                    ..f
                }),
            ),
            _ => (c.i, c.j, c.force),
        };
        let (gap, shift) = gap_of(p, i, j);
        let small = match j {
            Body::Grain(g) => p.disks[i.idx()].r.min(p.disks[g.idx()].r),
            Body::Wall(_) => p.disks[i.idx()].r,
        };
        if -gap > params.max_overlap * small {
            return Err(overlap_error(p, i.idx(), j, gap, small, params.max_overlap));
        }
        out.push(Contact {
            i,
            j,
            gap,
            shift,
            force,
        });
    }
    if !p.walls_listed {
        let tol = params.gap_tol * p.mean_radius();
        for i in 0..p.disks.len() {
            wall_contacts(p, i, tol, params, &mut out)?;
        }
    }
    out.sort_by_key(|c| (c.i, c.j));
    for (k, w) in out.windows(2).enumerate() {
        if w[0].i == w[1].i && w[0].j == w[1].j {
            return Err(Error::BadContact {
                file: p.source.clone(),
                index: k + 1,
                reason: format!(
                    "the pair {} – {} is listed twice",
                    p.disks[w[0].i.idx()].id,
                    match w[0].j {
                        Body::Grain(g) => p.disks[g.idx()].id.to_string(),
                        Body::Wall(wall) => wall.name().to_string(),
                    }
                ),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::generate;
    use proptest::prelude::*;

    /// O(n²) reference: every pair and every wall.
    fn brute(p: &Packing, params: &ContactParams) -> Vec<(GrainId, Body)> {
        let tol = params.gap_tol * p.mean_radius();
        let mut out = Vec::new();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                if gap_of(p, GrainId::from(i), Body::Grain(GrainId::from(j))).0 < tol {
                    out.push((GrainId::from(i), Body::Grain(GrainId::from(j))));
                }
            }
            for w in Wall::ALL {
                if p.boundary.gap(&p.disks[i], w).is_some_and(|g| g < tol) {
                    out.push((GrainId::from(i), Body::Wall(w)));
                }
            }
        }
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// The cell list finds exactly the pairs of the O(n²) search, in canonical order.
        #[test]
        fn cell_list_equals_brute_force(n in 2usize..250, seed in 0u64..1000, tol_exp in -9i32..-1) {
            let p = generate::deposition(&generate::DepositionParams::square(n, seed));
            let params = ContactParams { gap_tol: 10f64.powi(tol_exp), ..Default::default() };
            let fast: Vec<_> = detect(&p, &params).unwrap().iter().map(|c| (c.i, c.j)).collect();
            prop_assert_eq!(fast, brute(&p, &params));
        }
    }

    #[test]
    fn listed_contacts_are_reoriented_and_duplicates_rejected() {
        use crate::scene::ListedContact;
        let mut p = generate::triangle();
        let f = ContactForce {
            f_n: 1.0,
            f_t: 0.5,
            moment: 0.25,
        };
        p.contacts = Some(vec![
            ListedContact {
                i: GrainId(1),
                j: Body::Grain(GrainId(0)),
                force: Some(f),
            },
            ListedContact {
                i: GrainId(0),
                j: Body::Wall(Wall::Bottom),
                force: None,
            },
        ]);
        p.walls_listed = true;
        let c = from_listed(&p, &ContactParams::default()).unwrap();
        assert_eq!((c[0].i, c[0].j), (GrainId(0), Body::Grain(GrainId(1))));
        assert_eq!(c[1].j, Body::Wall(Wall::Bottom));
        let f1 = c[0].force.unwrap();
        assert_eq!((f1.f_n, f1.f_t, f1.moment), (1.0, 0.5, -0.25));
        p.contacts.as_mut().unwrap().push(ListedContact {
            i: GrainId(0),
            j: Body::Grain(GrainId(1)),
            force: None,
        });
        assert!(matches!(
            from_listed(&p, &ContactParams::default()),
            Err(Error::BadContact { .. })
        ));
    }
}
