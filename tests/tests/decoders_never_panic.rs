//! Every decoder on arbitrary bytes: an error or a value, never a panic (property-based fuzzing;
//! proptest shrinks any failure to a minimal input).

use gesticam_core::camera::StereoRig;
use gesticam_core::skin::SkinModel;
use gesticam_core::vectors::{Group, VectorFile, compute};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::path::Path;

thread_local! {
    static VECTORS: Vec<u8> = std::fs::read(gesticam_tests::vectors_dir().join("core.gcv")).unwrap();
}

fn work() -> gesticam_host::vectors::WorkBuffers {
    gesticam_host::vectors::WorkBuffers::default()
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x6765_7374), ..ProptestConfig::with_cases(3000) })]

    #[test]
    fn blobs_and_files_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = StereoRig::from_postcard(&bytes);
        let _ = SkinModel::from_postcard(&bytes);
        let _ = VectorFile::parse(&bytes);
        let text = String::from_utf8_lossy(&bytes);
        let _ = gesticam_host::recognition::msrc12::parse_csv(text.as_bytes(), Path::new("fuzz.csv"));
        let _ = gesticam_host::recognition::msrc12::parse_tagstream(text.as_bytes(), Path::new("fuzz.tagstream"));
        let _ = gesticam_calib::rig_file::from_toml(&text, Path::new("fuzz.toml"));
    }

    #[test]
    fn vector_groups_never_panic_on_garbage_inputs(
        group in prop::sample::select(Group::ALL.to_vec()),
        bytes in prop::collection::vec(any::<u8>(), 0..2000),
    ) {
        let mut buffers = work();
        let mut w = buffers.work();
        let mut out = vec![0u8; 1 << 16];
        let _ = compute(group.id(), &bytes, &mut out, &mut w);
    }

    /// Valid headers with mutated bodies: the decoders get past the magic and version checks.
    #[test]
    fn mutated_valid_blobs_never_panic(flip in 0usize..4096, val in any::<u8>(), cut in 0usize..4096) {
        let model = gesticam_host::vectors::synthetic_skin_model();
        let mut buf = vec![0u8; gesticam_core::skin::SKIN_BLOB_MAX_BYTES];
        let n = model.to_postcard(&mut buf).unwrap();
        buf.truncate(n);
        let i = flip % n;
        buf[i] = val;
        let _ = SkinModel::from_postcard(&buf[..(cut % (n + 1))]);
        // a byte of a record header of the committed vectors (the first 4 KB hold the headers and
        // inputs of the first records): parse must bound every length it reads
        let mut v = VECTORS.with(|f| f.clone());
        let j = flip % v.len().min(4096);
        v[j] = val;
        let _ = VectorFile::parse(&v);
    }
}
