//! Generators of scenes: small hand-made packings whose counts are known by hand, and dense
//! random packings made by sequential deposition.
//!
//! [`deposition`] is the rolling-deposition algorithm of Visscher and Bolsterli (Nature 239,
//! 504, 1972) in 2D: disks are dropped one at a time at a random abscissa, fall vertically onto
//! the pile, then roll (without sliding, without moving anything already placed) downhill over
//! the disk they hit until they rest on two supports that hold them against gravity (two disks, a
//! disk and a wall, or the floor). Every disk thus ends touching its supports exactly (to
//! rounding), so geometric contact detection recovers the contact network without ambiguity and
//! ⟨Z⟩ is close to 4. It is not a DEM settling (that is the `dem` module): it has no forces.
//! Time: O(n) expected with a cell grid (each drop looks at O(1) cells per row it falls through).

use super::{Boundary, BoxWalls, Disk, Packing};
use crate::rng::Rng;

fn packing(source: &str, disks: Vec<Disk>, b: BoxWalls, meta: serde_json::Value) -> Packing {
    Packing {
        source: source.into(),
        disks,
        boundary: Boundary::Box(b),
        gravity: [0.0, -super::STANDARD_GRAVITY],
        mu: None,
        mu_roll: None,
        density: None,
        contacts: None,
        walls_listed: false,
        rigid: Vec::new(),
        contacts_file: None,
        meta,
    }
}

fn disk(id: i64, x: f64, y: f64, r: f64) -> Disk {
    Disk {
        id,
        x,
        y,
        r,
        mass: None,
    }
}

/// Unit of the hand-made scenes: disks of radius 1 mm.
pub const HAND_R: f64 = 1e-3;

/// Three disks in a triangle on the floor of a wide box: g = 3, k = 5 (3 grain–grain, 2 floor).
pub fn triangle() -> Packing {
    let r = HAND_R;
    let h = 3f64.sqrt() * r;
    let b = BoxWalls {
        xmin: 0.0,
        xmax: 10.0 * r,
        ymin: 0.0,
        ymax: None,
    };
    let d = vec![
        disk(1, 4.0 * r, r, r),
        disk(2, 6.0 * r, r, r),
        disk(3, 5.0 * r, r + h, r),
    ];
    packing(
        "<generated triangle>",
        d,
        b,
        serde_json::json!({"generator": "triangle"}),
    )
}

/// A ring of four disks stacked as a square on the floor: g = 4, k = 6 (4 ring, 2 floor).
pub fn ring4() -> Packing {
    let r = HAND_R;
    let b = BoxWalls {
        xmin: 0.0,
        xmax: 10.0 * r,
        ymin: 0.0,
        ymax: None,
    };
    let d = vec![
        disk(1, 4.0 * r, r, r),
        disk(2, 6.0 * r, r, r),
        disk(3, 6.0 * r, 3.0 * r, r),
        disk(4, 4.0 * r, 3.0 * r, r),
    ];
    packing(
        "<generated ring4>",
        d,
        b,
        serde_json::json!({"generator": "ring4"}),
    )
}

/// A regular pentagon of five touching disks with one edge on the floor: g = 5, k = 7.
pub fn ring5() -> Packing {
    let r = HAND_R;
    // Circumradius of a regular pentagon of side 2r.
    let rc = 2.0 * r / (2.0 * (std::f64::consts::PI / 5.0).sin());
    let cx = 5.0 * r;
    // The bottom edge is horizontal: vertices at angles -90° ± 36°, then every 72°.
    let cy = r + rc * (std::f64::consts::PI / 5.0).cos();
    let d = (0..5)
        .map(|k| {
            let a = -std::f64::consts::FRAC_PI_2 - std::f64::consts::PI / 5.0
                + k as f64 * 2.0 * std::f64::consts::PI / 5.0;
            disk(k as i64 + 1, cx + rc * a.cos(), cy + rc * a.sin(), r)
        })
        .collect();
    let b = BoxWalls {
        xmin: 0.0,
        xmax: 10.0 * r,
        ymin: 0.0,
        ymax: None,
    };
    packing(
        "<generated ring5>",
        d,
        b,
        serde_json::json!({"generator": "ring5"}),
    )
}

