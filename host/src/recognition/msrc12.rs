//! The MSRC-12 Kinect gesture recordings (Fothergill et al., CHI 2012): one loader for the
//! skeleton CSV (plain or gzip) and the `.tagstream` action points.
//!
//! CSV: space separated, 81 columns — a timestamp, then 20 joints × `(x, y, z, w)` in metres at
//! 30 Hz in Kinect v1 order. Rows whose joints are all zero carry no skeleton; they are kept as
//! frames with `skeleton: None` (gaps, not zeros).
//!
//! Tagstream: header `XQPCTick;Tag`, then `TICK;G<n> <name>`. A tick maps onto the CSV clock by
//! `t = (tick·1000 + 49875/2) / 49875` (integer division); the tag belongs to the frame with the
//! nearest timestamp.

use std::fmt;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// Joints per skeleton.
pub const JOINTS: usize = 20;
/// Kinect v1 joint indices.
pub mod joint {
    /// Hip centre.
    pub const HIP_CENTER: usize = 0;
    /// Spine.
    pub const SPINE: usize = 1;
    /// Shoulder centre.
    pub const SHOULDER_CENTER: usize = 2;
    /// Head.
    pub const HEAD: usize = 3;
    /// Left shoulder.
    pub const SHOULDER_L: usize = 4;
    /// Left elbow.
    pub const ELBOW_L: usize = 5;
    /// Left wrist.
    pub const WRIST_L: usize = 6;
    /// Left hand.
    pub const HAND_L: usize = 7;
    /// Right shoulder.
    pub const SHOULDER_R: usize = 8;
    /// Right elbow.
    pub const ELBOW_R: usize = 9;
    /// Right wrist.
    pub const WRIST_R: usize = 10;
    /// Right hand.
    pub const HAND_R: usize = 11;
    /// The joints a stereo tracker sees, in the order of the camera features' joints and the
    /// simulator's truth: head, shoulders, elbows, wrists, hands (left first).
    pub const TRACKED: [usize; 9] = [
        HEAD, SHOULDER_L, SHOULDER_R, ELBOW_L, ELBOW_R, WRIST_L, WRIST_R, HAND_L, HAND_R,
    ];
}

/// An error reading an MSRC-12 file, naming the file and the line.
#[derive(Debug)]
pub struct LoadError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when the problem is in one.
    pub line: Option<usize>,
    /// What is wrong.
    pub what: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.path.display(), l, self.what),
            None => write!(f, "{}: {}", self.path.display(), self.what),
        }
    }
}

impl std::error::Error for LoadError {}

/// One CSV row.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Timestamp on the recording's clock (≈ 33,000 units per frame).
    pub time: u64,
    /// Joint positions `[x, y, z]` in metres, or `None` for a row without a skeleton.
    pub skeleton: Option<[[f32; 3]; JOINTS]>,
}

/// One action point of a tagstream.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tag {
    /// Gesture number 1..=12.
    pub gesture: u8,
    /// The tick converted to the CSV clock.
    pub time: u64,
}

fn err(path: &Path, line: Option<usize>, what: impl Into<String>) -> LoadError {
    LoadError {
        path: path.to_path_buf(),
        line,
        what: what.into(),
    }
}

fn open(path: &Path) -> Result<Box<dyn BufRead>, LoadError> {
    let f = std::fs::File::open(path).map_err(|e| err(path, None, format!("cannot open: {e}")))?;
    let gz = path.extension().is_some_and(|e| e == "gz");
    Ok(if gz {
        Box::new(BufReader::new(flate2::read::GzDecoder::new(f)))
    } else {
        Box::new(BufReader::new(f)) as Box<dyn BufRead>
    })
}

/// The longest line either MSRC-12 format may hold, bytes (an 81-column row is about 2 KB): a
/// longer one — e.g. a small `.gz` that inflates to one huge line — is refused when the limit is
/// reached, never read whole.
pub const MAX_LINE_BYTES: usize = 16 * 1024;

/// Lines of `reader`, each at most [`MAX_LINE_BYTES`]; `(line number, text)` or the error.
fn bounded_lines(
    reader: impl Read,
    path: &Path,
) -> impl Iterator<Item = Result<(usize, String), LoadError>> {
    let mut r = BufReader::new(reader);
    let path = path.to_path_buf();
    let mut line_no = 0usize;
    let mut done = false;
    std::iter::from_fn(move || {
        if done {
            return None;
        }
        line_no += 1;
        let mut buf = Vec::new();
        let got = (&mut r)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut buf);
        let out = match got {
            Err(e) => Err(err(&path, Some(line_no), format!("read failed: {e}"))),
            Ok(0) => {
                done = true;
                return None;
            }
            Ok(_) if buf.len() > MAX_LINE_BYTES && buf.last() != Some(&b'\n') => Err(err(
                &path,
                Some(line_no),
                format!("line longer than {MAX_LINE_BYTES} bytes (not an MSRC-12 file?)"),
            )),
            Ok(_) => String::from_utf8(buf)
                .map(|t| (line_no, t))
                .map_err(|_| err(&path, Some(line_no), "not UTF-8 text")),
        };
        done = out.is_err();
        Some(out)
    })
}

