//! Test vectors: one binary format, one set of files, three consumers — core's unit tests, the
//! host's integration tests and the emulated board (firmware-sim).
//!
//! A vector is `(group, input bytes, expected output bytes)`. Each group has an encoder for its
//! input (used by the host command that generates the file, `gesticam vectors generate`) and a
//! `compute` that decodes the input, runs the stage and encodes the output. The expected output
//! was computed by the host build of this crate; any other build recomputes it and compares.
//! Every group in this file is compared **bit for bit** (tolerance: exact).
//!
//! ## File layout (little-endian)
//! ```text
//! header:  magic "GCVT" | version u16 | reserved u16 | total_len u32 | records u32 | crc32 u32
//! record:  group u16 | input_len u32 | output_len u32 | input | output
//! ```
//! `crc32` is [`crate::crc::crc32`] of the first 16 header bytes followed by everything after
//! the header ([`file_crc`]), so a flipped bit anywhere in the file is caught before any vector
//! runs.
//!
//! Guarantees: [`VectorFile::parse`] checks the header, the checksum and every record's bounds
//! once ([`VectorFile::parse_exact`] also refuses bytes after `total_len`); iterating
//! afterwards cannot read outside the buffer. `compute` never panics on any input bytes: a short
//! or malformed input is [`VectorError::Truncated`] / [`VectorError::BadInput`].
//!
//! ## Adding a group
//! Add a variant to [`Group`] (and its row in [`Group::ALL`]), a file here with `encode_…` and
//! `compute`, one match arm in [`compute`], and a generator in the host's `vectors` module.

use core::fmt;

pub mod camera;
pub mod frontend;
pub mod kinematics;
pub mod particles;
pub mod pipeline;
pub mod recog;
pub mod sequence;
pub mod tracker;

/// Magic bytes of a vector file.
pub const MAGIC: [u8; 4] = *b"GCVT";
/// Format version of the vector file (what each version changed: CHANGELOG.md).
pub const VERSION: u16 = 10;
/// Header size in bytes.
pub const HEADER_LEN: usize = 20;
/// Record header size in bytes.
pub const RECORD_HEADER_LEN: usize = 10;

/// Errors reading a vector file or computing a vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum VectorError {
    /// The file does not start with [`MAGIC`].
    BadMagic,
    /// Another format version.
    Version(u16),
    /// A length field points past the end of the buffer (or an input is short).
    Truncated,
    /// An input decodes to values the group cannot use.
    BadInput,
    /// The output buffer is too small.
    OutputFull,
    /// A group id this build does not know.
    UnknownGroup(u16),
    /// The caller-lent [`Work`] is smaller than the vector needs.
    WorkTooSmall,
    /// The records do not match the header's checksum (the file is damaged).
    Checksum {
        /// The checksum in the header.
        stored: u32,
        /// The checksum of the records.
        computed: u32,
    },
    /// Bytes follow the `total_len` the header states ([`VectorFile::parse_exact`]).
    TrailingBytes {
        /// How many.
        extra: usize,
    },
}

impl fmt::Display for VectorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            VectorError::BadMagic => write!(f, "not a gesticam vector file (bad magic)"),
            VectorError::Version(v) => write!(f, "vector file version {v}, expected {VERSION}"),
            VectorError::Truncated => write!(f, "vector file or input truncated"),
            VectorError::BadInput => write!(f, "vector input is malformed"),
            VectorError::OutputFull => write!(f, "vector output buffer too small"),
            VectorError::UnknownGroup(g) => write!(f, "unknown vector group {g}"),
            VectorError::WorkTooSmall => write!(f, "working memory too small for this vector"),
            VectorError::Checksum { stored, computed } => write!(
                f,
                "vector file is damaged: checksum {computed:08x}, header says {stored:08x}"
            ),
            VectorError::TrailingBytes { extra } => {
                write!(
                    f,
                    "{extra} bytes after the end the vector file's header states"
                )
            }
        }
    }
}

impl core::error::Error for VectorError {}

