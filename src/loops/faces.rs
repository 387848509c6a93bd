//! Faces of the physical planar embedding of the contact graph.
//!
//! The rotation at a grain is the order of its contacts by the angle of the contact direction
//! (counter-clockwise; a wall contact points along the wall's outward normal). The rotation at
//! the wall vertex is the order of its contacts along the box boundary, clockwise (the box seen
//! from outside: the wall vertex sits on the far side of the sphere, so its orientation is the
//! opposite of the grains'). A face is traced by walking half-edges: arriving at `v` along
//! `u → v`, leave along the contact that follows `v → u` clockwise at `v`; the face lies on the
//! left of every half-edge of its walk. Every half-edge lies in exactly one face, so the faces
//! use each contact exactly twice (once per side) and `k = g + λ − 1` holds for a connected
//! network (Euler on the sphere).
//!
//! Time O(k log d) for sorting the rotations (d the largest degree) plus O(k) for the walks.
//! Reference: the combinatorial (rotation-system) embedding of J. Edmonds (1960) and J. W. T.
//! Youngs (1963); see B. Mohar and C. Thomassen, *Graphs on Surfaces* (2001), §3.2.

use super::Loop;
use crate::contact::ContactNetwork;
use crate::ids::ContactId;
use crate::scene::{Packing, Wall};

/// The faces of a network, with the half-edge → face map.
#[derive(Clone, Debug)]
pub struct Faces {
    /// The faces as closed walks.
    pub faces: Vec<Loop>,
    /// For each contact, the faces on its two sides: `[face left of a → b, face left of b → a]`.
    pub sides: Vec<[u32; 2]>,
    /// The loops of each face ([`Loop::cycles`]): one simple cycle, or several (degenerate
    /// faces), or none (a walk around a tree).
    pub cycles: Vec<Vec<Loop>>,
    /// The outer face: the face along the free surface of an open box (named from the wall
    /// vertex's rotation: the face across the stretch of boundary that holds the middle of the top);
    /// `None` when no contact-free stretch of the boundary is open (the lid is touched) or no
    /// grain touches a wall.
    pub outer: Option<usize>,
}

impl Faces {
    /// Every loop of every face, in face order, with the face it belongs to.
    pub fn loops(&self) -> Vec<(usize, &Loop)> {
        self.cycles
            .iter()
            .enumerate()
            .flat_map(|(f, c)| c.iter().map(move |l| (f, l)))
            .collect()
    }

    /// Whether loop `l` (an index into [`Faces::loops`]) belongs to the outer face.
    pub fn outer_loops(&self) -> Vec<bool> {
        self.loops()
            .iter()
            .map(|(f, _)| Some(*f) == self.outer)
            .collect()
    }
}

/// Position of a wall contact along the box boundary, counter-clockwise from the lower-left
/// corner (bottom, right, top, left), used to order the wall vertex's rotation.
fn boundary_position(p: &Packing, net: &ContactNetwork, c: ContactId, height: f64) -> f64 {
    let b = p.walls().expect("faces need a box");
    let con = &net.contacts[c.idx()];
    let d = &p.disks[net.grain[con.a as usize].idx()];
    let (w, h) = (b.width(), height);
    match con.wall.expect("a wall contact") {
        Wall::Bottom => d.x - b.xmin,
        Wall::Right => w + (d.y - b.ymin),
        Wall::Top => w + h + (b.xmax - d.x),
        Wall::Left => 2.0 * w + h + (b.ymin + h - d.y),
    }
}

/// The outer face, named from the topology: the face whose walk passes through the wall vertex
/// across the open top of the box. Along the boundary (counter-clockwise from the lower-left
/// corner: floor, right wall, lid, left wall) the wall vertex's contacts divide it into
/// stretches; the stretch that contains the middle of the top side is the free surface when no
/// contact touches the lid, and the face traced through it — arriving at the wall along the
/// last contact before it, leaving along the first after it — is the outer face. When a grain
/// touches the lid there is no free surface and no outer face (every face is a pore).
/// `rot_wall` is the wall vertex's rotation (its half-edges, by decreasing boundary position).
fn outer_face(
    net: &ContactNetwork,
    rot_wall: &[u32],
    position: &dyn Fn(ContactId) -> f64,
    top_middle: f64,
    face_of: &[u32],
) -> Option<usize> {
    if rot_wall.is_empty()
        || rot_wall
            .iter()
            .any(|&h| net.contacts[net.half[h as usize].1.idx()].wall == Some(Wall::Top))
    {
        return None;
    }
    // The first contact after the middle of the top side (cyclically: the smallest position
    // above it, else the smallest of all); the face leaving the wall along it is the outer one.
    let after = rot_wall
        .iter()
        .copied()
        .filter(|&h| position(net.half[h as usize].1) > top_middle)
        .min_by(|&a, &b| {
            position(net.half[a as usize].1).total_cmp(&position(net.half[b as usize].1))
        })
        .or_else(|| {
            rot_wall.iter().copied().min_by(|&a, &b| {
                position(net.half[a as usize].1).total_cmp(&position(net.half[b as usize].1))
            })
        })?;
    Some(face_of[after as usize] as usize)
}

