//! The LAMMPS dump reader (and validation) on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = hyperstat::harness::read(hyperstat::scene::Format::Lammps, data);
});
