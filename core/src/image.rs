//! Checked views over caller-owned pixel buffers.
//!
//! Guarantee: once [`YuyvFrame::new`], [`Plane::new`] or [`PlaneMut::new`] returns `Ok`, every
//! accessor of the view stays inside the buffer: width, height and stride were validated once,
//! and kernels that take a view never index out of bounds.
//!
//! Formats:
//! - **YUYV 4:2:2** (the camera's native format): two pixels in four bytes `Y0 U Y1 V`; the pair
//!   shares `U` and `V`. Width must be even. `stride_bytes ≥ 2·width`.
//! - **8-bit planes** (masks, probabilities) and **16-bit planes** (label maps):
//!   one element per pixel, `stride` counted in elements, `stride ≥ width`.

use core::fmt;

/// Why a buffer cannot be viewed as an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ImageError {
    /// Width or height is zero.
    Empty,
    /// YUYV needs an even width (pixels come in pairs).
    OddWidth {
        /// The width given.
        width: u16,
    },
    /// The stride is smaller than one row.
    StrideTooSmall {
        /// Stride given (bytes for YUYV, elements for planes).
        stride: usize,
        /// The smallest allowed.
        min: usize,
    },
    /// The buffer is shorter than `stride·(height−1) + row`.
    BufferTooSmall {
        /// Length given (bytes for YUYV, elements for planes).
        len: usize,
        /// Length needed.
        needed: usize,
    },
    /// Two images that must share a size do not.
    SizeMismatch {
        /// Expected `(width, height)`.
        expected: (u16, u16),
        /// Found `(width, height)`.
        found: (u16, u16),
    },
}

impl fmt::Display for ImageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ImageError::Empty => write!(f, "image has zero width or height"),
            ImageError::OddWidth { width } => {
                write!(f, "YUYV 4:2:2 needs an even width, got {width}")
            }
            ImageError::StrideTooSmall { stride, min } => {
                write!(f, "stride {stride} is smaller than a row ({min})")
            }
            ImageError::BufferTooSmall { len, needed } => {
                write!(f, "buffer holds {len} elements, the image needs {needed}")
            }
            ImageError::SizeMismatch { expected, found } => write!(
                f,
                "image is {}x{}, expected {}x{}",
                found.0, found.1, expected.0, expected.1
            ),
        }
    }
}

impl core::error::Error for ImageError {}

/// `stride·(height − 1) + row`, or `usize::MAX` when that overflows (no buffer is that long,
/// so the length check then fails as it should).
fn needed(stride: usize, height: u16, row: usize) -> usize {
    stride
        .checked_mul(height as usize - 1)
        .and_then(|n| n.checked_add(row))
        .unwrap_or(usize::MAX)
}

/// A YUYV 4:2:2 frame borrowed from the caller.
#[derive(Clone, Copy, Debug)]
pub struct YuyvFrame<'a> {
    data: &'a [u8],
    width: u16,
    height: u16,
    stride_bytes: usize,
}

impl<'a> YuyvFrame<'a> {
    /// Views `data` as a `width`x`height` YUYV frame whose rows start `stride_bytes` apart.
    pub fn new(
        data: &'a [u8],
        width: u16,
        height: u16,
        stride_bytes: usize,
    ) -> Result<Self, ImageError> {
        if width == 0 || height == 0 {
            return Err(ImageError::Empty);
        }
        if !width.is_multiple_of(2) {
            return Err(ImageError::OddWidth { width });
        }
        let row = 2 * width as usize;
        if stride_bytes < row {
            return Err(ImageError::StrideTooSmall {
                stride: stride_bytes,
                min: row,
            });
        }
        let need = needed(stride_bytes, height, row);
        if data.len() < need {
            return Err(ImageError::BufferTooSmall {
                len: data.len(),
                needed: need,
            });
        }
        Ok(YuyvFrame {
            data,
            width,
            height,
            stride_bytes,
        })
    }