/// The faces of the physical embedding. O(k log d).
pub fn faces(p: &Packing, net: &ContactNetwork) -> Faces {
    let nv = net.g + 1;
    let wall = net.wall();
    let b = p.walls().expect("faces need a box");
    // A height above every grain, so the top and left walls sort after the bottom and right.
    let height = b
        .ymax
        .map_or(0.0, |t| t - b.ymin)
        .max(p.fill_height() + 1.0);
    // Rotation: per vertex, its half-edge indices (into net.half) sorted counter-clockwise.
    let mut rot: Vec<u32> = (0..net.half.len() as u32).collect();
    let mut key = vec![0.0f64; net.half.len()];
    for v in 0..nv as u32 {
        let lo = net.offsets[v as usize] as usize;
        let hi = net.offsets[v as usize + 1] as usize;
        for (h, k) in key.iter_mut().enumerate().take(hi).skip(lo) {
            let (other, c) = net.half[h];
            *k = if v == wall {
                // Clockwise along the boundary = decreasing boundary position.
                -boundary_position(p, net, c, height)
            } else {
                let dv = &p.disks[net.grain[v as usize].idx()];
                let n = if other == wall {
                    net.contacts[c.idx()]
                        .wall
                        .expect("wall contact")
                        .outward_normal()
                } else {
                    let du = &p.disks[net.grain[other as usize].idx()];
                    [du.x - dv.x, du.y - dv.y]
                };
                n[1].atan2(n[0])
            };
        }
        rot[lo..hi].sort_by(|&x, &y| key[x as usize].total_cmp(&key[y as usize]).then(x.cmp(&y)));
    }
    // pos[h] = position of half-edge h in its vertex's rotation; twin[h] = the other side.
    let mut pos = vec![0u32; net.half.len()];
    for v in 0..nv {
        let lo = net.offsets[v] as usize;
        for (k, &h) in rot[lo..net.offsets[v + 1] as usize].iter().enumerate() {
            pos[h as usize] = k as u32;
        }
    }
    let mut ends = vec![[u32::MAX; 2]; net.k()];
    for v in 0..nv as u32 {
        for h in net.offsets[v as usize]..net.offsets[v as usize + 1] {
            let c = net.half[h as usize].1;
            let con = &net.contacts[c.idx()];
            // Side 0 is the half-edge a → b. For a loop edge a == b never happens (no self-contacts).
            let side = if v == con.a { 0 } else { 1 };
            ends[c.idx()][side] = h;
        }
    }
    let twin = |h: u32| -> u32 {
        let c = net.half[h as usize].1;
        let e = ends[c.idx()];
        if e[0] == h {
            e[1]
        } else {
            e[0]
        }
    };
    let vertex_of = |h: u32| -> u32 {
        // The vertex whose CSR range holds h.
        let c = net.half[h as usize].1;
        let con = &net.contacts[c.idx()];
        if ends[c.idx()][0] == h {
            con.a
        } else {
            con.b
        }
    };
    let mut face_of = vec![u32::MAX; net.half.len()];
    let mut out = Vec::new();
    for start in 0..net.half.len() as u32 {
        if face_of[start as usize] != u32::MAX {
            continue;
        }
        let f = out.len() as u32;
        let mut vertices = Vec::new();
        let mut contacts = Vec::new();
        let mut h = start;
        loop {
            face_of[h as usize] = f;
            vertices.push(vertex_of(h));
            contacts.push(net.half[h as usize].1);
            // Arrive at v = other end; leave along the half-edge clockwise after the twin.
            let t = twin(h);
            let v = vertex_of(t) as usize;
            let lo = net.offsets[v];
            let deg = net.offsets[v + 1] - lo;
            let k = pos[t as usize];
            h = rot[(lo + (k + deg - 1) % deg) as usize];
            if h == start {
                break;
            }
        }
        out.push(Loop { vertices, contacts });
    }
    let sides = ends
        .iter()
        .map(|e| [face_of[e[0] as usize], face_of[e[1] as usize]])
        .collect();
    let wall = net.wall();
    let centre = |v: u32| -> Option<[f64; 2]> {
        (v != wall).then(|| {
            let d = &p.disks[net.grain[v as usize].idx()];
            [d.x, d.y]
        })
    };
    let cycles = out.iter().map(|f| f.cycles(&centre)).collect();
    let wall_lo = net.offsets[wall as usize] as usize;
    let wall_hi = net.offsets[wall as usize + 1] as usize;
    let position = |c: ContactId| boundary_position(p, net, c, height);
    let outer = outer_face(
        net,
        &rot[wall_lo..wall_hi],
        &position,
        b.width() + height + 0.5 * b.width(),
        &face_of,
    );
    Faces {
        faces: out,
        sides,
        cycles,
        outer,
    }
}
