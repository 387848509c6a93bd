//! The (k, l) pebble game on a multigraph, with its rigid components and over-constrained
//! edges.
//!
//! Every vertex starts with k pebbles. An edge (u, v) is accepted (independent) when l + 1
//! pebbles can be gathered on u and v — by breadth-first searches along the directed edges for
//! a free pebble elsewhere, reversing the path found — and it is then covered by one of them
//! (oriented away from that vertex); otherwise it is rejected (redundant). The accepted edges
//! form a maximal (k, l)-sparse subgraph (|E'| ≤ k n' − l on every subset): for body–bar
//! frameworks in the plane (k = l = 3) the independent bars of a generic framework (Tay 1984),
//! for bar–joint frameworks (k = 2, l = 3) Laman's count (Jacobs & Hendrickson, J. Comput.
//! Phys. 137, 346, 1997; the (k, l) family: Lee & Streinu, Discrete Math. 308, 1425, 2008).
//!
//! A rejected edge's failed search visits exactly the smallest tight set holding u and v (with
//! l pebbles on them, nothing leaves it and no other pebble in it is free), so its accepted
//! edges with the rejected one are the edge's fundamental circuit; their union over all
//! rejected edges is the set of edges in some circuit: the over-constrained (stressed) edges.
//!
//! **Contraction (k = l, the frictional body–bar game).** A tight set S has k|S| − k edges, so
//! contracting it to one vertex holding its pebbles (free plus out-edges = k) keeps every count
//! k n' − k: the game on the contracted graph accepts exactly the same edges. Tight sets are
//! contracted as they appear: after an accepted edge whose ends hold exactly l pebbles, when
//! their reach holds no other (Lee–Streinu's detection, run at insertion), and after a failed
//! search (its region). An edge with both ends in one region is rejected at once. The searches
//! then run on the contracted graph and never cross a rigid cluster: Jacobs & Hendrickson's
//! cluster condensation.
//!
//! Stress under contraction: a failed search's region whose parts are over-constrained regions
//! (every edge stressed) or single vertices is exactly the union of the new edge's smallest
//! tight set and the regions it meets — that union is tight and closed, with no edge between
//! the parts' differences — so its edges are all stressed, exactly; a finer union–find keeps
//! these over-constrained sets, and a rejected edge inside one has its circuit there. A rejected
//! edge that meets an isostatic contracted region (whose smallest tight subset containing the
//! edge the contracted graph no longer shows) saturates that region: all its edges are marked
//! stressed, an upper bound, and [`PebbleGame::stress_is_bound`] says so. The exact method's
//! stressed contacts are exact in every case.
//!
//! **Shortcut (l > k, the frictionless bar–joint game).** Tight sets are not contracted there
//! (a (2, 3)-tight set is a rigid body of 3 freedoms, not a vertex of 2), but the failed
//! searches' regions are kept: a region's edges are all stressed, regions meeting in two or more
//! vertices merge (their union is tight with no edge between the differences), regions meeting
//! in one vertex (a hinge) do not, and an edge with both ends in one region is rejected without
//! a search, exactly.
//!
//! Components (maximal tight subgraphs: the rigid clusters) are found after the game by
//! Lee–Streinu's detection on the contracted graph: gather l pebbles on an accepted edge's
//! ends; if their reach holds no other free pebble it is tight, and it grows by every vertex
//! with an edge into it whose own reach finds no free pebble; a contracted region that no such
//! set holds is a component by itself. For l ≤ k components share no vertex; for l > k they
//! share at most one (a hinge).
//!
//! Time: O(n m) in the worst case. Measured (`benches/rigidity.rs`, edges inserted in a
//! spatial order): the contracted (3, 3) game near-linear to 10⁶ grains; the uncontracted
//! (2, 3) game about n^1.8 (free pebbles are scarce in a near-isostatic frictionless network
//! and the searches cross its rigid clusters). Memory O(n + m).

/// Marks "none" in the id arrays.
pub const NONE: u32 = u32::MAX;

