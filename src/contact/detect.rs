//! Contact detection: near pairs from the cell lists of [`super::cells`], gaps and overlaps
//! checked, wall contacts from the box; or the contacts a file lists.

use super::ContactParams;
use crate::error::{Error, Result};
use crate::ids::GrainId;
use crate::scene::{Body, BoxWalls, ContactForce, Packing, Wall};

/// A contact between grain `i` and body `j` (a grain of higher index, or a wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub i: GrainId,
    pub j: Body,
    /// Signed gap (m): negative for an overlap.
    pub gap: f64,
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
    b: &BoxWalls,
    i: usize,
    tol: f64,
    params: &ContactParams,
    out: &mut Vec<Contact>,
) -> Result<()> {
    let d = &p.disks[i];
    for w in Wall::ALL {
        if let Some(gap) = b.gap(d, w) {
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
    let b = *p.walls().ok_or_else(|| Error::Unsupported {
        file: p.source.clone(),
        what: "contact detection in a periodic cell".into(),
    })?;
    let n = p.disks.len();
    let tol = params.gap_tol * p.mean_radius();
    check_resolution(p, tol)?;
    let x: Vec<[f64; 2]> = p.disks.iter().map(|d| [d.x, d.y]).collect();
    let r: Vec<f64> = p.disks.iter().map(|d| d.r).collect();
    let pairs = super::cells::near_pairs(&x, &r, tol, [None, None]);
    let mut out = Vec::with_capacity(pairs.len() + n / 4);
    let mut k = 0;
    for i in 0..n {
        let di = &p.disks[i];
        while k < pairs.len() && pairs[k].0 as usize == i {
            let j = pairs[k].1;
            k += 1;
            let dj = &p.disks[j as usize];
            let gap = ((dj.x - di.x).powi(2) + (dj.y - di.y).powi(2)).sqrt() - di.r - dj.r;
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
                force: None,
            });
        }
        wall_contacts(p, &b, i, tol, params, &mut out)?;
    }
    Ok(out)
}

/// Signed gap of a grain–body pair.
fn gap_of(p: &Packing, b: &BoxWalls, i: GrainId, j: Body) -> f64 {
    let di = &p.disks[i.idx()];
    match j {
        Body::Grain(g) => {
            let dj = &p.disks[g.idx()];
            ((dj.x - di.x).powi(2) + (dj.y - di.y).powi(2)).sqrt() - di.r - dj.r
        }
        Body::Wall(w) => b.gap(di, w).unwrap_or(f64::INFINITY),
    }
}

/// The contacts the file lists (oriented so that `i < j` for grain pairs, in canonical order),
/// plus the wall contacts from geometry when the list has none of them. Each listed contact is
/// checked against the overlap limit; gaps are recorded but not filtered (the file is trusted).
pub fn from_listed(p: &Packing, params: &ContactParams) -> Result<Vec<Contact>> {
    params.validate()?;
    let b = *p.walls().ok_or_else(|| Error::Unsupported {
        file: p.source.clone(),
        what: "contact lists in a periodic cell".into(),
    })?;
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
        let gap = gap_of(p, &b, i, j);
        let small = match j {
            Body::Grain(g) => p.disks[i.idx()].r.min(p.disks[g.idx()].r),
            Body::Wall(_) => p.disks[i.idx()].r,
        };
        if -gap > params.max_overlap * small {
            return Err(overlap_error(p, i.idx(), j, gap, small, params.max_overlap));
        }
        out.push(Contact { i, j, gap, force });
    }
    if !p.walls_listed {
        let tol = params.gap_tol * p.mean_radius();
        for i in 0..p.disks.len() {
            wall_contacts(p, &b, i, tol, params, &mut out)?;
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
        let b = *p.walls().unwrap();
        let tol = params.gap_tol * p.mean_radius();
        let mut out = Vec::new();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                if gap_of(p, &b, GrainId::from(i), Body::Grain(GrainId::from(j))) < tol {
                    out.push((GrainId::from(i), Body::Grain(GrainId::from(j))));
                }
            }
            for w in Wall::ALL {
                if b.gap(&p.disks[i], w).is_some_and(|g| g < tol) {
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
