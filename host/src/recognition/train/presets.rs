//! The built-in training configurations: one table, [`PRESETS`], from which the CLI's values,
//! its help, the error text and README's list all come (a test compares README with it).
//!
//! `better` is [`TrainConfig`]'s default, the adopted configuration; `thesis` is written out
//! field by field; each ablation is the default with the one thing it ablates changed, so an
//! ablation always measures what removing that part of today's default costs. No preset is
//! defined in terms of another preset.

use super::config::{FeatureSet, Optimizer, TrainConfig, default_threshold_grid, motion_gate};
use crate::recognition::features::PositionUnit;
use anyhow::{Context, Result, bail};
use clap::builder::{PossibleValue, PossibleValuesParser};
use std::path::Path;

/// One built-in configuration.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// Its name (`--preset`, `cv --configs`).
    pub name: &'static str,
    /// One line on what it is.
    pub summary: &'static str,
    /// Builds it.
    pub config: fn() -> TrainConfig,
}

/// Every built-in configuration, `better` first.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "better",
        summary: "the adopted configuration (every default): 42 features in limb lengths, a window of 5 poses 9 frames apart, phase networks, 3 averaged Adam-trained sets, refit",
        config: TrainConfig::better,
    },
    Preset {
        name: "camera",
        summary: "better on the camera feature set: only what the stereo tracker sees (head, yaw, arm angles, hands relative to head and shoulders, velocities)",
        config: camera,
    },
    Preset {
        name: "thesis",
        summary: "the thesis: its nine pose parameters, the motion gate, one network set trained by online backpropagation with momentum on balanced samples",
        config: thesis,
    },
    Preset {
        name: "no-features",
        summary: "better on the thesis's nine pose parameters only",
        config: no_features,
    },
    Preset {
        name: "with-gate",
        summary: "better with the thesis's motion gate instead of fixed-rate windows",
        config: with_gate,
    },
    Preset {
        name: "no-phase",
        summary: "better without the preparation and retraction networks",
        config: no_phase,
    },
    Preset {
        name: "no-ensemble",
        summary: "better with one network set (on 20,000 negatives) instead of three averaged",
        config: no_ensemble,
    },
    Preset {
        name: "no-refit",
        summary: "better without refitting the networks on the validation subjects",
        config: no_refit,
    },
    Preset {
        name: "no-smoothing",
        summary: "better without score smoothing and per-gesture refractory periods",
        config: no_smoothing,
    },
    Preset {
        name: "no-label-smoothing",
        summary: "better trained on hard 0 / 1 targets",
        config: no_label_smoothing,
    },
    Preset {
        name: "shoulder-width-units",
        summary: "better with positions in the frame's shoulder width instead of limb lengths",
        config: shoulder_width_units,
    },
    Preset {
        name: "no-stroke-shift",
        summary: "better with G11's labels at its action point",
        config: no_stroke_shift,
    },
];

/// The thesis's configuration: its nine features, the motion gate, phase networks, one network
/// set trained by online backpropagation with momentum (lr 0.1, momentum 0.8, squared error,
/// stop at 0.05, at most 10 epochs) on balanced samples (positives repeated, 8000 negatives);
/// decision settings on two held-out subjects, no refitting, no smoothing.
pub fn thesis() -> TrainConfig {
    TrainConfig {
        name: "thesis".into(),
        features: FeatureSet::Thesis,
        gate: motion_gate(),
        stroke_before: 6,
        stroke_after: 3,
        phase_networks: true,
        negatives: 8_000,
        rest_speed: 0.015,
        rest_distance: 0.35,
        max_phase_frames: 45,
        optimizer: Optimizer::Thesis {
            lr: 0.1,
            momentum: 0.8,
            target_mse: 0.05,
            max_epochs: 10,
        },
        refractory_grid: vec![10, 20, 30],
        delay_grid: vec![0, 4, 8, 12],
        threshold_grid: default_threshold_grid(),
        validation_subjects: 2,
        seed: 5,
        oversample_positives: true,
        refit: false,
        per_gesture_thresholds: true,
        smoothing_grid: vec![0.0],
        gesture_refractory_grid: Vec::new(),
        ensemble: 1,
        label_smoothing: 0.0,
        position_unit: PositionUnit::ShoulderWidth,
        stroke_shift: Vec::new(),
    }
}

fn camera() -> TrainConfig {
    TrainConfig {
        name: "camera".into(),
        features: FeatureSet::Camera,
        ..TrainConfig::default()
    }
}

fn no_features() -> TrainConfig {
    TrainConfig {
        name: "no-features".into(),
        features: FeatureSet::Thesis,
        ..TrainConfig::default()
    }
}

fn with_gate() -> TrainConfig {
    TrainConfig {
        name: "with-gate".into(),
        gate: motion_gate(),
        ..TrainConfig::default()
    }
}

