//! The files of a synthetic survey, all in one folder:
//!
//! - `epoch-K.laz` (or `.xyz`), K from 1: the points in the spec's CRS. LAZ: LAS 1.2,
//!   point format 0, scale 0.001 m with the spec's origin as the offset, every point of
//!   class 2 (ground, spikes too: a survey does not know its spikes), the survey line in
//!   the point source id, and the CRS as a GeoTIFF key directory
//!   (ProjectedCSTypeGeoKey), which [`crate::terrain::las`] reads back as `EPSG:N`. XYZ:
//!   `x y z` with millimetres, after a `#` line naming the CRS.
//! - `displacement-K-L.exr` for consecutive epochs: the true displacement from epoch K
//!   to L ([`super::Truth::displacement`]) in channels `dx`, `dy` (metres, NaN on flat
//!   seabed) and `amplitude` (the summed large-dune amplitude, metres), one value per
//!   `truth_cell` cell over the extent in the local frame (x, y minus the spec's
//!   origin), row 0 at the south edge (see [`crate::field`]).
//! - `truth.json`: the spec, the CRS and origin, the floor and trains with their
//!   migration vectors, each epoch's plan summary and point and spike counts, and the
//!   fields' rectangles. The spec alone rebuilds the [`super::Truth`].
//!
//! Every file is first written under a hidden temporary name and renamed into place only
//! once all of them are written, so a failure leaves no partial output behind.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use las::point::Classification;
use serde_json::json;

use super::{SEABED_CLASS, Survey, SynthError, Truth, spec::crs_code};
use crate::field::dem::{Dem, GeoTransform};
use crate::field::{Field, FieldChannels, exr};

/// The point-file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Compressed LAS.
    Laz,
    /// ASCII `x y z`.
    Xyz,
}

impl Format {
    /// The file extension.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Format::Laz => "laz",
            Format::Xyz => "xyz",
        }
    }
}

/// The point resolution of the LAZ files, metres.
const SCALE: f64 = 0.001;

/// The true displacement from epoch `a` to `b` on a grid of `cell`-metre cells over the
/// extent (local frame), with its `amplitude` channel; see the module docs.
pub fn displacement_field(
    truth: &Truth,
    a: usize,
    b: usize,
    cell: f64,
) -> Result<Field, crate::field::FieldError> {
    let [w, h] = truth.extent;
    let (nx, ny) = ((w / cell).ceil() as usize, (h / cell).ceil() as usize);
    let mid = 0.5 * (truth.time_of(a) + truth.time_of(b));
    let n = nx * ny;
    let (mut dx, mut dy, mut amp) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::new());
    for j in 0..ny {
        for i in 0..nx {
            let x = (i as f64 + 0.5) * w / nx as f64;
            let y = (j as f64 + 0.5) * h / ny as f64;
            let [u, v] = truth.displacement(a, b, x, y);
            dx.push(u as f32);
            dy.push(v as f32);
            amp.push(truth.amplitudes(mid, x, y).iter().sum::<f64>() as f32);
        }
    }
    Field::new(
        nx,
        ny,
        [0.0, 0.0, w as f32, h as f32],
        dx,
        dy,
        vec![("amplitude".into(), amp)],
    )
}

/// Files written so far under temporary names: renamed into place by [`Staged::commit`],
/// removed if dropped before.
struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
    committed: bool,
}

impl Staged {
    fn temp(dir: &Path, name: &str) -> PathBuf {
        crate::atomic_file::temp_path(&dir.join(name))
    }

