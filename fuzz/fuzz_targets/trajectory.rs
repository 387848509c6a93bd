//! The streaming trajectory reader and the frame series of `analyze --frames` on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    hyperstat::harness::trajectory(data);
});