/// The state of a pebble game.
#[derive(Clone, Debug)]
pub struct PebbleGame {
    k: u8,
    l: u8,
    /// Contract failed searches' regions (k = l).
    contract: bool,
    /// Free pebbles of each vertex (of a region: all on its representative).
    free: Vec<u8>,
    /// Per representative, its out-edges (at most k: free + out = k on every vertex and on
    /// every contracted region).
    out: Vec<[u32; 3]>,
    out_len: Vec<u8>,
    /// Per edge, its ends as grains (the tail's representative covers it).
    tail: Vec<u32>,
    head: Vec<u32>,
    /// Per edge: accepted (independent), in a fundamental circuit (stressed).
    pub accepted: Vec<bool>,
    /// Per edge: in a fundamental circuit (stressed).
    pub stressed: Vec<bool>,
    /// Search marks (a stamp per vertex; the current stamp is `stamp_now`).
    stamp: Vec<u32>,
    stamp_now: u32,
    parent: Vec<u32>,
    visited: Vec<u32>,
    stack: Vec<u32>,
    /// Union–find of the contracted regions (parents; a vertex alone is its own), and sizes.
    region: Vec<u32>,
    size: Vec<u32>,
    /// Per representative: every edge inside its region is stressed (an over-constrained
    /// region), or not known to be (an isostatic tight region).
    is_over: Vec<bool>,
    /// Union–find of the over-constrained sets (each tight, all its edges stressed), finer than
    /// `region`: a rejected edge inside one has its circuit there.
    over: Vec<u32>,
    /// Per representative, what saturating it would still have to do, as linked lists (heads,
    /// tails, next pointers): the vertices whose over-constrained set is not yet its own (one
    /// vertex stands for a saturated part) and the inside edges not yet stressed. Emptied by a
    /// saturation, so each entry is handled once: O(n + m) over the game.
    member_head: Vec<u32>,
    member_tail: Vec<u32>,
    member_next: Vec<u32>,
    inside_head: Vec<u32>,
    inside_tail: Vec<u32>,
    inside_next: Vec<u32>,
    /// Whether some stressed edges are an upper bound (a rejected edge met an isostatic region
    /// whose smallest tight subset the contracted graph no longer shows).
    pub stress_is_bound: bool,
    /// For l > k (not contracted): the over-constrained regions (failed searches' regions,
    /// merged when they share two vertices) each vertex lies in, as ids of a union–find
    /// (`hinge_parent`); an edge with both ends in one region is rejected without a search.
    regions_of: Vec<Vec<u32>>,
    hinge_parent: Vec<u32>,
    /// Scratch: per region id, the stamp it was last counted at and its count.
    region_stamp: Vec<u32>,
    region_count: Vec<u32>,
}

impl PebbleGame {
    /// A game on `n` vertices with k pebbles each (k ≤ 3) and l + 1 pebbles to accept an edge.
    pub fn new(n: usize, k: u8, l: u8) -> PebbleGame {
        assert!((1..=3).contains(&k) && l < 2 * k, "0 <= l < 2k, k <= 3");
        PebbleGame {
            k,
            l,
            contract: k == l,
            free: vec![k; n],
            out: vec![[NONE; 3]; n],
            out_len: vec![0; n],
            tail: Vec::new(),
            head: Vec::new(),
            accepted: Vec::new(),
            stressed: Vec::new(),
            stamp: vec![0; n],
            stamp_now: 0,
            parent: vec![NONE; n],
            visited: Vec::new(),
            stack: Vec::new(),
            region: (0..n as u32).collect(),
            size: vec![1; n],
            is_over: vec![false; n],
            over: (0..n as u32).collect(),
            member_head: (0..n as u32).collect(),
            member_tail: (0..n as u32).collect(),
            member_next: vec![NONE; n],
            inside_head: vec![NONE; n],
            inside_tail: vec![NONE; n],
            inside_next: Vec::new(),
            stress_is_bound: false,
            regions_of: if k == l {
                Vec::new()
            } else {
                vec![Vec::new(); n]
            },
            hinge_parent: Vec::new(),
            region_stamp: Vec::new(),
            region_count: Vec::new(),
        }
    }

