//! Fuzz target: see tela_fuzz::size.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tela_fuzz::size(data));