    /// A tightly packed frame (`stride = 2·width`).
    pub fn packed(data: &'a [u8], width: u16, height: u16) -> Result<Self, ImageError> {
        Self::new(data, width, height, 2 * width as usize)
    }

    /// Width in pixels (even).
    pub fn width(&self) -> u16 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u16 {
        self.height
    }
    /// Row `y` as `2·width` bytes `Y0 U Y1 V …`; `None` when `y ≥ height`.
    pub fn row(&self, y: u16) -> Option<&'a [u8]> {
        if y >= self.height {
            return None;
        }
        let start = y as usize * self.stride_bytes;
        self.data.get(start..start + 2 * self.width as usize)
    }
    /// `(Y, U, V)` of pixel `(x, y)`; `None` outside the frame.
    pub fn pixel(&self, x: u16, y: u16) -> Option<(u8, u8, u8)> {
        if x >= self.width {
            return None;
        }
        let row = self.row(y)?;
        let pair = (x as usize / 2) * 4;
        let luma = row.get(2 * x as usize).copied()?;
        Some((luma, *row.get(pair + 1)?, *row.get(pair + 3)?))
    }
}

/// A read-only single-channel image (8-bit mask or probability, 16-bit labels).
#[derive(Clone, Copy, Debug)]
pub struct Plane<'a, T> {
    data: &'a [T],
    width: u16,
    height: u16,
    stride: usize,
}

/// A writable single-channel image over a caller-lent buffer.
#[derive(Debug)]
pub struct PlaneMut<'a, T> {
    data: &'a mut [T],
    width: u16,
    height: u16,
    stride: usize,
}

/// An 8-bit mask or probability image (0..=255).
pub type Mask<'a> = Plane<'a, u8>;
/// A writable 8-bit mask.
pub type MaskMut<'a> = PlaneMut<'a, u8>;
/// A 16-bit connected-component label map (0 = no label).
pub type LabelMap<'a> = Plane<'a, u16>;
/// A writable 16-bit label map.
pub type LabelMapMut<'a> = PlaneMut<'a, u16>;

fn check_plane(len: usize, width: u16, height: u16, stride: usize) -> Result<(), ImageError> {
    if width == 0 || height == 0 {
        return Err(ImageError::Empty);
    }
    if stride < width as usize {
        return Err(ImageError::StrideTooSmall {
            stride,
            min: width as usize,
        });
    }
    let need = needed(stride, height, width as usize);
    if len < need {
        return Err(ImageError::BufferTooSmall { len, needed: need });
    }
    Ok(())
}

impl<'a, T: Copy> Plane<'a, T> {
    /// Views `data` as a `width`x`height` plane whose rows start `stride` elements apart.
    pub fn new(data: &'a [T], width: u16, height: u16, stride: usize) -> Result<Self, ImageError> {
        check_plane(data.len(), width, height, stride)?;
        Ok(Plane {
            data,
            width,
            height,
            stride,
        })
    }
    /// Width in pixels.
    pub fn width(&self) -> u16 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u16 {
        self.height
    }
    /// Row `y`; `None` when `y ≥ height`.
    pub fn row(&self, y: u16) -> Option<&'a [T]> {
        if y >= self.height {
            return None;
        }
        let s = y as usize * self.stride;
        self.data.get(s..s + self.width as usize)
    }
    /// Pixel `(x, y)`; `None` outside.
    pub fn get(&self, x: u16, y: u16) -> Option<T> {
        if x >= self.width {
            return None;
        }
        self.row(y)?.get(x as usize).copied()
    }
    /// The samples viewed, rows `stride` apart.
    pub fn data(&self) -> &'a [T] {
        self.data
    }
    /// Elements from one row's start to the next's.
    pub fn stride(&self) -> usize {
        self.stride
    }
}