/// The vector groups.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u16)]
pub enum Group {
    /// World points through a camera to pixels.
    CameraProject = 1,
    /// Pixels to undistorted pixels and world rays.
    CameraUnproject = 2,
    /// Forward kinematics of the DH arm.
    KinematicsForward = 3,
    /// Inverse kinematics with swivel angle.
    KinematicsInverse = 4,
    /// Normalise, ESS, resampling and jitter of a particle set.
    Particles = 5,
    /// The board background model (2 luminance modes) over a frame sequence.
    BackgroundBoard = 10,
    /// The host background model ([`crate::background::HostBackground`]: 3 modes, Y U V, tiles
    /// of 8 pixels) over a frame sequence.
    BackgroundHost = 11,
    /// Skin classification and online adaptation over a frame sequence.
    Skin = 12,
    /// Hysteresis labelling and blob moments.
    Blobs = 13,
    /// The whole front end: background, skin, blobs, hypotheses.
    Frontend = 14,
    /// The stereo tracker (both front ends, the locator, the arm filters) and the camera
    /// features of its poses over a stereo sequence.
    Tracker = 15,
    /// f32 gesture-network inference from a postcard blob.
    MlpF32 = 20,
    /// int16 gesture-network inference beside f32, with the stated error bound checked.
    MlpInt16 = 21,
    /// The whole gesture recogniser (gate, window, networks, decisions) over a pose sequence.
    Gestures = 22,
    /// The whole pipeline: stereo frames through the tracker, the camera features and the
    /// recogniser to gesture events.
    Pipeline = 30,
}

impl Group {
    /// Every group, in file order.
    pub const ALL: [Group; 15] = [
        Group::CameraProject,
        Group::CameraUnproject,
        Group::KinematicsForward,
        Group::KinematicsInverse,
        Group::Particles,
        Group::BackgroundBoard,
        Group::BackgroundHost,
        Group::Skin,
        Group::Blobs,
        Group::Frontend,
        Group::Tracker,
        Group::MlpF32,
        Group::MlpInt16,
        Group::Gestures,
        Group::Pipeline,
    ];
    /// The group's id in the file.
    pub const fn id(self) -> u16 {
        self as u16
    }
    /// The group of an id.
    pub fn from_id(id: u16) -> Option<Group> {
        Group::ALL.into_iter().find(|g| g.id() == id)
    }
    /// A short name for reports.
    pub const fn name(self) -> &'static str {
        match self {
            Group::CameraProject => "camera.project",
            Group::CameraUnproject => "camera.unproject",
            Group::KinematicsForward => "kinematics.forward",
            Group::KinematicsInverse => "kinematics.inverse",
            Group::Particles => "particles",
            Group::BackgroundBoard => "background.board",
            Group::BackgroundHost => "background.host",
            Group::Skin => "skin",
            Group::Blobs => "blobs",
            Group::Frontend => "frontend",
            Group::Tracker => "tracker",
            Group::MlpF32 => "mlp.f32",
            Group::MlpInt16 => "mlp.int16",
            Group::Gestures => "gestures",
            Group::Pipeline => "pipeline",
        }
    }
    /// What one unit of work of the group is (for per-unit instruction counts).
    pub const fn unit(self) -> &'static str {
        match self {
            Group::CameraProject | Group::CameraUnproject => "point",
            Group::KinematicsForward => "pose",
            Group::KinematicsInverse => "target",
            Group::Particles => "filter step",
            Group::MlpF32 | Group::MlpInt16 => "window",
            Group::Gestures => "sequence",
            Group::Tracker | Group::Pipeline => "stereo frame",
            _ => "frame",
        }
    }
}

/// Caller-lent working memory for the groups that need frame-sized state (the board passes
/// statics, the host vectors). [`WORK_U8`], [`WORK_U16`] and [`WORK_U32`] values and
/// [`recog::MAX_NETWORKS`] networks of each format suffice for every group in this file.
#[derive(Debug)]
pub struct Work<'a> {
    /// Bytes (masks, probability images).
    pub u8s: &'a mut [u8],
    /// u16 values (model state, label maps).
    pub u16s: &'a mut [u16],
    /// u32 values (labelling scratch).
    pub u32s: &'a mut [u32],
    /// f32 networks of a `gestures` vector (28 KB each).
    pub nets: &'a mut [recog::BoardNet],
    /// int16 networks of a `gestures` vector (14 KB each).
    pub nets_q: &'a mut [recog::BoardNetQ],
    /// f32 networks over the camera feature set of a `pipeline` vector or a streamed sequence
    /// (27 KB each; up to [`recog::MAX_NETWORKS`] are used: a 3-member ensemble of every role).
    pub camera_nets: &'a mut [recog::CameraNet],
}

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// The tracker group's needs at its largest frame (160x120).
const TRACKER_WORK: (usize, usize, usize) = tracker::work_len(160, 120);