/// A hexagonal patch of equal disks filling a box exactly: rows of `n`, `n - 1`, `n`, ...
/// (`rows` rows), the long rows touching both side walls, the first row on the floor.
pub fn hex_patch(n: usize, rows: usize) -> Packing {
    let r = HAND_R;
    let h = 3f64.sqrt() * r;
    let mut d = Vec::new();
    for row in 0..rows {
        let (m, x0) = if row % 2 == 0 {
            (n, r)
        } else {
            (n - 1, 2.0 * r)
        };
        for k in 0..m {
            d.push(disk(
                d.len() as i64 + 1,
                x0 + 2.0 * r * k as f64,
                r + h * row as f64,
                r,
            ));
        }
    }
    let b = BoxWalls {
        xmin: 0.0,
        xmax: 2.0 * r * n as f64,
        ymin: 0.0,
        ymax: None,
    };
    packing(
        "<generated hex>",
        d,
        b,
        serde_json::json!({"generator": "hex_patch", "n": n, "rows": rows}),
    )
}

/// A grain in the corner touching the left wall and the floor, and a second grain beside it on
/// the floor: g = 2, k = 4, one corner loop of length 2.
pub fn corner() -> Packing {
    let r = HAND_R;
    let d = vec![disk(1, r, r, r), disk(2, 3.0 * r, r, r)];
    let b = BoxWalls {
        xmin: 0.0,
        xmax: 10.0 * r,
        ymin: 0.0,
        ymax: None,
    };
    packing(
        "<generated corner>",
        d,
        b,
        serde_json::json!({"generator": "corner"}),
    )
}

fn triangle_disks(extra: &[(f64, f64)]) -> Vec<Disk> {
    let r = HAND_R;
    let h = 3f64.sqrt() * r;
    let mut d = vec![
        disk(1, 4.0 * r, r, r),
        disk(2, 6.0 * r, r, r),
        disk(3, 5.0 * r, r + h, r),
    ];
    for &(x, y) in extra {
        d.push(disk(d.len() as i64 + 1, x * r, y * r, r));
    }
    d
}

fn wide_box() -> BoxWalls {
    BoxWalls {
        xmin: 0.0,
        xmax: 10.0 * HAND_R,
        ymin: 0.0,
        ymax: None,
    }
}

/// A bridge: a triangle on the floor, and on its apex grain a grain carrying an inverted
/// triangle. The contact between the apex and that grain is a bridge (both its sides are the
/// outer face). g = 6, k = 9, λ = 4.
pub fn bridge() -> Packing {
    let s3 = 3f64.sqrt();
    let yc = 1.0 + s3;
    let yd = yc + 2.0;
    let d = triangle_disks(&[(5.0, yd), (4.0, yd + s3), (6.0, yd + s3)]);
    packing(
        "<generated bridge>",
        d,
        wide_box(),
        serde_json::json!({"generator": "bridge"}),
    )
}

/// A cut vertex: a triangle on the floor with an inverted triangle standing on its apex grain
/// (a bow tie). The outer face visits the apex twice. g = 5, k = 8, λ = 4.
pub fn bowtie() -> Packing {
    let s3 = 3f64.sqrt();
    let yc = 1.0 + s3;
    let d = triangle_disks(&[(4.0, yc + s3), (6.0, yc + s3)]);
    packing(
        "<generated bowtie>",
        d,
        wide_box(),
        serde_json::json!({"generator": "bowtie"}),
    )
}

/// A dangling chain: a tower of two grains on the apex of a triangle. With the default rattler
/// removal the tower goes; with `--rattler-min 0` it stays and closes no loop. g = 5, k = 7.
pub fn dangling() -> Packing {
    let yc = 1.0 + 3f64.sqrt();
    let d = triangle_disks(&[(5.0, yc + 2.0), (5.0, yc + 4.0)]);
    packing(
        "<generated dangling>",
        d,
        wide_box(),
        serde_json::json!({"generator": "dangling"}),
    )
}

