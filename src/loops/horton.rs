//! Horton's minimum cycle basis.
//!
//! For every vertex v take a shortest-path (BFS) tree T_v; every edge {x, y} outside T_v whose
//! tree paths to v are disjoint closes a candidate cycle P(v, x) + {x, y} + P(y, v). Horton
//! proved that the candidates contain a minimum cycle basis; the greedy algorithm (candidates in
//! increasing length, kept when independent over GF(2) of those kept, tested by incremental
//! elimination on bitsets of the contacts) finds one. The candidates are generated in windows of
//! length (4, 8, 16, ...), each with BFS trees cut at half the window's length, and the search
//! stops when the basis is complete: the output is the same as that of the full algorithm with
//! the same tie-breaking (length, then root, then contact), but no candidate longer than needed
//! is built. Duplicate candidates (the same cycle from several roots) are tested once.
//!
//! Time O(n · b + c · r · k/64) with b the size of a BFS ball of the largest window, c the
//! candidates tested, r the rank; memory O(r · k/64) for the basis.
//! Reference: J. D. Horton, "A polynomial-time algorithm to find the shortest cycle basis of a
//! graph", SIAM J. Comput. 16 (1987) 358–366.

use super::gf2::{Basis, BitVec};
use super::Loop;
use crate::contact::ContactNetwork;
use crate::ids::ContactId;
use std::collections::HashSet;

/// A minimum cycle basis with the work it took.
#[derive(Clone, Debug)]
pub struct Mcb {
    /// The basis cycles, in increasing length.
    pub cycles: Vec<Loop>,
    /// Dimension of the cycle space, k − V + C (V the vertices that have a contact: the grains
    /// and the boundary bodies touched; C their components).
    pub dimension: usize,
    /// Candidate cycles tested for independence.
    pub tested: usize,
}

/// Dimension of the cycle space of the network (the wall vertex included).
pub fn cycle_space_dimension(net: &ContactNetwork) -> usize {
    let nv = net.vertices();
    let mut uf = petgraph::unionfind::UnionFind::<u32>::new(nv.max(1));
    for c in &net.contacts {
        uf.union(c.a, c.b);
    }
    let used: Vec<u32> = (0..nv as u32).filter(|&v| net.degree(v) > 0).collect();
    let mut roots: Vec<u32> = used.iter().map(|&v| uf.find(v)).collect();
    roots.sort_unstable();
    roots.dedup();
    net.k() + roots.len() - used.len()
}

pub(super) struct Bfs {
    pub(super) dist: Vec<u32>,
    pub(super) parent: Vec<u32>, // contact id of the tree edge to the parent
    pub(super) branch: Vec<u32>, // the root's child on the path (ROOT for the root)
    pub(super) order: Vec<u32>,
}

pub(super) const UNSEEN: u32 = u32::MAX;
const ROOT: u32 = u32::MAX - 1;

impl Bfs {
    pub(super) fn new(nv: usize) -> Self {
        Bfs {
            dist: vec![UNSEEN; nv],
            parent: vec![UNSEEN; nv],
            branch: vec![UNSEEN; nv],
            order: Vec::new(),
        }
    }

    pub(super) fn run(&mut self, net: &ContactNetwork, root: u32, depth: u32) {
        self.run_within(net, root, depth, |_| true);
    }

    /// BFS from `root` to `depth` in the subgraph of the vertices `inside` accepts.
    pub(super) fn run_within(
        &mut self,
        net: &ContactNetwork,
        root: u32,
        depth: u32,
        inside: impl Fn(u32) -> bool,
    ) {
        for &v in &self.order {
            self.dist[v as usize] = UNSEEN;
        }
        self.order.clear();
        self.dist[root as usize] = 0;
        self.branch[root as usize] = ROOT;
        self.parent[root as usize] = UNSEEN;
        self.order.push(root);
        let mut head = 0;
        while head < self.order.len() {
            let x = self.order[head];
            head += 1;
            let dx = self.dist[x as usize];
            if dx == depth {
                continue;
            }
            for &(y, c) in net.around(x) {
                if self.dist[y as usize] == UNSEEN && inside(y) {
                    self.dist[y as usize] = dx + 1;
                    self.parent[y as usize] = c.0;
                    self.branch[y as usize] = if x == root {
                        y
                    } else {
                        self.branch[x as usize]
                    };
                    self.order.push(y);
                }
            }
        }
    }

