//! The framebuffer: RGBA8 colour, f32 window depth and u32 object ids, bottom row first
//! (GL's lower-left origin), and its conversion to files.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::blend;
use super::fixed::Rect;

/// The largest width or height of an image, for every layer that makes one: the guard
/// band ([`super::MAX_WINDOW_COORD`]) must reach at least half a viewport beyond each
/// side, and it keeps a typo in a scene file from allocating gigabytes.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Colour, depth and id planes of `width * height` pixels, row 0 at the bottom.
///
/// The fields are private so that the planes always hold exactly `width * height`
/// pixels and the size stays within `1..=MAX_IMAGE_SIDE`: every index computed from
/// (x, y) is then in bounds. The planes can be written through the `_mut` accessors,
/// which hand out slices, never the vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    width: u32,
    height: u32,
    color: Vec<[u8; 4]>,
    depth: Vec<f32>,
    ids: Vec<u32>,
}

/// Why a framebuffer could not be made: its size, or planes that do not match it.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum FramebufferSizeError {
    /// A side is 0 or larger than [`MAX_IMAGE_SIDE`].
    #[error("framebuffer {width}x{height}: width and height must be 1..={MAX_IMAGE_SIDE}")]
    Size {
        /// The width asked for.
        width: u32,
        /// The height asked for.
        height: u32,
    },
    /// A plane given to [`Framebuffer::from_parts`] does not hold `width * height` values.
    #[error(
        "framebuffer {width}x{height} needs {} values per plane, got {color} colours, {depth} depths and {ids} ids",
        *width as u64 * *height as u64
    )]
    PlaneLength {
        /// The width given.
        width: u32,
        /// The height given.
        height: u32,
        /// Length of the colour plane given.
        color: usize,
        /// Length of the depth plane given.
        depth: usize,
        /// Length of the id plane given.
        ids: usize,
    },
}

/// Why writing a framebuffer to a file failed; each names the file.
#[derive(Debug, Error)]
pub enum FramebufferError {
    /// The PNG encoder or the file system refused the colour plane.
    #[error("cannot write PNG {path}: {source}")]
    Png {
        /// The file asked for.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: image::ImageError,
    },
    /// The EXR encoder or the file system refused the depth plane.
    #[error("cannot write EXR {path}: {source}")]
    Exr {
        /// The file asked for.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: exr::error::Error,
    },
    /// The finished temporary file could not be renamed to its final name.
    #[error("cannot move the finished file into place at {path}: {source}")]
    Rename {
        /// The file asked for.
        path: PathBuf,
        /// The file system's error.
        #[source]
        source: std::io::Error,
    },
}

