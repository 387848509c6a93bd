//! The elimination of the two halves of a nested-dissection order on two threads, with the
//! one-thread result.
//!
//! The order's top cut puts positions `[0, L)` (left half), `[L, L + R)` (right half) and the
//! separator after them; no row but the long ones meets both halves. Rows are inserted by
//! their first position, so the one-thread elimination inserts the left rows, then the right
//! rows, then the rest (the rows that start in the separator, and the long rows). A left row
//! is reduced against left pivots — stored by earlier left rows — until its leading position
//! reaches the separator, then against separator pivots stored by earlier left rows; it never
//! meets a right position (its columns and every left pivot row's lie in the left half and the
//! separator). A right row likewise, after all the left rows.
//!
//! So the work splits without changing a single operation: one thread inserts the left rows,
//! each stopped when it reaches the separator, and then resumes the stopped ones in their
//! order; the other thread, meanwhile, inserts the right rows into an echelon form of its own,
//! stopping them likewise. The right half's stored rows are then appended (their numbers, and
//! the multipliers that name them, shifted by the left's count), and its stopped rows resumed
//! in their order, then the rest. Each row undergoes the same reductions in the same order, so
//! the stored rows, the pivots, the dependent rows (put back in insertion order) and the
//! multipliers are the one-thread ones; only the numbering of the stored rows differs (each
//! still names only rows stored before it, as [`Multipliers::left_kernel`] needs).
//!
//! Time: the larger of the two halves' eliminations plus the separator's, against their sum;
//! memory: a second accumulator and pivot map (12 bytes a column).

use super::{Echelon, Halves, Multipliers, Pending, Scratch, LONG_ROW};

impl Halves {
    /// Whether the split is usable on these rows (sorted as inserted): both halves nonempty
    /// and within the columns, and no row that starts in the left half has an entry in the
    /// right half (else the one-thread order would not be reproduced, and the caller falls
    /// back to one thread).
    pub(super) fn separates(&self, input: &[Pending], n: usize) -> bool {
        let (l, r) = (self.left, self.right);
        if l == 0 || r == 0 || l + r > n {
            return false;
        }
        input.iter().take_while(|p| starts_before(p, l)).all(|p| {
            p.v.iter()
                .all(|e| (e.0 as usize) < l || e.0 as usize >= l + r)
        })
    }
}

/// Whether `p` is a row of the halves' phase that starts before position `end`: not long
/// (long rows are inserted last) and nonempty.
fn starts_before(p: &Pending, end: usize) -> bool {
    p.v.len() <= LONG_ROW && p.v.first().is_some_and(|x| (x.0 as usize) < end)
}

/// Eliminate `input` (sorted as inserted, [`Halves::separates`] checked) into `e`, the halves
/// on two threads.
pub(super) fn eliminate(
    e: &mut Echelon,
    mut input: Vec<Pending>,
    s: &mut Scratch,
    mult: &mut Option<Multipliers>,
    h: Halves,
) {
    let (l, r) = (h.left, h.right);
    let stop = (l + r) as u32;
    let n_left = input.iter().take_while(|p| starts_before(p, l)).count();
    let n_right = input[n_left..]
        .iter()
        .take_while(|p| starts_before(p, l + r))
        .count();
    let right: Vec<Pending> = input.drain(n_left..n_left + n_right).collect();
    let left: Vec<Pending> = input.drain(..n_left).collect();
    let rest = input;
    let (n, field, dense_from, track) = (e.order.len(), e.field, s.dense_from, s.track);
    let mut dep_seq = Vec::new();
    let (eb, mb, dep_b, stopped_b) = std::thread::scope(|sc| {
        let right_half = sc.spawn(move || {
            let mut eb = Echelon::empty(field, Vec::new());
            eb.pivot = vec![u32::MAX; n];
            let mut sb = Scratch::new(n, dense_from);
            sb.track = track;
            let mut mb = track.then(Multipliers::empty);
            let mut dep_b = Vec::new();
            let stopped = eb.run(right, &mut sb, &mut mb, &mut dep_b, stop);
            (eb, mb, dep_b, stopped)
        });
        let stopped_a = e.run(left, s, mult, &mut dep_seq, stop);
        let none = e.run(stopped_a, s, mult, &mut dep_seq, u32::MAX);
        debug_assert!(none.is_empty());
        right_half
            .join()
            .expect("the right half's elimination panicked")
    });
    let offset = e.rank() as u32;
    e.append(eb, l..l + r, offset);
    dep_seq.extend(dep_b);
    if let (Some(m), Some(mb)) = (mult.as_mut(), mb) {
        m.append(mb, offset);
    }
    let stopped_b: Vec<Pending> = stopped_b
        .into_iter()
        .map(|mut p| {
            for x in &mut p.mult {
                x.0 += offset;
            }
            p
        })
        .collect();
    let none = e.run(stopped_b, s, mult, &mut dep_seq, u32::MAX);
    debug_assert!(none.is_empty());
    let none = e.run(rest, s, mult, &mut dep_seq, u32::MAX);
    debug_assert!(none.is_empty());
    // The dependent rows in insertion order, as one thread lists them.
    let mut perm: Vec<usize> = (0..dep_seq.len()).collect();
    perm.sort_unstable_by_key(|&k| dep_seq[k]);
    e.dependent = perm.iter().map(|&k| e.dependent[k]).collect();
    if let Some(m) = mult {
        let mut deps = std::mem::take(&mut m.dependent);
        m.dependent = perm.iter().map(|&k| std::mem::take(&mut deps[k])).collect();
    }
}

