//! What a viewer may show: the scene files named on its command line, read once at the
//! start. A request names a scene by its name in this list and nothing else, so no path
//! a page sends ever reaches the file system; the files a scene reads are the ones its
//! own tables name, relative to its folder.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::ViewError;
use crate::scene::Scene;

/// A scene the viewer offers.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The file's stem: what a page names it by.
    pub name: String,
    /// The scene file.
    pub path: PathBuf,
    /// Its text as read.
    pub text: String,
    /// Its table, parsed.
    pub table: toml::Table,
    /// The scene, parsed and validated.
    pub scene: Scene,
    /// Where the file's name places it in a run's time series.
    pub epoch: Option<Epoch>,
}

/// The place of a run's scene in its time series, from the names `dunetess pipeline`
/// gives them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Epoch {
    /// `surface-K`: epoch K's surface.
    Surface {
        /// K.
        epoch: u32,
    },
    /// `glyphs-K-L`: the displacement from epoch K to L.
    Glyphs {
        /// K.
        from: u32,
        /// L.
        to: u32,
    },
}

impl Epoch {
    /// The epoch a scene's name gives, if it follows the pipeline's pattern.
    #[must_use]
    pub fn of_name(name: &str) -> Option<Epoch> {
        let num = |s: &str| s.parse::<u32>().ok();
        if let Some(k) = name.strip_prefix("surface-") {
            return num(k).map(|epoch| Epoch::Surface { epoch });
        }
        let (a, b) = name.strip_prefix("glyphs-")?.split_once('-')?;
        Some(Epoch::Glyphs {
            from: num(a)?,
            to: num(b)?,
        })
    }
}

/// The scenes of one viewer, in the order a page lists them.
#[derive(Clone, Debug)]
pub struct Catalog {
    /// What the command line named.
    pub source: PathBuf,
    /// The scenes.
    pub entries: Vec<Entry>,
}

impl Catalog {
    /// The scenes of `source`: a scene file; a folder of scene files; or a run folder of
    /// `dunetess pipeline` (its scenes) or of `dunetess demo` (the scenes of its
    /// `pipeline/`). Every scene must parse: an error names the file.
    pub fn open(source: &Path) -> Result<Catalog, ViewError> {
        let io = |e: std::io::Error| ViewError::Io {
            path: source.to_path_buf(),
            source: e,
        };
        let meta = std::fs::metadata(source).map_err(io)?;
        let files = if meta.is_dir() {
            let demo = source.join("pipeline");
            let dir = if scene_files(&demo).is_ok_and(|f| !f.is_empty()) {
                demo
            } else {
                source.to_path_buf()
            };
            scene_files(&dir).map_err(|e| ViewError::Io {
                path: dir.clone(),
                source: e,
            })?
        } else {
            vec![source.to_path_buf()]
        };
        if files.is_empty() {
            return Err(ViewError::NoScenes {
                path: source.to_path_buf(),
            });
        }
        let mut entries = files
            .into_iter()
            .map(|path| {
                let text = std::fs::read_to_string(&path).map_err(|e| ViewError::Io {
                    path: path.clone(),
                    source: e,
                })?;
                let scene = Scene::parse(&text, &path)?;
                let table = text.parse::<toml::Table>().map_err(|e| ViewError::Io {
                    path: path.clone(),
                    source: std::io::Error::other(e),
                })?;
                let name = path
                    .file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                Ok(Entry {
                    epoch: Epoch::of_name(&name),
                    name,
                    path,
                    text,
                    table,
                    scene,
                })
            })
            .collect::<Result<Vec<_>, ViewError>>()?;
        // A run's scenes in time order, surfaces first; other scenes by name after them.
        entries.sort_by(|a, b| match (a.epoch, b.epoch) {
            (Some(x), Some(y)) => x.cmp(&y),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => a.name.cmp(&b.name),
        });
        Ok(Catalog {
            source: source.to_path_buf(),
            entries,
        })
    }

    /// The scene a page names.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.name == name)
    }
}

/// The `.toml` files directly in `dir`, sorted.
fn scene_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_from_the_pipeline_names() {
        assert_eq!(
            Epoch::of_name("surface-3"),
            Some(Epoch::Surface { epoch: 3 })
        );
        assert_eq!(
            Epoch::of_name("glyphs-1-12"),
            Some(Epoch::Glyphs { from: 1, to: 12 })
        );
        for name in ["surface", "surface-x", "glyphs-1", "glyphs-1-", "vortex"] {
            assert_eq!(Epoch::of_name(name), None, "{name}");
        }
        assert!(Epoch::Surface { epoch: 9 } < Epoch::Glyphs { from: 1, to: 2 });
    }
}