impl Framebuffer {
    /// A framebuffer cleared to `clear_rgba`, depth 1.0 and id 0.
    pub fn new(
        width: u32,
        height: u32,
        clear_rgba: [u8; 4],
    ) -> Result<Framebuffer, FramebufferSizeError> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        Ok(Framebuffer {
            width,
            height,
            color: vec![clear_rgba; n],
            depth: vec![1.0; n],
            ids: vec![0; n],
        })
    }

    /// A framebuffer of planes made elsewhere (a GL read-back, say), each of
    /// `width * height` values, row 0 at the bottom.
    pub fn from_parts(
        width: u32,
        height: u32,
        color: Vec<[u8; 4]>,
        depth: Vec<f32>,
        ids: Vec<u32>,
    ) -> Result<Framebuffer, FramebufferSizeError> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        if color.len() != n || depth.len() != n || ids.len() != n {
            return Err(FramebufferSizeError::PlaneLength {
                width,
                height,
                color: color.len(),
                depth: depth.len(),
                ids: ids.len(),
            });
        }
        Ok(Framebuffer {
            width,
            height,
            color,
            depth,
            ids,
        })
    }

    /// Width in pixels, at least 1.
    #[inline]
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels, at least 1.
    #[inline]
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Straight-alpha RGBA8, row-major, row 0 at the bottom; index it with
    /// [`Framebuffer::index`].
    #[inline]
    #[must_use]
    pub fn color(&self) -> &[[u8; 4]] {
        &self.color
    }

    /// Window depth in [0, 1], cleared to 1.0 (the far plane); laid out as
    /// [`Framebuffer::color`].
    #[inline]
    #[must_use]
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Object ids, 0 for the background; laid out as [`Framebuffer::color`].
    #[inline]
    #[must_use]
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// The colour plane for writing: what the pipeline's bands and hand-drawn
    /// overlays store into.
    #[inline]
    pub fn color_mut(&mut self) -> &mut [[u8; 4]] {
        &mut self.color
    }

    /// The depth plane for writing, as [`Framebuffer::color_mut`].
    #[inline]
    pub fn depth_mut(&mut self) -> &mut [f32] {
        &mut self.depth
    }

    /// The id plane for writing, as [`Framebuffer::color_mut`].
    #[inline]
    pub fn ids_mut(&mut self) -> &mut [u32] {
        &mut self.ids
    }

    /// The three planes for writing at once (colour, depth, ids), so that they can be
    /// split into bands together.
    #[inline]
    pub fn planes_mut(&mut self) -> (&mut [[u8; 4]], &mut [f32], &mut [u32]) {
        (&mut self.color, &mut self.depth, &mut self.ids)
    }

    /// The whole framebuffer as a rectangle.
    #[inline]
    #[must_use]
    pub fn rect(&self) -> Rect {
        Rect::new(0, 0, self.width, self.height)
    }

    /// Index of pixel (x, y) in the planes.
    #[inline]
    #[must_use]
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Colour of pixel (x, y), row 0 at the bottom.
    #[inline]
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        self.color[self.index(x, y)]
    }

    /// Writes a colour to pixel (x, y), blended src-over or replacing it.
    #[inline]
    pub fn put_color(&mut self, x: u32, y: u32, rgba: [f32; 4], blend: bool) {
        let i = self.index(x, y);
        self.color[i] = blend::resolve(rgba, self.color[i], blend);
    }

    /// Flips rows so that the first row is the top one, as image files store them.
    fn top_down<T: Copy>(&self, plane: &[T]) -> Vec<T> {
        plane
            .chunks_exact(self.width as usize)
            .rev()
            .flatten()
            .copied()
            .collect()
    }

    /// Colour as RGBA8 bytes, top row first (the layout of PNG and most image APIs).
    #[must_use]
    pub fn to_rgba8_top_down(&self) -> Vec<u8> {
        self.top_down(&self.color).into_iter().flatten().collect()
    }

    /// Depth, top row first.
    #[must_use]
    pub fn depth_top_down(&self) -> Vec<f32> {
        self.top_down(&self.depth)
    }

    /// Ids, top row first.
    #[must_use]
    pub fn ids_top_down(&self) -> Vec<u32> {
        self.top_down(&self.ids)
    }

    /// Writes the colour plane as an RGBA8 PNG, top row first. The file appears whole or
    /// not at all: it is written beside `path` and renamed.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), FramebufferError> {
        let path = path.as_ref();
        write_atomically(path, |tmp| {
            let png = self
                .png_bytes(false)
                .map_err(|source| FramebufferError::Png {
                    path: path.to_path_buf(),
                    source,
                })?;
            std::fs::write(tmp, png).map_err(|source| FramebufferError::Png {
                path: path.to_path_buf(),
                source: image::ImageError::IoError(source),
            })
        })
    }

    /// The colour plane as the bytes of an RGBA8 PNG, top row first: the bytes
    /// [`Framebuffer::write_png`] writes, or with `fast` the same pixels compressed less
    /// ([`encode_png`]).
    pub fn png_bytes(&self, fast: bool) -> Result<Vec<u8>, image::ImageError> {
        encode_png(&self.to_rgba8_top_down(), self.width, self.height, fast)
    }

    /// Writes the depth plane as a single-channel f32 EXR (channel "Z"), top row first,
    /// through a temporary file as [`Framebuffer::write_png`].
    pub fn write_depth_exr(&self, path: impl AsRef<Path>) -> Result<(), FramebufferError> {
        use exr::prelude::*;
        let path = path.as_ref();
        let size = (self.width as usize, self.height as usize);
        let z = AnyChannel::new("Z", FlatSamples::F32(self.depth_top_down()));
        let layer = Layer::new(
            size,
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![z])),
        );
        // One thread: parallel compression may lay the chunks out in another order on
        // every run, and the file must be the same bytes (field::exr writes alike).
        write_atomically(path, |tmp| {
            Image::from_layer(layer)
                .write()
                .non_parallel()
                .to_file(tmp)
                .map_err(|source| FramebufferError::Exr {
                    path: path.to_path_buf(),
                    source,
                })
        })
    }
}

