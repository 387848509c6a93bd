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

/// How a rigid body's rotation is ordered (see [`rigid_frames`]).
#[derive(Clone, Copy, Debug)]
enum Frame {
    /// A container (the free grains' centroid inside the convex hull of its parts): clockwise
    /// around that centroid.
    Container([f64; 2]),
    /// An obstacle: counter-clockwise around its own centroid.
    Obstacle([f64; 2]),
    /// In a cell with one periodic axis: along that axis, as a floor (decreasing) or a lid
    /// (increasing) — `(axis, sign)`.
    Along(usize, f64),
}

/// Whether `q` lies inside the convex hull of `pts` (Andrew's monotone chain, O(m log m)).
fn in_hull(pts: &mut [[f64; 2]], q: [f64; 2]) -> bool {
    if pts.len() < 3 {
        return false;
    }
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let it: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in it {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull.len() >= 3 && (0..hull.len()).all(|k| cross(hull[k], hull[(k + 1) % hull.len()], q) > 0.0)
}

/// The order of each rigid body's rotation. The rotation at a body is the order of its contacts
/// met walking along the body with the body on the left (the rule that gives the box frame's
/// order). In the plane: for a container — the free grains' centroid c inside the convex hull
/// of the body's segment ends and fixed-grain centres (a closed polygon, a hopper, a ring) — and
/// for a part of a container (a floor, an arc: its contacts all on one side of its centroid),
/// that is clockwise around c; for an obstacle with grains all around its centroid,
/// counter-clockwise around that centroid (also on a torus). In a cell with one periodic axis:
/// along the axis, like the cell's floor or lid. Exact for bodies star-shaped from those
/// centres; a body the rule orders wrongly gives fewer faces, which Euler's check
/// (`euler.holds`) reports, or — at a body that is a cut vertex, where a wrong order can keep
/// the count — faces that overlap, which the signed-area check (`faces.area_check`, see
/// [`super::area`]) reports. O(m log m) per body of m parts.
fn rigid_frames(p: &Packing, net: &ContactNetwork) -> Vec<Frame> {
    let g = net.g.max(1) as f64;
    let c = net.grain.iter().fold([0.0, 0.0], |s, &v| {
        let d = &p.disks[v.idx()];
        [s[0] + d.x / g, s[1] + d.y / g]
    });
    let first_rigid = net.g + p.boundary.bodies().len();
    // The contact points on each rigid body.
    let mut touch: Vec<Vec<[f64; 2]>> = vec![Vec::new(); p.rigid.len()];
    for con in net.contacts.iter().filter(|k| k.b as usize >= first_rigid) {
        let d = &p.disks[net.grain[con.a as usize].idx()];
        let n = con.normal.expect("a body contact has a normal");
        touch[con.b as usize - first_rigid].push([d.x + d.r * n[0], d.y + d.r * n[1]]);
    }
    p.rigid
        .iter()
        .zip(&touch)
        .map(|(b, touch)| {
            let mut pts: Vec<[f64; 2]> = b.segments.iter().flat_map(|s| [s[0], s[1]]).collect();
            let first = pts
                .first()
                .copied()
                .or_else(|| {
                    b.grains
                        .first()
                        .map(|v| [p.disks[v.idx()].x, p.disks[v.idx()].y])
                })
                .unwrap_or(c);
            // Fixed grains through their images nearest to the first part (a body is compact).
            pts.extend(b.grains.iter().map(|v| {
                let d = &p.disks[v.idx()];
                let (m, _) = p.boundary.min_image([d.x - first[0], d.y - first[1]]);
                [first[0] + m[0], first[1] + m[1]]
            }));
            let m = pts.len().max(1) as f64;
            let centroid = pts
                .iter()
                .fold([0.0, 0.0], |s, q| [s[0] + q[0] / m, s[1] + q[1] / m]);
            // Whether the contacts surround the body's centroid (no gap of π or more in the
            // directions from it): an obstacle with grains all around.
            let surrounded = {
                let mut a: Vec<f64> = touch
                    .iter()
                    .map(|q| {
                        let (d, _) = p
                            .boundary
                            .min_image([q[0] - centroid[0], q[1] - centroid[1]]);
                        d[1].atan2(d[0])
                    })
                    .collect();
                a.sort_by(f64::total_cmp);
                a.len() >= 3
                    && a.windows(2)
                        .map(|w| w[1] - w[0])
                        .chain(std::iter::once(
                            a[0] + std::f64::consts::TAU - a[a.len() - 1],
                        ))
                        .all(|gap| gap < std::f64::consts::PI)
            };
            match p.boundary.cell() {
                Some(cell) if cell.periodic != [true, true] => {
                    let axis = cell.bounded_axis().expect("one bounded axis");
                    let along = 1 - axis;
                    // Below the grains (a floor): decreasing along x; above: increasing. For a
                    // periodic y: the left side increasing, the right side decreasing.
                    let below = centroid[axis] < c[axis];
                    let sign = match (along, below) {
                        (0, true) | (1, false) => -1.0,
                        _ => 1.0,
                    };
                    Frame::Along(along, sign)
                }
                Some(_) => Frame::Obstacle(centroid),
                None if in_hull(&mut pts, c) => Frame::Container(c),
                None if surrounded => Frame::Obstacle(centroid),
                None => Frame::Container(c),
            }
        })
        .collect()
}

/// The key that orders a body's rotation: its contacts along the body, clockwise seen from the
/// packing (the body is on the far side: its orientation is the opposite of the grains'). The
/// box frame: decreasing position along the boundary (floor, right wall, lid, left wall). A
/// cell's separate walls: along the periodic axis — the floor by decreasing x, the lid by
/// increasing x, the left wall by increasing y, the right wall by decreasing y. A rigid body:
/// by its [`Frame`].
fn body_key(p: &Packing, net: &ContactNetwork, c: ContactId, height: f64, frames: &[Frame]) -> f64 {
    let con = &net.contacts[c.idx()];
    let d = &p.disks[net.grain[con.a as usize].idx()];
    let first_rigid = net.g + p.boundary.bodies().len();
    if con.b as usize >= first_rigid {
        let n = con.normal.expect("a body contact has a normal");
        let q = [d.x + d.r * n[0], d.y + d.r * n[1]];
        let angle = |o: [f64; 2]| {
            let (m, _) = p.boundary.min_image([q[0] - o[0], q[1] - o[1]]);
            m[1].atan2(m[0])
        };
        return match frames[con.b as usize - first_rigid] {
            Frame::Container(o) => -angle(o),
            Frame::Obstacle(o) => angle(o),
            Frame::Along(k, sign) => sign * q[k],
        };
    }
    match &p.boundary {
        Boundary::Box(b) => -boundary_position(b, p, net, c, height),
        Boundary::Periodic(_) => match con.wall.expect("a body contact is a wall contact") {
            Wall::Bottom => -d.x,
            Wall::Top => d.x,
            Wall::Left => d.y,
            Wall::Right => -d.y,
        },
        Boundary::Open => unreachable!("an open plane has no walls"),
    }
}

/// The outer face of a packing held by rigid bodies in the open plane: the face above the
/// highest grain (along −gravity, or +y without gravity) when the ray up from its top meets no
/// segment and no fixed grain (an open container: a hopper, a floor) — the face whose sector at
/// that grain holds the up direction. `None` for a closed container.
fn outer_face_open(
    p: &Packing,
    net: &ContactNetwork,
    rot: &[u32],
    key: &[f64],
    face_of: &[u32],
) -> Option<usize> {
    let gl = p.gravity[0].hypot(p.gravity[1]);
    let up = if gl > 0.0 {
        [-p.gravity[0] / gl, -p.gravity[1] / gl]
    } else {
        [0.0, 1.0]
    };
    let reach = |v: u32| {
        let d = &p.disks[net.grain[v as usize].idx()];
        d.x * up[0] + d.y * up[1] + d.r
    };
    let top = (0..net.g as u32).max_by(|&a, &b| reach(a).total_cmp(&reach(b)))?;
    let d = &p.disks[net.grain[top as usize].idx()];
    let o = [d.x + d.r * up[0], d.y + d.r * up[1]];
    // Does the ray o + t·up (t > 0) meet a segment or a fixed grain?
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let blocked = p.rigid.iter().any(|b| {
        b.segments.iter().any(|s| {
            let e = [s[1][0] - s[0][0], s[1][1] - s[0][1]];
            let w = [s[0][0] - o[0], s[0][1] - o[1]];
            let den = cross(up, e);
            if den == 0.0 {
                return false;
            }
            let t = cross(w, e) / den;
            let u = cross(w, up) / den;
            // An end of a segment counts (a ray through a container's apex is blocked), with
            // a rounding margin.
            t > 0.0 && (-1e-9..=1.0 + 1e-9).contains(&u)
        }) || b.grains.iter().any(|v| {
            let f = &p.disks[v.idx()];
            let w = [f.x - o[0], f.y - o[1]];
            let along = w[0] * up[0] + w[1] * up[1];
            along > -f.r && cross(up, w).abs() < f.r
        })
    });
    if blocked {
        return None;
    }
    let lo = net.offsets[top as usize] as usize;
    let hi = net.offsets[top as usize + 1] as usize;
    let theta = up[1].atan2(up[0]);
    let at = &rot[lo..hi];
    let h = at
        .iter()
        .copied()
        .filter(|&h| key[h as usize] <= theta)
        .max_by(|&a, &b| key[a as usize].total_cmp(&key[b as usize]))
        .or_else(|| at.last().copied())?;
    Some(face_of[h as usize] as usize)
}

/// The branch vector from vertex `v`'s centre along contact `c` (through the contact's image in
/// a periodic cell; for a wall, the outward normal).
fn branch(p: &Packing, net: &ContactNetwork, v: u32, c: ContactId) -> [f64; 2] {
    let con = &net.contacts[c.idx()];
    if let Some(n) = con.normal {
        return n;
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
    faces_with(p, net, &|_, _| {})
}

/// The faces with each vertex's rotation passed through `adjust(v, rotation)` after it is
/// sorted (the rotation: half-edge indices into `net.half`). For tests that inject a wrong order.
pub(crate) fn faces_with(
    p: &Packing,
    net: &ContactNetwork,
    adjust: &dyn Fn(u32, &mut [u32]),
) -> Faces {
    // A height above every grain, so the box's top and left walls sort after the bottom and
    // right.
    let height = match &p.boundary {
        Boundary::Box(b) => b.ymax.map_or(0.0, |t| t - b.ymin),
        Boundary::Periodic(c) => c.ly,
        Boundary::Open => 0.0,
    }
    .max(p.fill_height() + 1.0);
    let frames = rigid_frames(p, net);
    let (rot, key) = rotation(p, net, adjust, height, &frames);
    let (pos, ends) = positions_and_ends(net, &rot);
    let (out, face_of) = trace_faces(net, &rot, &pos, &ends);
    let sides = ends
        .iter()
        .map(|e| [face_of[e[0] as usize], face_of[e[1] as usize]])
        .collect();
    let (winding, cycles) = windings_and_cycles(p, net, &out);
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
        Boundary::Open => outer_face_open(p, net, &rot, &key, &face_of),
    };
    Faces {
        faces: out,
        sides,
        cycles,
        outer,
        winding,
    }
}

/// Rotation: per vertex, its half-edge indices (into net.half) sorted counter-clockwise (by
/// `key`, returned too: the branch's angle, a body's position along it), then `adjust`ed.
fn rotation(
    p: &Packing,
    net: &ContactNetwork,
    adjust: &dyn Fn(u32, &mut [u32]),
    height: f64,
    frames: &[Frame],
) -> (Vec<u32>, Vec<f64>) {
    let nv = net.vertices();
    let mut rot: Vec<u32> = (0..net.half.len() as u32).collect();
    let mut key = vec![0.0f64; net.half.len()];
    for v in 0..nv as u32 {
        let lo = net.offsets[v as usize] as usize;
        let hi = net.offsets[v as usize + 1] as usize;
        for (h, k) in key.iter_mut().enumerate().take(hi).skip(lo) {
            let c = net.half[h].1;
            *k = if net.is_body(v) {
                body_key(p, net, c, height, frames)
            } else {
                let n = branch(p, net, v, c);
                n[1].atan2(n[0])
            };
        }
        rot[lo..hi].sort_by(|&x, &y| key[x as usize].total_cmp(&key[y as usize]).then(x.cmp(&y)));
        adjust(v, &mut rot[lo..hi]);
    }
    (rot, key)
}

/// pos[h] = position of half-edge h in its vertex's rotation; ends[c] = contact c's half-edges
/// (side 0: a → b).
fn positions_and_ends(net: &ContactNetwork, rot: &[u32]) -> (Vec<u32>, Vec<[u32; 2]>) {
    let nv = net.vertices();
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
    (pos, ends)
}

/// The faces: the walks of half-edges (leaving each vertex along the half-edge clockwise after
/// the arriving twin), and the face of every half-edge.
fn trace_faces(
    net: &ContactNetwork,
    rot: &[u32],
    pos: &[u32],
    ends: &[[u32; 2]],
) -> (Vec<Loop>, Vec<u32>) {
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
    (out, face_of)
}

/// Whether each face winds around the cell, and its simple cycles: positions along each walk
/// (unwrapped through the contacts' images), for the orientation test of degenerate faces; a
/// body restarts the accumulation at the next grain.
fn windings_and_cycles(
    p: &Packing,
    net: &ContactNetwork,
    out: &[Loop],
) -> (Vec<bool>, Vec<Vec<Loop>>) {
    let centre = |v: u32| -> [f64; 2] {
        let d = &p.disks[net.grain[v as usize].idx()];
        [d.x, d.y]
    };
    let mut winding = Vec::with_capacity(out.len());
    let mut cycles = Vec::with_capacity(out.len());
    for f in out {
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
    (winding, cycles)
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
