//! The one place that knows how network weights are stored: a postcard header followed by the
//! raw little-endian parameters.
//!
//! ```text
//! blob = postcard(BlobHeader) ++ data[data_len]
//! BlobHeader { magic "GCNN", version u16 (2), format u8 (0 f32, 1 int16),
//!              shapes [(inputs u32, outputs u32); 3], frac_bits [u8; 3], bound f32, data_len u32,
//!              id BlobId { kind u8, gesture u8, hand u8, member u8 }, data_crc32 u32 }
//! data (per layer, input side first): weights input-major (for each input, its O weights), then biases;
//!      f32 → f32 LE each; int16 → i16 LE weights, i32 LE biases
//! ```
//!
//! Version 2 added `id` (what the network is for: its [`Role`] and ensemble member, so a blob
//! put in another network's place is named for what it is) and `data_crc32` (CRC-32 of the
//! data bytes). Version 1 blobs (no `id`, no checksum) are still read, as
//! [`BlobId::UNSPECIFIED`].
//!
//! Guarantees: [`load_f32`] / [`load_q15`] check magic, version, format, every layer's shape
//! against the compile-time shape of the target network, the data length, the data's CRC-32
//! (version 2) and that every f32 parameter is finite, before writing anything; an error names
//! the layer and the sizes. They never panic on any bytes. [`write_f32`] / [`write_q15`]
//! produce exactly what the loaders read (golden-bytes tests both ways).

use super::Mlp;
use super::fixed::MlpQ15;
use crate::crc::crc32_update;
use crate::gestures::{Hand, Role};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Magic bytes of a network blob.
pub const MAGIC: [u8; 4] = *b"GCNN";
/// Format version of the blobs written (2: [`BlobId`] and the data's CRC-32; 1 is still read).
pub const VERSION: u16 = 2;
/// Format byte of f32 networks.
pub const FORMAT_F32: u8 = 0;
/// Format byte of int16 networks.
pub const FORMAT_Q15: u8 = 1;

/// What a network blob is for: its role in a model and its ensemble member.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BlobId {
    /// 0 unspecified (a version 1 blob, or a network outside a model), 1 a gesture's stroke,
    /// 2 preparation, 3 retraction.
    pub kind: u8,
    /// The gesture, 0-based (kind 1; else 0).
    pub gesture: u8,
    /// 0 body, 1 left hand, 2 right hand (kind 1; else 0).
    pub hand: u8,
    /// Its member of the role's ensemble, 0-based.
    pub member: u8,
}

impl BlobId {
    /// No role recorded.
    pub const UNSPECIFIED: BlobId = BlobId {
        kind: 0,
        gesture: 0,
        hand: 0,
        member: 0,
    };

    /// Member `member` of the networks of `role`.
    pub const fn of(role: Role, member: u8) -> BlobId {
        let (kind, gesture, hand) = match role {
            Role::Gesture { gesture, hand } => (
                1,
                gesture,
                match hand {
                    Hand::Body => 0,
                    Hand::Left => 1,
                    Hand::Right => 2,
                },
            ),
            Role::Preparation => (2, 0, 0),
            Role::Retraction => (3, 0, 0),
        };
        BlobId {
            kind,
            gesture,
            hand,
            member,
        }
    }
}

impl fmt::Display for BlobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            0 => return write!(f, "a network of no recorded role"),
            1 => {
                let hand = match self.hand {
                    0 => "body",
                    1 => "left hand",
                    2 => "right hand",
                    _ => "unknown hand",
                };
                write!(f, "gesture {} (0-based), {hand}", self.gesture)?
            }
            2 => write!(f, "preparation")?,
            3 => write!(f, "retraction")?,
            k => write!(f, "unknown role kind {k}")?,
        }
        write!(f, ", ensemble member {}", self.member)
    }
}

/// The postcard-encoded head of a blob (version 2; a version 1 head reads with
/// [`BlobId::UNSPECIFIED`] and no checksum).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlobHeader {
    /// [`MAGIC`].
    pub magic: [u8; 4],
    /// [`VERSION`].
    pub version: u16,
    /// [`FORMAT_F32`] or [`FORMAT_Q15`].
    pub format: u8,
    /// `(inputs, outputs)` of each layer.
    pub shapes: [(u32, u32); 3],
    /// Weight fraction bits per layer (int16 only; 0 for f32).
    pub frac_bits: [u8; 3],
    /// The fixed-point error bound (int16 only; 0 for f32).
    pub bound: f32,
    /// Bytes of parameters after the header.
    pub data_len: u32,
    /// What the network is for (version 2).
    pub id: BlobId,
    /// CRC-32 of the parameter bytes (version 2; checked on loading).
    pub data_crc32: u32,
}