    /// The length of the candidate cycle that contact `c` from `x` to `y` closes with the tree
    /// paths (each contact once, from its `a` end; both ends in the ball; not a tree edge; the
    /// ends on different branches of the root, so the paths are disjoint), or `None`.
    pub(super) fn closes(
        &self,
        net: &ContactNetwork,
        x: u32,
        y: u32,
        c: ContactId,
    ) -> Option<usize> {
        let (xi, yi) = (x as usize, y as usize);
        let closes = net.contacts[c.idx()].a == x
            && self.dist[yi] != UNSEEN
            && self.parent[xi] != c.0
            && self.parent[yi] != c.0
            && self.branch[xi] != self.branch[yi];
        closes.then(|| (self.dist[xi] + self.dist[yi] + 1) as usize)
    }

    /// The path from `x` up to the root: (vertices from x, contacts from x).
    fn up(&self, net: &ContactNetwork, mut x: u32, vs: &mut Vec<u32>, cs: &mut Vec<ContactId>) {
        while self.parent[x as usize] != UNSEEN {
            let c = self.parent[x as usize];
            vs.push(x);
            cs.push(ContactId(c));
            let con = &net.contacts[c as usize];
            x = if con.a == x { con.b } else { con.a };
        }
        vs.push(x);
    }
}

/// The candidate cycle of root `v` and contact `c`: v … a, c, b … v.
pub(super) fn candidate(net: &ContactNetwork, bfs: &Bfs, c: u32) -> Loop {
    let con = &net.contacts[c as usize];
    let (mut va, mut ca) = (Vec::new(), Vec::new());
    bfs.up(net, con.a, &mut va, &mut ca); // a … v
    let (mut vb, mut cb) = (Vec::new(), Vec::new());
    bfs.up(net, con.b, &mut vb, &mut cb); // b … v
                                          // Walk: v … a (reverse of a … v), then c to b, then b … v (without repeating v).
    let mut vertices: Vec<u32> = va.iter().rev().copied().collect();
    let mut contacts: Vec<ContactId> = ca.iter().rev().copied().collect();
    contacts.push(ContactId(c));
    vertices.extend(vb[..vb.len() - 1].iter().copied());
    contacts.extend(cb.iter().copied());
    Loop { vertices, contacts }
}

/// Horton's minimum cycle basis of the network.
pub fn horton(net: &ContactNetwork) -> Mcb {
    let nv = net.vertices();
    let k = net.k();
    let dim = cycle_space_dimension(net);
    let mut basis = Basis::new(k);
    let mut cycles = Vec::with_capacity(dim);
    let mut tested = 0;
    let mut bfs = Bfs::new(nv);
    let (mut lo, mut hi) = (0usize, 4usize);
    while cycles.len() < dim {
        let depth = hi.div_ceil(2) as u32;
        let mut seen: HashSet<Vec<u32>> = HashSet::new();
        let mut cands: Vec<(usize, Loop)> = Vec::new();
        for v in 0..nv as u32 {
            bfs.run(net, v, depth);
            for &x in &bfs.order {
                for &(y, c) in net.around(x) {
                    let Some(len) = bfs.closes(net, x, y, c) else {
                        continue;
                    };
                    if len <= lo || len > hi {
                        continue;
                    }
                    let l = candidate(net, &bfs, c.0);
                    if seen.insert(l.edge_set()) {
                        cands.push((len, l));
                    }
                }
            }
        }
        cands.sort_by_key(|(len, _)| *len);
        for (_, l) in cands {
            tested += 1;
            let mut bits = BitVec::zeros(k);
            for c in &l.contacts {
                bits.flip(c.idx());
            }
            if basis.insert(bits) {
                cycles.push(l);
                if cycles.len() == dim {
                    break;
                }
            }
        }
        if hi > 2 * nv + 1 {
            break;
        }
        lo = hi;
        hi *= 2;
    }
    Mcb {
        cycles,
        dimension: dim,
        tested,
    }
}
