//! The evaluation protocol: events `(frame, gesture)` against ground-truth action points.
//!
//! An event matches a tag when the gestures are equal and they are at most [`TOLERANCE`] frames
//! (0.5 s) apart; matching is greedy by smallest distance (ties: earlier event, then earlier
//! tag), each tag and each event matched at most once. Per gesture: precision, recall, F1 from
//! the counts pooled over every sequence given; then macro-F1 over the 12 gestures, micro-F1
//! from the pooled counts, and macro-F1 over the nine arm gestures G1, G3, G4, G5, G6, G8, G9,
//! G10, G11. A gesture with no tag and no event has F1 0 (it cannot happen on MSRC-12 folds,
//! where every subject performs every gesture).
//!
//! Instance accuracy (the peer's third figure, no events involved), over the
//! [`INSTANCE_FRAMES`] frames ending at each tag (the recogniser's per-gesture scores, frames
//! without scores left out; a tag without any scored frame counts as wrong), in two readings of
//! "argmax over the 30 frames": *mean* — the gesture with the highest mean score is the tag's;
//! *peak* — the gesture holding the single highest score of those frames is the tag's. The
//! networks are trained to fire on the stroke (a few frames around the tag), so most of the 30
//! frames precede what they look for, which the mean reading counts against them.
//!
//! Stray events: unmatched events with no tag of any gesture within [`TOLERANCE`] frames —
//! false alarms at rest or between gestures rather than near misses — counted per gesture and
//! per minute of recording (30 frames per second).

use crate::recognition::features::{ARM_GESTURES, GESTURE_NAMES, GESTURES};
use crate::recognition::sequence::TagFrame;
use serde::Serialize;

/// Largest event–tag distance of a match, frames.
pub const TOLERANCE: usize = 15;
/// Frames ending at a tag over which instance accuracy averages the scores (1 s).
pub const INSTANCE_FRAMES: usize = 30;

/// Pooled match counts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// Matched events per gesture.
    pub tp: [u32; GESTURES],
    /// Unmatched events per gesture.
    pub fp: [u32; GESTURES],
    /// Unmatched tags per gesture.
    pub fn_: [u32; GESTURES],
    /// `confusion[true][predicted]`: for each tag, the gesture of the nearest event within the
    /// tolerance (any gesture), column 12 when there is none.
    pub confusion: [[u32; GESTURES + 1]; GESTURES],
    /// Tags scored for instance accuracy.
    pub instances: u32,
    /// Of them, those whose highest mean score was their own gesture's.
    pub instances_correct: u32,
    /// Of them, those whose single highest score was their own gesture's.
    pub instances_correct_peak: u32,
    /// Stray events per gesture (unmatched, no tag of any gesture within the tolerance).
    pub stray: [u32; GESTURES],
    /// Frames evaluated (for stray events per minute; 0 when the caller does not count them).
    pub frames: u64,
}

impl Counts {
    /// Adds another set of counts.
    pub fn add(&mut self, o: &Counts) {
        for g in 0..GESTURES {
            self.tp[g] += o.tp[g];
            self.fp[g] += o.fp[g];
            self.fn_[g] += o.fn_[g];
            for k in 0..=GESTURES {
                self.confusion[g][k] += o.confusion[g][k];
            }
        }
        self.instances += o.instances;
        self.instances_correct += o.instances_correct;
        self.instances_correct_peak += o.instances_correct_peak;
        for g in 0..GESTURES {
            self.stray[g] += o.stray[g];
        }
        self.frames += o.frames;
    }