/// The head of a version 1 blob.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct HeaderV1 {
    magic: [u8; 4],
    version: u16,
    format: u8,
    shapes: [(u32, u32); 3],
    frac_bits: [u8; 3],
    bound: f32,
    data_len: u32,
}

/// The start every version shares.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Prefix {
    magic: [u8; 4],
    version: u16,
}

/// Why a blob was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BlobError {
    /// The header does not decode (truncated or not a blob).
    Header,
    /// The blob does not start with [`MAGIC`].
    BadMagic,
    /// Another format version.
    Version {
        /// Version in the blob.
        found: u16,
    },
    /// Another number format (f32 blob given to the int16 loader or the reverse).
    Format {
        /// Format byte in the blob.
        found: u8,
        /// The loader's format.
        expected: u8,
    },
    /// A layer's shape differs from the network's.
    Shape {
        /// Layer index, input side first.
        layer: u8,
        /// `(inputs, outputs)` of the network type.
        expected: (u32, u32),
        /// `(inputs, outputs)` in the blob.
        found: (u32, u32),
    },
    /// The parameter bytes are not as long as the shapes say.
    DataLength {
        /// Bytes the shapes need.
        expected: u32,
        /// Bytes present.
        found: u32,
    },
    /// The parameter bytes' CRC-32 differs from the header's (damaged).
    Checksum {
        /// CRC-32 in the header.
        expected: u32,
        /// CRC-32 of the bytes present.
        found: u32,
    },
    /// A parameter of this layer is NaN or infinite.
    NonFinite {
        /// Layer index.
        layer: u8,
    },
    /// The output buffer is too small.
    OutputFull,
}

impl fmt::Display for BlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BlobError::Header => write!(f, "network blob header unreadable (truncated?)"),
            BlobError::BadMagic => write!(f, "not a gesticam network blob (bad magic)"),
            BlobError::Version { found } => {
                write!(f, "network blob version {found}, expected {VERSION}")
            }
            BlobError::Format { found, expected } => {
                write!(f, "network blob format {found}, expected {expected}")
            }
            BlobError::Shape {
                layer,
                expected,
                found,
            } => write!(
                f,
                "layer {layer} is {}x{} in the blob, the network needs {}x{}",
                found.0, found.1, expected.0, expected.1
            ),
            BlobError::DataLength { expected, found } => write!(
                f,
                "network blob holds {found} parameter bytes, the shapes need {expected}"
            ),
            BlobError::Checksum { expected, found } => write!(
                f,
                "network blob parameters have CRC-32 {found:#010x}, the header records \
                 {expected:#010x} (damaged)"
            ),
            BlobError::NonFinite { layer } => {
                write!(f, "layer {layer} of the blob has a non-finite parameter")
            }
            BlobError::OutputFull => write!(f, "output buffer too small for the blob"),
        }
    }
}

impl core::error::Error for BlobError {}

fn shapes_of<const I: usize, const H1: usize, const H2: usize>() -> [(u32, u32); 3] {
    Mlp::<I, H1, H2>::SHAPES.map(|(a, b)| (a as u32, b as u32))
}

/// Reads and checks the header (either version); returns it and the parameter bytes.
pub fn read_header(bytes: &[u8]) -> Result<(BlobHeader, &[u8]), BlobError> {
    if bytes.get(..4).is_some_and(|m| m != MAGIC) {
        return Err(BlobError::BadMagic);
    }
    let (p, _): (Prefix, &[u8]) =
        postcard::take_from_bytes(bytes).map_err(|_| BlobError::Header)?;
    if p.magic != MAGIC {
        return Err(BlobError::BadMagic);
    }
    match p.version {
        1 => {
            let (h, rest): (HeaderV1, &[u8]) =
                postcard::take_from_bytes(bytes).map_err(|_| BlobError::Header)?;
            let h = BlobHeader {
                magic: h.magic,
                version: h.version,
                format: h.format,
                shapes: h.shapes,
                frac_bits: h.frac_bits,
                bound: h.bound,
                data_len: h.data_len,
                id: BlobId::UNSPECIFIED,
                data_crc32: 0,
            };
            Ok((h, rest))
        }
        VERSION => postcard::take_from_bytes(bytes).map_err(|_| BlobError::Header),
        found => Err(BlobError::Version { found }),
    }
}

