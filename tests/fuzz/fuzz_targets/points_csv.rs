//! Fuzz target `points_csv`: see `gesticam_tests::fuzz::decode`.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| gesticam_tests::fuzz::decode("points_csv", data));
