//! Regenerates the generated fixtures in `fixtures/` (deterministic: the same files every run).
//!
//! `cargo run --release --example make_fixtures` — the hand-made scenes (triangle, rings, the
//! hexagonal patch, the corner grain, loop-degeneracy scenes) and the dense 1681-grain packing made by
//! rolling deposition (seed 1). Bad fixtures in `fixtures/bad/` are written by hand.

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

use hyperstat::scene::{self, generate, Packing};
use std::fmt::Write as _;

fn write(path: &str, p: &Packing) {
    std::fs::write(path, scene::json::to_string(p)).expect("write fixture");
    println!("wrote {path} ({} grains)", p.len());
}

/// The same packing as a LAMMPS atoms dump and a `dump local` file of its grain–grain contacts.
fn write_lammps(stem: &str, p: &Packing) {
    let b = p.walls().expect("box");
    let mut s = String::new();
    let _ = writeln!(s, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{}", p.len());
    let top = b.ymax.unwrap_or(b.ymin + 2.0 * p.fill_height());
    let _ = writeln!(
        s,
        "ITEM: BOX BOUNDS ff ff pp\n{:e} {:e}\n{:e} {:e}\n-5e-04 5e-04",
        b.xmin, b.xmax, b.ymin, top
    );
    // Columns in a non-default order, with extra columns, to exercise the header lookup.
    let _ = writeln!(s, "ITEM: ATOMS type radius id y x z mass");
    for d in &p.disks {
        let _ = writeln!(
            s,
            "1 {:e} {} {:e} {:e} 0 {:e}",
            d.r,
            d.id,
            d.y,
            d.x,
            2650.0 * std::f64::consts::PI * d.r * d.r
        );
    }
    std::fs::write(format!("{stem}.dump"), s).expect("write dump");
    let contacts = hyperstat::contact::detect(p, &Default::default()).expect("contacts");
    let pairs: Vec<_> = contacts
        .iter()
        .filter_map(|c| match c.j {
            scene::Body::Grain(j) => Some((p.disks[c.i.idx()].id, p.disks[j.idx()].id)),
            scene::Body::Wall(_) | scene::Body::Segment { .. } => None,
        })
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n{}",
        pairs.len()
    );
    let _ = writeln!(
        s,
        "ITEM: BOX BOUNDS ff ff pp\n{:e} {:e}\n{:e} {:e}\n-5e-04 5e-04",
        b.xmin, b.xmax, b.ymin, top
    );
    let _ = writeln!(s, "ITEM: ENTRIES index c_cprop[1] c_cprop[2] c_cpl[1]");
    for (k, (a, c)) in pairs.iter().enumerate() {
        let _ = writeln!(s, "{} {}.0 {}.0 0", k + 1, a, c);
    }
    std::fs::write(format!("{stem}-local.dump"), s).expect("write local dump");
    println!("wrote {stem}.dump and {stem}-local.dump");
}

fn main() {
    write("fixtures/triangle.json", &generate::triangle());
    write("fixtures/ring4.json", &generate::ring4());
    write("fixtures/ring5.json", &generate::ring5());
    write("fixtures/hex.json", &generate::hex_patch(4, 3));
    write("fixtures/corner.json", &generate::corner());
    write("fixtures/bridge.json", &generate::bridge());
    write("fixtures/bowtie.json", &generate::bowtie());
    write("fixtures/dangling.json", &generate::dangling());
    write("fixtures/moments/slope.json", &generate::slope(0.2));
    write_lammps("fixtures/hex", &generate::hex_patch(4, 3));
    let dense = generate::deposition(&generate::DepositionParams::default());
    write("fixtures/dense-1681.json", &dense);
    write_lammps("fixtures/dense-1681", &dense);
    let small = generate::deposition(&generate::DepositionParams::square(200, 2));
    write("fixtures/dense-200.json", &small);
}