/// Bytes of [`Work::u8s`] every group fits in.
pub const WORK_U8: usize = max(4 * 160 * 120, TRACKER_WORK.0);
/// Values of [`Work::u16s`] every group fits in.
pub const WORK_U16: usize = max(160 * 120 * 8, TRACKER_WORK.1);
/// Values of [`Work::u32s`] every group fits in.
pub const WORK_U32: usize = max(80 * 60 + 1, TRACKER_WORK.2);

/// What a computed vector produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Computed {
    /// Output bytes written.
    pub bytes: usize,
    /// Units of work done (points, poses, frames, …).
    pub units: u32,
}

/// Decodes the input of a vector of `group`, runs the stage, writes the output into `out`, and
/// returns the number of bytes written.
pub fn compute(
    group: u16,
    input: &[u8],
    out: &mut [u8],
    work: &mut Work<'_>,
) -> Result<Computed, VectorError> {
    let mut r = Reader::new(input);
    let mut w = Writer::new(out);
    let units = match Group::from_id(group).ok_or(VectorError::UnknownGroup(group))? {
        Group::CameraProject => camera::compute_project(&mut r, &mut w)?,
        Group::CameraUnproject => camera::compute_unproject(&mut r, &mut w)?,
        Group::KinematicsForward => kinematics::compute_forward(&mut r, &mut w)?,
        Group::KinematicsInverse => kinematics::compute_inverse(&mut r, &mut w)?,
        Group::Particles => particles::compute(&mut r, &mut w)?,
        Group::BackgroundBoard => frontend::compute_background::<2, 1, 1>(&mut r, &mut w, work)?,
        Group::BackgroundHost => frontend::compute_background::<3, 3, 8>(&mut r, &mut w, work)?,
        Group::Skin => frontend::compute_skin(&mut r, &mut w, work)?,
        Group::Blobs => frontend::compute_blobs(&mut r, &mut w, work)?,
        Group::Frontend => frontend::compute_frontend(&mut r, &mut w, work)?,
        Group::Tracker => tracker::compute(&mut r, &mut w, work)?,
        Group::Pipeline => pipeline::compute(&mut r, &mut w, work)?,
        Group::MlpF32 => recog::compute_f32(&mut r, &mut w)?,
        Group::MlpInt16 => recog::compute_q15(&mut r, &mut w)?,
        Group::Gestures => recog::compute_gestures(&mut r, &mut w, work)?,
    };
    if !r.is_empty() {
        return Err(VectorError::BadInput);
    }
    Ok(Computed {
        bytes: w.len(),
        units,
    })
}

/// A little-endian reader over a byte slice; every read is bounds-checked.
#[derive(Debug)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Reads `buf` from the start.
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0 }
    }
    /// True when everything was read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.buf.len()
    }
    /// Everything not read yet (consumed).
    pub fn rest(&mut self) -> &'a [u8] {
        let s = self.buf.get(self.pos..).unwrap_or(&[]);
        self.pos = self.buf.len();
        s
    }
    /// The next `n` bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], VectorError> {
        let end = self.pos.checked_add(n).ok_or(VectorError::Truncated)?;
        let s = self.buf.get(self.pos..end).ok_or(VectorError::Truncated)?;
        self.pos = end;
        Ok(s)
    }
    fn array<const K: usize>(&mut self) -> Result<[u8; K], VectorError> {
        let mut a = [0u8; K];
        a.copy_from_slice(self.bytes(K)?);
        Ok(a)
    }
    /// A `u8`.
    pub fn u8(&mut self) -> Result<u8, VectorError> {
        Ok(self.array::<1>()?[0])
    }

    /// A flag stored as one byte, 0 or 1 ([`VectorError::BadInput`] otherwise).
    pub fn bool(&mut self) -> Result<bool, VectorError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(VectorError::BadInput),
        }
    }
    /// A `u16`.
    pub fn u16(&mut self) -> Result<u16, VectorError> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, VectorError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, VectorError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    /// An `f32` (bit pattern preserved).
    pub fn f32(&mut self) -> Result<f32, VectorError> {
        Ok(f32::from_bits(self.u32()?))
    }
    /// `K` consecutive `f32`.
    pub fn f32s<const K: usize>(&mut self) -> Result<[f32; K], VectorError> {
        let mut a = [0.0f32; K];
        for x in a.iter_mut() {
            *x = self.f32()?;
        }
        Ok(a)
    }
}

