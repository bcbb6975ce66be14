//! JPEG encoding of the rendered frames (baseline JFIF, ITU-T T.81, by the `image` crate).

use image::codecs::jpeg::JpegEncoder;
use image::{ExtendedColorType, ImageEncoder, ImageError};

/// `rgb` (row-major RGB8, `width × height`) as a JPEG file of `quality` (1–100).
pub fn encode(rgb: &[u8], width: u32, height: u32, quality: u8) -> Result<Vec<u8>, ImageError> {
    // A frame compresses to roughly a tenth of its raw size at quality 85.
    let mut out = Vec::with_capacity(rgb.len() / 8);
    JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100)).write_image(
        rgb,
        width,
        height,
        ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}
