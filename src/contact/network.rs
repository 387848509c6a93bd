//! The contact graph after rattler removal, in compressed adjacency form.

use super::{Contact, ContactParams};
use crate::ids::{ContactId, GrainId};
use crate::scene::{Body, ContactForce, Packing, Wall};
use petgraph::unionfind::UnionFind;
use serde::Serialize;

/// A contact of the network, between vertex `a` (an active grain) and vertex `b` (an active
/// grain of higher index, or a boundary body's vertex `g + body`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetContact {
    /// The grain end (network vertex index, `< g`).
    pub a: u32,
    /// The other end (`< g`: a grain; `≥ g`: a boundary body).
    pub b: u32,
    /// Which wall, for a wall contact.
    pub wall: Option<Wall>,
    /// For a contact with a boundary body (a wall, a segment, a fixed grain): the unit normal
    /// from the centre of `a` towards the body. `None` for a grain pair.
    pub normal: Option<[f64; 2]>,
    /// The other body as the packing names it (a grain, a wall, a segment, a fixed grain).
    pub other: Body,
    /// Signed gap (m).
    pub gap: f64,
    /// In a periodic cell, the image of `b` that `a` touches (x_b + shift·L); zero otherwise.
    pub shift: [i32; 2],
    /// Forces from the file, oriented from `a`.
    pub force: Option<ContactForce>,
}

/// Connected components of the network (the wall vertex included).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Components {
    /// Number of components of the graph on the active grains and the wall vertex.
    pub count: usize,
    /// Active grains not connected to the wall vertex (file ids).
    pub off_wall: Vec<i64>,
    /// Sizes (in grains) of the components, largest first; the wall's component first of all.
    pub sizes: Vec<usize>,
}

/// The contact graph of the active grains with each boundary body as one vertex.
#[derive(Clone, Debug)]
pub struct ContactNetwork {
    /// Number of active grains g; the boundary bodies are the vertices `g..g + bodies.len()`.
    pub g: usize,
    /// The boundary bodies (the box frame, a cell's separate walls; none for a torus).
    pub bodies: Vec<crate::scene::BoundaryBody>,
    /// Active vertex → packing grain.
    pub grain: Vec<GrainId>,
    /// The contacts, in canonical order.
    pub contacts: Vec<NetContact>,
    /// Grains removed as rattlers (packing ids, in removal order).
    pub rattlers: Vec<GrainId>,
    /// CSR offsets: the half-edges of vertex v are `half[offsets[v]..offsets[v + 1]]`.
    pub offsets: Vec<u32>,
    /// Half-edges `(other vertex, contact)`, grouped by vertex, contacts in increasing order.
    pub half: Vec<(u32, ContactId)>,
    /// Components, the wall vertex included.
    pub components: Components,
    /// Counts before rattler removal: (grains, contacts).
    pub raw_counts: (usize, usize),
}

impl ContactNetwork {
    /// Build the network: remove rattlers (grains with fewer than `rattler_min` contacts, wall
    /// contacts included, repeatedly), renumber, build adjacency and components. O(n + k).
    pub fn build(p: &Packing, contacts: &[Contact], params: &ContactParams) -> ContactNetwork {
        let n = p.disks.len();
        let fixed = p.fixed_body();
        let (inc_start, inc, mut degree) = incidence(contacts, &fixed, n);
        let (alive, rattlers) = peel_rattlers(
            contacts,
            &fixed,
            &inc_start,
            &inc,
            &mut degree,
            params.rattler_min,
        );
        let mut local = vec![u32::MAX; n];
        let mut grain = Vec::with_capacity(n - rattlers.len());
        for v in 0..n {
            if alive[v] {
                local[v] = grain.len() as u32;
                grain.push(GrainId::from(v));
            }
        }
        let g = grain.len();
        let bodies = p.bodies();
        let mut net = net_contacts(p, contacts, &fixed, &alive, &local, g, &bodies);
        // A fixed grain's contacts were listed under their lower id: back to canonical order
        // (by grain end, then the other vertex; the sort is stable).
        net.sort_by_key(|c| (c.a, c.b));
        let (offsets, half) = csr(g + bodies.len(), &net);
        let components = components(p, &grain, &net, bodies.len());
        ContactNetwork {
            g,
            bodies,
            grain,
            contacts: net,
            rattlers,
            offsets,
            half,
            components,
            raw_counts: (n, contacts.len()),
        }
    }

