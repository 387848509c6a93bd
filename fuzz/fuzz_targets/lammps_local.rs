//! The LAMMPS `dump local` contact-list reader on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    hyperstat::harness::read_local(data);
});
