//! Displacement fields as EXR files: one f32 (or f16) channel per quantity, `dx` and `dy`
//! required, any others (a correlation coefficient, say) carried along by name.
//!
//! EXR rows run top-down; a field's row 0 is at the bottom of its world rectangle (the
//! y-up convention of the rest of the project), so rows are flipped on the way in and out.

use std::path::{Path, PathBuf};

use exr::prelude::{
    AnyChannel, AnyChannels, FlatSamples, Image, WritableImage, read_first_flat_layer_from_file,
};

/// A field's channels as read from an EXR file, rows bottom-up.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldChannels {
    /// Columns of every channel.
    pub width: usize,
    /// Rows of every channel.
    pub height: usize,
    /// `(name, values)`; `dx` and `dy` first, then the others in the file's order.
    pub channels: Vec<(String, Vec<f32>)>,
}

impl FieldChannels {
    /// The values of the channel called `name`, where there is one.
    #[must_use]
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

/// Why an EXR file of channels could not be read or written; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ExrFieldError {
    /// The file is missing or not a readable EXR.
    #[error("{path}: cannot read EXR: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        source: exr::error::Error,
    },
    /// A required channel is not in the file.
    #[error("{path}: no channel '{name}' (found: {})", found.join(", "))]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        name: &'static str,
        /// The channels the file has, in its order.
        found: Vec<String>,
    },
    /// The encoder or the file system refused the temporary file.
    #[error("{path}: cannot write EXR: {source}")]
    Write {
        /// The file asked for.
        path: PathBuf,
        /// The encoder's error.
        source: exr::error::Error,
    },
    /// The finished temporary file could not be renamed to its final name.
    #[error("{path}: cannot write EXR: renaming {} into place: {source}", tmp.display())]
    Rename {
        /// The file asked for.
        path: PathBuf,
        /// The finished temporary file.
        tmp: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
}

fn flip_rows(values: Vec<f32>, width: usize) -> Vec<f32> {
    values
        .chunks(width.max(1))
        .rev()
        .flatten()
        .copied()
        .collect()
}

/// Channels renamed since files were first written: `(old, new)`. A file with the old
/// name reads as if written with the new one, so fields written before the rename keep
/// working (`valid` held the correlation's reason code, 0 meaning valid, which its name
/// said backwards).
const RENAMED: [(&str, &str); 1] = [("valid", "reason")];

/// Every channel of the file's first layer, rows bottom-up, in the file's order, renamed
/// channels under their new names ([`RENAMED`]).
pub fn read_all(path: &Path) -> Result<FieldChannels, ExrFieldError> {
    let image = read_first_flat_layer_from_file(path).map_err(|source| ExrFieldError::Read {
        path: path.into(),
        source,
    })?;
    let size = image.layer_data.size;
    let width = size.0;
    let channels = image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| {
            let name = c.name.to_string();
            let name = RENAMED
                .iter()
                .find(|(old, _)| *old == name)
                .map_or(name, |(_, new)| (*new).to_string());
            (
                name,
                flip_rows(c.sample_data.values_as_f32().collect(), width),
            )
        })
        .collect();
    Ok(FieldChannels {
        width,
        height: size.1,
        channels,
    })
}

/// One named channel, rows bottom-up (a depth image's `Z`, say).
pub fn read_channel(path: &Path, name: &'static str) -> Result<Vec<f32>, ExrFieldError> {
    let all = read_all(path)?;
    match all.channel(name) {
        Some(v) => Ok(v.to_vec()),
        None => Err(ExrFieldError::MissingChannel {
            path: path.into(),
            name,
            found: all.channels.iter().map(|(n, _)| n.clone()).collect(),
        }),
    }
}

/// A displacement field: `dx` and `dy` first, then the other channels.
pub fn read(path: &Path) -> Result<FieldChannels, ExrFieldError> {
    let FieldChannels {
        width,
        height,
        channels: mut named,
    } = read_all(path)?;
    let found: Vec<String> = named.iter().map(|(n, _)| n.clone()).collect();
    let mut channels = Vec::with_capacity(named.len());
    for required in ["dx", "dy"] {
        let Some(i) = named.iter().position(|(n, _)| n == required) else {
            return Err(ExrFieldError::MissingChannel {
                path: path.into(),
                name: required,
                found: found.clone(),
            });
        };
        channels.push(named.remove(i));
    }
    channels.extend(named);
    Ok(FieldChannels {
        width,
        height,
        channels,
    })
}