impl Echelon {
    /// Append `other`'s stored rows (pivots in `range` only), numbered from `offset` (this
    /// form's rank), and its dependent rows.
    fn append(&mut self, other: Echelon, range: std::ops::Range<usize>, offset: u32) {
        debug_assert_eq!(offset as usize, self.rank());
        let base = self.cols.len();
        self.start
            .extend(other.start[1..].iter().map(|&x| base + x));
        self.cols.extend_from_slice(&other.cols);
        self.vals.extend_from_slice(&other.vals);
        for p in range {
            let r = other.pivot[p];
            if r != u32::MAX {
                debug_assert_eq!(self.pivot[p], u32::MAX);
                self.pivot[p] = r + offset;
            }
        }
        self.origin.extend_from_slice(&other.origin);
        self.dependent.extend_from_slice(&other.dependent);
        self.fill += other.fill;
    }
}

impl Multipliers {
    /// Append `other`'s (which name stored rows from 0) with the stored rows renumbered from
    /// `offset`.
    fn append(&mut self, other: Multipliers, offset: u32) {
        let base = self.rows.len();
        self.start
            .extend(other.start[1..].iter().map(|&x| base + x));
        self.rows.extend(other.rows.iter().map(|&r| r + offset));
        self.vals.extend_from_slice(&other.vals);
        self.inv_lead.extend_from_slice(&other.inv_lead);
        self.dependent.extend(
            other
                .dependent
                .into_iter()
                .map(|d| d.into_iter().map(|(r, v)| (r + offset, v)).collect()),
        );
    }
}

#[cfg(test)]
mod tests {
    use crate::exact::dissection::{nested_dissection_rows_halves, tests::augmented_with_points};
    use crate::exact::modp::{Field, P61, P64};

    /// Two threads give the one-thread elimination of [A₃; faces] of deposition packings: the
    /// same stored row (entries and input row) at every pivot, the same dependent rows in the
    /// same order (copies of rows make dependent rows on both sides), the same left null
    /// vectors — with the stored rows numbered differently
    /// (so the split did run).
    #[test]
    fn the_halves_on_two_threads_give_the_one_thread_elimination() {
        for (n, seed) in [(1500, 1), (4000, 2)] {
            let (mut m, pts, _) = augmented_with_points(n, seed);
            // Copies of every 50th row: dependent rows in both halves and the separator.
            let copies: Vec<_> = m.rows.iter().step_by(50).cloned().collect();
            m.rows.extend(copies);
            let (order, halves) = nested_dissection_rows_halves(&m, &pts);
            let h = halves.expect("a cut");
            for f in [P61, P64].map(Field::new) {
                let (a, la) = m.echelon_tracked(f, Some(&order));
                let (b, lb) = m.echelon_tracked_halves(f, Some(&order), Some(h));
                assert_eq!((a.rank(), a.fill), (b.rank(), b.fill));
                for p in 0..m.ncols {
                    let (ra, rb) = (a.pivot[p], b.pivot[p]);
                    assert_eq!(ra == u32::MAX, rb == u32::MAX, "pivot at {p}");
                    if ra != u32::MAX {
                        assert_eq!(a.row(ra), b.row(rb));
                        assert_eq!(a.origin[ra as usize], b.origin[rb as usize]);
                    }
                }
                assert!(a.dependent.len() > 10);
                assert_eq!(a.dependent, b.dependent);
                assert_eq!(la.left_kernel(&a, m.nrows()), lb.left_kernel(&b, m.nrows()));
                assert_ne!(a.origin, b.origin, "the split did not run");
            }
        }
    }
}
