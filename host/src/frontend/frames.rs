//! Reading frames for the pipeline: a folder of images (PNG, JPEG, BMP, PNM, TIFF; sorted by
//! file name) or a
//! Y4M file (4:2:2 or 4:2:0, 8-bit; chroma upsampled vertically by repetition for 4:2:0),
//! delivered as packed YUYV. RGB images go through the BT.601 matrix of [`crate::frontend::color`]; Y4M is
//! already YUV and passes through.

use crate::frontend::color::rgb_to_yuyv;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// One decoded frame.
#[derive(Clone, Debug)]
pub struct YuyvImage {
    /// Name (the image's file name, or `frame<NNNNNN>` for Y4M).
    pub name: String,
    /// Width in pixels (even).
    pub width: u16,
    /// Height in pixels.
    pub height: u16,
    /// Packed YUYV, `2·width·height` bytes.
    pub data: Vec<u8>,
}

/// File extensions read as images (lower case): PNG, JPEG, BMP, PNM (PGM, PPM, PBM, PAM) and
/// TIFF.
pub const IMAGE_EXTENSIONS: [&str; 10] = [
    "png", "jpg", "jpeg", "bmp", "pgm", "ppm", "pbm", "pam", "tif", "tiff",
];

/// Decodes an image file to 8-bit RGB: grey, colour, palette and 16-bit images of any of the
/// [`IMAGE_EXTENSIONS`] formats are converted (16-bit channels keep their top 8 bits). An image
/// that does not decode whole — truncated, or not an image — is an error naming the file.
pub fn load_image_rgb(path: &Path) -> Result<image::RgbImage> {
    Ok(open_image(path)?.to_rgb8())
}

/// Decodes an image file to 8-bit grey levels (see [`load_image_rgb`]).
pub fn load_image_luma(path: &Path) -> Result<image::GrayImage> {
    Ok(open_image(path)?.to_luma8())
}

/// [`gesticam_calib::image_file::open`], the one image reader.
fn open_image(path: &Path) -> Result<image::DynamicImage> {
    gesticam_calib::image_file::open(path).map_err(|e| anyhow::anyhow!(e))
}

/// The image files of a folder, sorted by name. Other files (not of the
/// [`IMAGE_EXTENSIONS`]) are left out with one note naming the first and their count
/// ([`crate::notes::note`]: an error with `--strict`); sub-folders are not looked into.
pub fn image_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v = Vec::new();
    let mut other = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let p = e
            .with_context(|| format!("cannot list {}", dir.display()))?
            .path();
        let is_image = p
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
        if is_image {
            v.push(p);
        } else if !p.is_dir() {
            other.push(p);
        }
    }
    v.sort();
    other.sort();
    if v.is_empty() {
        bail!(
            "{}: no images (looked for {})",
            dir.display(),
            IMAGE_EXTENSIONS.join(", ")
        );
    }
    if let Some(first) = other.first() {
        crate::notes::note(format!(
            "{}: {} file(s) that are not images left out, first {}",
            dir.display(),
            other.len(),
            first.display()
        ))?;
    }
    Ok(v)
}

/// Decodes one image to YUYV (an odd width is an error: YUYV pairs pixels).
pub fn load_image(path: &Path) -> Result<YuyvImage> {
    let img = load_image_rgb(path)?;
    let (w, h) = img.dimensions();
    if w % 2 != 0 || w > u16::MAX as u32 || h > u16::MAX as u32 || w == 0 || h == 0 {
        bail!(
            "{}: {w}x{h} cannot be a YUYV frame (width must be even and non-zero)",
            path.display()
        );
    }
    let mut data = Vec::new();
    rgb_to_yuyv(img.as_raw(), w as usize, h as usize, &mut data);
    Ok(YuyvImage {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        width: w as u16,
        height: h as u16,
        data,
    })
}

/// A reader that counts the bytes it has delivered (so a frame cut short by the end of the
/// stream is told from the end of the stream).
struct Counting {
    inner: Box<dyn std::io::Read>,
    read: std::rc::Rc<std::cell::Cell<u64>>,
}

impl std::io::Read for Counting {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read.set(self.read.get() + n as u64);
        Ok(n)
    }
}

/// A Y4M file read frame by frame (8-bit 4:2:2 or 4:2:0), each frame delivered as packed
/// YUYV: memory stays one frame whatever the video's length. A frame cut short by the end of
/// the stream is an error.
pub struct Y4mReader {
    dec: y4m::Decoder<Counting>,
    read: std::rc::Rc<std::cell::Cell<u64>>,
    path: PathBuf,
    width: usize,
    height: usize,
    vsub: usize,
    frames: usize,
}

