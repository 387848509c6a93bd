//! Minimum cycle basis from Horton's candidates, tested for independence in face coordinates.
//!
//! On a connected graph cellularly embedded in the sphere (every component of a box packing's
//! contact graph, the wall vertex included), the face boundaries span the cycle space with one
//! relation (their sum is zero), so the faces but one, `o`, are a basis, and a cycle `C` has
//! unique coordinates in it: the set `S(C)` of faces on the side of `C` that does not hold `o`
//! (found by a flood fill of the faces that does not cross `C`). Those vectors are sparse and
//! local: a short cycle encloses few faces. The greedy algorithm runs over the faces (as unit
//! vectors) and Horton's candidates (as in [`super::horton`]), both in increasing length, the
//! faces of a length before the other candidates of that length, each kept when independent of
//! those kept (sparse elimination over GF(2); the pivot of a row is its face latest in the
//! processing order). Three facts make it near-linear on packings:
//!
//! - a candidate of length ℓ whose `S(C)` holds only faces already processed (faces of length
//!   ≤ ℓ) is in their span, so it is rejected without elimination; only cycles that enclose a
//!   longer face reach the elimination;
//! - the basis is complete once every face but `o` is processed, so no candidate is longer than
//!   the second-longest face of each component (`o` is chosen as a longest face), and the BFS
//!   balls stay small;
//! - the roots are taken in an order (the boundary bodies first, then the grains) and each root's
//!   BFS tree spans only the vertices not before it. Every cycle `C` is a sum of candidates of
//!   length ≤ |C| and cycles shorter than `C` for any root `x` on `C` whose search graph holds
//!   `C` (telescope `C` over its edges with the tree paths from `x`: each term is a closed walk
//!   of length d(x, a) + d(x, b) + 1 ≤ |C|), and `C` lies in the search graph of its first vertex
//!   in the order; by induction on length the candidates span every cycle with no longer ones,
//!   so the greedy over them is a minimum basis. Without this the wall vertex (degree ~ the
//!   perimeter) would put a ball of the whole boundary layer into the search of every grain near
//!   a wall (6.1 s instead of 22 s at 10⁶ grains).
//!
//! The result is a minimum cycle basis (the same length multiset as [`super::horton::horton`];
//! ties may pick other cycles, and this method prefers faces). The flood fill is interleaved
//! between the two sides of `C` so that it costs twice the smaller side.
//!
//! **A torus** (a periodic cell's wrapping component, V − E + F = 0): the faces but one span
//! only the null-homologous cycles (dimension F − 1 of F + 1); a cycle around the torus has no
//! sides (the two fills meet) and is skipped by the greedy above. The two missing dimensions are
//! the GF(2) homology classes (the parities of the cycle's total image shift): the greedy,
//! having filled the null-homologous part at length ℓ, takes the shortest cycle of a nonzero
//! class h₁ and then the shortest of a class outside {0, h₁} (`shortest_wrapping`: BFS in the
//! four-sheeted parity cover from the contacts that cross the cell), provided the first is no
//! shorter than ℓ — else a cycle around the cell competes with the faces (a tiny cell, e.g. the
//! 3 × 3 square lattice) and [`local_mcb`] returns `None`, as it does for a component that is
//! neither a cellular sphere nor a torus.
//!
//! Time O(Σ_ℓ n · b(ℓ/2) + Σ_C |S(C)|), b(r) the size of a BFS ball of radius r and ℓ up to the
//! second-longest face; memory O(k + λ + the kept rows). References: J. D. Horton, SIAM J.
//! Comput. 16 (1987) 358–366 (the candidates); the face coordinates of a plane graph's cycle
//! space, e.g. R. Diestel, *Graph Theory*, §4.5 (the faces but one are a basis).

use super::faces::Faces;
use super::horton::{candidate, cycle_space_dimension, Bfs, Mcb, UNSEEN};
use crate::contact::ContactNetwork;

const NONE: u32 = u32::MAX;

/// Sparse GF(2) rows over face keys, each row sorted ascending, pivot its largest key.
struct Rows {
    rows: Vec<Vec<u32>>,
    pivot: Vec<u32>,
    scratch: Vec<u32>,
}

impl Rows {
    /// Reduce `v` (sorted ascending, no repeats); store it and return true if independent.
    fn insert(&mut self, mut v: Vec<u32>) -> bool {
        while let Some(&p) = v.last() {
            let r = self.pivot[p as usize];
            if r == NONE {
                self.pivot[p as usize] = self.rows.len() as u32;
                self.rows.push(v);
                return true;
            }
            symmetric_difference(&v, &self.rows[r as usize], &mut self.scratch);
            std::mem::swap(&mut v, &mut self.scratch);
        }
        false
    }
}