    /// Whether vertex `v` is a boundary body (not a grain).
    pub fn is_body(&self, v: u32) -> bool {
        v as usize >= self.g
    }

    /// The bipartite components with no boundary body (possible only in a fully periodic
    /// cell), each as its grain vertices with their colour (0 or 1). On such a component the
    /// torque rows Σ_c f_t,c = τ_i have one dependency, Σ (−1)^colour row_i = 0, since every
    /// contact joins the two colours: rank A₃ = g − (number of these components). O(g + k).
    pub fn free_bipartite_components(&self) -> Vec<Vec<(u32, u8)>> {
        let n = self.vertices();
        let mut colour = vec![u8::MAX; n];
        let mut out = Vec::new();
        for s in 0..self.g as u32 {
            if colour[s as usize] != u8::MAX {
                continue;
            }
            colour[s as usize] = 0;
            let (mut stack, mut comp) = (vec![s], vec![]);
            let (mut bipartite, mut body) = (true, false);
            while let Some(v) = stack.pop() {
                comp.push((v, colour[v as usize]));
                if self.is_body(v) {
                    body = true;
                }
                let lo = self.offsets[v as usize] as usize;
                let hi = self.offsets[v as usize + 1] as usize;
                for &(w, _) in &self.half[lo..hi] {
                    let want = 1 - colour[v as usize];
                    if colour[w as usize] == u8::MAX {
                        colour[w as usize] = want;
                        stack.push(w);
                    } else if colour[w as usize] != want {
                        bipartite = false;
                    }
                }
            }
            if bipartite && !body {
                comp.sort_unstable();
                out.push(comp);
            }
        }
        out
    }

    /// The highest grain vertex of every component with no boundary body (a torus' components,
    /// or clusters cut off from every body), in increasing order. O(g + k).
    pub fn free_component_roots(&self) -> Vec<u32> {
        let n = self.vertices();
        let mut seen = vec![false; n];
        let mut out = Vec::new();
        for s in 0..n as u32 {
            if seen[s as usize] {
                continue;
            }
            seen[s as usize] = true;
            let (mut stack, mut top, mut body) = (vec![s], s, false);
            while let Some(v) = stack.pop() {
                top = top.max(v);
                body |= self.is_body(v);
                let lo = self.offsets[v as usize] as usize;
                let hi = self.offsets[v as usize + 1] as usize;
                for &(w, _) in &self.half[lo..hi] {
                    if !seen[w as usize] {
                        seen[w as usize] = true;
                        stack.push(w);
                    }
                }
            }
            if !body {
                out.push(top);
            }
        }
        out.sort_unstable();
        out
    }

    /// Number of vertices: the grains and the boundary bodies.
    pub fn vertices(&self) -> usize {
        self.g + self.bodies.len()
    }

    /// The name of vertex `v` in reports: a grain's file id, or a body's name (`wall` for the box
    /// frame).
    pub fn vertex_name(&self, p: &Packing, v: u32) -> serde_json::Value {
        if self.is_body(v) {
            serde_json::Value::from(self.bodies[v as usize - self.g].name.clone())
        } else {
            serde_json::Value::from(p.disks[self.grain[v as usize].idx()].id)
        }
    }

    /// The name of every contact, `A-B`, in contact order: both ends as the input names them —
    /// the grain end's file id, then the other grain's id, the wall (`left`, `right`, `bottom`,
    /// `top`: a corner grain's two contacts with the box frame are told apart), the rigid body's
    /// label for a segment, or the fixed grain's id. Names are unique: where one grain touches
    /// the same end twice (two segments of one body; two images of one grain in a small periodic
    /// cell), each of those contacts gets a suffix `#1`, `#2`, … in contact order. These are the
    /// ensemble's CSV column names (`fn:A-B`) and the Python package's `contacts`. O(k).
    pub fn contact_names(&self, p: &Packing) -> Vec<String> {
        let id = |v: u32| p.disks[self.grain[v as usize].idx()].id.to_string();
        let base: Vec<String> = self
            .contacts
            .iter()
            .map(|c| {
                let other = match c.other {
                    Body::Wall(w) => w.name().to_string(),
                    Body::Segment { body, .. } => p.rigid[body as usize].name.clone(),
                    Body::Grain(j) if self.is_body(c.b) => p.disks[j.idx()].id.to_string(),
                    Body::Grain(_) => id(c.b),
                };
                format!("{}-{other}", id(c.a))
            })
            .collect();
        let mut count: std::collections::HashMap<&str, usize> = Default::default();
        for b in &base {
            *count.entry(b.as_str()).or_default() += 1;
        }
        let mut taken: std::collections::HashSet<String> = base
            .iter()
            .filter(|b| count[b.as_str()] == 1)
            .cloned()
            .collect();
        let mut next: std::collections::HashMap<&str, usize> = Default::default();
        base.iter()
            .map(|b| {
                if count[b.as_str()] == 1 {
                    return b.clone();
                }
                let n = next.entry(b.as_str()).or_insert(0);
                loop {
                    *n += 1;
                    let name = format!("{b}#{n}");
                    if taken.insert(name.clone()) {
                        return name;
                    }
                }
            })
            .collect()
    }