/// A little-endian writer into a caller-lent buffer; a write that does not fit is
/// [`VectorError::OutputFull`].
#[derive(Debug)]
pub struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl<'a> Writer<'a> {
    /// Writes into `buf` from the start.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Writer { buf, pos: 0 }
    }
    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.pos
    }
    /// True when nothing was written.
    pub fn is_empty(&self) -> bool {
        self.pos == 0
    }
    /// The bytes written so far.
    pub fn written(&self) -> &[u8] {
        self.buf.get(..self.pos).unwrap_or(&[])
    }
    /// Appends raw bytes.
    pub fn bytes(&mut self, b: &[u8]) -> Result<(), VectorError> {
        let end = self
            .pos
            .checked_add(b.len())
            .ok_or(VectorError::OutputFull)?;
        self.buf
            .get_mut(self.pos..end)
            .ok_or(VectorError::OutputFull)?
            .copy_from_slice(b);
        self.pos = end;
        Ok(())
    }
    /// Appends a `u8`.
    pub fn u8(&mut self, v: u8) -> Result<(), VectorError> {
        self.bytes(&[v])
    }
    /// Appends a `u16`.
    pub fn u16(&mut self, v: u16) -> Result<(), VectorError> {
        self.bytes(&v.to_le_bytes())
    }
    /// Appends a `u32`.
    pub fn u32(&mut self, v: u32) -> Result<(), VectorError> {
        self.bytes(&v.to_le_bytes())
    }
    /// Appends a `u64`.
    pub fn u64(&mut self, v: u64) -> Result<(), VectorError> {
        self.bytes(&v.to_le_bytes())
    }
    /// Appends an `f32` bit pattern.
    pub fn f32(&mut self, v: f32) -> Result<(), VectorError> {
        self.u32(v.to_bits())
    }
    /// Appends several `f32`.
    pub fn f32s(&mut self, v: &[f32]) -> Result<(), VectorError> {
        v.iter().try_for_each(|&x| self.f32(x))
    }
}

/// One vector of a file.
#[derive(Clone, Copy, Debug)]
pub struct Record<'a> {
    /// Group id.
    pub group: u16,
    /// Input bytes.
    pub input: &'a [u8],
    /// Output computed by the host build.
    pub expected: &'a [u8],
}

/// A validated vector file.
#[derive(Clone, Copy, Debug)]
pub struct VectorFile<'a> {
    body: &'a [u8],
    records: u32,
}

impl<'a> VectorFile<'a> {
    /// [`VectorFile::parse`] of a buffer that must hold exactly one file: bytes after
    /// `total_len` are [`VectorError::TrailingBytes`] (a file read from disk).
    pub fn parse_exact(bytes: &'a [u8]) -> Result<Self, VectorError> {
        let f = Self::parse(bytes)?;
        let total = HEADER_LEN + f.body.len();
        if bytes.len() > total {
            return Err(VectorError::TrailingBytes {
                extra: bytes.len() - total,
            });
        }
        Ok(f)
    }