    /// Adds one sequence's instances: `scores[t]` are frame `t`'s per-gesture scores (`None`
    /// where the recogniser had none).
    pub fn add_instances(&mut self, scores: &[Option<[f32; GESTURES]>], tags: &[TagFrame]) {
        for t in tags {
            self.instances += 1;
            let lo = (t.frame + 1).saturating_sub(INSTANCE_FRAMES);
            let hi = (t.frame + 1).min(scores.len());
            let mut sum = [0f64; GESTURES];
            let mut peak = [f32::NEG_INFINITY; GESTURES];
            let mut n = 0u32;
            for s in scores.get(lo..hi).unwrap_or(&[]).iter().flatten() {
                for ((a, p), &v) in sum.iter_mut().zip(peak.iter_mut()).zip(s) {
                    *a += f64::from(v);
                    *p = p.max(v);
                }
                n += 1;
            }
            // ties go to the lower gesture number
            let best = (0..GESTURES).max_by(|&a, &b| sum[a].total_cmp(&sum[b]).then(b.cmp(&a)));
            let top = (0..GESTURES).max_by(|&a, &b| peak[a].total_cmp(&peak[b]).then(b.cmp(&a)));
            if n > 0 && best == Some(t.gesture as usize) {
                self.instances_correct += 1;
            }
            if n > 0 && top == Some(t.gesture as usize) {
                self.instances_correct_peak += 1;
            }
        }
    }
}

/// Matches one sequence's events against its tags.
pub fn match_events(events: &[(usize, u8)], tags: &[TagFrame]) -> Counts {
    let mut pairs = Vec::new();
    for (ei, &(ef, eg)) in events.iter().enumerate() {
        for (ti, t) in tags.iter().enumerate() {
            let d = ef.abs_diff(t.frame);
            if eg == t.gesture && d <= TOLERANCE {
                pairs.push((d, ef, t.frame, ei, ti));
            }
        }
    }
    pairs.sort_unstable();
    let mut e_used = vec![false; events.len()];
    let mut t_used = vec![false; tags.len()];
    let mut c = Counts::default();
    for (_, _, _, ei, ti) in pairs {
        if !e_used[ei] && !t_used[ti] {
            e_used[ei] = true;
            t_used[ti] = true;
            c.tp[events[ei].1 as usize] += 1;
        }
    }
    for (ei, &(ef, g)) in events.iter().enumerate() {
        if !e_used[ei] {
            c.fp[g as usize] += 1;
            if tags.iter().all(|t| ef.abs_diff(t.frame) > TOLERANCE) {
                c.stray[g as usize] += 1;
            }
        }
    }
    for (ti, t) in tags.iter().enumerate() {
        if !t_used[ti] {
            c.fn_[t.gesture as usize] += 1;
        }
        let nearest = events
            .iter()
            .filter(|(f, _)| f.abs_diff(t.frame) <= TOLERANCE)
            .min_by_key(|(f, g)| (f.abs_diff(t.frame), *g != t.gesture))
            .map_or(GESTURES, |(_, g)| *g as usize);
        c.confusion[t.gesture as usize][nearest] += 1;
    }
    c
}

/// Precision, recall and F1 of one gesture.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Prf {
    /// Gesture name.
    pub gesture: String,
    /// Tags.
    pub tags: u32,
    /// Events.
    pub events: u32,
    /// Matched.
    pub matched: u32,
    /// Precision.
    pub precision: f64,
    /// Recall.
    pub recall: f64,
    /// F1.
    pub f1: f64,
    /// Stray events (see the module documentation).
    pub stray: u32,
}

/// The scores of an evaluation.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Scores {
    /// Macro-F1 over the 12 gestures.
    pub macro_f1: f64,
    /// Micro-F1 over all events and tags.
    pub micro_f1: f64,
    /// Macro-F1 over the nine arm gestures.
    pub arms_macro_f1: f64,
    /// Instance accuracy, mean reading (see the module documentation; 0 when no tag was scored).
    pub instance_accuracy: f64,
    /// Instance accuracy, peak reading.
    pub instance_accuracy_peak: f64,
    /// Stray events per minute of recording, all gestures (0 when no frames were counted).
    pub stray_per_minute: f64,
    /// Per gesture.
    pub per_gesture: Vec<Prf>,
}

fn f1(tp: u32, fp: u32, fn_: u32) -> (f64, f64, f64) {
    let p = if tp + fp > 0 {
        tp as f64 / (tp + fp) as f64
    } else {
        0.0
    };
    let r = if tp + fn_ > 0 {
        tp as f64 / (tp + fn_) as f64
    } else {
        0.0
    };
    let f = if tp > 0 { 2.0 * p * r / (p + r) } else { 0.0 };
    (p, r, f)
}

