//! Streamed pipeline sequences (`.gcs`): a whole rendered stereo sequence through the whole
//! pipeline with a whole trained model, too long for the vector file and for the board's
//! memory, checked frame by frame as it is read.
//!
//! A `.gcs` file (little-endian):
//!
//! | field | bytes |
//! |---|---|
//! | [`MAGIC`] | 4 |
//! | [`VERSION`] u16, 0 u16 | 4 |
//! | header length `h` u32, the header: a `pipeline` vector's input up to its frames ([`super::pipeline::encode_pipeline_header`], which states the frame count `n`) | 4 + `h` |
//! | per frame: the left then the right YUYV frame, record length `k` u32, the frame's output record (a `pipeline` vector's per-frame record) | `4·w·h` + 4 + `k` |
//! | [`END`], `n` u32 | 8 |
//! | status length `s` u32, the two status bytes a `pipeline` vector writes first | 4 + `s` |
//!
//! [`run`] drives the pipeline over frames it is handed and hands back each frame's record:
//! the host writes a file with it; [`check`] reads a file through a [`Source`] (a disk file,
//! semihosting reads on the emulated board), recomputes every record and compares it byte for
//! byte, holding one stereo frame at a time.

use super::pipeline::{self, BoardPipeline};
use super::tracker;
use super::{Reader, VectorError, Work, Writer};

/// First bytes of a `.gcs` file.
pub const MAGIC: [u8; 4] = *b"GCSQ";
/// Last record's tag.
pub const END: [u8; 4] = *b"GCSE";
/// Format version.
pub const VERSION: u16 = 1;
/// Most bytes of one frame's output record.
pub const MAX_RECORD: usize = 4096;

/// One stereo frame in, its record out: what [`run`] asks of its caller.
pub trait Stream {
    /// Fills `frame` with the next stereo frame, the left then the right YUYV image.
    fn next_frame(&mut self, frame: &mut [u8]) -> Result<(), VectorError>;
    /// Takes frame `index`'s output record and the gesture it announced, if any.
    fn record(&mut self, index: u32, record: &[u8], event: Option<u8>) -> Result<(), VectorError>;
}

struct Streamed<'s, 'b, S> {
    stream: &'s mut S,
    frame: &'b mut [u8],
    out: &'b mut [u8],
}

impl<S: Stream> pipeline::Frames for Streamed<'_, '_, S> {
    fn run(
        &mut self,
        pipeline: &mut BoardPipeline<'_>,
        frames: u32,
        (width, height): (u16, u16),
        _r: &mut Reader<'_>,
        _w: &mut Writer<'_>,
    ) -> Result<u32, VectorError> {
        let len = 4 * usize::from(width) * usize::from(height);
        let frame = self.frame.get_mut(..len).ok_or(VectorError::WorkTooSmall)?;
        for i in 0..frames {
            self.stream.next_frame(frame)?;
            let (left, right) = tracker::next_pair(&mut Reader::new(frame), (width, height))?;
            let mut w = Writer::new(self.out);
            let event = pipeline::push_frame(pipeline, &left, &right, &mut w)?;
            self.stream.record(i, w.written(), event)?;
        }
        Ok(frames)
    }
}

/// What [`run`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ran {
    /// Bytes of the status record written into `status`.
    pub status_len: usize,
    /// Stereo frames run (0 when the status reports a refusal).
    pub frames: u32,
}

/// Runs the pipeline `header` describes ([`super::pipeline::encode_pipeline_header`]) over the
/// frames `stream` supplies, on `work`; `frame` holds one stereo frame (`4·w·h` bytes), `out`
/// one record (up to [`MAX_RECORD`]), `status` the status record (2 bytes).
pub fn run(
    header: &[u8],
    work: &mut Work<'_>,
    frame: &mut [u8],
    out: &mut [u8],
    status: &mut [u8],
    stream: &mut impl Stream,
) -> Result<Ran, VectorError> {
    let mut r = Reader::new(header);
    let mut w = Writer::new(status);
    let mut s = Streamed { stream, frame, out };
    let frames = pipeline::drive(&mut r, &mut w, work, &mut s)?;
    if !r.is_empty() {
        return Err(VectorError::BadInput);
    }
    Ok(Ran {
        status_len: w.len(),
        frames,
    })
}

/// Bytes of a `.gcs` file, read in order.
pub trait Source {
    /// Fills `buf` with the next `buf.len()` bytes; [`VectorError::Truncated`] at the end.
    fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), VectorError>;
}

/// Reads a little-endian `u32`.
fn read_u32(src: &mut impl Source) -> Result<u32, VectorError> {
    let mut b = [0u8; 4];
    src.read_exact(&mut b)?;
    Ok(u32::from_le_bytes(b))
}

/// Reads a length-prefixed field into `buf`; returns its length.
fn read_field(src: &mut impl Source, buf: &mut [u8]) -> Result<usize, VectorError> {
    let n = read_u32(src)? as usize;
    let b = buf.get_mut(..n).ok_or(VectorError::WorkTooSmall)?;
    src.read_exact(b)?;
    Ok(n)
}