impl Y4mReader {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<Y4mReader> {
        let f =
            std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        Y4mReader::from_reader(Box::new(std::io::BufReader::new(f)), path)
    }

    /// Reads a Y4M stream from `r`; `path` names it in errors.
    pub fn from_reader(r: Box<dyn std::io::Read>, path: &Path) -> Result<Y4mReader> {
        let read = std::rc::Rc::new(std::cell::Cell::new(0));
        let dec = y4m::decode(Counting {
            inner: r,
            read: read.clone(),
        })
        .map_err(|e| anyhow::anyhow!("{}: not a Y4M stream: {e}", path.display()))?;
        let (w, h) = (dec.get_width(), dec.get_height());
        let vsub = match dec.get_colorspace() {
            y4m::Colorspace::C422 => 1,
            y4m::Colorspace::C420
            | y4m::Colorspace::C420jpeg
            | y4m::Colorspace::C420paldv
            | y4m::Colorspace::C420mpeg2 => 2,
            other => bail!(
                "{}: colour space {other:?} not supported (8-bit 4:2:2 or 4:2:0)",
                path.display()
            ),
        };
        if w % 2 != 0 || w == 0 || h == 0 || w > u16::MAX as usize || h > u16::MAX as usize {
            bail!("{}: {w}x{h} cannot be a YUYV frame", path.display());
        }
        Ok(Y4mReader {
            dec,
            read,
            path: path.to_path_buf(),
            width: w,
            height: h,
            vsub,
            frames: 0,
        })
    }

    /// The frame size.
    pub fn size(&self) -> (u16, u16) {
        (self.width as u16, self.height as u16)
    }

    /// Frames read so far.
    pub fn frames_read(&self) -> usize {
        self.frames
    }

    /// The next frame as packed YUYV into `out`; `false` at the end of the file. A frame cut
    /// short by the end of the file is an error naming the file and the frame.
    pub fn next_into(&mut self, out: &mut Vec<u8>) -> Result<bool> {
        let (w, h, vsub) = (self.width, self.height, self.vsub);
        let before = self.read.get();
        let frame = match self.dec.read_frame() {
            Ok(f) => f,
            // the end of the stream at a frame boundary; any byte of a next frame read means
            // that frame was cut short
            Err(y4m::Error::EOF) if self.read.get() == before => return Ok(false),
            Err(e) => bail!(
                "{}: frame {} is cut short or damaged: {e}",
                self.path.display(),
                self.frames + 1
            ),
        };
        let (yp, up, vp) = (
            frame.get_y_plane(),
            frame.get_u_plane(),
            frame.get_v_plane(),
        );
        let cw = w / 2;
        let ch = h.div_ceil(vsub);
        if yp.len() < w * h || up.len() < cw * ch || vp.len() < cw * ch {
            bail!(
                "{}: frame {} is truncated",
                self.path.display(),
                self.frames + 1
            );
        }
        out.clear();
        out.reserve(2 * w * h);
        for y in 0..h {
            let cy = y / vsub;
            for x in 0..cw {
                out.extend_from_slice(&[
                    yp[y * w + 2 * x],
                    up[cy * cw + x],
                    yp[y * w + 2 * x + 1],
                    vp[cy * cw + x],
                ]);
            }
        }
        self.frames += 1;
        Ok(true)
    }
}

/// Decodes every frame of a Y4M file (for short files; [`Y4mReader`] streams).
pub fn load_y4m(path: &Path) -> Result<Vec<YuyvImage>> {
    let mut r = Y4mReader::open(path)?;
    let (w, h) = r.size();
    let mut out = Vec::new();
    let mut data = Vec::new();
    while r.next_into(&mut data)? {
        out.push(YuyvImage {
            name: format!("frame{:06}", out.len() + 1),
            width: w,
            height: h,
            data: std::mem::take(&mut data),
        });
    }
    if out.is_empty() {
        bail!("{}: no frames", path.display());
    }
    Ok(out)
}