    /// The representative of v's region (path halving).
    #[inline]
    fn find(&mut self, mut v: u32) -> u32 {
        while self.region[v as usize] != v {
            let p = self.region[v as usize];
            self.region[v as usize] = self.region[p as usize];
            v = p;
        }
        v
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.free.len()
    }

    /// Free pebbles in all.
    pub fn free_pebbles(&self) -> usize {
        self.free.iter().map(|&f| f as usize).sum()
    }

    /// Accepted edges.
    pub fn independent(&self) -> usize {
        self.accepted.iter().filter(|&&a| a).count()
    }

    fn new_stamp(&mut self) {
        self.stamp_now = self.stamp_now.wrapping_add(1);
        if self.stamp_now == 0 {
            self.stamp.fill(0);
            self.stamp_now = 1;
        }
        self.visited.clear();
    }

    #[inline]
    fn mark(&mut self, v: u32) -> bool {
        if self.stamp[v as usize] == self.stamp_now {
            false
        } else {
            self.stamp[v as usize] = self.stamp_now;
            self.visited.push(v);
            true
        }
    }

    fn push_out(&mut self, v: u32, e: u32) {
        let n = self.out_len[v as usize] as usize;
        debug_assert!(n < self.k as usize, "at most k out-edges");
        self.out[v as usize][n] = e;
        self.out_len[v as usize] += 1;
    }

    fn remove_out(&mut self, v: u32, e: u32) {
        let n = self.out_len[v as usize] as usize;
        let o = &mut self.out[v as usize];
        let i = o[..n].iter().position(|&x| x == e).expect("an out-edge");
        o[i] = o[n - 1];
        o[n - 1] = NONE;
        self.out_len[v as usize] -= 1;
    }

    /// Search from representative `s` for a free pebble at a representative not yet marked
    /// this stamp; on success move it to `s` by reversing the path and return true. Breadth
    /// first: the nearest free pebble is found, so a search explores the ball out to it, not a
    /// path across the cluster (depth first, the time at 10⁴ grains grew tenfold).
    fn search(&mut self, s: u32) -> bool {
        self.stack.clear();
        self.stack.push(s);
        let mut head = 0;
        while head < self.stack.len() {
            let w = self.stack[head];
            head += 1;
            for i in 0..self.out_len[w as usize] as usize {
                let e = self.out[w as usize][i];
                let x = self.find(self.head[e as usize]);
                if !self.mark(x) {
                    continue;
                }
                self.parent[x as usize] = e;
                if self.free[x as usize] > 0 {
                    self.reverse_path(s, x);
                    return true;
                }
                self.stack.push(x);
            }
        }
        false
    }

    /// Reverse the path of parent edges from `s` to `x` (x's pebble moves to s).
    fn reverse_path(&mut self, s: u32, x: u32) {
        let mut y = x;
        while y != s {
            let e = self.parent[y as usize];
            let w = self.find(self.tail[e as usize]);
            self.remove_out(w, e);
            self.push_out(y, e);
            std::mem::swap(&mut self.tail[e as usize], &mut self.head[e as usize]);
            y = w;
        }
        self.free[x as usize] -= 1;
        self.free[s as usize] += 1;
    }

    /// Gather pebbles on representatives u and v until they hold `want` (≤ l + 1); false (and
    /// the marked set is their whole reach) when no more can be had.
    fn gather(&mut self, u: u32, v: u32, want: u8) -> bool {
        let k = self.k;
        loop {
            if self.free[u as usize] + self.free[v as usize] >= want {
                return true;
            }
            self.new_stamp();
            self.mark(u);
            self.mark(v);
            if self.free[u as usize] < k && self.search(u) {
                continue;
            }
            if self.free[v as usize] < k && self.search(v) {
                continue;
            }
            return false;
        }
    }

    fn find_over(&mut self, mut v: u32) -> u32 {
        while self.over[v as usize] != v {
            let p = self.over[v as usize];
            self.over[v as usize] = self.over[p as usize];
            v = p;
        }
        v
    }