/// A single disk on the floor with gravity tilted by `theta` (a slope of angle θ): it stands only
/// if its contact carries a rolling moment (μ_r ≥ tan θ). Analyse with `--rattler-min 1`.
pub fn slope(theta: f64) -> Packing {
    let r = HAND_R;
    let mut p = packing(
        "<generated slope>",
        vec![disk(1, 5.0 * r, r, r)],
        wide_box(),
        serde_json::json!({"generator": "slope", "theta": theta}),
    );
    p.gravity = [
        super::STANDARD_GRAVITY * theta.sin(),
        -super::STANDARD_GRAVITY * theta.cos(),
    ];
    p
}

/// Two disks on the floor against the side walls and a third between them, lifted by `sag`
/// radii above their line so that it rests on them through nearly horizontal contacts.
pub fn near_flat_arch(sag: f64) -> Packing {
    let r = 1e-3;
    let dx = (4.0 * r * r - (sag * r) * (sag * r)).sqrt();
    let mut p = triangle();
    p.disks[0].x = 3.0 * r;
    p.disks[1].x = 3.0 * r + 2.0 * dx;
    p.disks[2].x = 3.0 * r + dx;
    p.disks[2].y = r + sag * r;
    // Side walls against the outer disks take the arch's thrust.
    if let Boundary::Box(b) = &mut p.boundary {
        b.xmin = 2.0 * r;
        b.xmax = 4.0 * r + 2.0 * dx;
    }
    p.source = format!("<near-flat arch sag={sag}>");
    p
}

/// Parameters of [`deposition`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepositionParams {
    /// Number of disks.
    pub n: usize,
    /// Box width (m); the box has no lid.
    pub width: f64,
    /// Smallest radius (m); radii are uniform in [r_min, r_max].
    pub r_min: f64,
    /// Largest radius (m).
    pub r_max: f64,
    /// Seed of the random abscissae and radii.
    pub seed: u64,
}

impl Default for DepositionParams {
    /// The seed's scene: 1681 disks of radius U[0.1, 0.15] mm in a box 10 mm wide.
    fn default() -> Self {
        DepositionParams {
            n: 1681,
            width: 0.01,
            r_min: 1e-4,
            r_max: 1.5e-4,
            seed: 1,
        }
    }
}

/// The most disks [`deposition`] makes (its memory is about 100 bytes a disk).
pub const MAX_DEPOSITION_GRAINS: usize = 50_000_000;

impl DepositionParams {
    /// Check the ranges (the command line's `generate` and the library's callers): 1 to
    /// [`MAX_DEPOSITION_GRAINS`] disks, 0 < r_min ≤ r_max ≤ 1 m, a width of at least 2 r_max
    /// and at most 10⁶ r_max.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::error::{in_range_open, require};
        require(
            (1..=MAX_DEPOSITION_GRAINS).contains(&self.n),
            "grains",
            || format!("1 to {MAX_DEPOSITION_GRAINS} disks, got {}", self.n),
        )?;
        in_range_open("r-max", self.r_max, 0.0, 1.0)?;
        in_range_open("r-min", self.r_min, 0.0, self.r_max)?;
        in_range_open("width", self.width, 0.0, 1e6 * self.r_max)?;
        require(self.width >= 2.0 * self.r_max, "width", || {
            format!(
                "{:e} m is narrower than the largest disk ({:e} m across)",
                self.width,
                2.0 * self.r_max
            )
        })
    }

    /// A square-ish scene of `n` disks with the default radii (width ∝ √n, ~41 disks for 1681;
    /// at least 4 r_max).
    pub fn square(n: usize, seed: u64) -> Self {
        let d = Self::default();
        DepositionParams {
            n,
            // At least 4 r_max wide, so that even one disk fits between the walls.
            width: (d.width * (n as f64 / 1681.0).sqrt()).max(4.0 * d.r_max),
            seed,
            ..d
        }
    }
}

struct Grid {
    h: f64,
    nx: usize,
    cells: Vec<Vec<u32>>, // row-major, rows grow on demand
}

