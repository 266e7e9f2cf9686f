//! Fuzz target: see tela_fuzz::checkpoint.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tela_fuzz::checkpoint(data));