/// What the blob is for ([`BlobId::UNSPECIFIED`] for a version 1 blob), from its header.
pub fn identity(bytes: &[u8]) -> Result<BlobId, BlobError> {
    read_header(bytes).map(|(h, _)| h.id)
}

fn check<const I: usize, const H1: usize, const H2: usize>(
    h: &BlobHeader,
    data: &[u8],
    format: u8,
    wbytes: u32,
    bbytes: u32,
) -> Result<(), BlobError> {
    if h.format != format {
        return Err(BlobError::Format {
            found: h.format,
            expected: format,
        });
    }
    let want = shapes_of::<I, H1, H2>();
    for (layer, (e, f)) in want.iter().zip(&h.shapes).enumerate() {
        if e != f {
            return Err(BlobError::Shape {
                layer: layer as u8,
                expected: *e,
                found: *f,
            });
        }
    }
    let need: u32 = want.iter().map(|(i, o)| i * o * wbytes + o * bbytes).sum();
    let found = u32::try_from(data.len()).unwrap_or(u32::MAX);
    if h.data_len != need || found != need {
        return Err(BlobError::DataLength {
            expected: need,
            found: found.min(h.data_len),
        });
    }
    if h.version >= 2 {
        let crc = crate::crc::crc32(data);
        if crc != h.data_crc32 {
            return Err(BlobError::Checksum {
                expected: h.data_crc32,
                found: crc,
            });
        }
    }
    Ok(())
}

struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Cursor<'_> {
    fn take<const K: usize>(&mut self) -> [u8; K] {
        let mut a = [0u8; K];
        if let Some(s) = self.buf.get(self.pos..self.pos + K) {
            a.copy_from_slice(s);
        }
        self.pos += K;
        a
    }
}

struct Out<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Out<'_> {
    fn put(&mut self, b: &[u8]) -> Result<(), BlobError> {
        let end = self.pos + b.len();
        self.buf
            .get_mut(self.pos..end)
            .ok_or(BlobError::OutputFull)?
            .copy_from_slice(b);
        self.pos = end;
        Ok(())
    }
}

fn f32_layer<const I: usize, const O: usize>(
    c: &mut Cursor<'_>,
    w: &mut [[f32; O]; I],
    b: &mut [f32; O],
) -> bool {
    let mut ok = true;
    for x in w.iter_mut().flatten().chain(b.iter_mut()) {
        *x = f32::from_le_bytes(c.take());
        ok &= x.is_finite();
    }
    ok
}

/// Loads an f32 blob into `m` (unchanged on error).
pub fn load_f32<const I: usize, const H1: usize, const H2: usize>(
    bytes: &[u8],
    m: &mut Mlp<I, H1, H2>,
) -> Result<(), BlobError> {
    let (h, data) = read_header(bytes)?;
    check::<I, H1, H2>(&h, data, FORMAT_F32, 4, 4)?;
    // Validate finiteness before touching `m`.
    for (layer, chunk) in layer_ranges::<I, H1, H2>(4, 4).iter().enumerate() {
        let ok = data
            .get(chunk.0..chunk.1)
            .unwrap_or(&[])
            .chunks_exact(4)
            .all(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite());
        if !ok {
            return Err(BlobError::NonFinite { layer: layer as u8 });
        }
    }
    let mut c = Cursor { buf: data, pos: 0 };
    f32_layer(&mut c, &mut m.l1.weight, &mut m.l1.bias);
    f32_layer(&mut c, &mut m.l2.weight, &mut m.l2.bias);
    f32_layer(&mut c, &mut m.out.weight, &mut m.out.bias);
    Ok(())
}

fn layer_ranges<const I: usize, const H1: usize, const H2: usize>(
    wbytes: usize,
    bbytes: usize,
) -> [(usize, usize); 3] {
    let mut start = 0;
    Mlp::<I, H1, H2>::SHAPES.map(|(i, o)| {
        let end = start + i * o * wbytes + o * bbytes;
        let r = (start, end);
        start = end;
        r
    })
}

fn write_header(out: &mut [u8], h: &BlobHeader) -> Result<usize, BlobError> {
    Ok(postcard::to_slice(h, out)
        .map_err(|_| BlobError::OutputFull)?
        .len())
}

