//! The x y r text / CSV reader (and validation) on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = hyperstat::harness::read(hyperstat::scene::Format::Text, data);
});