fn ratio(a: u32, b: u32) -> f64 {
    if b > 0 {
        f64::from(a) / f64::from(b)
    } else {
        0.0
    }
}

/// Scores from pooled counts.
pub fn scores(c: &Counts) -> Scores {
    let per: Vec<Prf> = (0..GESTURES)
        .map(|g| {
            let (p, r, f) = f1(c.tp[g], c.fp[g], c.fn_[g]);
            Prf {
                gesture: GESTURE_NAMES[g].into(),
                tags: c.tp[g] + c.fn_[g],
                events: c.tp[g] + c.fp[g],
                matched: c.tp[g],
                precision: p,
                recall: r,
                f1: f,
                stray: c.stray[g],
            }
        })
        .collect();
    let (tp, fp, fn_) = (c.tp.iter().sum(), c.fp.iter().sum(), c.fn_.iter().sum());
    Scores {
        macro_f1: per.iter().map(|p| p.f1).sum::<f64>() / GESTURES as f64,
        micro_f1: f1(tp, fp, fn_).2,
        arms_macro_f1: ARM_GESTURES.iter().map(|&g| per[g].f1).sum::<f64>()
            / ARM_GESTURES.len() as f64,
        instance_accuracy: ratio(c.instances_correct, c.instances),
        instance_accuracy_peak: ratio(c.instances_correct_peak, c.instances),
        stray_per_minute: if c.frames > 0 {
            f64::from(c.stray.iter().sum::<u32>()) * 1800.0 / c.frames as f64
        } else {
            0.0
        },
        per_gesture: per,
    }
}

/// Macro-F1 over the gestures that have tags (for selection on a few validation subjects).
pub fn present_macro_f1(c: &Counts) -> f64 {
    let present: Vec<usize> = (0..GESTURES).filter(|&g| c.tp[g] + c.fn_[g] > 0).collect();
    if present.is_empty() {
        return 0.0;
    }
    present
        .iter()
        .map(|&g| f1(c.tp[g], c.fp[g], c.fn_[g]).2)
        .sum::<f64>()
        / present.len() as f64
}