impl Grid {
    fn col(&self, x: f64) -> isize {
        (x / self.h).floor() as isize
    }
    fn row(&self, y: f64) -> isize {
        (y / self.h).floor() as isize
    }
    fn rows(&self) -> isize {
        (self.cells.len() / self.nx) as isize
    }
    fn insert(&mut self, k: u32, x: f64, y: f64) {
        let (c, r) = (
            self.col(x).clamp(0, self.nx as isize - 1) as usize,
            self.row(y).max(0) as usize,
        );
        while self.cells.len() <= r * self.nx + c {
            self.cells.extend((0..self.nx).map(|_| Vec::new()));
        }
        self.cells[r * self.nx + c].push(k);
    }
    fn cell(&self, c: isize, r: isize) -> &[u32] {
        if c < 0 || r < 0 || c >= self.nx as isize || r >= self.rows() {
            return &[];
        }
        &self.cells[r as usize * self.nx + c as usize]
    }
}

/// Rolling deposition of `p.n` disks (see the module docs). Deterministic for a seed.
pub fn deposition(p: &DepositionParams) -> Packing {
    let mut rng = Rng::new(p.seed);
    let w = p.width;
    let mut grid = Grid {
        h: 2.0 * p.r_max,
        nx: ((w / (2.0 * p.r_max)).ceil() as usize).max(1),
        cells: Vec::new(),
    };
    let mut placed: Vec<Disk> = Vec::with_capacity(p.n);
    let mut stuck = 0usize;
    let mut redrops = 0usize;
    for k in 0..p.n {
        let r = rng.range(p.r_min, p.r_max);
        let mut x0 = rng.range(r, w - r);
        let mut c = drop_one(&placed, &grid, w, r, x0, &mut rng, &mut stuck);
        // A roll that ends inside another disk (a rare miss of the roll's event search) is
        // redone from a new abscissa, so that the packing never overlaps.
        let mut tries = 0;
        while overlaps(&placed, &grid, c, r) && tries < 1000 {
            tries += 1;
            redrops += 1;
            x0 = rng.range(r, w - r);
            c = drop_one(&placed, &grid, w, r, x0, &mut rng, &mut stuck);
        }
        grid.insert(k as u32, c[0], c[1]);
        placed.push(disk(k as i64 + 1, c[0], c[1], r));
    }
    let b = BoxWalls {
        xmin: 0.0,
        xmax: w,
        ymin: 0.0,
        ymax: None,
    };
    packing(
        &format!("<generated deposition n={} seed={}>", p.n, p.seed),
        placed,
        b,
        serde_json::json!({"generator": "rolling deposition (Visscher-Bolsterli 1972)", "params": p, "unresolved_rolls": stuck, "redrops": redrops}),
    )
}

/// Whether a disk of radius `r` at `c` overlaps a placed disk by more than 10⁻⁹ r (the roll
/// leaves touching disks at rounding distance). The grid's cells are 2 r_max wide, so the 3 × 3
/// cells around `c` hold every disk that can reach it.
fn overlaps(placed: &[Disk], grid: &Grid, c: [f64; 2], r: f64) -> bool {
    let (col, row) = (grid.col(c[0]), grid.row(c[1]));
    (col - 1..=col + 1).any(|cc| {
        (row - 1..=row + 1).any(|rr| {
            grid.cell(cc, rr).iter().any(|&j| {
                let d = &placed[j as usize];
                let s = r + d.r;
                let dist = (c[0] - d.x).hypot(c[1] - d.y);
                s - dist > 1e-9 * r
            })
        })
    })
}

