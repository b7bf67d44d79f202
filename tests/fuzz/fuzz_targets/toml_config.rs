//! Fuzz target `toml_config`: see `gesticam_tests::fuzz::decode`.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| gesticam_tests::fuzz::decode("toml_config", data));
