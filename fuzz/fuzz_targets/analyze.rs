//! The whole analysis (contacts, loops, both minimum cycle bases, theorems, forces, the cone and
//! μ_min) on small packings made from the bytes, and on small files in every format.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    hyperstat::harness::generated(data);
    hyperstat::harness::read_and_analyze(data);
});