/// The per-gesture table and the confusion matrix as text.
pub fn report(s: &Scores, c: &Counts) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:<20} {:>5} {:>6} {:>7} {:>9} {:>6} {:>6} {:>6}",
        "gesture", "tags", "events", "matched", "precision", "recall", "F1", "stray"
    );
    for p in &s.per_gesture {
        let _ = writeln!(
            o,
            "{:<20} {:>5} {:>6} {:>7} {:>9.3} {:>6.3} {:>6.3} {:>6}",
            p.gesture, p.tags, p.events, p.matched, p.precision, p.recall, p.f1, p.stray
        );
    }
    let _ = writeln!(
        o,
        "macro-F1 {:.3}   micro-F1 {:.3}   arms-only macro-F1 {:.3}   instance accuracy {:.3} (mean) {:.3} (peak)",
        s.macro_f1, s.micro_f1, s.arms_macro_f1, s.instance_accuracy, s.instance_accuracy_peak
    );
    let _ = writeln!(
        o,
        "stray events (no tag within {TOLERANCE} frames): {} in all, {:.2} per minute",
        c.stray.iter().sum::<u32>(),
        s.stray_per_minute
    );
    let _ = writeln!(
        o,
        "\nconfusion (rows: tag; columns: nearest event within {TOLERANCE} frames; '-' none)"
    );
    let _ = write!(o, "{:>5}", "");
    for g in 0..GESTURES {
        let _ = write!(o, "{:>5}", format!("G{}", g + 1));
    }
    let _ = writeln!(o, "{:>5}", "-");
    for g in 0..GESTURES {
        let _ = write!(o, "{:>5}", format!("G{}", g + 1));
        for k in 0..=GESTURES {
            let _ = write!(o, "{:>5}", c.confusion[g][k]);
        }
        let _ = writeln!(o);
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tag(frame: usize, gesture: u8) -> TagFrame {
        TagFrame { frame, gesture }
    }

    #[test]
    fn greedy_one_to_one_matching() {
        let tags = [tag(100, 0), tag(120, 0), tag(300, 1)];
        // event 110 is 10 from both 100 and 120; 118 is nearer 120, so greedy gives
        // (118,120), then (110,100); 200 matches nothing; 300 of the wrong gesture is an FP
        let events = [(110, 0), (118, 0), (200, 0), (300, 2)];
        let c = match_events(&events, &tags);
        assert_eq!(c.tp[0], 2);
        assert_eq!(c.fp[0], 1);
        assert_eq!(c.fp[2], 1);
        assert_eq!(c.fn_[1], 1);
        assert_eq!(c.confusion[1][2], 1);
        assert_eq!(c.confusion[0][0], 2);
        // 200 is far from every tag (stray); 300 sits on a tag of another gesture (not stray)
        assert_eq!((c.stray[0], c.stray[2]), (1, 0));
        // exactly 15 frames from a tag of another gesture is near, 16 is stray
        assert_eq!(match_events(&[(115, 3)], &[tag(100, 0)]).stray[3], 0);
        assert_eq!(match_events(&[(116, 3)], &[tag(100, 0)]).stray[3], 1);
        let mut per = Counts {
            frames: 3600,
            ..c.clone()
        };
        per.add(&Counts::default());
        assert!((scores(&per).stray_per_minute - 0.5).abs() < 1e-12);
        // exactly 15 frames matches, 16 does not
        assert_eq!(match_events(&[(115, 0)], &[tag(100, 0)]).tp[0], 1);
        assert_eq!(match_events(&[(116, 0)], &[tag(100, 0)]).tp[0], 0);
        // one event cannot match two tags
        let c = match_events(&[(100, 0)], &[tag(95, 0), tag(105, 0)]);
        assert_eq!((c.tp[0], c.fn_[0]), (1, 1));
    }

    #[test]
    fn instances_take_the_best_mean_over_the_thirty_frames_ending_at_the_tag() {
        let mut s = vec![None; 100];
        let mut one = [0f32; GESTURES];
        one[3] = 0.9;
        let mut other = [0f32; GESTURES];
        other[5] = 0.5;
        // frames 21..=50 end at tag 50: gesture 3 on 10 of them (mean 0.3), gesture 5 on 20
        // (mean 0.33); frame 20 is outside the window
        let mut early = [0f32; GESTURES];
        early[3] = 100.0;
        s[20] = Some(early);
        s[21..31].fill(Some(one));
        s[31..51].fill(Some(other));
        let mut c = Counts::default();
        c.add_instances(&s, &[tag(50, 5), tag(50, 3), tag(10, 0), tag(99, 5)]);
        // mean: 50/5 right, 50/3 wrong, 10 has no scored frame, 99: frames 70..=99 unscored;
        // peak: gesture 3's 0.9 beats gesture 5's 0.5, so 50/3 is right and 50/5 wrong
        assert_eq!((c.instances, c.instances_correct), (4, 1));
        assert_eq!(c.instances_correct_peak, 1);
        let mut p = Counts::default();
        p.add_instances(&s, &[tag(50, 3)]);
        assert_eq!((p.instances_correct, p.instances_correct_peak), (0, 1));
        let mut d = Counts::default();
        d.add(&c);
        d.add(&p);
        assert_eq!(
            (d.instances, d.instances_correct, d.instances_correct_peak),
            (5, 1, 2)
        );
        assert!((scores(&d).instance_accuracy - 0.2).abs() < 1e-12);
        assert!((scores(&d).instance_accuracy_peak - 0.4).abs() < 1e-12);
    }

    #[test]
    fn f1_aggregates() {
        let mut c = Counts::default();
        c.tp[0] = 8;
        c.fp[0] = 2;
        c.fn_[0] = 2;
        let s = scores(&c);
        assert!((s.per_gesture[0].f1 - 0.8).abs() < 1e-12);
        assert!((s.macro_f1 - 0.8 / 12.0).abs() < 1e-12);
        assert!((s.micro_f1 - 0.8).abs() < 1e-12);
        assert!((s.arms_macro_f1 - 0.8 / 9.0).abs() < 1e-12);
        assert!((present_macro_f1(&c) - 0.8).abs() < 1e-12);
    }
}
