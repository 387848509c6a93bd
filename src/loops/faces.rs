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
use crate::scene::{Boundary, Packing, Wall};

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
    /// Per face: whether its walk winds around a periodic direction (a nonzero sum of image
    /// shifts, on a walk that does not pass through a boundary body): such a face is not a disk
    /// on the torus.
    pub winding: Vec<bool>,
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
fn boundary_position(
    b: &crate::scene::BoxWalls,
    p: &Packing,
    net: &ContactNetwork,
    c: ContactId,
    height: f64,
) -> f64 {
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

/// The key that orders a body's rotation: its contacts along the body, clockwise seen from the
/// packing (the body is on the far side: its orientation is the opposite of the grains'). The
/// box frame: decreasing position along the boundary (floor, right wall, lid, left wall). A
/// cell's separate walls: along the periodic axis — the floor by decreasing x, the lid by
/// increasing x, the left wall by increasing y, the right wall by decreasing y.
fn body_key(p: &Packing, net: &ContactNetwork, c: ContactId, height: f64) -> f64 {
    let con = &net.contacts[c.idx()];
    let d = &p.disks[net.grain[con.a as usize].idx()];
    match &p.boundary {
        Boundary::Box(b) => -boundary_position(b, p, net, c, height),
        Boundary::Periodic(_) => match con.wall.expect("a body contact is a wall contact") {
            Wall::Bottom => -d.x,
            Wall::Top => d.x,
            Wall::Left => d.y,
            Wall::Right => -d.y,
        },
    }
}

/// The branch vector from vertex `v`'s centre along contact `c` (through the contact's image in
/// a periodic cell; for a wall, the outward normal).
fn branch(p: &Packing, net: &ContactNetwork, v: u32, c: ContactId) -> [f64; 2] {
    let con = &net.contacts[c.idx()];
    if let Some(w) = con.wall {
        return w.outward_normal();
    }
    let (da, db) = (
        &p.disks[net.grain[con.a as usize].idx()],
        &p.disks[net.grain[con.b as usize].idx()],
    );
    let (d, _) = p.boundary.min_image([db.x - da.x, db.y - da.y]);
    if v == con.a {
        d
    } else {
        [-d[0], -d[1]]
    }
}

/// The faces of the physical embedding. O(k log d).
pub fn faces(p: &Packing, net: &ContactNetwork) -> Faces {
    let nv = net.vertices();
    // A height above every grain, so the box's top and left walls sort after the bottom and
    // right.
    let height = match &p.boundary {
        Boundary::Box(b) => b.ymax.map_or(0.0, |t| t - b.ymin),
        Boundary::Periodic(c) => c.ly,
    }
    .max(p.fill_height() + 1.0);
    // Rotation: per vertex, its half-edge indices (into net.half) sorted counter-clockwise.
    let mut rot: Vec<u32> = (0..net.half.len() as u32).collect();
    let mut key = vec![0.0f64; net.half.len()];
    for v in 0..nv as u32 {
        let lo = net.offsets[v as usize] as usize;
        let hi = net.offsets[v as usize + 1] as usize;
        for (h, k) in key.iter_mut().enumerate().take(hi).skip(lo) {
            let c = net.half[h].1;
            *k = if net.is_body(v) {
                body_key(p, net, c, height)
            } else {
                let n = branch(p, net, v, c);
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
    // Positions along each walk (unwrapped through the contacts' images), for the orientation
    // test of degenerate faces; a body restarts the accumulation at the next grain.
    let centre = |v: u32| -> [f64; 2] {
        let d = &p.disks[net.grain[v as usize].idx()];
        [d.x, d.y]
    };
    let mut winding = Vec::with_capacity(out.len());
    let mut cycles = Vec::with_capacity(out.len());
    for f in &out {
        let n = f.len();
        let mut pts: Vec<Option<[f64; 2]>> = Vec::with_capacity(n);
        let mut here: Option<[f64; 2]> = None;
        let mut shift = [0i64; 2];
        let mut through_body = false;
        for i in 0..n {
            let v = f.vertices[i];
            if net.is_body(v) {
                through_body = true;
                pts.push(None);
                here = None;
                continue;
            }
            let at = here.unwrap_or_else(|| centre(v));
            pts.push(Some(at));
            let c = f.contacts[i];
            let con = &net.contacts[c.idx()];
            let sgn = if v == con.a { 1 } else { -1 };
            shift[0] += sgn * con.shift[0] as i64;
            shift[1] += sgn * con.shift[1] as i64;
            let l = branch(p, net, v, c);
            here = Some([at[0] + l[0], at[1] + l[1]]);
        }
        winding.push(!through_body && shift != [0, 0]);
        cycles.push(f.cycles(&|i| pts[i]));
    }
    let outer = match &p.boundary {
        Boundary::Box(b) => {
            let wall = net.g as u32;
            let wall_lo = net.offsets[wall as usize] as usize;
            let wall_hi = net.offsets[wall as usize + 1] as usize;
            let position = |c: ContactId| boundary_position(b, p, net, c, height);
            outer_face(
                net,
                &rot[wall_lo..wall_hi],
                &position,
                b.width() + height + 0.5 * b.width(),
                &face_of,
            )
        }
        Boundary::Periodic(c) => outer_face_of_cell(p, net, c, &out, &winding),
    };
    Faces {
        faces: out,
        sides,
        cycles,
        outer,
        winding,
    }
}

/// The outer face of a cell with one periodic axis and no touched upper wall: the face along
/// the free surface — among the faces that hold the grain farthest from the lower wall, the one
/// that winds around the periodic direction (else the longest). None for a torus or when the
/// upper wall is touched.
fn outer_face_of_cell(
    p: &Packing,
    net: &ContactNetwork,
    c: &crate::scene::Cell,
    faces: &[Loop],
    winding: &[bool],
) -> Option<usize> {
    let axis = c.bounded_axis()?;
    let upper = if axis == 0 { Wall::Right } else { Wall::Top };
    if net.contacts.iter().any(|k| k.wall == Some(upper)) {
        return None;
    }
    let reach = |v: u32| {
        let d = &p.disks[net.grain[v as usize].idx()];
        if axis == 0 {
            d.x + d.r
        } else {
            d.y + d.r
        }
    };
    let top = (0..net.g as u32).max_by(|&a, &b| reach(a).total_cmp(&reach(b)))?;
    let holding: Vec<usize> = (0..faces.len())
        .filter(|&f| faces[f].vertices.contains(&top))
        .collect();
    holding.iter().copied().find(|&f| winding[f]).or_else(|| {
        holding
            .iter()
            .copied()
            .max_by_key(|&f| (faces[f].len(), std::cmp::Reverse(f)))
    })
}