/// Frames from a folder of images (sorted by name) or a `.y4m` file, decoded one at a time:
/// memory stays one frame whatever the input's length. Every frame must have the first one's
/// size.
pub enum FrameSource {
    /// A folder of images.
    Images {
        /// The folder.
        dir: PathBuf,
        /// Its image files, sorted.
        files: Vec<PathBuf>,
        /// The next file's index.
        next: usize,
        /// The first frame's size, once read.
        size: Option<(u16, u16)>,
    },
    /// A Y4M stream.
    Y4m(Y4mReader),
}

impl FrameSource {
    /// Opens a folder of images or a `.y4m` file.
    pub fn open(input: &Path) -> Result<FrameSource> {
        if input.is_dir() {
            Ok(FrameSource::Images {
                dir: input.to_path_buf(),
                files: image_files(input)?,
                next: 0,
                size: None,
            })
        } else if input.extension().is_some_and(|e| e == "y4m") {
            Ok(FrameSource::Y4m(Y4mReader::open(input)?))
        } else {
            bail!(
                "{}: neither a folder of images nor a .y4m file",
                input.display()
            )
        }
    }

    /// How many frames there are, when known before reading them (a folder).
    pub fn len_hint(&self) -> Option<usize> {
        match self {
            FrameSource::Images { files, .. } => Some(files.len()),
            FrameSource::Y4m(_) => None,
        }
    }

    /// The next frame, or `None` at the end.
    pub fn next_frame(&mut self) -> Result<Option<YuyvImage>> {
        match self {
            FrameSource::Images {
                dir,
                files,
                next,
                size,
            } => {
                let Some(p) = files.get(*next) else {
                    return Ok(None);
                };
                *next += 1;
                let f = load_image(p)?;
                let first = *size.get_or_insert((f.width, f.height));
                if (f.width, f.height) != first {
                    bail!(
                        "{}: frame {} is {}x{}, the first is {}x{}",
                        dir.display(),
                        f.name,
                        f.width,
                        f.height,
                        first.0,
                        first.1
                    );
                }
                Ok(Some(f))
            }
            FrameSource::Y4m(r) => {
                let (w, h) = r.size();
                let mut data = Vec::new();
                if !r.next_into(&mut data)? {
                    return Ok(None);
                }
                Ok(Some(YuyvImage {
                    name: format!("frame{:06}", r.frames_read()),
                    width: w,
                    height: h,
                    data,
                }))
            }
        }
    }
}

/// Every frame of a folder of images or a `.y4m` file, in memory (short inputs; the stages that
/// run on videos read a [`FrameSource`]).
pub fn load_input(input: &Path) -> Result<Vec<YuyvImage>> {
    let mut src = FrameSource::open(input)?;
    let mut out = Vec::new();
    while let Some(f) = src.next_frame()? {
        out.push(f);
    }
    if out.is_empty() {
        bail!("{}: no frames", input.display());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y4m_422_and_420_become_yuyv() {
        let dir = std::env::temp_dir().join(format!("gesticam-y4m-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (cs, tag) in [("422", 1usize), ("420jpeg", 2)] {
            let p = dir.join(format!("t{cs}.y4m"));
            let (w, h) = (4usize, 2usize);
            let mut bytes = format!("YUV4MPEG2 W{w} H{h} F30:1 C{cs}\nFRAME\n").into_bytes();
            bytes.extend((0..w * h).map(|i| i as u8));
            let c = (w / 2) * (h / tag);
            bytes.extend((0..c).map(|i| 100 + i as u8));
            bytes.extend((0..c).map(|i| 200 + i as u8));
            std::fs::write(&p, &bytes).unwrap();
            let f = load_y4m(&p).unwrap();
            assert_eq!(f.len(), 1);
            assert_eq!(&f[0].data[..4], &[0, 100, 1, 200]);
            let row1 = &f[0].data[8..12];
            if tag == 1 {
                assert_eq!(row1, &[4, 102, 5, 202]);
            } else {
                assert_eq!(row1, &[4, 100, 5, 200]);
            }
            // truncated file: a clear error naming it
            std::fs::write(&p, &bytes[..bytes.len() - 3]).unwrap();
            let e = load_y4m(&p).unwrap_err().to_string();
            assert!(e.contains(&p.display().to_string()), "{e}");
            // a whole first frame and a second cut short: the second is an error, not dropped
            let header_len = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
            let mut two = bytes.clone();
            two.extend_from_slice(&bytes[header_len..bytes.len() - 5]);
            std::fs::write(&p, &two).unwrap();
            let e = load_y4m(&p).unwrap_err().to_string();
            assert!(e.contains("frame 2") && e.contains("cut short"), "{e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