fn f32_params<const I: usize, const H1: usize, const H2: usize>(
    m: &Mlp<I, H1, H2>,
) -> impl Iterator<Item = &f32> {
    m.l1.weight
        .iter()
        .flatten()
        .chain(&m.l1.bias)
        .chain(m.l2.weight.iter().flatten())
        .chain(&m.l2.bias)
        .chain(m.out.weight.iter().flatten())
        .chain(&m.out.bias)
}

/// Writes `m` as an f32 blob for `id` into `out`; returns the blob's length.
pub fn write_f32<const I: usize, const H1: usize, const H2: usize>(
    m: &Mlp<I, H1, H2>,
    id: BlobId,
    out: &mut [u8],
) -> Result<usize, BlobError> {
    let data_crc32 = f32_params(m).fold(0, |c, x| crc32_update(c, &x.to_le_bytes()));
    let h = BlobHeader {
        magic: MAGIC,
        version: VERSION,
        format: FORMAT_F32,
        shapes: shapes_of::<I, H1, H2>(),
        frac_bits: [0; 3],
        bound: 0.0,
        data_len: (Mlp::<I, H1, H2>::BYTES) as u32,
        id,
        data_crc32,
    };
    let n = write_header(out, &h)?;
    let mut o = Out { buf: out, pos: n };
    for x in f32_params(m) {
        o.put(&x.to_le_bytes())?;
    }
    Ok(o.pos)
}

/// Bytes of the int16 parameters (what `data_len` holds for an int16 blob).
pub const fn q15_data_len(shapes: &[(usize, usize); 3]) -> usize {
    let mut n = 0;
    let mut k = 0;
    while k < 3 {
        n += shapes[k].0 * shapes[k].1 * 2 + shapes[k].1 * 4;
        k += 1;
    }
    n
}

/// Calls `put` with the int16 parameters' bytes in blob order.
fn q15_bytes<const I: usize, const H1: usize, const H2: usize, E>(
    q: &MlpQ15<I, H1, H2>,
    mut put: impl FnMut(&[u8]) -> Result<(), E>,
) -> Result<(), E> {
    for w in q.l1.weight_q.iter().flatten() {
        put(&w.to_le_bytes())?;
    }
    for b in &q.l1.bias_acc {
        put(&b.to_le_bytes())?;
    }
    for w in q.l2.weight_q.iter().flatten() {
        put(&w.to_le_bytes())?;
    }
    for b in &q.l2.bias_acc {
        put(&b.to_le_bytes())?;
    }
    for w in q.out.weight_q.iter().flatten() {
        put(&w.to_le_bytes())?;
    }
    for b in &q.out.bias_acc {
        put(&b.to_le_bytes())?;
    }
    Ok(())
}

/// Writes `q` as an int16 blob for `id` into `out`; returns the blob's length.
pub fn write_q15<const I: usize, const H1: usize, const H2: usize>(
    q: &MlpQ15<I, H1, H2>,
    id: BlobId,
    out: &mut [u8],
) -> Result<usize, BlobError> {
    let mut data_crc32 = 0;
    q15_bytes(q, |b| {
        data_crc32 = crc32_update(data_crc32, b);
        Ok::<(), BlobError>(())
    })?;
    let h = BlobHeader {
        magic: MAGIC,
        version: VERSION,
        format: FORMAT_Q15,
        shapes: shapes_of::<I, H1, H2>(),
        frac_bits: [
            q.l1.weight_frac_bits,
            q.l2.weight_frac_bits,
            q.out.weight_frac_bits,
        ],
        bound: q.bound,
        data_len: q15_data_len(&Mlp::<I, H1, H2>::SHAPES) as u32,
        id,
        data_crc32,
    };
    let n = write_header(out, &h)?;
    let mut o = Out { buf: out, pos: n };
    q15_bytes(q, |b| o.put(b))?;
    Ok(o.pos)
}

fn q_layer<const I: usize, const O: usize>(
    c: &mut Cursor<'_>,
    w: &mut [[i16; O]; I],
    b: &mut [i32; O],
) {
    for x in w.iter_mut().flatten() {
        *x = i16::from_le_bytes(c.take());
    }
    for x in b.iter_mut() {
        *x = i32::from_le_bytes(c.take());
    }
}