/// Where a disk of radius `r` dropped at `x0` comes to rest.
fn drop_one(
    placed: &[Disk],
    grid: &Grid,
    w: f64,
    r: f64,
    x0: f64,
    rng: &mut Rng,
    stuck: &mut usize,
) -> [f64; 2] {
    const EPS: f64 = 1e-12;
    let mut x = x0;
    let mut y_top = f64::INFINITY;
    // `last` is the disk just rolled off (excluded from the fall just after leaving it).
    for _ in 0..10_000 {
        // Fall: the highest support below y_top.
        let mut best: Option<(f64, usize)> = None;
        let (c0, c1) = (
            grid.col(x - r - grid.h / 2.0) - 1,
            grid.col(x + r + grid.h / 2.0) + 1,
        );
        let start = if y_top.is_finite() {
            grid.row(y_top + r + grid.h).min(grid.rows() - 1)
        } else {
            grid.rows() - 1
        };
        let mut row = start;
        while row >= 0 {
            if let Some((yb, _)) = best {
                if (row as f64 + 1.0) * grid.h + r + grid.h / 2.0 < yb {
                    break;
                }
            }
            for c in c0..=c1 {
                for &j in grid.cell(c, row) {
                    let d = &placed[j as usize];
                    let dx = x - d.x;
                    let s = r + d.r;
                    if dx.abs() >= s {
                        continue;
                    }
                    let yc = d.y + (s * s - dx * dx).sqrt();
                    if yc <= y_top + EPS && best.is_none_or(|(yb, _)| yc > yb) {
                        best = Some((yc, j as usize));
                    }
                }
            }
            row -= 1;
        }
        let Some((yc, j)) = best.filter(|&(yc, _)| yc > r) else {
            return [x, r];
        };
        // Roll over j, downhill.
        let mut on = j;
        let mut c = [x, yc];
        let mut dir = if c[0] > placed[on].x {
            1.0
        } else if c[0] < placed[on].x {
            -1.0
        } else if rng.uniform() < 0.5 {
            1.0
        } else {
            -1.0
        };
        let mut left: Option<usize> = None;
        let mut rolled_off = false;
        for _ in 0..1000 {
            match roll(placed, grid, w, r, on, c, dir, left) {
                Roll::Off(cx) => {
                    // Left the disk at the height of its centre: fall again from there.
                    x = cx;
                    y_top = placed[on].y;
                    rolled_off = true;
                    break;
                }
                Roll::Rest(p) => return p,
                Roll::Hit(p, k) => {
                    let (a, b) = (&placed[on], &placed[k]);
                    if stable(p, [a.x, a.y], [b.x, b.y]) {
                        return p;
                    }
                    // Unstable on the pair: keep rolling, now over k, away from `on`.
                    left = Some(on);
                    on = k;
                    c = p;
                    dir = if p[0] >= b.x { 1.0 } else { -1.0 };
                }
            }
        }
        if !rolled_off {
            *stuck += 1;
            return c;
        }
    }
    *stuck += 1;
    [x, y_top.min(1e300)]
}

enum Roll {
    /// Rolled to the horizontal through the support's centre: leaves it at this abscissa.
    Off(f64),
    /// Came to rest against a wall or the floor.
    Rest([f64; 2]),
    /// Touched another disk at this position.
    Hit([f64; 2], usize),
}

