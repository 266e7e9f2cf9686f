//! Fuzz target: see tela_fuzz::view.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tela_fuzz::view(data));