/// A field as shown in an error: at most 24 characters.
fn shown(f: &str) -> String {
    if f.chars().count() > 24 {
        format!("{:?}…", f.chars().take(24).collect::<String>())
    } else {
        format!("{f:?}")
    }
}

/// Parses skeleton rows from any reader; `path` names the source in errors.
pub fn parse_csv(reader: impl Read, path: &Path) -> Result<Vec<Frame>, LoadError> {
    let mut frames = Vec::new();
    for line in bounded_lines(reader, path) {
        let (line_no, line) = line?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut fields = line.split_ascii_whitespace();
        let t = fields.next().unwrap_or("");
        let time: u64 = t.parse().map_err(|_| {
            err(
                path,
                Some(line_no),
                format!("timestamp {} is not an integer", shown(t)),
            )
        })?;
        let mut vals = [0f32; JOINTS * 4];
        let mut n = 0;
        for f in fields {
            let slot = vals
                .get_mut(n)
                .ok_or_else(|| err(path, Some(line_no), "more than 81 columns"))?;
            *slot = f.parse().map_err(|_| {
                err(
                    path,
                    Some(line_no),
                    format!("column {} ({}) is not a number", n + 2, shown(f)),
                )
            })?;
            if !slot.is_finite() {
                return Err(err(
                    path,
                    Some(line_no),
                    format!("column {} is not finite", n + 2),
                ));
            }
            n += 1;
        }
        if n != JOINTS * 4 {
            return Err(err(
                path,
                Some(line_no),
                format!("{} columns, expected 81 (truncated row?)", n + 1),
            ));
        }
        let skeleton = if vals.iter().all(|&v| v == 0.0) {
            None
        } else {
            let mut s = [[0f32; 3]; JOINTS];
            for (j, p) in s.iter_mut().enumerate() {
                *p = [vals[4 * j], vals[4 * j + 1], vals[4 * j + 2]];
            }
            Some(s)
        };
        frames.push(Frame { time, skeleton });
    }
    if frames.is_empty() {
        return Err(err(path, None, "no rows"));
    }
    Ok(frames)
}

/// Loads a skeleton CSV, plain or `.gz`.
pub fn load_csv(path: &Path) -> Result<Vec<Frame>, LoadError> {
    parse_csv(open(path)?, path)
}

/// Converts a tagstream tick to the CSV clock (in 128 bits: a tick of any size converts, and
/// the time, 1000/49875 of it, fits).
pub fn tick_to_time(tick: u64) -> u64 {
    ((u128::from(tick) * 1000 + 49875 / 2) / 49875) as u64
}

/// Parses a tagstream from any reader; `path` names the source in errors.
pub fn parse_tagstream(reader: impl Read, path: &Path) -> Result<Vec<Tag>, LoadError> {
    let mut lines = bounded_lines(reader, path);
    let header = lines
        .next()
        .transpose()?
        .map(|(_, t)| t)
        .unwrap_or_default();
    if header.trim() != "XQPCTick;Tag" {
        return Err(err(
            path,
            Some(1),
            format!("header {}, expected \"XQPCTick;Tag\"", shown(header.trim())),
        ));
    }
    let mut tags = Vec::new();
    for line in lines {
        let (line_no, line) = line?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let (tick, tag) = line
            .split_once(';')
            .ok_or_else(|| err(path, Some(line_no), "no ';' between tick and tag"))?;
        let tick: u64 = tick.trim().parse().map_err(|_| {
            err(
                path,
                Some(line_no),
                format!("tick {} is not an integer", shown(tick)),
            )
        })?;
        let g = tag
            .trim()
            .strip_prefix('G')
            .and_then(|r| r.split(' ').next())
            .and_then(|n| n.parse::<u8>().ok())
            .filter(|g| (1..=12).contains(g))
            .ok_or_else(|| {
                err(
                    path,
                    Some(line_no),
                    format!("tag {} is not G1..G12", shown(tag)),
                )
            })?;
        tags.push(Tag {
            gesture: g,
            time: tick_to_time(tick),
        });
    }
    Ok(tags)
}

/// Loads a `.tagstream` file.
pub fn load_tagstream(path: &Path) -> Result<Vec<Tag>, LoadError> {
    parse_tagstream(open(path)?, path)
}