/// Loads an int16 blob into `q` (unchanged on error).
pub fn load_q15<const I: usize, const H1: usize, const H2: usize>(
    bytes: &[u8],
    q: &mut MlpQ15<I, H1, H2>,
) -> Result<(), BlobError> {
    let (h, data) = read_header(bytes)?;
    check::<I, H1, H2>(&h, data, FORMAT_Q15, 2, 4)?;
    if !(h.bound.is_finite() && h.bound >= 0.0) {
        return Err(BlobError::NonFinite { layer: 2 });
    }
    if let Some(layer) = h.frac_bits.iter().position(|&f| f > 30) {
        return Err(BlobError::Shape {
            layer: layer as u8,
            expected: (0, 30),
            found: (0, u32::from(h.frac_bits[layer])),
        });
    }
    let mut c = Cursor { buf: data, pos: 0 };
    q_layer(&mut c, &mut q.l1.weight_q, &mut q.l1.bias_acc);
    q_layer(&mut c, &mut q.l2.weight_q, &mut q.l2.bias_acc);
    q_layer(&mut c, &mut q.out.weight_q, &mut q.out.bias_acc);
    q.l1.weight_frac_bits = h.frac_bits[0];
    q.l2.weight_frac_bits = h.frac_bits[1];
    q.out.weight_frac_bits = h.frac_bits[2];
    q.bound = h.bound;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::fixed::quantize;
    use super::*;

    fn net() -> Mlp<3, 2, 2> {
        let mut m = Mlp::<3, 2, 2>::ZERO;
        let mut v = 0.0f32;
        for x in
            m.l1.weight
                .iter_mut()
                .flatten()
                .chain(&mut m.l1.bias)
                .chain(m.l2.weight.iter_mut().flatten())
                .chain(&mut m.l2.bias)
                .chain(m.out.weight.iter_mut().flatten())
                .chain(&mut m.out.bias)
        {
            v += 0.25;
            *x = v - 2.0;
        }
        m
    }

    const ID: BlobId = BlobId::of(
        Role::Gesture {
            gesture: 4,
            hand: Hand::Right,
        },
        1,
    );

    #[test]
    fn f32_golden_bytes_both_ways() {
        let m = net();
        let mut buf = [0u8; 256];
        let n = write_f32(&m, ID, &mut buf).unwrap();
        let params: std::vec::Vec<u8> = (0..17)
            .flat_map(|k| (0.25 * (k + 1) as f32 - 2.0).to_le_bytes())
            .collect();
        let crc = crate::crc::crc32(&params);
        // header: magic, version 2 (varint), format 0, shapes as varints, frac 0,0,0,
        // bound 0.0 (4 bytes LE), data_len 68 (varint): 17 parameters; then the id (kind 1,
        // gesture 4, hand 2, member 1) and the data's CRC-32 as a varint
        let mut golden_head = std::vec![
            b'G', b'C', b'N', b'N', 2, 0, 3, 2, 2, 2, 2, 1, 0, 0, 0, 0, 0, 0, 0, 68, 1, 4, 2, 1,
        ];
        let mut c = crc;
        loop {
            let b = (c & 0x7f) as u8;
            c >>= 7;
            if c == 0 {
                golden_head.push(b);
                break;
            }
            golden_head.push(b | 0x80);
        }
        let head = golden_head.len();
        assert_eq!(&buf[..head], &golden_head[..]);
        assert_eq!(n, head + 68);
        // first parameter: -1.75 LE
        assert_eq!(&buf[head..head + 4], &(-1.75f32).to_le_bytes());
        let mut back = Mlp::<3, 2, 2>::ZERO;
        load_f32(&buf[..n], &mut back).unwrap();
        assert_eq!(back, m);
        assert_eq!(identity(&buf[..n]), Ok(ID));
        // and reading the golden bytes gives the same network
        let mut golden = golden_head.clone();
        golden.extend(&params);
        let mut g = Mlp::<3, 2, 2>::ZERO;
        load_f32(&golden, &mut g).unwrap();
        assert_eq!(g, m);
        // a version 1 blob (no id, no checksum) still reads, as unspecified
        let mut v1 = std::vec![
            b'G', b'C', b'N', b'N', 1, 0, 3, 2, 2, 2, 2, 1, 0, 0, 0, 0, 0, 0, 0, 68
        ];
        v1.extend(&params);
        let mut g1 = Mlp::<3, 2, 2>::ZERO;
        load_f32(&v1, &mut g1).unwrap();
        assert_eq!(g1, m);
        assert_eq!(identity(&v1), Ok(BlobId::UNSPECIFIED));
    }

    #[test]
    fn a_damaged_parameter_fails_the_checksum_and_the_id_names_the_role() {
        let m = net();
        let mut buf = [0u8; 256];
        let n = write_f32(&m, ID, &mut buf).unwrap();
        let mut v = buf[..n].to_vec();
        v[n - 10] ^= 0x01;
        let mut same = Mlp::<3, 2, 2>::ZERO;
        assert!(matches!(
            load_f32(&v, &mut same),
            Err(BlobError::Checksum { .. })
        ));
        assert_eq!(same, Mlp::ZERO);
        let mut q = MlpQ15::<3, 2, 2>::ZERO;
        quantize(&m, &mut q).unwrap();
        let n = write_q15(&q, BlobId::of(Role::Retraction, 2), &mut buf).unwrap();
        let mut v = buf[..n].to_vec();
        v[n - 1] ^= 0x40;
        let mut back = MlpQ15::<3, 2, 2>::ZERO;
        assert!(matches!(
            load_q15(&v, &mut back),
            Err(BlobError::Checksum { .. })
        ));
        assert_eq!(
            std::format!("{}", identity(&buf[..n]).unwrap()),
            "retraction, ensemble member 2"
        );
        assert_eq!(
            std::format!("{ID}"),
            "gesture 4 (0-based), right hand, ensemble member 1"
        );
    }

    #[test]
    fn loaders_refuse_wrong_blobs_with_named_layers() {
        let m = net();
        let mut buf = [0u8; 256];
        let n = write_f32(&m, ID, &mut buf).unwrap();
        let blob = &buf[..n];
        let mut other = Mlp::<4, 2, 2>::ZERO;
        let e = load_f32(blob, &mut other).unwrap_err();
        assert_eq!(
            e,
            BlobError::Shape {
                layer: 0,
                expected: (4, 2),
                found: (3, 2)
            }
        );
        assert!(std::format!("{e}").contains("layer 0"));
        let mut other2 = Mlp::<3, 2, 5>::ZERO;
        assert!(matches!(
            load_f32(blob, &mut other2),
            Err(BlobError::Shape { layer: 1, .. })
        ));
        let mut v = blob.to_vec();
        v[4] = 7;
        let mut same = Mlp::<3, 2, 2>::ZERO;
        assert_eq!(
            load_f32(&v, &mut same),
            Err(BlobError::Version { found: 7 })
        );
        assert_eq!(load_f32(b"XXXX", &mut same), Err(BlobError::BadMagic));
        for cut in 0..n {
            assert!(load_f32(&blob[..cut], &mut same).is_err(), "cut {cut}");
        }
        assert_eq!(
            same,
            Mlp::ZERO,
            "a failed load leaves the network unchanged"
        );
        let mut bad = m;
        bad.out.bias[0] = f32::NAN;
        let mut nan = [0u8; 256];
        let k = write_f32(&bad, ID, &mut nan).unwrap();
        assert_eq!(
            load_f32(&nan[..k], &mut same),
            Err(BlobError::NonFinite { layer: 2 })
        );
        let mut q = MlpQ15::<3, 2, 2>::ZERO;
        assert_eq!(
            load_q15(blob, &mut q),
            Err(BlobError::Format {
                found: 0,
                expected: 1
            })
        );
        // garbage never panics
        for k in 0..200u32 {
            let junk: std::vec::Vec<u8> = (0..(k % 40)).map(|i| (i * 31 + k * 7) as u8).collect();
            let _ = load_f32(&junk, &mut same);
            let _ = load_q15(&junk, &mut q);
        }
    }

    #[test]
    fn q15_round_trip() {
        let m = net();
        let mut q = MlpQ15::<3, 2, 2>::ZERO;
        quantize(&m, &mut q).unwrap();
        let mut buf = [0u8; 256];
        let n = write_q15(&q, ID, &mut buf).unwrap();
        let mut back = MlpQ15::<3, 2, 2>::ZERO;
        load_q15(&buf[..n], &mut back).unwrap();
        assert_eq!(back, q);
        let x = [0.3, -1.0, 2.0];
        assert_eq!(back.score(&x), q.score(&x));
        assert!((q.score(&x) - m.score(&x)).abs() <= q.bound);
    }
}