/// `out = a Δ b` for sorted sets.
fn symmetric_difference(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    out.clear();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// The side of a cycle that holds no dropped face, by an interleaved flood fill of both sides.
struct Sides {
    /// Per face: the last fill that reached it, `2 t` (side 0) or `2 t + 1` (side 1).
    mark: Vec<u64>,
    queues: [Vec<u32>; 2],
}

enum Side {
    /// The faces of the side without the dropped face.
    Faces(usize),
    /// Both fills met: the cycle does not separate (not on a sphere).
    NotSeparating,
}

impl Sides {
    /// Fill from the two faces of contact `c` without crossing the contacts marked `t` in
    /// `on_cycle`. Returns which queue holds the side without a dropped face.
    fn fill(&mut self, faces: &Faces, dropped: &[bool], on_cycle: &[u64], c: u32, t: u64) -> Side {
        let start = faces.sides[c as usize];
        if start[0] == start[1] {
            return Side::NotSeparating;
        }
        let mut head = [0usize; 2];
        let mut has_dropped = [false; 2];
        for s in 0..2 {
            self.queues[s].clear();
            self.queues[s].push(start[s]);
            self.mark[start[s] as usize] = 2 * t + s as u64;
            has_dropped[s] = dropped[start[s] as usize];
        }
        // Interleave until one side is complete or holds a dropped face; then finish the other.
        let mut active = [true, true];
        loop {
            for s in 0..2 {
                if !active[s] {
                    continue;
                }
                if head[s] == self.queues[s].len() {
                    // Side s is complete.
                    if !has_dropped[s] {
                        return Side::Faces(s);
                    }
                    active[s] = false;
                    continue;
                }
                let f = self.queues[s][head[s]];
                head[s] += 1;
                for &e in &faces.faces[f as usize].contacts {
                    if on_cycle[e.idx()] == t {
                        continue;
                    }
                    let sd = faces.sides[e.idx()];
                    let o = if sd[0] == f { sd[1] } else { sd[0] };
                    let m = self.mark[o as usize];
                    if m == 2 * t + s as u64 {
                        continue;
                    }
                    if m == 2 * t + 1 - s as u64 {
                        return Side::NotSeparating;
                    }
                    self.mark[o as usize] = 2 * t + s as u64;
                    has_dropped[s] |= dropped[o as usize];
                    self.queues[s].push(o);
                }
                if has_dropped[s] {
                    active[s] = false;
                }
            }
            if !active[0] && !active[1] {
                // Both sides hold a dropped face: two components' faces, impossible for a
                // cycle of one component.
                return Side::NotSeparating;
            }
        }
    }
}

/// The GF(2) homology class of each contact's image shift: bit 0 the parity of the x shift,
/// bit 1 that of the y shift. A closed walk's class is the sum of its contacts'.
fn parity(net: &ContactNetwork, c: usize) -> u8 {
    let s = net.contacts[c].shift;
    (s[0].rem_euclid(2) as u8) | ((s[1].rem_euclid(2) as u8) << 1)
}

/// The two cycles that complete a basis of the torus component of `root`: the shortest cycle
/// with a nonzero class h₁ in H₁(torus; GF(2)) = GF(2)², and the shortest with a class outside
/// {0, h₁}. A shortest closed walk of class h through v is a shortest path from (v, 0) to (v, h)
/// in the four-sheeted cover (vertex, class so far); a shortest walk with a class in a set
/// contains a simple cycle with a class in it no longer than itself (its pieces' classes add
/// up to the walk's), so the minima over walks are the minima over cycles. Every walk of class
/// h crosses a contact whose parity shares a bit with h, so the roots are those contacts' first
/// ends. Time O(b · (V + E)) for b such contacts (about √g in a cell), memory O(V). `None` when
/// some class has no cycle (not a torus).
fn shortest_wrapping(
    net: &ContactNetwork,
    uf: &mut petgraph::unionfind::UnionFind<u32>,
    root: u32,
) -> Option<[super::Loop; 2]> {
    let nv = net.vertices();
    let mut roots: Vec<u32> = (0..net.k())
        .filter(|&c| parity(net, c) != 0 && uf.find(net.contacts[c].a) == root)
        .map(|c| net.contacts[c].a)
        .collect();
    roots.sort_unstable();
    roots.dedup();
    // best[h]: (length, root) of the shortest closed walk of class h found.
    let mut best = [(usize::MAX, NONE); 4];
    let mut dist = vec![u32::MAX; 4 * nv];
    let mut seen: Vec<usize> = Vec::new();
    let mut queue: Vec<usize> = Vec::new();
    let bfs =
        |r: u32, dist: &mut Vec<u32>, seen: &mut Vec<usize>, queue: &mut Vec<usize>, cap: usize| {
            for &i in seen.iter() {
                dist[i] = u32::MAX;
            }
            seen.clear();
            queue.clear();
            let s = 4 * r as usize;
            dist[s] = 0;
            seen.push(s);
            queue.push(s);
            let mut head = 0;
            while head < queue.len() {
                let u = queue[head];
                head += 1;
                let du = dist[u];
                if du as usize >= cap {
                    continue;
                }
                let (v, h) = (u / 4, u % 4);
                for &(w, c) in net.around(v as u32) {
                    let x = 4 * w as usize + (h ^ parity(net, c.idx()) as usize);
                    if dist[x] == u32::MAX {
                        dist[x] = du + 1;
                        seen.push(x);
                        queue.push(x);
                    }
                }
            }
        };
    for &r in &roots {
        let cap = best[1..].iter().map(|b| b.0).max().unwrap_or(usize::MAX);
        bfs(r, &mut dist, &mut seen, &mut queue, cap);
        for (h, b) in best.iter_mut().enumerate().skip(1) {
            let d = dist[4 * r as usize + h];
            if d != u32::MAX && (d as usize) < b.0 {
                *b = (d as usize, r);
            }
        }
    }
    // The walk of class h from its root, as contacts, by walking the BFS back.
    let walk = |h: usize, dist: &mut Vec<u32>, seen: &mut Vec<usize>, queue: &mut Vec<usize>| {
        let r = best[h].1;
        bfs(r, dist, seen, queue, usize::MAX);
        // Walked back from (r, h) to (r, 0): a closed walk from r in reverse order.
        let mut out = Vec::new();
        let mut u = 4 * r as usize + h;
        while dist[u] > 0 {
            let (v, hv) = (u / 4, u % 4);
            let (w, c) = net
                .around(v as u32)
                .iter()
                .map(|&(w, c)| (4 * w as usize + (hv ^ parity(net, c.idx()) as usize), c))
                .find(|&(x, _)| dist[x] != u32::MAX && dist[x] + 1 == dist[u])
                .expect("a BFS predecessor");
            out.push(c);
            u = w;
        }
        (r, out)
    };
    // A simple cycle of the walk with a class in `ok` (the walk's pieces at repeated vertices).
    let simple = |(start, edges): (u32, Vec<crate::ids::ContactId>), ok: &dyn Fn(u8) -> bool| {
        let mut pieces: Vec<Vec<crate::ids::ContactId>> = Vec::new();
        split(net, start, edges, &mut pieces);
        pieces
            .into_iter()
            .filter(|p| ok(p.iter().fold(0u8, |a, c| a ^ parity(net, c.idx()))))
            .min_by_key(Vec::len)
            .and_then(|p| super::Loop::from_edge_set(net, &p))
    };
    let h1 = (1..4).min_by_key(|&h| (best[h].0, h))?;
    if best[h1].0 == usize::MAX {
        return None;
    }
    let first = simple(walk(h1, &mut dist, &mut seen, &mut queue), &|c| c != 0)?;
    let c1 = first
        .contacts
        .iter()
        .fold(0u8, |a, c| a ^ parity(net, c.idx())) as usize;
    let h2 = (1..4)
        .filter(|&h| h != c1)
        .min_by_key(|&h| (best[h].0, h))?;
    if best[h2].0 == usize::MAX {
        return None;
    }
    let second = simple(walk(h2, &mut dist, &mut seen, &mut queue), &|c| {
        c != 0 && c as usize != c1
    })?;
    Some([first, second])
}

/// Split a closed walk from `start` (its contacts in order) at repeated vertices into closed
/// walks without repeats.
fn split(
    net: &ContactNetwork,
    start: u32,
    edges: Vec<crate::ids::ContactId>,
    out: &mut Vec<Vec<crate::ids::ContactId>>,
) {
    let n = edges.len();
    let mut v = start;
    let mut stack: Vec<(u32, crate::ids::ContactId)> = Vec::with_capacity(n);
    let mut at: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    at.insert(v, 0);
    for c in edges {
        let con = &net.contacts[c.idx()];
        let w = if con.a == v { con.b } else { con.a };
        stack.push((w, c));
        if let Some(&i) = at.get(&w) {
            // A closed piece from position i: pop it.
            let piece: Vec<(u32, crate::ids::ContactId)> = stack.drain(i..).collect();
            for (x, _) in &piece[..piece.len() - 1] {
                at.remove(x);
            }
            out.push(piece.into_iter().map(|(_, c)| c).collect());
        } else {
            at.insert(w, stack.len());
        }
        v = w;
    }
}

/// The minimum cycle basis, or `None` when a component of the network is neither a cellular
/// sphere nor a torus, or a torus' cycles around the cell are shorter than its faces need.
pub fn local_mcb(net: &ContactNetwork, faces: &Faces) -> Option<Mcb> {
    let nv = net.vertices();
    let nf = faces.faces.len();
    let dim = cycle_space_dimension(net);
    let (mut uf, longest, torus) = cellular_components(net, faces)?;
    // On the torus the faces but one span the null-homologous cycles only; the two classes of
    // H₁(torus; GF(2)) are added after (see `shortest_wrapping`).
    let wrapping = match torus {
        Some(root) => {
            let w = shortest_wrapping(net, &mut uf, root)?;
            Some(w)
        }
        None => None,
    };
    let homology = if wrapping.is_some() { 2 } else { 0 };
    let mut dropped = vec![false; nf];
    let mut n_dropped = 0;
    for &f in longest.iter().filter(|&&f| f != NONE) {
        dropped[f as usize] = true;
        n_dropped += 1;
    }
    let coordinates = faces.faces.iter().filter(|w| !w.is_empty()).count() - n_dropped;
    if coordinates + homology != dim {
        return None;
    }
    let contractible = dim - homology;
    let (order, key) = face_keys(faces);
    // A face is an item when its walk is one simple cycle (a degenerate face's pieces are
    // Horton candidates); `processed` faces are in the span of the items tested so far.
    let simple: Vec<bool> = (0..nf)
        .map(|f| faces.cycles[f].len() == 1 && !faces.faces[f].is_degenerate())
        .collect();
    let mut processed = vec![false; nf];
    let mut rows = Rows {
        rows: Vec::new(),
        pivot: vec![NONE; nf],
        scratch: Vec::new(),
    };
    let mut sides = Sides {
        mark: vec![u64::MAX; nf],
        queues: [Vec::new(), Vec::new()],
    };
    let mut on_cycle = vec![u64::MAX; net.k()];
    let mut t: u64 = 0;
    let mut bfs = Bfs::new(nv);
    let (roots, rank) = roots_by_rank(net);
    let mut cycles = Vec::with_capacity(dim);
    let mut tested = 0;
    let mut next_face = 0;
    let mut len = 1usize;
    while cycles.len() < contractible && len <= 2 * nv + 1 {
        len += 1;
        // The faces of this length.
        while next_face < nf && faces.faces[order[next_face] as usize].len() <= len {
            let f = order[next_face] as usize;
            next_face += 1;
            if dropped[f] || !simple[f] {
                continue;
            }
            tested += 1;
            processed[f] = true;
            if rows.insert(vec![key[f]]) {
                cycles.push(faces.cycles[f][0].clone());
            }
        }
        if cycles.len() == contractible {
            break;
        }
        // Horton's candidates of this length: root v, tree paths to the ends of a contact.
        let depth = (len / 2) as u32;
        for &v in &roots {
            let r = rank[v as usize];
            bfs.run_within(net, v, depth, |y| rank[y as usize] >= r);
            for i in 0..bfs.order.len() {
                let x = bfs.order[i];
                for &(y, c) in net.around(x) {
                    if bfs.closes(net, x, y, c) != Some(len) {
                        continue;
                    }
                    tested += 1;
                    t += 1;
                    on_cycle[c.idx()] = t;
                    mark_tree_paths(net, &bfs, &mut on_cycle, [x, y], t);
                    let s = match sides.fill(faces, &dropped, &on_cycle, c.0, t) {
                        Side::Faces(s) => s,
                        // A cycle around the torus: not in the faces' span; its class is
                        // covered by the wrapping cycles (checked below).
                        Side::NotSeparating if wrapping.is_some() => continue,
                        Side::NotSeparating => return None,
                    };
                    let side = &sides.queues[s];
                    if side.iter().all(|&f| processed[f as usize]) {
                        continue;
                    }
                    let mut vector: Vec<u32> = side.iter().map(|&f| key[f as usize]).collect();
                    vector.sort_unstable();
                    if rows.insert(vector) {
                        cycles.push(candidate(net, &bfs, c.0));
                        if cycles.len() == contractible {
                            break;
                        }
                    }
                }
                if cycles.len() == contractible {
                    break;
                }
            }
            if cycles.len() == contractible {
                break;
            }
        }
    }
    if let Some([a, b]) = wrapping {
        // The greedy takes the null-homologous cycles up to `len` and then the two shortest
        // cycles of independent classes, provided none of those is shorter than `len` (a tiny
        // cell, where a cycle around the torus competes with the faces: not handled here).
        if cycles.len() != contractible || a.len() < len {
            return None;
        }
        cycles.push(a);
        cycles.push(b);
    }
    Some(Mcb {
        cycles,
        dimension: dim,
        tested,
    })
}

/// The components of the contact graph, each face's component and its longest face (the
/// dropped one: the lowest index among ties), and the torus component if one: `None` unless
/// every component is a sphere (V − E + F = 2) but at most one torus (0: a periodic cell's
/// wrapping component, its faces disks).
fn cellular_components(
    net: &ContactNetwork,
    faces: &Faces,
) -> Option<(petgraph::unionfind::UnionFind<u32>, Vec<u32>, Option<u32>)> {
    let nv = net.vertices();
    // Components, and per component V − E + F = 2.
    let mut uf = petgraph::unionfind::UnionFind::<u32>::new(nv.max(1));
    for c in &net.contacts {
        uf.union(c.a, c.b);
    }
    let mut euler = vec![0i64; nv];
    for v in 0..nv as u32 {
        if net.degree(v) > 0 {
            euler[uf.find(v) as usize] += 1;
        }
    }
    for c in &net.contacts {
        euler[uf.find(c.a) as usize] -= 1;
    }
    // The dropped face of each component: a longest walk, the lowest index among ties.
    let mut longest = vec![NONE; nv];
    for (f, w) in faces.faces.iter().enumerate() {
        let Some(e) = w.contacts.first() else {
            continue;
        };
        let r = uf.find(net.contacts[e.idx()].a) as usize;
        euler[r] += 1;
        if longest[r] == NONE || w.len() > faces.faces[longest[r] as usize].len() {
            longest[r] = f as u32;
        }
    }
    // Spheres (V − E + F = 2), and at most one torus (0: a periodic cell's wrapping component,
    // its faces disks); anything else is not cellular.
    let mut torus = None;
    for v in 0..nv as u32 {
        if net.degree(v) > 0 && uf.find(v) == v {
            match euler[v as usize] {
                2 => {}
                0 if torus.is_none() && !faces.winding.iter().any(|&w| w) => torus = Some(v),
                _ => return None,
            }
        }
    }
    Some((uf, longest, torus))
}

/// The faces in processing order (walk length, then index) and each face's key (its place in
/// that order).
fn face_keys(faces: &Faces) -> (Vec<u32>, Vec<u32>) {
    let nf = faces.faces.len();
    let mut order: Vec<u32> = (0..nf as u32).collect();
    order.sort_by_key(|&f| (faces.faces[f as usize].len(), f));
    let mut key = vec![0u32; nf];
    for (i, &f) in order.iter().enumerate() {
        key[f as usize] = i as u32;
    }
    (order, key)
}

/// The roots in order, each searching the graph without the roots before it: the boundary
/// bodies (high degree) first, then the grains; and each vertex's rank among them.
fn roots_by_rank(net: &ContactNetwork) -> (Vec<u32>, Vec<u32>) {
    let nv = net.vertices();
    let roots: Vec<u32> = (net.g as u32..nv as u32)
        .chain(0..net.g as u32)
        .filter(|&v| net.degree(v) > 0)
        .collect();
    let mut rank = vec![u32::MAX; nv];
    for (i, &v) in roots.iter().enumerate() {
        rank[v as usize] = i as u32;
    }
    (roots, rank)
}

/// Marks with `t` the contacts of the tree paths from both `ends` of a closing contact to the
/// search's root.
#[inline]
fn mark_tree_paths(net: &ContactNetwork, bfs: &Bfs, on_cycle: &mut [u64], ends: [u32; 2], t: u64) {
    for end in ends {
        let mut z = end;
        while bfs.parent[z as usize] != UNSEEN {
            let e = bfs.parent[z as usize];
            on_cycle[e as usize] = t;
            let ce = &net.contacts[e as usize];
            z = if ce.a == z { ce.b } else { ce.a };
        }
    }
}
