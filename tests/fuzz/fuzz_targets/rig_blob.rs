//! Fuzz target `rig_blob`: see `gesticam_tests::fuzz::decode`.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| gesticam_tests::fuzz::decode("rig_blob", data));
