//! Image comparison: how far an image (the GPU path's, usually) is from a reference (the
//! oracle's), in named metrics, with per-scene tolerances and images to look at.
//!
//! A single "differs" says nothing useful when a GPU path is checked against an oracle:
//! a rounding step in one channel, an edge moved by a pixel and a wrong colour all
//! differ. So the comparison reports, from strict to forgiving:
//!
//! - [`exact`]: pixels whose four bytes are equal;
//! - [`threshold`]: pixels whose every channel (alpha included) differs by at most t, the
//!   largest channel difference, and a histogram of per-pixel largest differences;
//! - [`tolerant`]: a pixel matches if a pixel within 1 px of it (3x3, clamped at the
//!   borders) in the other image matches within t, checked A to B and B to A, so a
//!   rasterization edge moved by one pixel passes while a missing glyph does not;
//! - [`flip()`]: NVIDIA's FLIP (LDR, Andersson et al. 2020), a perceptual error per pixel,
//!   with its mean and percentiles, and its error map as an image.
//!
//! [`compare`] runs them all into a [`Report`]; a [`Tolerance`] says which values a scene
//! accepts, each bound next to the reason for it in the scene. [`diff_image`] and
//! [`flip_image`] draw what differs; [`write_png`] writes them next to the actual image.
//!
//! Images are [`Rgba8Image`]: a small owned type (width, height, tightly packed RGBA8 rows
//! top to bottom) rather than `image::RgbaImage`, so that the framebuffer and the GL
//! read-back can hand over their bytes without depending on the `image` crate's types;
//! conversions both ways exist. All counts are integers summed in row order, so every
//! metric is deterministic for any thread count.

mod diff;
mod flip;
mod io;
mod metrics;
mod report;

pub use diff::{DiffStyle, diff_image, flip_image};
pub use flip::{DEFAULT_PIXELS_PER_DEGREE, FlipOutput, FlipStats, flip};
pub use io::{read_png, sibling_path, write_png};
pub use metrics::{ExactMatch, ThresholdStats, TolerantStats, exact, threshold, tolerant};
pub use report::{
    CompareOptions, Comparison, Direction, Report, Tolerance, ToleranceFailure, compare,
    compare_files,
};

use std::path::PathBuf;

/// An RGBA8 image: `width * height` pixels of 4 bytes, rows top to bottom, no padding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8Image {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Rgba8Image {
    /// Wraps `data`; fails if its length is not `width * height * 4`.
    pub fn new(width: u32, height: u32, data: Vec<u8>) -> Result<Self, CompareError> {
        let expected = (width as u64) * (height as u64) * 4;
        if data.len() as u64 != expected {
            return Err(CompareError::BadBuffer {
                width,
                height,
                len: data.len(),
            });
        }
        Ok(Rgba8Image {
            width,
            height,
            data,
        })
    }

    /// An image of one colour.
    #[must_use]
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> Self {
        let n = width as usize * height as usize;
        Rgba8Image {
            width,
            height,
            data: rgba.repeat(n),
        }
    }

    /// An image whose pixel (x, y) is `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> [u8; 4]) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize * 4);
        for y in 0..height {
            for x in 0..width {
                data.extend_from_slice(&f(x, y));
            }
        }
        Rgba8Image {
            width,
            height,
            data,
        }
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGBA bytes, rows top to bottom.
    #[must_use]
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The RGBA bytes, mutably; the length cannot change through a slice.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Gives the bytes back.
    #[must_use]
    pub fn into_data(self) -> Vec<u8> {
        self.data
    }

    /// The pixel at (x, y), or `None` outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        Some([
            self.data[i],
            self.data[i + 1],
            self.data[i + 2],
            self.data[i + 3],
        ])
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixel_count(&self) -> u64 {
        self.width as u64 * self.height as u64
    }

    /// The bytes of row y (y < height).
    fn row(&self, y: usize) -> &[u8] {
        let stride = self.width as usize * 4;
        &self.data[y * stride..(y + 1) * stride]
    }

    fn same_size(&self, other: &Rgba8Image) -> Result<(), CompareError> {
        if self.width == other.width && self.height == other.height {
            Ok(())
        } else {
            Err(CompareError::SizeMismatch {
                a: "image a".into(),
                b: "image b".into(),
                a_size: (self.width, self.height),
                b_size: (other.width, other.height),
            })
        }
    }
}

impl From<image::RgbaImage> for Rgba8Image {
    fn from(img: image::RgbaImage) -> Self {
        let (width, height) = img.dimensions();
        Rgba8Image {
            width,
            height,
            data: img.into_raw(),
        }
    }
}

impl From<Rgba8Image> for image::RgbaImage {
    fn from(img: Rgba8Image) -> Self {
        // The length invariant of Rgba8Image is exactly what from_raw checks.
        image::RgbaImage::from_raw(img.width, img.height, img.data)
            .expect("Rgba8Image holds width * height * 4 bytes")
    }
}

/// What can go wrong when comparing images, naming the file or image concerned.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The two images do not have the same size, so no pixel-wise metric is defined.
    #[error("{a} is {}x{} but {b} is {}x{}; images of different sizes cannot be compared", a_size.0, a_size.1, b_size.0, b_size.1)]
    SizeMismatch {
        /// The first image's name (its path, when read from a file).
        a: String,
        /// The second image's name.
        b: String,
        /// The first image's width and height.
        a_size: (u32, u32),
        /// The second image's width and height.
        b_size: (u32, u32),
    },
    /// A byte buffer whose length does not match the size it was given.
    #[error("an RGBA8 image of {width}x{height} needs {} bytes, got {len}", *width as u64 * *height as u64 * 4)]
    BadBuffer {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
        /// Bytes given.
        len: usize,
    },
    /// A FLIP viewing condition outside (0, 1000] pixels per degree (its filters grow with
    /// it; 67 is a desktop monitor).
    #[error("pixels per degree {0}: expected a number in (0, 1000]; 67.02 is FLIP's default")]
    PixelsPerDegree(f32),
    /// A file that could not be read as a PNG image.
    #[error("{}: not a readable PNG image: {source}", path.display())]
    ReadPng {
        /// The file.
        path: PathBuf,
        /// Why.
        source: image::ImageError,
    },
    /// A PNG that could not be encoded or written.
    #[error("{}: could not write the PNG image: {source}", path.display())]
    WritePng {
        /// The file.
        path: PathBuf,
        /// Why.
        source: image::ImageError,
    },
    /// A file-system error around writing (temporary file, rename).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl CompareError {
    /// Replaces the generic image names of a size mismatch with real ones (file paths).
    #[must_use]
    pub fn with_names(self, a_name: &str, b_name: &str) -> Self {
        match self {
            CompareError::SizeMismatch { a_size, b_size, .. } => CompareError::SizeMismatch {
                a: a_name.to_owned(),
                b: b_name.to_owned(),
                a_size,
                b_size,
            },
            other => other,
        }
    }
}