    /// Checks the header, the checksum and that every record lies inside `bytes`. `bytes` may
    /// be longer than the file (the board hands over a whole RAM window); `total_len` bounds
    /// it.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, VectorError> {
        let mut r = Reader::new(bytes);
        if r.bytes(4).map_err(|_| VectorError::BadMagic)? != MAGIC {
            return Err(VectorError::BadMagic);
        }
        let version = r.u16()?;
        if version != VERSION {
            return Err(VectorError::Version(version));
        }
        let _reserved = r.u16()?;
        let total = r.u32()? as usize;
        let records = r.u32()?;
        let stored = r.u32()?;
        let file = bytes.get(..total).ok_or(VectorError::Truncated)?;
        let body = file.get(HEADER_LEN..).ok_or(VectorError::Truncated)?;
        let computed = file_crc(file);
        if computed != stored {
            return Err(VectorError::Checksum { stored, computed });
        }
        let vf = VectorFile { body, records };
        let mut n = 0u32;
        let mut it = vf.iter_checked();
        for rec in it.by_ref() {
            rec?;
            n += 1;
        }
        if n != records || !it.r.is_empty() {
            return Err(VectorError::Truncated);
        }
        Ok(vf)
    }
    /// Number of records.
    pub fn len(&self) -> u32 {
        self.records
    }
    /// True when the file holds no records.
    pub fn is_empty(&self) -> bool {
        self.records == 0
    }
    fn iter_checked(&self) -> RecordIter<'a> {
        RecordIter {
            r: Reader::new(self.body),
            left: self.records,
        }
    }
    /// The records, in file order (already validated by `parse`).
    pub fn records(&self) -> impl Iterator<Item = Record<'a>> + 'a {
        self.iter_checked().map_while(Result::ok)
    }
}

struct RecordIter<'a> {
    r: Reader<'a>,
    left: u32,
}

impl<'a> Iterator for RecordIter<'a> {
    type Item = Result<Record<'a>, VectorError>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let mut one = || -> Result<Record<'a>, VectorError> {
            let group = self.r.u16()?;
            let il = self.r.u32()? as usize;
            let ol = self.r.u32()? as usize;
            let input = self.r.bytes(il)?;
            let expected = self.r.bytes(ol)?;
            Ok(Record {
                group,
                input,
                expected,
            })
        };
        Some(one())
    }
}

/// The outcome of checking every vector of one group.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GroupReport {
    /// Group id.
    pub group: u16,
    /// Vectors of this group.
    pub vectors: u32,
    /// Vectors whose recomputed output equals the expected bytes.
    pub identical: u32,
    /// Vectors whose compute failed (counted as not identical).
    pub errors: u32,
    /// Time spent in `compute` for this group, in the caller's clock units.
    pub clock: u64,
    /// Units of work done (see [`Group::unit`]).
    pub units: u32,
}

/// Recomputes every vector in `file` and calls `report` once per group, in order of first
/// appearance (records of a group need not be adjacent). `clock` is read around each compute
/// (the board passes a tick counter, the host nanoseconds); `scratch` receives outputs and
/// `work` is the groups' working memory. Returns `(vectors, identical)` over the whole file.
pub fn check_all(
    file: &VectorFile<'_>,
    scratch: &mut [u8],
    work: &mut Work<'_>,
    mut clock: impl FnMut() -> u64,
    mut report: impl FnMut(&GroupReport),
) -> (u32, u32) {
    let mut total = (0u32, 0u32);
    for g in Group::ALL.iter().map(|g| g.id()).chain(
        file.records()
            .map(|r| r.group)
            .filter(|id| Group::from_id(*id).is_none()),
    ) {
        let mut rep = GroupReport {
            group: g,
            ..GroupReport::default()
        };
        for rec in file.records().filter(|r| r.group == g) {
            rep.vectors += 1;
            let t0 = clock();
            let res = compute(rec.group, rec.input, scratch, work);
            rep.clock += clock().wrapping_sub(t0);
            match res {
                Ok(c) if scratch.get(..c.bytes) == Some(rec.expected) => {
                    rep.identical += 1;
                    rep.units += c.units;
                }
                Ok(_) => {}
                Err(_) => rep.errors += 1,
            }
        }
        if rep.vectors > 0 {
            total.0 += rep.vectors;
            total.1 += rep.identical;
            report(&rep);
        }
    }
    total
}

/// The checksum a vector file's header carries: CRC-32 of `file[..16]` (the header before the
/// checksum field) then of `file[HEADER_LEN..]` (the records). 0 for a file shorter than its
/// header.
pub fn file_crc(file: &[u8]) -> u32 {
    match (file.get(..HEADER_LEN - 4), file.get(HEADER_LEN..)) {
        (Some(head), Some(body)) => crate::crc::crc32_update(crate::crc::crc32(head), body),
        _ => 0,
    }
}

/// Writes a vector-file header for `records` records and `total_len` bytes into
/// `out[..HEADER_LEN]`, with `crc32` the file's checksum ([`file_crc`]; write 0 first and
/// patch it in once the records follow).
pub fn write_header(
    out: &mut Writer<'_>,
    total_len: u32,
    records: u32,
    crc32: u32,
) -> Result<(), VectorError> {
    out.bytes(&MAGIC)?;
    out.u16(VERSION)?;
    out.u16(0)?;
    out.u32(total_len)?;
    out.u32(records)?;
    out.u32(crc32)
}