fn no_phase() -> TrainConfig {
    TrainConfig {
        name: "no-phase".into(),
        phase_networks: false,
        ..TrainConfig::default()
    }
}

fn no_ensemble() -> TrainConfig {
    TrainConfig {
        name: "no-ensemble".into(),
        ensemble: 1,
        negatives: 20_000,
        ..TrainConfig::default()
    }
}

fn no_refit() -> TrainConfig {
    TrainConfig {
        name: "no-refit".into(),
        refit: false,
        ..TrainConfig::default()
    }
}

fn no_smoothing() -> TrainConfig {
    TrainConfig {
        name: "no-smoothing".into(),
        smoothing_grid: vec![0.0],
        gesture_refractory_grid: Vec::new(),
        ..TrainConfig::default()
    }
}

fn no_label_smoothing() -> TrainConfig {
    TrainConfig {
        name: "no-label-smoothing".into(),
        label_smoothing: 0.0,
        ..TrainConfig::default()
    }
}

fn shoulder_width_units() -> TrainConfig {
    TrainConfig {
        name: "shoulder-width-units".into(),
        position_unit: PositionUnit::ShoulderWidth,
        ..TrainConfig::default()
    }
}

fn no_stroke_shift() -> TrainConfig {
    TrainConfig {
        name: "no-stroke-shift".into(),
        stroke_shift: Vec::new(),
        ..TrainConfig::default()
    }
}

/// The preset names, in table order.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.name).collect()
}

/// The built-in configuration called `name`; the error lists every name.
pub fn preset(name: &str) -> Result<TrainConfig> {
    match PRESETS.iter().find(|p| p.name == name) {
        Some(p) => Ok((p.config)()),
        None => bail!(
            "unknown configuration {name:?}; the presets are: {}",
            names().join(", ")
        ),
    }
}

/// The clap parser of `--preset`: the names, each with its summary in `--help`.
pub fn value_parser() -> PossibleValuesParser {
    PossibleValuesParser::new(
        PRESETS
            .iter()
            .map(|p| PossibleValue::new(p.name).help(p.summary)),
    )
}

/// The configuration a command runs: a TOML file, else a preset, else the default.
pub fn resolve(config: Option<&Path>, preset_name: Option<&str>) -> Result<TrainConfig> {
    match (config, preset_name) {
        (Some(p), _) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            TrainConfig::from_toml(&text)
                .with_context(|| format!("{}: bad configuration", p.display()))
        }
        (None, Some(n)) => preset(n),
        (None, None) => Ok(TrainConfig::default()),
    }
}

/// A configuration named on a `cv --configs` list: a preset name, or a path ending in `.toml`.
pub fn named_or_file(item: &str) -> Result<TrainConfig> {
    if item.ends_with(".toml") {
        resolve(Some(Path::new(item)), None)
    } else {
        preset(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid_named_and_unique() {
        let mut seen = std::collections::HashSet::new();
        for p in PRESETS {
            let c = (p.config)();
            assert_eq!(c.name, p.name, "a preset reports its own name");
            c.validate().unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert!(seen.insert(p.name), "{} twice", p.name);
        }
        assert_eq!(PRESETS[0].name, "better");
        assert_eq!((PRESETS[0].config)(), TrainConfig::default());
    }

    #[test]
    fn each_ablation_changes_only_what_it_names() {
        let base = toml::Table::try_from(TrainConfig::default()).unwrap();
        let changed = |name: &str| -> Vec<String> {
            let t = toml::Table::try_from(preset(name).unwrap()).unwrap();
            let mut v: Vec<String> = t
                .iter()
                .filter(|(k, v)| *k != "name" && base.get(*k) != Some(v))
                .map(|(k, _)| k.clone())
                .collect();
            v.sort();
            v
        };
        assert_eq!(changed("no-features"), ["features"]);
        assert_eq!(changed("camera"), ["features"]);
        assert_eq!(changed("with-gate"), ["gate"]);
        assert_eq!(changed("no-phase"), ["phase_networks"]);
        assert_eq!(changed("no-ensemble"), ["ensemble", "negatives"]);
        assert_eq!(changed("no-refit"), ["refit"]);
        assert_eq!(
            changed("no-smoothing"),
            ["gesture_refractory_grid", "smoothing_grid"]
        );
        assert_eq!(changed("no-label-smoothing"), ["label_smoothing"]);
        assert_eq!(changed("shoulder-width-units"), ["position_unit"]);
        assert_eq!(changed("no-stroke-shift"), ["stroke_shift"]);
    }

    #[test]
    fn unknown_names_list_the_presets() {
        let e = preset("no-such-preset").unwrap_err().to_string();
        for p in PRESETS {
            assert!(e.contains(p.name), "{e}");
        }
        assert!(e.contains("\"no-such-preset\""), "{e}");
    }
}
