//! Exact rank of the augmented torque system modulo 2⁶¹ − 1 (`cargo bench --bench exact`), with
//! the loop rows and the safe drop of `stability::rows`.
//! Target: under 50 ms for 5000 grains (FLINT's dense exact rank takes about 18 s there).

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

mod common;

use divan::Bencher;
use hyperstat::contact::{self, ContactNetwork, ContactParams};
use hyperstat::exact::modp::{Field, P61};
use hyperstat::loops::faces::faces;
use hyperstat::stability::rows::{LoopChoice, LoopRows};
use hyperstat::stability::theorems;

fn main() {
    divan::main();
}

struct Case {
    m: hyperstat::exact::IntMatrix,
    order: Vec<u32>,
    p: &'static hyperstat::scene::Packing,
    net: ContactNetwork,
    f: hyperstat::loops::faces::Faces,
}

fn case(n: usize) -> Case {
    let p = common::deposition(n);
    let params = ContactParams::default();
    let net = ContactNetwork::build(p, &contact::detect(p, &params).unwrap(), &params);
    let f = faces(p, &net);
    let m = {
        let rows = LoopRows::build(p, &net, &f, LoopChoice::Faces(None));
        rows.matrix(&net)
    };
    let order = theorems::column_order(p, &net, &m);
    Case {
        m,
        order,
        p,
        net,
        f,
    }
}

#[divan::bench(args = [1_681, 5_000, 20_000, 100_000], sample_count = 5, sample_size = 1)]
fn augmented_rank_mod_p(bencher: Bencher, n: usize) {
    let c = case(n);
    bencher.bench(|| {
        let e = c.m.echelon(Field::new(P61), Some(&c.order));
        (e.rank(), e.fill)
    });
}

#[divan::bench(args = [1_681, 5_000, 20_000], sample_count = 3, sample_size = 1)]
fn all_theorem_checks(bencher: Bencher, n: usize) {
    let c = case(n);
    bencher.bench(|| {
        let rows = LoopRows::build(c.p, &c.net, &c.f, LoopChoice::Faces(None));
        theorems::theorems(c.p, &c.net, &c.f, &rows)
    });
}