/// Memory [`check`] works in, lent by the caller.
#[derive(Debug)]
pub struct CheckBuffers<'a> {
    /// The header (the model's networks are most of it: 1.2 MB for 42 networks).
    pub header: &'a mut [u8],
    /// One stereo frame, `4·w·h` bytes.
    pub frame: &'a mut [u8],
    /// One computed record, [`MAX_RECORD`] bytes.
    pub out: &'a mut [u8],
    /// One stored record, [`MAX_RECORD`] bytes.
    pub expected: &'a mut [u8],
}

/// What [`check`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Checked {
    /// Stereo frames in the file.
    pub frames: u32,
    /// Frames whose record is identical to the stored one.
    pub identical: u32,
    /// The first frame whose record differs.
    pub first_mismatch: Option<u32>,
    /// True when the status record is identical.
    pub status_identical: bool,
    /// Gestures announced.
    pub events: u32,
    /// Clock readings spent in the pipeline (between a frame's arrival and its record).
    pub clock: u64,
}

impl Checked {
    /// True when the status and every frame's record are identical.
    pub fn all_identical(&self) -> bool {
        self.status_identical && self.identical == self.frames
    }
}

struct Checker<'s, 'b, S, C> {
    src: &'s mut S,
    expected: &'b mut [u8],
    clock: C,
    started: u64,
    report: Checked,
}

impl<S: Source, C: FnMut() -> u64> Stream for Checker<'_, '_, S, C> {
    fn next_frame(&mut self, frame: &mut [u8]) -> Result<(), VectorError> {
        self.src.read_exact(frame)?;
        self.started = (self.clock)();
        Ok(())
    }
    fn record(&mut self, index: u32, record: &[u8], event: Option<u8>) -> Result<(), VectorError> {
        let spent = (self.clock)().wrapping_sub(self.started);
        self.report.clock = self.report.clock.wrapping_add(spent);
        let n = read_field(self.src, self.expected)?;
        if self.expected.get(..n) == Some(record) {
            self.report.identical += 1;
        } else if self.report.first_mismatch.is_none() {
            self.report.first_mismatch = Some(index);
        }
        self.report.events += u32::from(event.is_some());
        Ok(())
    }
}

/// Reads a `.gcs` file from `src`, recomputes every frame's record with the pipeline its
/// header describes and compares each with the stored one. `clock` is read around each
/// frame's computation (not around reading it). Errors are for a file that cannot be read as
/// a sequence; differences are in the report.
pub fn check(
    src: &mut impl Source,
    bufs: CheckBuffers<'_>,
    work: &mut Work<'_>,
    clock: impl FnMut() -> u64,
) -> Result<Checked, VectorError> {
    let mut head = [0u8; 8];
    src.read_exact(&mut head)?;
    if head[..4] != MAGIC {
        return Err(VectorError::BadMagic);
    }
    let version = u16::from_le_bytes([head[4], head[5]]);
    if version != VERSION {
        return Err(VectorError::Version(version));
    }
    let h = read_field(src, bufs.header)?;
    let mut status = [0u8; 2];
    let mut c = Checker {
        src,
        expected: bufs.expected,
        clock,
        started: 0,
        report: Checked::default(),
    };
    let header = bufs.header.get(..h).unwrap_or(&[]);
    let ran = run(header, work, bufs.frame, bufs.out, &mut status, &mut c)?;
    let mut report = c.report;
    report.frames = ran.frames;
    let mut end = [0u8; 4];
    src.read_exact(&mut end)?;
    if end != END || read_u32(src)? != ran.frames {
        return Err(VectorError::BadInput);
    }
    let mut stored_status = [0u8; 2];
    let s = read_field(src, &mut stored_status)?;
    report.status_identical = status.get(..ran.status_len) == stored_status.get(..s);
    Ok(report)
}

/// Writes the start of a `.gcs` file through `put` (which appends bytes): the magic, the
/// version and the header. Then, per frame, the stereo frame's bytes and [`write_record`];
/// then [`write_end`].
pub fn write_start(
    put: &mut impl FnMut(&[u8]) -> Result<(), VectorError>,
    header: &[u8],
) -> Result<(), VectorError> {
    put(&MAGIC)?;
    put(&VERSION.to_le_bytes())?;
    put(&[0, 0])?;
    put_field(put, header)
}

/// Appends one frame's record (after the frame's bytes).
pub fn write_record(
    put: &mut impl FnMut(&[u8]) -> Result<(), VectorError>,
    record: &[u8],
) -> Result<(), VectorError> {
    put_field(put, record)
}

/// Appends the end tag, the frame count and the status record.
pub fn write_end(
    put: &mut impl FnMut(&[u8]) -> Result<(), VectorError>,
    frames: u32,
    status: &[u8],
) -> Result<(), VectorError> {
    put(&END)?;
    put(&frames.to_le_bytes())?;
    put_field(put, status)
}

fn put_field(
    put: &mut impl FnMut(&[u8]) -> Result<(), VectorError>,
    b: &[u8],
) -> Result<(), VectorError> {
    let n = u32::try_from(b.len()).map_err(|_| VectorError::BadInput)?;
    put(&n.to_le_bytes())?;
    put(b)
}