fn check_size(width: u32, height: u32) -> Result<(), FramebufferSizeError> {
    if (1..=MAX_IMAGE_SIDE).contains(&width) && (1..=MAX_IMAGE_SIDE).contains(&height) {
        Ok(())
    } else {
        Err(FramebufferSizeError::Size { width, height })
    }
}

/// Writes through [`crate::atomic_file`], a failed rename reported on `path`.
/// RGBA8 pixels, top row first, as PNG bytes: with `fast`, compressed less (for
/// previews, where encoding time counts more than size); otherwise the bytes every PNG
/// of the project is written with.
pub fn encode_png(
    rgba: &[u8],
    width: u32,
    height: u32,
    fast: bool,
) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut out = Vec::new();
    let encoder = if fast {
        PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub)
    } else {
        PngEncoder::new(&mut out)
    };
    encoder.write_image(rgba, width, height, image::ExtendedColorType::Rgba8)?;
    Ok(out)
}

fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), FramebufferError>,
) -> Result<(), FramebufferError> {
    crate::atomic_file::write_with(path, write, |source| FramebufferError::Rename {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn a_depth_exr_is_the_same_bytes_on_every_write() {
        let mut fb = Framebuffer::new(640, 480, [0; 4]).unwrap();
        for (i, d) in fb.depth_mut().iter_mut().enumerate() {
            // Varied enough that the compressed chunks differ in size.
            *d = ((i * 2_654_435_761) % 1_000_003) as f32 / 1_000_003.0;
        }
        let dir = std::env::temp_dir().join(format!("dunetess-exr-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let first: Vec<u8> = {
            fb.write_depth_exr(dir.join("a.exr")).unwrap();
            fs::read(dir.join("a.exr")).unwrap()
        };
        for k in 0..4 {
            let p = dir.join(format!("b{k}.exr"));
            fb.write_depth_exr(&p).unwrap();
            assert!(fs::read(&p).unwrap() == first, "write {k} differs");
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn sizes_outside_one_to_the_largest_side_are_refused() {
        for (w, h) in [
            (0, 1),
            (1, 0),
            (MAX_IMAGE_SIDE + 1, 1),
            (1, MAX_IMAGE_SIDE + 1),
        ] {
            assert_eq!(
                Framebuffer::new(w, h, [0; 4]),
                Err(FramebufferSizeError::Size {
                    width: w,
                    height: h
                })
            );
        }
        let fb = Framebuffer::new(3, 2, [1, 2, 3, 4]).unwrap();
        assert_eq!((fb.width(), fb.height(), fb.color().len()), (3, 2, 6));
    }

    #[test]
    fn parts_must_hold_one_value_per_pixel() {
        let ok = Framebuffer::from_parts(2, 1, vec![[9; 4]; 2], vec![0.5; 2], vec![7; 2]);
        assert_eq!(ok.unwrap().ids(), &[7, 7]);
        let short = Framebuffer::from_parts(2, 1, vec![[9; 4]; 2], vec![0.5; 1], vec![7; 2]);
        let err = short.unwrap_err();
        assert_eq!(
            err,
            FramebufferSizeError::PlaneLength {
                width: 2,
                height: 1,
                color: 2,
                depth: 1,
                ids: 2
            }
        );
        assert!(
            err.to_string().contains("needs 2 values per plane"),
            "{err}"
        );
    }
}