/// A tagstream's action points as `(frame index, gesture number 1..=12)`, each at the frame
/// of `frames` nearest its time (a tag with no frame near it is left out).
pub fn load_tag_frames(frames: &[Frame], path: &Path) -> Result<Vec<(usize, u8)>, LoadError> {
    Ok(load_tagstream(path)?
        .into_iter()
        .filter_map(|t| nearest_frame(frames, t.time).map(|i| (i, t.gesture)))
        .collect())
}

/// The index of the frame whose timestamp is nearest `time` (ties to the earlier frame).
pub fn nearest_frame(frames: &[Frame], time: u64) -> Option<usize> {
    let i = frames.partition_point(|f| f.time < time);
    match (i.checked_sub(1), frames.get(i)) {
        (Some(a), Some(b)) => Some(if time - frames[a].time <= b.time - time {
            a
        } else {
            i
        }),
        (Some(a), None) => Some(a),
        (None, Some(_)) => Some(i),
        (None, None) => None,
    }
}

/// A sequence's skeleton file and its tagstream, when there is one.
pub type SequenceFiles = (PathBuf, Option<PathBuf>);

/// What listing an MSRC-12 folder found: the sequences to read, a note on each file not read as
/// it stands, and the counts.
#[derive(Clone, Debug, Default)]
pub struct Listing {
    /// `(csv, tagstream)` in name order.
    pub sequences: Vec<SequenceFiles>,
    /// One line per file read otherwise than as it stands or left out, naming it.
    pub notes: Vec<String>,
    /// Sequences listed, and files left out by reason.
    pub tally: crate::notes::Tally,
}

impl Listing {
    /// Sequences listed without a tagstream (read with no tags).
    pub fn without_tags(&self) -> usize {
        self.sequences.iter().filter(|(_, t)| t.is_none()).count()
    }
}

/// The sequences of an MSRC-12 folder, `(csv, tagstream)` in name order, and a note on each file
/// that is not read as it stands: a sequence present both as `X.csv` and `X.csv.gz` is read
/// once (the `.csv.gz`), a sequence without its `X.tagstream` is read with no tags, and a
/// `.tagstream` with no sequence beside it is left out.
pub fn list_sequences_noting(dir: &Path) -> Result<Listing, LoadError> {
    let rd = std::fs::read_dir(dir).map_err(|e| err(dir, None, format!("cannot list: {e}")))?;
    let mut by_stem: std::collections::BTreeMap<String, Vec<PathBuf>> = Default::default();
    let mut tagstreams = Vec::new();
    for entry in rd {
        let p = entry
            .map_err(|e| err(dir, None, format!("cannot list: {e}")))?
            .path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let stem = name
            .strip_suffix(".csv.gz")
            .or_else(|| name.strip_suffix(".csv"));
        if let Some(stem) = stem {
            by_stem.entry(stem.to_string()).or_default().push(p.clone());
        } else if let Some(stem) = name.strip_suffix(".tagstream") {
            tagstreams.push((stem.to_string(), p.clone()));
        }
    }
    let mut l = Listing::default();
    let stems: std::collections::BTreeSet<String> = by_stem.keys().cloned().collect();
    for (stem, mut files) in by_stem {
        files.sort();
        // `X.csv` sorts before `X.csv.gz`: keep the last
        let Some(csv) = files.pop() else { continue };
        for dup in &files {
            l.notes.push(format!(
                "{}: the same sequence as {}; reading {} only",
                dup.display(),
                csv.display(),
                csv.display()
            ));
            l.tally.skip("duplicate");
        }
        let tags = dir.join(format!("{stem}.tagstream"));
        if !tags.exists() {
            l.notes.push(format!(
                "{}: no {stem}.tagstream beside it; read with no tags",
                csv.display()
            ));
        }
        l.sequences.push((csv, tags.exists().then_some(tags)));
    }
    tagstreams.sort();
    for (stem, p) in tagstreams {
        if !stems.contains(&stem) {
            l.notes.push(format!(
                "{}: no {stem}.csv or {stem}.csv.gz beside it; left out",
                p.display()
            ));
            l.tally.skip("tagstream without its sequence");
        }
    }
    if l.sequences.is_empty() {
        return Err(err(dir, None, "no .csv or .csv.gz sequences"));
    }
    l.tally.read = l.sequences.len();
    Ok(l)
}

