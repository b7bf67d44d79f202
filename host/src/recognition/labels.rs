//! Frame-level training targets of a labelled sequence: which gesture's stroke covers a frame,
//! and the preparation and retraction phases around it (the thesis's three phases).
//!
//! Guarantees: [`label`] returns one entry per frame in every vector; it never indexes outside
//! the sequence, whatever the tags (a tag past the end labels nothing beyond it).

use crate::recognition::features::FULL;
use crate::recognition::sequence::{Sequence, TagFrame};
use crate::recognition::train::TrainConfig;

/// Frame-level targets of one sequence.
#[derive(Clone, Debug, Default)]
pub struct Labels {
    /// Gesture whose stroke covers the frame.
    pub stroke: Vec<Option<u8>>,
    /// Gesture whose own network takes the frame as a positive: the stroke, or for a gesture
    /// with a [`TrainConfig::stroke_shift`] its stroke labels moved that much later. Every
    /// other network, and the phase labels, keep [`Labels::stroke`].
    pub own: Vec<Option<u8>>,
    /// Preparation frames.
    pub preparation: Vec<bool>,
    /// Retraction frames.
    pub retraction: Vec<bool>,
}

/// Stroke, preparation and retraction labels from the action points, the hands' speed and the
/// rest pose (thesis: a gesture starts when the hands leave the rest pose and ends when they
/// are back). The rest pose is the median hand position over the slowest quarter of the
/// sequence's frames.
pub fn label(seq: &Sequence, cfg: &TrainConfig) -> Labels {
    let n = seq.frames.len();
    let mut l = Labels {
        stroke: vec![None; n],
        own: vec![None; n],
        preparation: vec![false; n],
        retraction: vec![false; n],
    };
    let mut starts = Vec::new();
    // the frames a stroke labels around `centre`, within the sequence
    let span = |centre: usize| {
        (
            centre.saturating_sub(cfg.stroke_before),
            (centre + cfg.stroke_after).min(n.saturating_sub(1)),
        )
    };
    // the gesture's own labels sit `stroke_shift` frames after the action point
    let own_span = |t: &TagFrame| {
        span(
            t.frame
                + cfg
                    .stroke_shift
                    .get(usize::from(t.gesture))
                    .map_or(0, |&s| s as usize),
        )
    };
    for t in &seq.tags {
        let (a, b) = span(t.frame);
        l.stroke
            .iter_mut()
            .take(b + 1)
            .skip(a)
            .for_each(|s| *s = Some(t.gesture));
        starts.push((a, b));
        let (a, b) = own_span(t);
        l.own
            .iter_mut()
            .take(b + 1)
            .skip(a)
            .for_each(|s| *s = Some(t.gesture));
    }
    // hands (features 9..15) and their speed (25..31)
    let hands = |f: &[f32; FULL]| -> [f32; 6] { core::array::from_fn(|k| f[9 + k]) };
    let speed = |f: &[f32; FULL]| -> f32 { (25..31).map(|k| f[k] * f[k]).sum::<f32>().sqrt() };
    let mut valid: Vec<(f32, [f32; 6])> = seq
        .frames
        .iter()
        .flatten()
        .filter(|f| f[9..31].iter().all(|v| v.is_finite()))
        .map(|f| (speed(f), hands(f)))
        .collect();
    if valid.len() < 8 {
        return l;
    }
    valid.sort_by(|a, b| a.0.total_cmp(&b.0));
    let slow = &valid[..valid.len() / 4];
    let rest: [f32; 6] = core::array::from_fn(|k| {
        let mut v: Vec<f32> = slow.iter().map(|(_, h)| h[k]).collect();
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    });
    let at_rest: Vec<bool> = seq
        .frames
        .iter()
        .map(|f| match f {
            Some(f) if f[9..31].iter().all(|v| v.is_finite()) => {
                let h = hands(f);
                let d = (0..6).map(|k| (h[k] - rest[k]).powi(2)).sum::<f32>().sqrt();
                d < cfg.rest_distance && speed(f) < cfg.rest_speed
            }
            _ => false,
        })
        .collect();
    starts.sort_unstable();
    for (k, &(a, b)) in starts.iter().enumerate() {
        let prev_end = if k > 0 { starts[k - 1].1 + 1 } else { 0 };
        let next_start = starts.get(k + 1).map_or(n, |s| s.0);
        let mut t = a;
        while t > prev_end && a - t < cfg.max_phase_frames && !at_rest[t - 1] {
            t -= 1;
            if l.stroke[t].is_none() {
                l.preparation[t] = true;
            }
        }
        let mut t = b + 1;
        while t < next_start && t - b <= cfg.max_phase_frames && !at_rest[t] {
            if l.stroke[t].is_none() {
                l.retraction[t] = true;
            }
            t += 1;
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recognition::features::{GESTURES, PositionUnit};

    fn toy_seq() -> Sequence {
        // hands at rest, then a movement of frames 20..40 with a tag at 30
        let frames = (0..60)
            .map(|t| {
                let mut f = [0f32; FULL];
                let moving = (20..40).contains(&t);
                let x = if moving {
                    (t - 20) as f32 * 0.05
                } else if t >= 40 {
                    1.0 - (t.min(50) - 40) as f32 * 0.1
                } else {
                    0.0
                };
                f[9] = x;
                f[25] = if moving {
                    0.05
                } else if (40..50).contains(&t) {
                    -0.1
                } else {
                    0.0
                };
                Some(f)
            })
            .collect();
        Sequence {
            name: "toy".into(),
            subject: 1,
            frames,
            tags: vec![TagFrame {
                frame: 30,
                gesture: 2,
            }],
            unit: PositionUnit::ArmLength,
            kind: Default::default(),
            body_scale: Vec::new(),
        }
    }

    #[test]
    fn phases_surround_the_stroke() {
        let cfg = TrainConfig::better();
        let l = label(&toy_seq(), &cfg);
        assert_eq!(l.stroke[30], Some(2));
        assert_eq!(l.stroke[24], Some(2));
        assert_eq!(l.stroke[23], None);
        assert!(l.preparation[22] && l.preparation[20]);
        assert!(!l.preparation[10], "rest is not preparation");
        assert!(l.retraction[34] && l.retraction[45]);
        assert!(!l.retraction[55]);
    }

    #[test]
    fn stroke_shift_moves_one_gestures_labels_later() {
        // the toy's one tag is G3 (index 2) at frame 30: its stroke labels 24..=33 move to
        // 29..=38 with a shift of 5; a shift of another gesture changes nothing
        let seq = toy_seq();
        let mut shift = vec![0; GESTURES];
        shift[2] = 5;
        let cfg = TrainConfig {
            stroke_shift: shift,
            ..TrainConfig::better()
        };
        let l = label(&seq, &cfg);
        let own: Vec<usize> = (0..60).filter(|&t| l.own[t] == Some(2)).collect();
        assert_eq!(own, (29..=38).collect::<Vec<_>>());
        // only the gesture's own targets move: the stroke (other networks' hard negatives)
        // and the phases stay at the action point
        let plain = label(&seq, &TrainConfig::better());
        assert_eq!(
            (&l.stroke, &l.preparation, &l.retraction),
            (&plain.stroke, &plain.preparation, &plain.retraction)
        );
        assert_eq!(plain.own, plain.stroke);
        let mut other = vec![0; GESTURES];
        other[10] = 5;
        let l = label(
            &seq,
            &TrainConfig {
                stroke_shift: other,
                ..TrainConfig::better()
            },
        );
        assert_eq!(l.own, plain.own);
        // refused: a shift beyond the protocol's reach, and a list of the wrong length
        let e = TrainConfig::from_toml("stroke_shift = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 13, 0]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("G11") && e.contains("13"), "{e}");
        let e = TrainConfig::from_toml("stroke_shift = [5]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stroke_shift holds 1"), "{e}");
    }
}
