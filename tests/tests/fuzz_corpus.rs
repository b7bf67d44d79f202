//! The fuzz targets' committed seed corpus (`tests/fuzz/corpus/<target>/`), and seeded
//! mutations of it, through every decoder on the stable toolchain: the short smoke of the
//! coverage-guided fuzzing that `scripts/fuzz` runs (libFuzzer, nightly) for millions of inputs.

use gesticam_tests::fuzz::{TARGETS, decode};
use rand_core::{Rng, SeedableRng};

#[test]
fn fuzz_corpus_and_its_mutations_never_panic() {
    let root = gesticam_tests::workspace_root().join("tests/fuzz/corpus");
    let mut rng = rand_pcg::Pcg32::seed_from_u64(0x66757a7a);
    for t in TARGETS {
        let dir = root.join(t);
        let files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        assert!(!files.is_empty(), "{t}: no seed inputs");
        let mut runs = 0;
        for f in &files {
            let seed = std::fs::read(f).unwrap();
            decode(t, &seed);
            for _ in 0..60 {
                let mut m = seed.clone();
                match rng.next_u32() % 3 {
                    0 if !m.is_empty() => {
                        let i = rng.next_u32() as usize % m.len();
                        m[i] = rng.next_u32() as u8;
                    }
                    1 => m.truncate(rng.next_u32() as usize % (m.len() + 1)),
                    _ => {
                        let i = rng.next_u32() as usize % (m.len() + 1);
                        m.insert(i, rng.next_u32() as u8);
                    }
                }
                decode(t, &m);
                runs += 1;
            }
        }
        println!("{t}: {} seeds, {runs} mutations", files.len());
    }
}