/// [`list_sequences_noting`], each note said through [`crate::notes::note`] (a warning, or an
/// error with `--strict`).
pub fn list_sequences(dir: &Path) -> anyhow::Result<Listing> {
    let l = list_sequences_noting(dir)?;
    for n in &l.notes {
        crate::notes::note(n)?;
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: u64, v: f32) -> String {
        let mut s = t.to_string();
        for _ in 0..80 {
            s.push_str(&format!(" {v}"));
        }
        s
    }

    #[test]
    fn parses_rows_and_gaps() {
        let text = format!("{}\n{}\n", row(10, 0.0), row(20, 0.5));
        let f = parse_csv(text.as_bytes(), Path::new("x.csv")).unwrap();
        assert_eq!(f.len(), 2);
        assert!(f[0].skeleton.is_none());
        assert_eq!(f[1].skeleton.unwrap()[3], [0.5, 0.5, 0.5]);
    }

    #[test]
    fn a_huge_line_is_refused_at_the_limit_without_echoing_it() {
        // 64 MB of digits on one line, gzipped to a few kilobytes.
        use std::io::Write;
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        let chunk = vec![b'7'; 1 << 20];
        for _ in 0..64 {
            gz.write_all(&chunk).unwrap();
        }
        let bytes = gz.finish().unwrap();
        assert!(bytes.len() < 1 << 20, "{} compressed bytes", bytes.len());
        let p = Path::new("huge.csv.gz");
        let e = parse_csv(flate2::read::GzDecoder::new(&bytes[..]), p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("huge.csv.gz:1") && e.contains("longer than"),
            "{e}"
        );
        assert!(e.len() < 200, "{} bytes of error", e.len());
        let row = format!("{} {}", "1".repeat(30), "0 ".repeat(80));
        let e = parse_csv(row.as_bytes(), p).unwrap_err().to_string();
        assert!(
            e.contains("timestamp") && e.contains('…') && e.len() < 200,
            "{e}"
        );
    }

    #[test]
    fn duplicates_and_missing_tags_are_noted() {
        let dir = std::env::temp_dir().join(format!("gesticam-msrc-list-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["A_p01.csv", "A_p01.csv.gz", "A_p01.tagstream", "B_p01.csv"] {
            std::fs::write(dir.join(f), b"").unwrap();
        }
        std::fs::write(dir.join("C_p01.tagstream"), b"").unwrap();
        let l = list_sequences_noting(&dir).unwrap();
        let (list, notes) = (l.sequences.clone(), l.notes.clone());
        assert_eq!(list.len(), 2, "{list:?}");
        assert!(list[0].0.ends_with("A_p01.csv.gz") && list[0].1.is_some());
        assert!(list[1].0.ends_with("B_p01.csv") && list[1].1.is_none());
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].contains("A_p01.csv:") && notes[0].contains("same sequence"));
        assert!(notes[1].contains("B_p01.csv") && notes[1].contains("no B_p01.tagstream"));
        assert!(notes[2].contains("C_p01.tagstream") && notes[2].contains("left out"));
        assert_eq!(l.without_tags(), 1);
        assert_eq!(
            l.tally.summary("sequences"),
            "read 2 sequences; skipped 2 (1 duplicate, 1 tagstream without its sequence)"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn truncated_row_names_file_and_line() {
        let text = format!("{}\n10 0.1 0.2\n", row(1, 0.1));
        let e = parse_csv(text.as_bytes(), Path::new("a.csv")).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().starts_with("a.csv:2:"), "{e}");
        let e = parse_csv(&b"12 x"[..], Path::new("b.csv")).unwrap_err();
        assert!(e.to_string().contains("not a number"), "{e}");
    }

    #[test]
    fn tagstream_needs_its_header() {
        let ok = "XQPCTick;Tag\n139167732109;G10 Change weapon\n";
        let t = parse_tagstream(ok.as_bytes(), Path::new("t")).unwrap();
        assert_eq!(
            t,
            vec![Tag {
                gesture: 10,
                time: tick_to_time(139167732109)
            }]
        );
        let e = parse_tagstream(&b"139167732109;G10 x\n"[..], Path::new("t")).unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
        let e = parse_tagstream(&b"XQPCTick;Tag\n5;G13 x\n"[..], Path::new("t")).unwrap_err();
        assert!(e.to_string().contains("G1..G12"), "{e}");
        // the fuzzer's input: a tick whose time overflowed the clock's 64-bit arithmetic
        let big = "XQPCTick;Tag\n1234568888888888887;G3 \n;G20\n";
        let e = parse_tagstream(big.as_bytes(), Path::new("t")).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        let t = parse_tagstream(&big.as_bytes()[..37], Path::new("t")).unwrap();
        assert_eq!(t[0].time, 24_753_260_930_103_035);
        assert_eq!(tick_to_time(u64::MAX), 369_859_530_299_940_885);
        assert_eq!(tick_to_time(49875), 1000);
    }

    #[test]
    fn nearest_frame_ties_early() {
        let f: Vec<Frame> = [0u64, 10, 20]
            .iter()
            .map(|&time| Frame {
                time,
                skeleton: None,
            })
            .collect();
        assert_eq!(nearest_frame(&f, 5), Some(0));
        assert_eq!(nearest_frame(&f, 6), Some(1));
        assert_eq!(nearest_frame(&f, 99), Some(2));
        assert_eq!(nearest_frame(&[], 1), None);
    }
}