    /// Number of contacts k (wall contacts included).
    pub fn k(&self) -> usize {
        self.contacts.len()
    }

    /// Number of grain–wall contacts.
    pub fn wall_contacts(&self) -> usize {
        self.contacts.iter().filter(|c| c.normal.is_some()).count()
    }

    /// The half-edges at vertex `v`: `(other vertex, contact)`.
    pub fn around(&self, v: u32) -> &[(u32, ContactId)] {
        &self.half[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// Degree of vertex `v` (parallel edges counted).
    pub fn degree(&self, v: u32) -> usize {
        (self.offsets[v as usize + 1] - self.offsets[v as usize]) as usize
    }

    /// ⟨Z⟩ = 2k/g as the seed defines it (wall contacts counted in k).
    pub fn z_mean(&self) -> f64 {
        2.0 * self.k() as f64 / self.g as f64
    }

    /// Mean number of contacts per grain, (2 k_gg + k_gw)/g.
    pub fn mean_degree(&self) -> f64 {
        let kw = self.wall_contacts();
        (2 * (self.k() - kw) + kw) as f64 / self.g as f64
    }
}

/// The free grain ends of a contact (a fixed grain is part of a body, never an unknown; a
/// contact between two body parts has none).
#[inline]
fn free_ends(fixed: &[Option<u32>], c: &Contact) -> [Option<usize>; 2] {
    let free = |g: GrainId| fixed[g.idx()].is_none();
    [
        free(c.i).then_some(c.i.idx()),
        match c.j {
            Body::Grain(j) if free(j) => Some(j.idx()),
            _ => None,
        },
    ]
}

/// Per-grain incident contacts, for the peeling (CSR: grain v's at `inc[start[v]..start[v +
/// 1]]`), and each grain's degree.
fn incidence(
    contacts: &[Contact],
    fixed: &[Option<u32>],
    n: usize,
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let ends = |c: &Contact| free_ends(fixed, c);
    let mut degree = vec![0u32; n];
    let mut inc_start = vec![0u32; n + 1];
    for c in contacts {
        for v in ends(c).into_iter().flatten() {
            inc_start[v + 1] += 1;
        }
    }
    for k in 0..n {
        inc_start[k + 1] += inc_start[k];
    }
    let mut fill = inc_start.clone();
    let mut inc = vec![0u32; inc_start[n] as usize];
    for (k, c) in contacts.iter().enumerate() {
        let e = ends(c);
        if e[0].is_none() && e[1].is_none() {
            continue;
        }
        for v in e.into_iter().flatten() {
            inc[fill[v] as usize] = k as u32;
            fill[v] += 1;
            degree[v] += 1;
        }
    }
    (inc_start, inc, degree)
}

/// Rattlers peeled off (grains of fewer than `rattler_min` contacts, repeatedly): which grains
/// are left (fixed grains are not vertices, and never rattlers) and the rattlers in order.
fn peel_rattlers(
    contacts: &[Contact],
    fixed: &[Option<u32>],
    inc_start: &[u32],
    inc: &[u32],
    degree: &mut [u32],
    rattler_min: u32,
) -> (Vec<bool>, Vec<GrainId>) {
    let n = fixed.len();
    let ends = |c: &Contact| free_ends(fixed, c);
    let mut alive: Vec<bool> = fixed.iter().map(Option::is_none).collect();
    let mut rattlers = Vec::new();
    let mut stack: Vec<usize> = (0..n)
        .filter(|&v| alive[v] && degree[v] < rattler_min)
        .collect();
    stack.reverse();
    let mut queued = vec![false; n];
    for &v in &stack {
        queued[v] = true;
    }
    while let Some(v) = stack.pop() {
        if !alive[v] {
            continue;
        }
        alive[v] = false;
        rattlers.push(GrainId::from(v));
        for &k in &inc[inc_start[v] as usize..inc_start[v + 1] as usize] {
            let e = ends(&contacts[k as usize]);
            let Some(other) = (if e[0] == Some(v) { e[1] } else { e[0] }) else {
                continue;
            };
            if alive[other] {
                degree[other] -= 1;
                if degree[other] < rattler_min && !queued[other] {
                    queued[other] = true;
                    stack.push(other);
                }
            }
        }
    }
    (alive, rattlers)
}

/// The network's contacts between the grains left (`local`: their indices) and the bodies, a
/// fixed grain's contact turned to its free end; in the listed order.
#[allow(clippy::too_many_arguments)]
fn net_contacts(
    p: &Packing,
    contacts: &[Contact],
    fixed: &[Option<u32>],
    alive: &[bool],
    local: &[u32],
    g: usize,
    bodies: &[crate::scene::BoundaryBody],
) -> Vec<NetContact> {
    let free = |g: GrainId| fixed[g.idx()].is_none();
    let ends = |c: &Contact| free_ends(fixed, c);
    let first_rigid = (g + p.boundary.bodies().len()) as u32;
    let body_of = |w: Wall| -> u32 {
        let b = bodies
            .iter()
            .position(|b| b.walls.contains(&w))
            .expect("a validated wall contact belongs to a boundary body");
        (g + b) as u32
    };
    let unit = |d: [f64; 2]| {
        let l = d[0].hypot(d[1]);
        [d[0] / l, d[1] / l]
    };
    let centre = |v: GrainId| [p.disks[v.idx()].x, p.disks[v.idx()].y];
    let mut net: Vec<NetContact> = Vec::with_capacity(contacts.len());
    for c in contacts {
        let e = ends(c);
        if e.iter().all(Option::is_none) || e.iter().flatten().any(|&v| !alive[v]) {
            continue;
        }
        let (a, other, force) = match (e[0], c.j) {
            // A fixed grain `i` touches the free grain `j`: the free grain is the end `a`
            // (swapping the ends flips n and t together: fn and ft keep their values, the
            // moment on the new `a` is the opposite one).
            (None, Body::Grain(j)) => (
                j,
                Body::Grain(c.i),
                c.force.map(|f| ContactForce {
                    moment: -f.moment,
                    ..f
                }),
            ),
            _ => (c.i, c.j, c.force),
        };
        let (b, wall, normal, shift) = match other {
            Body::Grain(j) if free(j) => (local[j.idx()], None, None, c.shift),
            Body::Grain(j) => {
                let (xa, xj) = (centre(a), centre(j));
                let (d, _) = p.boundary.min_image([xj[0] - xa[0], xj[1] - xa[1]]);
                (
                    first_rigid + fixed[j.idx()].expect("a fixed grain"),
                    None,
                    Some(unit(d)),
                    [0, 0],
                )
            }
            Body::Wall(w) => (body_of(w), Some(w), Some(w.outward_normal()), [0, 0]),
            Body::Segment { body, seg } => {
                let s = &p.rigid[body as usize].segments[seg as usize];
                let xa = centre(a);
                let q = crate::scene::nearest_on_segment(s, xa);
                let d = [q[0] - xa[0], q[1] - xa[1]];
                // A centre on the segment (impossible within the overlap limit): its normal.
                let d = if d[0].hypot(d[1]) > 0.0 {
                    d
                } else {
                    [s[0][1] - s[1][1], s[1][0] - s[0][0]]
                };
                (first_rigid + body, None, Some(unit(d)), [0, 0])
            }
        };
        net.push(NetContact {
            a: local[a.idx()],
            b,
            wall,
            normal,
            other,
            gap: c.gap,
            shift,
            force,
        });
    }
    net
}

fn csr(nv: usize, net: &[NetContact]) -> (Vec<u32>, Vec<(u32, ContactId)>) {
    let mut offsets = vec![0u32; nv + 1];
    for c in net {
        offsets[c.a as usize + 1] += 1;
        offsets[c.b as usize + 1] += 1;
    }
    for k in 0..nv {
        offsets[k + 1] += offsets[k];
    }
    let mut fill = offsets.clone();
    let mut half = vec![(0u32, ContactId(0)); offsets[nv] as usize];
    for (k, c) in net.iter().enumerate() {
        for (v, o) in [(c.a, c.b), (c.b, c.a)] {
            half[fill[v as usize] as usize] = (o, ContactId::from(k));
            fill[v as usize] += 1;
        }
    }
    (offsets, half)
}

/// Components of the graph on the grains and the bodies. The grains are held when their
/// component holds a boundary body (for a fully periodic cell, which has none: when it is the
/// largest component); the others are "off the wall". The held components come first in
/// `sizes`.
fn components(p: &Packing, grain: &[GrainId], net: &[NetContact], bodies: usize) -> Components {
    let g = grain.len();
    let nv = g + bodies;
    let mut uf = UnionFind::<u32>::new(nv.max(1));
    for c in net {
        uf.union(c.a, c.b);
    }
    let labels = uf.into_labeling();
    let mut sizes = std::collections::BTreeMap::<u32, usize>::new();
    for &l in labels.iter().take(g) {
        *sizes.entry(l).or_default() += 1;
    }
    let held: std::collections::BTreeSet<u32> = if bodies > 0 {
        labels[g..nv].iter().copied().collect()
    } else {
        // The largest component (the lowest label among equals).
        sizes
            .iter()
            .max_by_key(|(l, n)| (**n, std::cmp::Reverse(**l)))
            .map(|(l, _)| *l)
            .into_iter()
            .collect()
    };
    let off_wall: Vec<i64> = (0..g)
        .filter(|&v| !held.contains(&labels[v]))
        .map(|v| p.disks[grain[v].idx()].id)
        .collect();
    // Component count over the grains and the touched bodies (a body no grain touches — an
    // untouched lid, a cell's floor under fixed grains — is no vertex of the network, as
    // Euler's check counts it).
    let mut touched = vec![false; bodies];
    for c in net.iter().filter(|c| c.b as usize >= g) {
        touched[c.b as usize - g] = true;
    }
    let mut all_labels: std::collections::BTreeSet<u32> = labels
        .iter()
        .take(nv)
        .enumerate()
        .filter(|&(v, _)| v < g || touched[v - g])
        .map(|(_, l)| *l)
        .collect();
    let count = all_labels.len();
    let mut held_sizes: Vec<usize> = held
        .iter()
        .map(|l| sizes.get(l).copied().unwrap_or(0))
        .collect();
    held_sizes.sort_unstable_by(|a, b| b.cmp(a));
    for l in &held {
        all_labels.remove(l);
    }
    let mut rest: Vec<usize> = all_labels
        .iter()
        .filter_map(|l| sizes.get(l).copied())
        .collect();
    rest.sort_unstable_by(|a, b| b.cmp(a));
    let mut all = held_sizes;
    if all.is_empty() {
        all.push(0);
    }
    all.extend(rest);
    Components {
        count,
        off_wall,
        sizes: all,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn network(file: &str) -> (Packing, ContactNetwork) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let p = crate::scene::load(&path, None, &crate::scene::ReadOptions::default())
            .unwrap()
            .0;
        let params = ContactParams::default();
        let c = super::super::detect(&p, &params).unwrap();
        let net = ContactNetwork::build(&p, &c, &params);
        (p, net)
    }

    fn unique(names: &[String]) -> bool {
        let set: std::collections::HashSet<&String> = names.iter().collect();
        set.len() == names.len()
    }

    /// A grain in the corner of the box touches two walls of the one frame vertex: its two
    /// contacts are named by their walls (`1-left`, `1-bottom`), not `1-wall` twice.
    #[test]
    fn contact_names_of_a_corner_grain_name_its_walls_and_are_unique() {
        let (p, net) = network("fixtures/corner.json");
        let mut names = net.contact_names(&p);
        assert!(unique(&names), "{names:?}");
        names.sort();
        assert_eq!(names, ["1-2", "1-bottom", "1-left", "2-bottom"]);
    }

    /// A grain in a corner of a triangular container touches two segments of one body: the
    /// body's label with a suffix, unique.
    #[test]
    fn contact_names_of_two_segments_of_one_body_get_suffixes() {
        let (p, net) = network("fixtures/boundaries/triangle-container.json");
        let names = net.contact_names(&p);
        assert!(unique(&names), "{names:?}");
        assert!(names.iter().any(|n| n == "1-triangle#1"), "{names:?}");
        assert!(names.iter().any(|n| n == "1-triangle#2"), "{names:?}");
        assert!(names.iter().all(|n| !n.contains("wall")), "{names:?}");
    }
}