impl<'a, T: Copy> PlaneMut<'a, T> {
    /// Views `data` as a writable `width`x`height` plane whose rows start `stride` elements apart.
    pub fn new(
        data: &'a mut [T],
        width: u16,
        height: u16,
        stride: usize,
    ) -> Result<Self, ImageError> {
        check_plane(data.len(), width, height, stride)?;
        Ok(PlaneMut {
            data,
            width,
            height,
            stride,
        })
    }
    /// Width in pixels.
    pub fn width(&self) -> u16 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u16 {
        self.height
    }
    /// Row `y` for writing; `None` when `y ≥ height`.
    pub fn row_mut(&mut self, y: u16) -> Option<&mut [T]> {
        if y >= self.height {
            return None;
        }
        let s = y as usize * self.stride;
        let w = self.width as usize;
        self.data.get_mut(s..s + w)
    }
    /// Row `y − 1` (read-only, `None` for the first row) and row `y` (writable): what a raster
    /// scan needs.
    pub fn rows_prev_and_mut(&mut self, y: u16) -> Option<(Option<&[T]>, &mut [T])> {
        if y >= self.height {
            return None;
        }
        let w = self.width as usize;
        let s = y as usize * self.stride;
        let (before, cur) = self.data.split_at_mut(s);
        let cur = cur.get_mut(..w)?;
        let prev = if y == 0 {
            None
        } else {
            before.get(s - self.stride..s - self.stride + w)
        };
        Some((prev, cur))
    }
    /// Sets every pixel to `value`.
    pub fn fill(&mut self, value: T) {
        for y in 0..self.height {
            if let Some(r) = self.row_mut(y) {
                r.fill(value);
            }
        }
    }
    /// A read-only view of the same pixels.
    pub fn as_plane(&self) -> Plane<'_, T> {
        Plane {
            data: self.data,
            width: self.width,
            height: self.height,
            stride: self.stride,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yuyv_validates_and_reads_pairs() {
        let buf = [10u8, 100, 20, 200, 30, 101, 40, 201];
        let f = YuyvFrame::packed(&buf, 4, 1).unwrap();
        assert_eq!(f.pixel(0, 0), Some((10, 100, 200)));
        assert_eq!(f.pixel(1, 0), Some((20, 100, 200)));
        assert_eq!(f.pixel(3, 0), Some((40, 101, 201)));
        assert_eq!(f.pixel(4, 0), None);
        assert_eq!(f.pixel(0, 1), None);
        assert_eq!(
            YuyvFrame::packed(&buf, 3, 1).unwrap_err(),
            ImageError::OddWidth { width: 3 }
        );
        assert_eq!(
            YuyvFrame::packed(&buf, 4, 2).unwrap_err(),
            ImageError::BufferTooSmall { len: 8, needed: 16 }
        );
        assert_eq!(
            YuyvFrame::packed(&buf, 0, 1).unwrap_err(),
            ImageError::Empty
        );
        assert!(matches!(
            YuyvFrame::new(&buf, 4, 1, 6),
            Err(ImageError::StrideTooSmall { stride: 6, min: 8 })
        ));
    }

    #[test]
    fn planes_respect_stride() {
        let mut buf = [0u16; 12];
        let mut p = PlaneMut::new(&mut buf, 3, 3, 4).unwrap();
        p.fill(7);
        assert_eq!(p.as_plane().get(2, 2), Some(7));
        assert_eq!(p.as_plane().get(3, 0), None);
        assert_eq!(buf[3], 0, "padding is not written");
        assert!(Plane::new(&buf[..10], 3, 3, 4).is_err());
        assert!(matches!(
            Plane::new(&buf, 3, 3, usize::MAX),
            Err(ImageError::BufferTooSmall { .. })
        ));
        assert!(YuyvFrame::new(&[0u8; 8], 4, 2, usize::MAX / 2 + 7).is_err());
        assert!(Plane::new(&buf[..11], 3, 3, 4).is_ok());
    }
}