/// Writes one record header; the caller appends `input` and `output`.
pub fn write_record(
    out: &mut Writer<'_>,
    group: u16,
    input: &[u8],
    output: &[u8],
) -> Result<(), VectorError> {
    out.u16(group)?;
    out.u32(u32::try_from(input.len()).map_err(|_| VectorError::OutputFull)?)?;
    out.u32(u32::try_from(output.len()).map_err(|_| VectorError::OutputFull)?)?;
    out.bytes(input)?;
    out.bytes(output)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed vectors, as every consumer reads them.
    const FILE: &[u8] = include_bytes!("../../../tests/vectors/core.gcv");

    #[test]
    fn committed_vectors_recompute_identically() {
        let f = VectorFile::parse(FILE).unwrap();
        assert!(!f.is_empty());
        let mut scratch = std::vec![0u8; 1 << 20];
        let mut groups = 0;
        let (mut a, mut b, mut c, mut d, mut e, mut cn) = test_work();
        let (n, same) = check_all(
            &f,
            &mut scratch,
            &mut Work {
                u8s: &mut a,
                u16s: &mut b,
                u32s: &mut c,
                nets: &mut d,
                nets_q: &mut e,
                camera_nets: &mut cn,
            },
            || 0,
            |r| {
                groups += 1;
                assert_eq!(r.identical, r.vectors, "group {} differs", r.group);
            },
        );
        assert_eq!(n, same);
        assert_eq!(groups, Group::ALL.len(), "every group has vectors");
    }

    #[test]
    fn int16_vectors_stay_within_their_bound() {
        let f = VectorFile::parse(FILE).unwrap();
        let mut windows = 0;
        for rec in f.records().filter(|r| r.group == Group::MlpInt16.id()) {
            assert_eq!(rec.expected[0], 0, "int16 vector refused its blobs");
            for w in rec.expected[1..].chunks(9) {
                assert_eq!(w.len(), 9);
                let q = f32::from_le_bytes([w[0], w[1], w[2], w[3]]);
                let x = f32::from_le_bytes([w[4], w[5], w[6], w[7]]);
                // NaN windows are the one case where the flag is 0
                assert_eq!(w[8] == 1, !(q.is_nan() || x.is_nan()), "{q} vs {x}");
                windows += 1;
            }
        }
        assert!(windows > 50);
        // the refused blobs of the f32 group report their error codes
        let codes: std::vec::Vec<u8> = f
            .records()
            .filter(|r| r.group == Group::MlpF32.id())
            .map(|r| r.expected[0])
            .collect();
        assert!(
            codes.contains(&5) && codes.contains(&3) && codes.contains(&4) && codes.contains(&9),
            "{codes:?}"
        );
    }

    #[test]
    fn gesture_vectors_average_ensembles_and_refuse_bad_groups() {
        let f = VectorFile::parse(FILE).unwrap();
        let recs: std::vec::Vec<_> = f
            .records()
            .filter(|r| r.group == Group::Gestures.id())
            .collect();
        let status: std::vec::Vec<u8> = recs.iter().map(|r| r.expected[0]).collect();
        // single networks f32 and int16, a bad role, ensembles of two f32 and int16, then an
        // odd count and a pair naming two roles
        assert_eq!(
            status,
            [
                0,
                0,
                recog::STATUS_RECOGNIZER,
                0,
                0,
                recog::STATUS_ENSEMBLE,
                recog::STATUS_ENSEMBLE
            ]
        );
        // frames of (event, decision, outputs): single networks n0, n1, n2 and the ensembles
        // (n0, n1), (n2, n0) see the same poses through the same gate
        let single = recs[0].expected[1..].chunks_exact(2 + 3 * 4);
        let pairs = recs[3].expected[1..].chunks_exact(2 + 2 * 4);
        assert_eq!(single.len(), pairs.len());
        let f32_at = |b: &[u8], k: usize| {
            f32::from_le_bytes([b[2 + 4 * k], b[3 + 4 * k], b[4 + 4 * k], b[5 + 4 * k]])
        };
        let mut scored = 0;
        for (s, p) in single.zip(pairs) {
            assert_eq!(s[1], p[1], "same gate decisions");
            let (o0, o1, o2) = (f32_at(s, 0), f32_at(s, 1), f32_at(s, 2));
            assert_eq!(f32_at(p, 0).to_bits(), ((0.0 + o0 + o1) / 2.0).to_bits());
            assert_eq!(f32_at(p, 1).to_bits(), ((0.0 + o2 + o0) / 2.0).to_bits());
            scored += usize::from(o0 != 0.0);
        }
        assert!(scored > 50, "{scored} frames scored");
    }

    #[test]
    fn corrupted_files_are_refused_or_detected() {
        assert_eq!(
            VectorFile::parse(b"nope").unwrap_err(),
            VectorError::BadMagic
        );
        assert_eq!(
            VectorFile::parse(&FILE[..FILE.len() - 1]).unwrap_err(),
            VectorError::Truncated
        );
        let mut v = FILE.to_vec();
        let other = VERSION + 1;
        v[4..6].copy_from_slice(&other.to_le_bytes());
        assert_eq!(
            VectorFile::parse(&v).unwrap_err(),
            VectorError::Version(other)
        );
        // one flipped bit of the last expected output byte: the checksum refuses the file
        let mut v = FILE.to_vec();
        let last = v.len() - 1;
        v[last] ^= 1;
        assert!(matches!(
            VectorFile::parse(&v).unwrap_err(),
            VectorError::Checksum { .. }
        ));
        // with the checksum made right again the file parses and the check sees the change
        let crc = file_crc(&v);
        v[HEADER_LEN - 4..HEADER_LEN].copy_from_slice(&crc.to_le_bytes());
        let f = VectorFile::parse_exact(&v).unwrap();
        let mut scratch = std::vec![0u8; 1 << 20];
        let (mut a, mut b, mut c, mut d, mut e, mut cn) = test_work();
        let mut work = Work {
            u8s: &mut a,
            u16s: &mut b,
            u32s: &mut c,
            nets: &mut d,
            nets_q: &mut e,
            camera_nets: &mut cn,
        };
        let (n, same) = check_all(&f, &mut scratch, &mut work, || 0, |_| {});
        assert_eq!(same + 1, n);
        // a window longer than the file parses (the board's RAM window); exactly is refused
        let mut longer = FILE.to_vec();
        longer.extend_from_slice(&[0xAA; 7]);
        assert!(VectorFile::parse(&longer).is_ok());
        assert_eq!(
            VectorFile::parse_exact(&longer).unwrap_err(),
            VectorError::TrailingBytes { extra: 7 }
        );
    }

    type TestWork = (
        std::vec::Vec<u8>,
        std::vec::Vec<u16>,
        std::vec::Vec<u32>,
        std::vec::Vec<recog::BoardNet>,
        std::vec::Vec<recog::BoardNetQ>,
        std::vec::Vec<recog::CameraNet>,
    );

    fn test_work() -> TestWork {
        (
            std::vec![0; WORK_U8],
            std::vec![0; WORK_U16],
            std::vec![0; WORK_U32],
            std::vec![recog::BoardNet::ZERO; recog::MAX_NETWORKS],
            std::vec![recog::BoardNetQ::ZERO; recog::MAX_NETWORKS],
            std::vec![recog::CameraNet::ZERO; recog::MAX_NETWORKS],
        )
    }

    #[test]
    fn compute_survives_garbage() {
        let mut out = std::vec![0u8; 1 << 16];
        let (mut a, mut b, mut c, mut d, mut e, mut cn) = test_work();
        let mut work = Work {
            u8s: &mut a,
            u16s: &mut b,
            u32s: &mut c,
            nets: &mut d,
            nets_q: &mut e,
            camera_nets: &mut cn,
        };
        for g in Group::ALL {
            for len in [0usize, 1, 7, 64, 300, 5000] {
                let junk: std::vec::Vec<u8> = (0..len).map(|i| (i * 37 + 11) as u8).collect();
                let _ = compute(g.id(), &junk, &mut out, &mut work);
            }
        }
        assert_eq!(
            compute(999, &[], &mut out, &mut work),
            Err(VectorError::UnknownGroup(999))
        );
    }
}