/// Whether a disk at `c` resting on disks centred at `a` and `b` is held against gravity
/// (the upward vertical is a non-negative combination of the two contact normals).
fn stable(c: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let (n1, n2) = ([c[0] - a[0], c[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
    let det = n1[0] * n2[1] - n1[1] * n2[0];
    if det.abs() < 1e-300 {
        return false;
    }
    // Solve s n1 + t n2 = (0, 1).
    let s = -n2[0] / det;
    let t = n1[0] / det;
    s >= 0.0 && t >= 0.0
}

/// Roll a disk of radius `r` at `c` over disk `on` in direction `dir` (+1: clockwise on the
/// right side, towards the horizontal; -1: the mirror image) until the first event.
#[allow(clippy::too_many_arguments)]
fn roll(
    placed: &[Disk],
    grid: &Grid,
    w: f64,
    r: f64,
    on: usize,
    c: [f64; 2],
    dir: f64,
    left: Option<usize>,
) -> Roll {
    use std::f64::consts::PI;
    let s = &placed[on];
    let big_r = r + s.r;
    let theta0 = (c[1] - s.y).atan2(c[0] - s.x);
    // Travel u ≥ 0 maps to θ = θ0 - dir·u; the end is θ = 0 (dir = 1) or θ = π (dir = -1).
    let theta_at = |u: f64| theta0 - dir * u;
    let u_end = if dir > 0.0 {
        theta0.max(0.0)
    } else {
        (PI - theta0).max(0.0)
    };
    let travel = |theta: f64| -> f64 {
        let mut u = (theta0 - theta) * dir;
        // Bring into [-π, π) around 0.
        while u < -PI {
            u += 2.0 * PI;
        }
        while u >= PI {
            u -= 2.0 * PI;
        }
        u
    };
    let mut first: Option<(f64, Option<usize>)> = None; // (travel, Some(k) disk | None wall/floor)
    let mut consider = |u: f64, what: Option<usize>| {
        if u > 1e-12 && u <= u_end + 1e-15 && first.is_none_or(|(b, _)| u < b) {
            first = Some((u, what));
        }
    };
    // Side walls.
    let xw = if dir > 0.0 { w - r } else { r };
    let cw = (xw - s.x) / big_r;
    if cw.abs() <= 1.0 {
        let a = cw.acos();
        for th in [a, -a] {
            consider(travel(th), None);
        }
    }
    // Floor.
    let sf = (r - s.y) / big_r;
    if sf.abs() <= 1.0 {
        let a = sf.asin();
        for th in [a, PI - a] {
            consider(travel(th), None);
        }
    }
    // Other disks: intersections of the circle of radius R about `on` with the circle of radius
    // r + r_k about k.
    let (cc, cr) = (grid.col(s.x), grid.row(s.y));
    for dc in -3..=3 {
        for dr in -3..=3 {
            for &k in grid.cell(cc + dc, cr + dr) {
                let k = k as usize;
                if k == on || Some(k) == left {
                    continue;
                }
                let o = &placed[k];
                let (dx, dy) = (o.x - s.x, o.y - s.y);
                let d = (dx * dx + dy * dy).sqrt();
                let rk = r + o.r;
                if d >= big_r + rk || d <= (big_r - rk).abs() || d == 0.0 {
                    continue;
                }
                let phi = dy.atan2(dx);
                let cos_a = (big_r * big_r + d * d - rk * rk) / (2.0 * big_r * d);
                let a = cos_a.clamp(-1.0, 1.0).acos();
                for th in [phi + a, phi - a] {
                    consider(travel(th), Some(k));
                }
            }
        }
    }
    match first {
        None => Roll::Off(s.x + dir * big_r),
        Some((u, what)) => {
            let th = theta_at(u);
            let p = [s.x + big_r * th.cos(), s.y + big_r * th.sin()];
            match what {
                None => Roll::Rest([p[0].clamp(r, w - r), p[1].max(r)]),
                Some(k) => Roll::Hit(p, k),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deposition_is_deterministic_and_overlap_free() {
        let p = DepositionParams::square(300, 5);
        let a = deposition(&p);
        let b = deposition(&p);
        assert_eq!(a.disks, b.disks);
        let d = &a.disks;
        for i in 0..d.len() {
            assert!(d[i].x - d[i].r >= -1e-15 && d[i].x + d[i].r <= p.width + 1e-15);
            assert!(d[i].y - d[i].r >= -1e-15);
            for j in 0..i {
                let dist = ((d[i].x - d[j].x).powi(2) + (d[i].y - d[j].y).powi(2)).sqrt();
                assert!(dist - d[i].r - d[j].r > -1e-12 * d[i].r, "overlap {i} {j}");
            }
        }
        assert_eq!(a.meta["unresolved_rolls"], 0);
    }

    fn assert_no_overlap(d: &[Disk], width: f64) {
        for i in 0..d.len() {
            assert!(d[i].x - d[i].r >= -1e-15 && d[i].x + d[i].r <= width + 1e-15);
            assert!(d[i].y - d[i].r >= -1e-15);
            for j in 0..i {
                let dist = (d[i].x - d[j].x).hypot(d[i].y - d[j].y);
                assert!(
                    dist - d[i].r - d[j].r > -1e-9 * d[i].r,
                    "disks {} and {} overlap by {:e} of a radius",
                    d[j].id,
                    d[i].id,
                    (d[i].r + d[j].r - dist) / d[i].r
                );
            }
        }
    }

    /// The case a property run found (487 disks, seed 2350): a roll ended 8.5 % of a radius
    /// inside another disk; the disk is now dropped again instead.
    #[test]
    fn deposition_487_2350_does_not_overlap() {
        let p = DepositionParams::square(487, 2350);
        let a = deposition(&p);
        assert_no_overlap(&a.disks, p.width);
        assert!(a.meta["redrops"].as_u64().unwrap() >= 1);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// No deposition packing overlaps, whatever its size and seed.
        #[test]
        fn deposition_never_overlaps(n in 2usize..700, seed in 0u64..100_000) {
            let p = DepositionParams::square(n, seed);
            assert_no_overlap(&deposition(&p).disks, p.width);
        }
    }
}
