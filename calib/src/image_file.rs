//! The one reader of image files (PNG, JPEG, BMP, PNM, TIFF; the format from the bytes) that
//! calibration and the host both use: the file is decoded whole or refused, naming it.
//!
//! A decoder that meets the end of a file early may say nothing (the JPEG decoder read a JPEG
//! cut in half without an error): a JPEG must end with its end-of-image marker `FF D9` (trailing zero
//! bytes or whitespace allowed), or it is refused as cut short. An image of 0 pixels is refused.

use std::path::Path;

/// Decodes `path`; the error names the file and the cause.
pub fn open(path: &Path) -> Result<image::DynamicImage, String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: cannot read image: {e}", path.display());
    let bytes = std::fs::read(path).map_err(|e| fail(&e))?;
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| fail(&e))?;
    let end = bytes
        .iter()
        .rposition(|&b| b != 0 && !b.is_ascii_whitespace())
        .map_or(&bytes[..0], |i| &bytes[..=i]);
    if reader.format() == Some(image::ImageFormat::Jpeg) && !end.ends_with(&[0xff, 0xd9]) {
        return Err(format!(
            "{}: the JPEG has no end-of-image marker (cut short?)",
            path.display()
        ));
    }
    let img = reader.decode().map_err(|e| fail(&e))?;
    if img.width() == 0 || img.height() == 0 {
        return Err(format!(
            "{}: the image is empty ({}x{})",
            path.display(),
            img.width(),
            img.height()
        ));
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jpeg_cut_short_is_refused_and_a_whole_one_read() {
        let dir = std::env::temp_dir().join(format!("gesticam-image-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let whole = dir.join("whole.jpg");
        image::RgbImage::from_fn(32, 16, |x, y| image::Rgb([x as u8 * 8, y as u8 * 16, 90]))
            .save(&whole)
            .unwrap();
        assert_eq!(open(&whole).unwrap().width(), 32);
        let bytes = std::fs::read(&whole).unwrap();
        let cut = dir.join("cut.jpg");
        std::fs::write(&cut, &bytes[..bytes.len() - 2]).unwrap();
        let e = open(&cut).unwrap_err();
        assert!(e.contains("cut.jpg") && e.contains("end-of-image"), "{e}");
        // padding after the marker is allowed
        let mut padded = bytes.clone();
        padded.extend_from_slice(&[0, 0, b'\n']);
        let p = dir.join("padded.jpg");
        std::fs::write(&p, padded).unwrap();
        open(&p).unwrap();
        std::fs::remove_dir_all(&dir).ok();
    }
}