/// Writes f32 channels (rows bottom-up), through a temporary file renamed into place.
pub fn write(path: &Path, field: &FieldChannels) -> Result<(), ExrFieldError> {
    let list = field
        .channels
        .iter()
        .map(|(name, values)| {
            AnyChannel::new(
                name.as_str(),
                FlatSamples::F32(flip_rows(values.clone(), field.width)),
            )
        })
        .collect();
    let image = Image::from_channels((field.width, field.height), AnyChannels::sort(list));
    // Parallel compression writes blocks in the order they finish (the default line order
    // is "unspecified"), so the bytes would depend on scheduling; one thread keeps files
    // byte-identical from run to run.
    crate::atomic_file::write_with(
        path,
        |tmp| {
            image
                .write()
                .non_parallel()
                .to_file(tmp)
                .map_err(|source| ExrFieldError::Write {
                    path: path.into(),
                    source,
                })
        },
        |source| ExrFieldError::Rename {
            path: path.into(),
            tmp: crate::atomic_file::temp_path(path),
            source,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_channel_written_under_its_old_name_reads_under_its_new_one() {
        let dir = std::env::temp_dir().join(format!("dunetess-exr-old-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("old.exr");
        let field = FieldChannels {
            width: 2,
            height: 1,
            channels: vec![
                ("dx".into(), vec![0.5, 1.0]),
                ("dy".into(), vec![0.0, 0.0]),
                ("valid".into(), vec![0.0, 4.0]),
            ],
        };
        write(&path, &field).unwrap();
        let back = read(&path).unwrap();
        let names: Vec<&str> = back.channels.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["dx", "dy", "reason"]);
        assert_eq!(back.channels[2].1, [0.0, 4.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn channels_round_trip_with_rows_bottom_up() {
        let dir = std::env::temp_dir().join(format!("dunetess-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("field.exr");
        let field = FieldChannels {
            width: 3,
            height: 2,
            channels: vec![
                ("dx".into(), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
                ("dy".into(), vec![f32::NAN, -1.0, 0.5, 0.25, 8.0, 1e-3]),
                ("correlation".into(), vec![0.9, 0.8, 0.7, 0.6, 0.5, 0.4]),
            ],
        };
        write(&path, &field).unwrap();
        let back = read(&path).unwrap();
        assert_eq!((back.width, back.height), (3, 2));
        for (name, values) in &field.channels {
            let (_, got) = back.channels.iter().find(|(n, _)| n == name).unwrap();
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got), bits(values), "{name}");
        }
        assert_eq!(back.channels[0].0, "dx");
        assert_eq!(back.channels[1].0, "dy");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn missing_dy_is_an_error_naming_the_channels() {
        let dir = std::env::temp_dir().join(format!("dunetess-exr-missing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("nodx.exr");
        let field = FieldChannels {
            width: 1,
            height: 1,
            channels: vec![("dx".into(), vec![1.0])],
        };
        write(&path, &field).unwrap();
        let err = read(&path).unwrap_err().to_string();
        assert!(
            err.contains("no channel 'dy'") && err.contains("found: dx"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// Why [`read_field`] could not make a field of an EXR file.
#[derive(Debug, thiserror::Error)]
pub enum ExrFieldFileError {
    /// The file could not be read as a displacement field's channels.
    #[error(transparent)]
    Exr(#[from] ExrFieldError),
    /// A channel named as the vector is not in the file.
    #[error("{}: no channel '{name}' for the vector (found: {})", path.display(), found.join(", "))]
    VectorChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        name: String,
        /// The channels the file has, in its order.
        found: Vec<String>,
    },
    /// The channels do not make a field over `rect`.
    #[error("{path}: {source}")]
    Field {
        /// The EXR file.
        path: PathBuf,
        /// What the field's constructor refused.
        source: super::FieldError,
    },
}

/// The displacement field of an EXR file (`dx`, `dy` and any other channels) over the
/// world rectangle `rect`.
pub fn read_field(path: &Path, rect: [f32; 4]) -> Result<super::Field, ExrFieldFileError> {
    read_field_vector(path, rect, None)
}

/// [`read_field`] with the vector taken from two other named channels (`["east",
/// "north"]` of a correlation's output, say) instead of `dx` and `dy`. The field's `dx`
/// and `dy` are then those channels; the file's own `dx` and `dy` are dropped, so a
/// channel name means one thing, and every other channel is kept.
pub fn read_field_vector(
    path: &Path,
    rect: [f32; 4],
    vector: Option<&[String; 2]>,
) -> Result<super::Field, ExrFieldFileError> {
    let ch = read(path)?;
    let (width, height) = (ch.width, ch.height);
    let mut it = ch.channels.into_iter();
    let (_, mut dx) = it.next().expect("read() puts dx first");
    let (_, mut dy) = it.next().expect("read() puts dy second");
    let mut rest: Vec<(String, Vec<f32>)> = it.collect();
    if let Some(names) = vector {
        let found: Vec<String> = ["dx", "dy"]
            .into_iter()
            .map(String::from)
            .chain(rest.iter().map(|(n, _)| n.clone()))
            .collect();
        let pick = |name: &String, rest: &mut Vec<(String, Vec<f32>)>| match name.as_str() {
            "dx" => Ok(dx.clone()),
            "dy" => Ok(dy.clone()),
            _ => rest
                .iter()
                .position(|(n, _)| n == name)
                .map(|i| rest.remove(i).1)
                .ok_or_else(|| ExrFieldFileError::VectorChannel {
                    path: path.into(),
                    name: name.clone(),
                    found: found.clone(),
                }),
        };
        let x = pick(&names[0], &mut rest)?;
        let y = pick(&names[1], &mut rest)?;
        (dx, dy) = (x, y);
    }
    super::Field::new(width, height, rect, dx, dy, rest).map_err(|source| {
        ExrFieldFileError::Field {
            path: path.into(),
            source,
        }
    })
}
