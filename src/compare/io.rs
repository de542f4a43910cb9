//! PNG in and out. Writing goes through a temporary file and a rename, so a failed or
//! interrupted run never leaves a partial image where a test or a user expects one.

use std::path::{Path, PathBuf};

use super::{CompareError, Rgba8Image};

/// Reads a PNG of any colour type and bit depth as RGBA8 (16-bit channels are rounded to
/// 8 bits, grey is expanded, a missing alpha is opaque).
pub fn read_png(path: &Path) -> Result<Rgba8Image, CompareError> {
    let err = |source| CompareError::ReadPng {
        path: path.to_owned(),
        source,
    };
    let reader = image::ImageReader::open(path)
        .map_err(|e| err(image::ImageError::IoError(e)))?
        .with_guessed_format()
        .map_err(|e| err(image::ImageError::IoError(e)))?;
    let img = reader.decode().map_err(err)?;
    Ok(img.into_rgba8().into())
}

/// Writes `img` as an RGBA8 PNG at `path`, atomically (temporary file, then rename).
pub fn write_png(path: &Path, img: &Rgba8Image) -> Result<(), CompareError> {
    crate::atomic_file::write_with(
        path,
        |tmp| {
            image::save_buffer_with_format(
                tmp,
                img.data(),
                img.width(),
                img.height(),
                image::ExtendedColorType::Rgba8,
                image::ImageFormat::Png,
            )
            .map_err(|source| CompareError::WritePng {
                path: path.to_owned(),
                source,
            })
        },
        |source| CompareError::Io {
            path: path.to_owned(),
            source,
        },
    )
}

/// The path of an image that belongs to `actual`, next to it: `out/frame.png` with tag
/// `diff` gives `out/frame.diff.png`. Keeps the artefacts of one comparison together.
#[must_use]
pub fn sibling_path(actual: &Path, tag: &str) -> PathBuf {
    let stem = actual.file_stem().unwrap_or_default().to_string_lossy();
    actual.with_file_name(format!("{stem}.{tag}.png"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_sibling_path_keeps_directory() {
        assert_eq!(
            sibling_path(Path::new("out/frame.png"), "diff"),
            PathBuf::from("out/frame.diff.png")
        );
    }
}
