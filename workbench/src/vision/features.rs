//! ORB features (Rublee et al., ICCV 2011) of a grayscale image, through kornia-imgproc's
//! deterministic ORB (8-level pyramid, FAST + Harris, rotated 256-bit BRIEF).

use std::path::{Path, PathBuf};

use kornia_image::{Image, ImageSize};
use kornia_imgproc::features::OrbDetector;

/// Features per image of the OpenCV baseline in shared/reference/robust-estimation.md §6, so
/// that our matches are comparable with it.
pub const DEFAULT_FEATURES: usize = 3000;

/// What went wrong reading an image or computing its features.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    #[error("{path}: cannot read the image: {source}")]
    Read {
        path: PathBuf,
        source: image::ImageError,
    },
    #[error("ORB on a {width}×{height} image: {message}")]
    Orb {
        width: u32,
        height: u32,
        message: String,
    },
}

/// A grayscale image, 8 bits a pixel, row-major.
#[derive(Debug, Clone)]
pub struct Gray {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

/// Keypoint positions (pixels, x right, y down, at full resolution) and their ORB descriptors.
#[derive(Debug, Clone, Default)]
pub struct Features {
    pub xy: Vec<[f64; 2]>,
    pub descriptors: Vec<[u8; 32]>,
}

/// Reads a PNG (any colour type) as 8-bit luma (ITU-R BT.709 weights, as `image` converts).
pub fn read_gray(path: &Path) -> Result<Gray, FeatureError> {
    let img = image::open(path).map_err(|source| FeatureError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let luma = img.to_luma8();
    Ok(Gray {
        width: luma.width(),
        height: luma.height(),
        pixels: luma.into_raw(),
    })
}

/// Decodes one JPEG image (ITU-T T.81, a camera channel's message) as 8-bit luma.
pub fn jpeg_gray(bytes: &[u8]) -> Result<Gray, image::ImageError> {
    let luma = image::load_from_memory_with_format(bytes, image::ImageFormat::Jpeg)?.to_luma8();
    Ok(Gray {
        width: luma.width(),
        height: luma.height(),
        pixels: luma.into_raw(),
    })
}

/// Up to `n` ORB features of `img`.
pub fn orb(img: &Gray, n: usize) -> Result<Features, FeatureError> {
    let err = |e: &dyn std::fmt::Display| FeatureError::Orb {
        width: img.width,
        height: img.height,
        message: e.to_string(),
    };
    let size = ImageSize {
        width: img.width as usize,
        height: img.height as usize,
    };
    let image: Image<u8, 1> = Image::new(size, img.pixels.clone()).map_err(|e| err(&e))?;
    let detector = OrbDetector {
        n_keypoints: n,
        ..OrbDetector::default()
    };
    let f = detector
        .detect_and_extract_u8(&image)
        .map_err(|e| err(&e))?;
    Ok(Features {
        xy: f
            .keypoints_xy
            .iter()
            .zip(&f.octaves)
            .map(|(p, &octave)| {
                let s = f64::from(detector.downscale).powi(i32::from(octave));
                // kornia reports a level-L pixel (c, r) as (c·s, r·s); the centre of that
                // pixel lies at (c + ½)·s − ½ in full-resolution pixel-centre coordinates
                // (the pyramid levels cover the same extent), so shift by (s − 1)/2.
                let shift = 0.5 * (s - 1.0);
                [f64::from(p[0]) + shift, f64::from(p[1]) + shift]
            })
            .collect(),
        descriptors: f.descriptors,
    })
}
