//! Fuzz target: see tela_fuzz::scene.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tela_fuzz::scene(data));