    fn union_over(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find_over(a), self.find_over(b));
        if a != b {
            self.over[a as usize] = b;
        }
    }

    /// Declare every edge inside representative `r`'s region stressed (an upper bound: used
    /// when a rejected edge's circuit lies in an isostatic region, somewhere the contracted
    /// graph cannot see). O(its pending lists), each entry once.
    fn saturate(&mut self, r: u32) {
        if self.is_over[r as usize] {
            return;
        }
        if self.size[r as usize] == 1 {
            self.is_over[r as usize] = true;
            return;
        }
        self.stress_is_bound = true;
        let mut e = self.inside_head[r as usize];
        while e != NONE {
            self.stressed[e as usize] = true;
            e = self.inside_next[e as usize];
        }
        let mut v = self.member_head[r as usize];
        while v != NONE {
            self.union_over(v, r);
            v = self.member_next[v as usize];
        }
        self.is_over[r as usize] = true;
        self.settle_lists(r);
    }

    /// An over-constrained representative's lists: itself, and no pending edge.
    fn settle_lists(&mut self, r: u32) {
        self.member_head[r as usize] = r;
        self.member_tail[r as usize] = r;
        self.member_next[r as usize] = NONE;
        self.inside_head[r as usize] = NONE;
        self.inside_tail[r as usize] = NONE;
    }

    /// Contract the representatives in `reps` (a tight, closed region) to one: pebbles,
    /// out-edges, vertices and inside edges to the largest. `overconstrained`: the region of a
    /// failed search — the edges that fall inside are stressed, and so is every edge of the
    /// region (exactly when its parts were over-constrained regions or single vertices; an
    /// isostatic part is saturated first, an upper bound).
    fn contract_region(&mut self, reps: &[u32], overconstrained: bool) {
        if overconstrained {
            for &x in reps {
                self.saturate(x);
            }
        }
        let r = *reps
            .iter()
            .max_by_key(|&&x| (self.size[x as usize], std::cmp::Reverse(x)))
            .expect("a region");
        let mut edges = Vec::new();
        for &x in reps {
            let n = self.out_len[x as usize] as usize;
            edges.extend_from_slice(&self.out[x as usize][..n]);
            self.out[x as usize] = [NONE; 3];
            self.out_len[x as usize] = 0;
            if x != r {
                self.region[x as usize] = r;
                self.size[r as usize] += self.size[x as usize];
                self.free[r as usize] += self.free[x as usize];
                self.free[x as usize] = 0;
                // Concatenate the vertex and inside-edge lists.
                let (rt, xh) = (self.member_tail[r as usize], self.member_head[x as usize]);
                self.member_next[rt as usize] = xh;
                self.member_tail[r as usize] = self.member_tail[x as usize];
                if self.inside_head[x as usize] != NONE {
                    if self.inside_head[r as usize] == NONE {
                        self.inside_head[r as usize] = self.inside_head[x as usize];
                    } else {
                        let t = self.inside_tail[r as usize];
                        self.inside_next[t as usize] = self.inside_head[x as usize];
                    }
                    self.inside_tail[r as usize] = self.inside_tail[x as usize];
                }
            }
            if overconstrained {
                self.union_over(x, r);
            }
        }
        for e in edges {
            if self.find(self.head[e as usize]) == r {
                if overconstrained {
                    self.stressed[e as usize] = true;
                }
                self.inside_next[e as usize] = NONE;
                if self.inside_head[r as usize] == NONE {
                    self.inside_head[r as usize] = e;
                } else {
                    let t = self.inside_tail[r as usize];
                    self.inside_next[t as usize] = e;
                }
                self.inside_tail[r as usize] = e;
            } else {
                self.push_out(r, e);
            }
        }
        self.is_over[r as usize] = overconstrained;
        if overconstrained {
            self.settle_lists(r);
        }
        debug_assert_eq!(
            self.free[r as usize] + self.out_len[r as usize],
            self.k,
            "a contracted region holds k pebbles or out-edges"
        );
    }

    /// After accepting an edge between representatives u and v (k = l): if they hold exactly l
    /// pebbles and their reach no other, the reach is tight: contract it (Lee–Streinu's
    /// component detection, at the edge's insertion). O(reach).
    fn detect(&mut self, u: u32, v: u32) {
        if self.free[u as usize] + self.free[v as usize] != self.l {
            return;
        }
        self.new_stamp();
        self.mark(u);
        self.mark(v);
        self.stack.clear();
        self.stack.extend([u, v]);
        let mut q = 0;
        while q < self.stack.len() {
            let w = self.stack[q];
            q += 1;
            for i in 0..self.out_len[w as usize] as usize {
                let e = self.out[w as usize][i];
                let x = self.find(self.head[e as usize]);
                if self.mark(x) {
                    if self.free[x as usize] > 0 {
                        return;
                    }
                    self.stack.push(x);
                }
            }
        }
        let region = std::mem::take(&mut self.visited);
        self.contract_region(&region, false);
        self.visited = region;
    }

    fn find_region(&mut self, mut r: u32) -> u32 {
        while self.hinge_parent[r as usize] != r {
            let p = self.hinge_parent[r as usize];
            self.hinge_parent[r as usize] = self.hinge_parent[p as usize];
            r = p;
        }
        r
    }

    /// The regions of v, each once, as union–find roots (the list is rewritten so).
    fn regions(&mut self, v: u32) -> Vec<u32> {
        let mut list = std::mem::take(&mut self.regions_of[v as usize]);
        for r in list.iter_mut() {
            *r = self.find_region(*r);
        }
        list.sort_unstable();
        list.dedup();
        self.regions_of[v as usize] = list.clone();
        list
    }

    /// Whether u and v lie in one over-constrained region (l > k).
    fn share_region(&mut self, u: u32, v: u32) -> bool {
        if self.regions_of[u as usize].is_empty() || self.regions_of[v as usize].is_empty() {
            return false;
        }
        let a = self.regions(u);
        let b = self.regions(v);
        a.iter().any(|r| b.binary_search(r).is_ok())
    }

    /// Record a failed search's region (l > k): a new region, merged with every region that
    /// shares two or more of its vertices (for l > k tight sets meeting in two vertices make a
    /// tight set, with no edge between their differences: all its edges stay stressed).
    fn add_region(&mut self, set: &[u32]) {
        let id = self.hinge_parent.len() as u32;
        self.hinge_parent.push(id);
        self.region_stamp.push(0);
        self.region_count.push(0);
        let stamp = id + 1;
        let mut merge = Vec::new();
        for &x in set {
            for r in self.regions(x) {
                let ri = r as usize;
                if self.region_stamp[ri] != stamp {
                    self.region_stamp[ri] = stamp;
                    self.region_count[ri] = 0;
                }
                self.region_count[ri] += 1;
                if self.region_count[ri] == 2 {
                    merge.push(r);
                }
            }
        }
        for r in merge {
            self.hinge_parent[r as usize] = id;
        }
        for &x in set {
            self.regions_of[x as usize].push(id);
            self.regions(x);
        }
    }

    /// Insert edge (u, v), u ≠ v. Returns whether it was accepted (independent). A rejected
    /// edge marks its fundamental circuit as stressed.
    pub fn insert(&mut self, u: u32, v: u32) -> bool {
        assert_ne!(u, v, "no loops");
        let e = self.tail.len() as u32;
        let (ru, rv) = (self.find(u), self.find(v));
        if ru == rv || (!self.contract && self.share_region(u, v)) {
            // Both ends in one contracted (or over-constrained) region: redundant. Its circuit
            // lies in the region: already stressed when the ends share an over-constrained set;
            // otherwise the region is saturated (an upper bound).
            if self.contract && self.find_over(u) != self.find_over(v) {
                self.saturate(ru);
            }
            self.inside_next.push(NONE);
            self.tail.push(u);
            self.head.push(v);
            self.accepted.push(false);
            self.stressed.push(true);
            return false;
        }
        let ok = self.gather(ru, rv, self.l + 1);
        self.inside_next.push(NONE);
        self.accepted.push(ok);
        self.stressed.push(!ok);
        if ok {
            let (t, a, b) = if self.free[ru as usize] > 0 {
                (ru, u, v)
            } else {
                (rv, v, u)
            };
            self.tail.push(a);
            self.head.push(b);
            self.free[t as usize] -= 1;
            self.push_out(t, e);
            if self.contract {
                self.detect(ru, rv);
            }
        } else {
            self.tail.push(u);
            self.head.push(v);
            let region = std::mem::take(&mut self.visited);
            if self.contract {
                self.contract_region(&region, true);
            } else {
                // The failed search's region: its vertices' out-edges stay in it.
                for &x in &region {
                    for j in 0..self.out_len[x as usize] as usize {
                        let f = self.out[x as usize][j] as usize;
                        self.stressed[f] = true;
                    }
                }
                self.add_region(&region);
            }
            self.visited = region;
        }
        ok
    }

    /// The ends of edge e.
    pub fn ends(&self, e: usize) -> (u32, u32) {
        (self.tail[e], self.head[e])
    }

    /// The rigid components: per edge its component (or [`NONE`]: in no tight subgraph), and
    /// the components' vertex sets (edges in insertion order, then the contracted regions that
    /// no larger set holds). Rejected edges join the component holding both their ends.
    #[allow(clippy::needless_range_loop)] // edges are ids into several arrays
    pub fn components(&mut self) -> (Vec<u32>, Vec<Vec<u32>>) {
        let n = self.n();
        let m = self.tail.len();
        let disjoint = self.l <= self.k;
        let rep: Vec<u32> = (0..n as u32).map(|v| self.find(v)).collect();
        let cross = |g: &PebbleGame, e: usize| {
            g.accepted[e] && rep[g.tail[e] as usize] != rep[g.head[e] as usize]
        };
        // Undirected adjacency of the accepted edges between representatives.
        let (start, adj) = self.cross_adjacency(&rep);
        let mut vcomp = vec![NONE; n];
        let mut ecomp = vec![NONE; m];
        let mut comps: Vec<Vec<u32>> = Vec::new();
        // Per component: membership and "reaches a free pebble" marks (of representatives).
        let mut member = vec![NONE; n];
        let mut excluded = vec![NONE; n];
        for e in 0..m {
            if !cross(self, e) || ecomp[e] != NONE {
                continue;
            }
            let (u, v) = (rep[self.tail[e] as usize], rep[self.head[e] as usize]);
            if disjoint && (vcomp[u as usize] != NONE || vcomp[v as usize] != NONE) {
                continue;
            }
            let ok = self.gather(u, v, self.l);
            debug_assert!(ok, "an accepted edge's ends can hold l pebbles");
            // More than l pebbles on the ends: no tight set holds both.
            if !ok || self.free[u as usize] + self.free[v as usize] > self.l {
                continue;
            }
            // The reach of u and v.
            self.new_stamp();
            self.mark(u);
            self.mark(v);
            self.stack.clear();
            self.stack.extend([u, v]);
            // Stops at the first other free pebble (then no tight set holds both): a full
            // reach of every floppy edge made this pass quadratic near isostaticity.
            let mut other_free = false;
            'reach: while let Some(w) = self.stack.pop() {
                for i in 0..self.out_len[w as usize] as usize {
                    let x = rep[self.head[self.out[w as usize][i] as usize] as usize];
                    if self.mark(x) {
                        if self.free[x as usize] > 0 {
                            other_free = true;
                            break 'reach;
                        }
                        self.stack.push(x);
                    }
                }
            }
            if other_free {
                continue;
            }
            let c = comps.len() as u32;
            let mut set: Vec<u32> = self.visited.clone();
            for &x in &set {
                member[x as usize] = c;
            }
            // Grow by the representatives pointing into the set whose reach has no free pebble.
            let mut q = 0;
            while q < set.len() {
                let x = set[q];
                q += 1;
                for &f in &adj[start[x as usize] as usize..start[x as usize + 1] as usize] {
                    if rep[self.head[f as usize] as usize] != x {
                        continue;
                    }
                    let w = rep[self.tail[f as usize] as usize];
                    if member[w as usize] == c || excluded[w as usize] == c {
                        continue;
                    }
                    // Does w reach a free pebble (or an excluded vertex) outside the set?
                    self.new_stamp();
                    self.mark(w);
                    self.stack.clear();
                    self.stack.push(w);
                    let mut found = self.free[w as usize] > 0;
                    'dfs: while let Some(y) = self.stack.pop() {
                        for i in 0..self.out_len[y as usize] as usize {
                            let z = rep[self.head[self.out[y as usize][i] as usize] as usize];
                            if member[z as usize] == c {
                                continue;
                            }
                            if excluded[z as usize] == c || self.free[z as usize] > 0 {
                                found = true;
                                break 'dfs;
                            }
                            if self.mark(z) {
                                self.stack.push(z);
                            }
                        }
                    }
                    if found {
                        excluded[w as usize] = c;
                    } else {
                        for &y in &self.visited {
                            member[y as usize] = c;
                            set.push(y);
                        }
                    }
                }
            }
            // Its edges: the accepted cross edges with both ends in it.
            for &x in &set {
                if disjoint {
                    vcomp[x as usize] = c;
                }
                for &f in &adj[start[x as usize] as usize..start[x as usize + 1] as usize] {
                    let (a, b) = (
                        rep[self.tail[f as usize] as usize],
                        rep[self.head[f as usize] as usize],
                    );
                    if member[a as usize] == c && member[b as usize] == c {
                        ecomp[f as usize] = c;
                    }
                }
            }
            comps.push(set);
        }
        // Contracted regions in no larger component are components by themselves.
        for r in 0..n {
            if rep[r] == r as u32 && self.size[r] > 1 && vcomp[r] == NONE {
                vcomp[r] = comps.len() as u32;
                comps.push(vec![r as u32]);
            }
        }
        self.expand_regions(&rep, &mut comps);
        self.assign_other_edges(&rep, &vcomp, &comps, &mut ecomp);
        (ecomp, comps)
    }

    /// The accepted edges between different representatives, by representative (CSR: edges
    /// of representative r at `adj[start[r]..start[r + 1]]`).
    fn cross_adjacency(&self, rep: &[u32]) -> (Vec<u32>, Vec<u32>) {
        let (n, m) = (self.n(), self.tail.len());
        let cross = |g: &PebbleGame, e: usize| {
            g.accepted[e] && rep[g.tail[e] as usize] != rep[g.head[e] as usize]
        };
        let mut start = vec![0u32; n + 1];
        for e in 0..m {
            if cross(self, e) {
                start[rep[self.tail[e] as usize] as usize + 1] += 1;
                start[rep[self.head[e] as usize] as usize + 1] += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut adj = vec![0u32; start[n] as usize];
        for e in 0..m {
            if cross(self, e) {
                for v in [self.tail[e], self.head[e]] {
                    let r = rep[v as usize] as usize;
                    adj[fill[r] as usize] = e as u32;
                    fill[r] += 1;
                }
            }
        }
        (start, adj)
    }

    /// Representatives expanded to their vertices (when regions were contracted), in place.
    fn expand_regions(&self, rep: &[u32], comps: &mut [Vec<u32>]) {
        let n = self.n();
        if self.contract {
            let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
            for v in 0..n {
                if rep[v] != v as u32 {
                    members[rep[v] as usize].push(v as u32);
                }
            }
            for set in comps.iter_mut() {
                let reps = std::mem::take(set);
                for r in reps {
                    set.push(r);
                    set.extend_from_slice(&members[r as usize]);
                }
            }
        }
    }

    /// The edges not yet assigned: edges inside a region get its component, rejected edges the
    /// component holding both ends (`NONE` when none does).
    fn assign_other_edges(
        &self,
        rep: &[u32],
        vcomp: &[u32],
        comps: &[Vec<u32>],
        ecomp: &mut [u32],
    ) {
        let (n, m) = (self.n(), self.tail.len());
        let disjoint = self.l <= self.k;
        let mut memberships: Vec<Vec<u32>> = vec![Vec::new(); n];
        if !disjoint {
            for (c, set) in comps.iter().enumerate() {
                for &x in set {
                    memberships[x as usize].push(c as u32);
                }
            }
        }
        for (e, ec) in ecomp.iter_mut().enumerate().take(m) {
            let (u, v) = (self.tail[e] as usize, self.head[e] as usize);
            if self.accepted[e] && (*ec != NONE || rep[u] != rep[v]) {
                continue;
            }
            *ec = if disjoint {
                let (a, b) = (vcomp[rep[u] as usize], vcomp[rep[v] as usize]);
                if a == b {
                    a
                } else {
                    NONE
                }
            } else {
                memberships[u]
                    .iter()
                    .copied()
                    .find(|c| memberships[v].contains(c))
                    .unwrap_or(NONE)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle of bars is (2, 3)-tight: 3 accepted, 2·3 − 3 = 3 free pebbles left, one
    /// component of 3 vertices; a fourth bar (doubled) is rejected and stresses all four.
    #[test]
    fn laman_triangle_is_rigid_and_a_double_bar_is_redundant() {
        let mut g = PebbleGame::new(3, 2, 3);
        assert!(g.insert(0, 1) && g.insert(1, 2) && g.insert(2, 0));
        assert_eq!(g.free_pebbles(), 3);
        assert!(!g.insert(0, 1));
        // Two bars on two joints are already a circuit (2 > 2·2 − 3).
        assert_eq!(g.stressed, vec![true, false, false, true]);
        let (ec, comps) = g.components();
        assert_eq!(comps.len(), 1);
        assert_eq!(comps[0].len(), 3);
        assert!(ec.iter().all(|&c| c == 0));
    }

    /// Two triangles sharing one vertex (a bow tie) are two (2, 3) components meeting at a hinge;
    /// a square (4 bars on 4 joints) is floppy, one free pebble over 3: each bar is its own
    /// component (a single bar is (2, 3)-tight: 1 = 2·2 − 3).
    #[test]
    fn bowtie_has_two_components_and_a_square_none() {
        let mut g = PebbleGame::new(5, 2, 3);
        for (a, b) in [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 2)] {
            assert!(g.insert(a, b));
        }
        assert_eq!(g.free_pebbles(), 4);
        let (ec, comps) = g.components();
        assert_eq!(comps.len(), 2);
        assert_eq!(ec, vec![0, 0, 0, 1, 1, 1]);
        let mut sq = PebbleGame::new(4, 2, 3);
        for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 0)] {
            assert!(sq.insert(a, b));
        }
        assert_eq!(sq.free_pebbles(), 4);
        let (ec, comps) = sq.components();
        assert_eq!(comps.len(), 4);
        assert_eq!(ec, vec![0, 1, 2, 3]);
    }

    /// Body–bar (3, 3): two bodies and three bars are rigid; a fourth bar is redundant; two such
    /// pairs joined by two bars (a pin) are two components, sharing no body.
    #[test]
    fn body_bar_pairs_are_rigid_with_three_bars() {
        let mut g = PebbleGame::new(4, 3, 3);
        for _ in 0..3 {
            assert!(g.insert(0, 1));
        }
        assert!(!g.insert(1, 0));
        for _ in 0..3 {
            assert!(g.insert(2, 3));
        }
        assert!(g.insert(1, 2) && g.insert(1, 2));
        // 4 bodies: 12 pebbles − 8 independent bars = 4 free: 3 trivial, 1 floppy (the hinge).
        assert_eq!(g.free_pebbles(), 4);
        let (ec, comps) = g.components();
        assert_eq!(comps.len(), 2);
        // Each pair was contracted when its third bar made it tight; the regions are the
        // components, in order of their vertices.
        assert_eq!(ec, vec![0, 0, 0, 0, 1, 1, 1, NONE, NONE]);
        // The fourth bar of {0, 1} fell inside an isostatic region: its circuit (all four bars)
        // is found by saturating the region, which here is exactly the circuit.
        assert!(g.stress_is_bound);
        assert_eq!(g.stressed.iter().filter(|&&s| s).count(), 4);
    }
}