    fn commit(mut self) -> Result<Vec<PathBuf>, SynthError> {
        for (tmp, path) in &self.files {
            std::fs::rename(tmp, path).map_err(|source| SynthError::Io {
                path: path.clone(),
                source,
            })?;
        }
        self.committed = true;
        Ok(self.files.iter().map(|(_, p)| p.clone()).collect())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            for (tmp, _) in &self.files {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}

/// Writes `survey` into `dir` (created if missing) as the module docs say; returns the
/// files written, points first, then the fields, then `truth.json`.
pub fn write_survey(
    survey: &Survey,
    dir: &Path,
    format: Format,
) -> Result<Vec<PathBuf>, SynthError> {
    std::fs::create_dir_all(dir).map_err(|source| SynthError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut staged = Staged {
        files: Vec::new(),
        committed: false,
    };
    let mut epochs = Vec::new();
    for (e, epoch) in survey.epochs.iter().enumerate() {
        let name = format!("epoch-{}.{}", e + 1, format.extension());
        let path = dir.join(&name);
        let tmp = Staged::temp(dir, &name);
        staged.files.push((tmp.clone(), path.clone()));
        match format {
            Format::Laz => write_laz(survey, e, &tmp, &path)?,
            Format::Xyz => write_xyz(survey, e, &tmp, &path)?,
        }
        let p = &epoch.plan;
        epochs.push(json!({
            "epoch": e + 1,
            "file": name,
            "points": epoch.cloud.len(),
            "spikes": epoch.spikes(),
            "lines": p.lines.len(),
            "line_spacing": p.line_spacing,
            "ping_spacing": p.ping_spacing,
            "beams": p.beams,
            "missing_lines": p.lines.iter().enumerate().filter(|(_, l)| l.missing).map(|(i, _)| i).collect::<Vec<_>>(),
            "partial_lines": p.lines.iter().enumerate().filter_map(|(i, l)| l.gap.map(|g| json!({"line": i, "along": g}))).collect::<Vec<_>>(),
            "holes": p.holes,
        }));
    }
    let cell = survey.spec.truth_cell;
    let mut fields = Vec::new();
    for a in 0..survey.epochs.len().saturating_sub(1) {
        let name = format!("displacement-{}-{}.exr", a + 1, a + 2);
        let path = dir.join(&name);
        let field = displacement_field(&survey.truth, a, a + 1, cell).map_err(|source| {
            SynthError::Field {
                path: path.clone(),
                source,
            }
        })?;
        // exr::write renames its own temporary file; it writes to a staging name here so
        // that the final name appears only with the others.
        let tmp = Staged::temp(dir, &name).with_extension("exr");
        staged.files.push((tmp.clone(), path.clone()));
        let mut channels = vec![
            ("dx".to_string(), field.dx().to_vec()),
            ("dy".to_string(), field.dy().to_vec()),
        ];
        channels.extend(field.channels().iter().cloned());
        exr::write(
            &tmp,
            &FieldChannels {
                width: field.width(),
                height: field.height(),
                channels,
            },
        )?;
        fields.push(json!({
            "from": a + 1,
            "to": a + 2,
            "file": name,
            "rect": field.rect(),
            "width": field.width(),
            "height": field.height(),
            "channels": ["dx", "dy", "amplitude"],
        }));
    }
    // The noise-free seabed of every epoch, for checking fits and DEMs against.
    let mut truth_dems = Vec::new();
    for e in 0..survey.epochs.len() {
        let name = format!("truth-{}.tif", e + 1);
        let path = dir.join(&name);
        let tmp = Staged::temp(dir, &name).with_extension("tif");
        staged.files.push((tmp.clone(), path.clone()));
        truth_dem(survey, e)
            .map_err(|source| SynthError::TruthGrid {
                path: path.clone(),
                source,
            })?
            .write_geotiff(&tmp)?;
        truth_dems.push(json!({"epoch": e + 1, "file": name, "cell": cell}));
    }
    let truth = json!({
        "generator": "dunetess synth",
        "frame": "local: x, y in metres from `origin`, z the height in metres (negative below sea level)",
        "crs": super::spec_crs(&survey.spec),
        "origin": survey.spec.origin,
        "extent": survey.spec.extent,
        "class": SEABED_CLASS,
        "spec": survey.spec,
        "floor": survey.truth.floor,
        "trains": survey.truth.trains,
        "displacement_truth": "the energy-weighted migration of the large trains: sum A_t^2 m_t / sum A_t^2 per epoch, A_t a large train's local amplitude at the mid epoch; NaN where sum A_t < 1 m",
        "epochs": epochs,
        "displacement": fields,
        "heights": truth_dems,
    });
    let path = dir.join("truth.json");
    let tmp = Staged::temp(dir, "truth.json");
    staged.files.push((tmp.clone(), path.clone()));
    let text = serde_json::to_string_pretty(&truth).map_err(|e| SynthError::Io {
        path: path.clone(),
        source: e.into(),
    })?;
    std::fs::write(&tmp, text + "\n").map_err(|source| SynthError::Io { path, source })?;
    staged.commit()
}

/// The true heights of epoch `e` at the centres of `truth_cell` cells over the extent,
/// georeferenced in the spec's CRS.
fn truth_dem(survey: &Survey, e: usize) -> Result<Dem, crate::field::GridError> {
    let spec = &survey.spec;
    let cell = spec.truth_cell;
    let w = (spec.extent[0] / cell).ceil().max(1.0) as usize;
    let h = (spec.extent[1] / cell).ceil().max(1.0) as usize;
    let mut values = Vec::with_capacity(w * h);
    for row in 0..h {
        // Row 0 is the north edge.
        let y = spec.extent[1] - (row as f64 + 0.5) * cell;
        for col in 0..w {
            let x = (col as f64 + 0.5) * cell;
            values.push(survey.truth.height(e, x, y) as f32);
        }
    }
    let geo = GeoTransform {
        left: spec.origin[0],
        top: spec.origin[1] + spec.extent[1],
        cell_width: cell,
        cell_height: cell,
    };
    Dem::new(w, h, values, geo, Some(super::spec_crs(spec)))
}

/// The GeoTIFF key directory of a projected CRS with EPSG code `code`: model type
/// projected (1024 = 1), raster type pixel-is-area (1025 = 1), ProjectedCSTypeGeoKey
/// (3072 = code), as u16 words, keys in ascending order.
fn geokeys(code: u16) -> Vec<u8> {
    let words: [u16; 16] = [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, code];
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn write_laz(survey: &Survey, e: usize, tmp: &Path, path: &Path) -> Result<(), SynthError> {
    let las_err = |source| SynthError::Las {
        path: path.to_path_buf(),
        source,
    };
    let io_err = |source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    };
    let spec = &survey.spec;
    let epoch = &survey.epochs[e];
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).map_err(las_err)?;
    b.point_format.is_compressed = true;
    b.generating_software = "dunetess synth".into();
    b.system_identifier = "synthetic multibeam".into();
    // The survey date, where the spec dates its epochs (the las crate's own default
    // would be today's, which no two runs share).
    b.date = spec.parsed_dates().ok().and_then(|d| d.get(e).copied());
    let t = |offset| las::Transform {
        scale: SCALE,
        offset,
    };
    b.transforms = las::Vector {
        x: t(spec.origin[0]),
        y: t(spec.origin[1]),
        z: t(0.0),
    };
    if let Some(code) = crs_code(&spec.crs) {
        b.vlrs.push(las::Vlr {
            user_id: "LASF_Projection".into(),
            record_id: 34735,
            description: "GeoKeyDirectoryTag".into(),
            data: geokeys(code),
        });
    }
    let header = b.into_header().map_err(las_err)?;
    let file = File::create(tmp).map_err(io_err)?;
    let mut w = las::Writer::new(BufWriter::new(file), header).map_err(las_err)?;
    for (p, &line) in epoch.cloud.absolute_points().zip(&epoch.line) {
        w.write_point(las::Point {
            x: p[0],
            y: p[1],
            z: p[2],
            return_number: 1,
            number_of_returns: 1,
            classification: Classification::Ground,
            point_source_id: line,
            ..Default::default()
        })
        .map_err(las_err)?;
    }
    let buf = w.into_inner().map_err(las_err)?;
    let file = buf.into_inner().map_err(|e| io_err(e.into_error()))?;
    file.sync_all().map_err(io_err)
}

fn write_xyz(survey: &Survey, e: usize, tmp: &Path, path: &Path) -> Result<(), SynthError> {
    let io_err = |source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(tmp).map_err(io_err)?;
    let mut out = BufWriter::new(file);
    let crs = super::spec_crs(&survey.spec);
    writeln!(
        out,
        "# dunetess synth epoch {}, {crs}, x y z in metres",
        e + 1
    )
    .map_err(io_err)?;
    for p in survey.epochs[e].cloud.absolute_points() {
        writeln!(out, "{:.3} {:.3} {:.3}", p[0], p[1], p[2]).map_err(io_err)?;
    }
    let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
    file.sync_all().map_err(io_err)
}
