//! `host/config/train.toml`, the commented example configuration, is the default configuration
//! field for field, and `gesticam config print` reads back as what it printed.

use gesticam_host::recognition::train::TrainConfig;
use gesticam_host::recognition::train::presets::{PRESETS, preset};

#[test]
fn the_commented_example_is_the_default_configuration() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/train.toml");
    let text = std::fs::read_to_string(path).unwrap();
    assert_eq!(
        TrainConfig::from_toml(&text).unwrap(),
        TrainConfig::default()
    );
    // every field is in it (a field added to TrainConfig must be documented there too)
    let written: toml::Table = toml::from_str(&text).unwrap();
    let all = toml::Table::try_from(TrainConfig::default()).unwrap();
    let mut missing: Vec<&String> = all.keys().filter(|k| !written.contains_key(*k)).collect();
    missing.sort();
    assert!(missing.is_empty(), "{path} lacks {missing:?}");
}

#[test]
fn every_printed_preset_reads_back_as_itself() {
    for p in PRESETS {
        let cfg = preset(p.name).unwrap();
        let text = toml::to_string(&cfg).unwrap();
        assert_eq!(TrainConfig::from_toml(&text).unwrap(), cfg, "{}", p.name);
    }
}
