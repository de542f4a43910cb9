//! The stages of a pipeline run, in the order they run, each a call of the module that
//! does the work: `terrain::fit`, `terrain::trim`, `terrain::grid`, `correlate`, the
//! oracle (`render`) and the crest chart.
//!
//! | stage | inputs | outputs |
//! | --- | --- | --- |
//! | `fit-K` | survey K | `fit-K.lr`, `fit-K.json` (the fit's report), `errors-K.xyz` (points beyond 2x the tolerance) |
//! | `trim-K` | survey K | `extent-K.geojson` |
//! | `grid-K` | `fit-K.lr`, `extent-K.geojson` | `dem-K.tif` |
//! | `correlate-K-L` | `dem-K.tif`, `dem-L.tif` | `disp-K-L.exr`, `disp-K-L.json` |
//! | `surface-K` | `fit-K.lr`, `errors-K.xyz`, `dem-K.tif` | `surface-K.toml`, `surface-K.png` |
//! | `glyphs-K-L` | `fit-K.lr`, `dem-K.tif`, `disp-K-L.exr` | `glyphs-K-L.exr`, `glyphs-K-L.toml`, `glyphs-K-L.png` (with the colour bar) |
//! | `rates` | every `disp-K-L.exr` (3 or more dated epochs) | `rate.exr`, `rate.json` |
//! | `rate-map` | `fit-1.lr`, `dem-1.tif`, `rate.exr` | `rates.exr`, `rates.toml`, `rates.png` |
//! | `crests` | every `dem-K.tif`, the consecutive `disp-K-L.exr` | `crests.png`, `crests.json`, `crests.geojson`, `crest-migration.png` |

use std::path::{Path, PathBuf};

use serde_json::json;

use super::{Runner, WorkflowError, WorkflowOptions, crest_track, crests, scenes};
use crate::correlate::{CorrelateOptions, correlate};
use crate::field::Dem;
use crate::layers;
use crate::scene::Scene;
use crate::terrain::fit::{FitOptions, fit};
use crate::terrain::georef::{read_lr, write_lr};
use crate::terrain::{Extent, read_points, trim};

/// The correlation's settings for the pipeline.
pub type CorrelateSettings = CorrelateOptions;

/// The correlation settings the pipeline uses unless told otherwise: windows of 51
/// pixels (102 m at a 2 m DEM), a search of 12 pixels (24 m at 2 m, two intervals of the
/// fastest synthetic large dunes) and a node every 4 pixels. The rest is
/// [`CorrelateOptions::default`].
///
/// A window must span about a dune wavelength to see the dunes move: over a fraction of
/// one, a dune's long stoss flank is close to a quadratic, and a shifted quadratic
/// differs from itself by a plane, which the plane-removed NCC discards. 51 px resolves
/// the demo's 60 to 120 m dunes (`tests/demo_scene.rs`: no valid node more than a pixel
/// off); on the 250 m to 1 km dunes of the generator's default, 31 px windows left 39 %
/// of the valid nodes more than a pixel off (docs/workflow.md, "The earlier demo
/// scene"). The correlation's spread test (`max_spread`) is left off: on the demo no
/// valid node is a pixel off without it, and at 3 px it keeps a sixth of them.
#[must_use]
pub fn default_correlate() -> CorrelateOptions {
    CorrelateOptions {
        window: 51,
        search: 12,
        step: 4,
        ..CorrelateOptions::default()
    }
}

/// Points at least this many tolerances off the surface are the error points of
/// `surface-K`.
pub const ERROR_POINTS_TOLERANCES: f64 = 2.0;

fn lr_of(path: &PathBuf) -> Result<(crate::lr::LrSurface, crate::terrain::Georef), WorkflowError> {
    let text = std::fs::read_to_string(path).map_err(|source| WorkflowError::Io {
        path: path.clone(),
        source,
    })?;
    read_lr(&text).map_err(|source| WorkflowError::Surface {
        path: path.clone(),
        source,
    })
}

/// Every stage of `opts` on `runner`'s folder, in order.
pub fn run_all(opts: &WorkflowOptions, runner: &mut Runner) -> Result<(), WorkflowError> {
    let n = opts.surveys.len();
    for (i, survey) in opts.surveys.iter().enumerate() {
        let k = i + 1;
        fit_stage(opts, runner, k, survey)?;
        trim_stage(runner, k, survey)?;
        grid_stage(opts, runner, k)?;
    }
    let intervals = opts.intervals();
    for &(k, l) in &intervals {
        correlate_stage(opts, runner, k, l)?;
    }
    let dates = super::epoch_dates(opts)?;
    if n >= 3
        && let Some(dates) = &dates
    {
        rates_stage(runner, &intervals, dates)?;
    }
    for k in 1..=n {
        surface_stage(opts, runner, k)?;
    }
    for &(k, l) in &intervals {
        glyphs_stage(runner, k, l)?;
    }
    if runner.record("rates").is_some() {
        rate_map_stage(runner)?;
    }
    crests_stage(runner, n, dates.as_deref())
}

fn fit_stage(
    opts: &WorkflowOptions,
    runner: &mut Runner,
    k: usize,
    survey: &Path,
) -> Result<(), WorkflowError> {
    if let Some(tiled) = &opts.tiles {
        return tiled_fit_stage(opts, tiled, runner, k, survey);
    }
    let fit_opts = FitOptions {
        tolerance: opts.tolerance,
        ..FitOptions::default()
    };
    let params = json!({ "tolerance": opts.tolerance });
    let [lr, report, errors] = [
        format!("fit-{k}.lr"),
        format!("fit-{k}.json"),
        format!("errors-{k}.xyz"),
    ];
    let outputs = [lr.clone(), report.clone(), errors.clone()];
    runner.stage(
        &format!("fit-{k}"),
        &[survey.to_path_buf()],
        params,
        &outputs,
        |out| {
            let cloud = read_points(survey, None)?;
            let fitted = fit(&cloud, &fit_opts, |_| {}).map_err(|source| WorkflowError::Fit {
                path: survey.to_path_buf(),
                source,
            })?;
            let threshold = ERROR_POINTS_TOLERANCES * opts.tolerance;
            let errors_text = fitted.errors_xyz(&cloud, threshold);
            out.write(&lr, write_lr(&fitted.surface, &fitted.georef).as_bytes())?;
            let report_text =
                serde_json::to_string_pretty(&fitted.report).expect("plain data") + "\n";
            out.write(&report, report_text.as_bytes())?;
            out.write(&errors, errors_text.as_bytes())?;
            let last = fitted.report.iterations.last().expect("one solve at least");
            let beyond = errors_text.lines().count() - 1;
            Ok(json!({
                "points": fitted.report.points,
                "spikes": fitted.report.spikes,
                "iterations": last.iteration + 1,
                "functions": last.functions,
                "elements": last.elements,
                "rms_m": last.rms_error,
                "max_m": last.max_error,
                "within_tolerance": last.within_tolerance,
                "beyond_2x_tolerance": beyond,
                "stopped_by": fitted.report.stopped_by,
            }))
        },
    )?;
    Ok(())
}

/// The fit stage of a tiled run: the survey planned into `tiles-K/` (kept between runs,
/// so a rerun fits only the tiles whose points changed), the tiles fitted in a local
/// loop or as a Slurm array job, stitched C1, and joined into one surface
/// (`LrSurface::union`), which is `fit-K.lr` for the stages after it as a one-piece fit
/// is. The error points are every point at least the threshold from that surface
/// (spikes included: the tiles' spike flags are their own).
fn tiled_fit_stage(
    opts: &WorkflowOptions,
    tiled: &super::TiledFit,
    runner: &mut Runner,
    k: usize,
    survey: &Path,
) -> Result<(), WorkflowError> {
    use crate::tiles::stitch::{Continuity, stitch};
    let params = json!({
        "tolerance": opts.tolerance,
        "tile_size": tiled.tile_size,
        "slurm": tiled.slurm,
    });
    let [lr, report, errors] = [
        format!("fit-{k}.lr"),
        format!("fit-{k}.json"),
        format!("errors-{k}.xyz"),
    ];
    let outputs = [lr.clone(), report.clone(), errors.clone()];
    let dir = runner.path(&format!("tiles-{k}"));
    let tiles_err = |source| WorkflowError::Tiles {
        path: survey.to_path_buf(),
        source,
    };
    runner.stage(
        &format!("fit-{k}"),
        &[survey.to_path_buf()],
        params,
        &outputs,
        |out| {
            let options = crate::tiles::PlanOptions {
                tile_size: tiled.tile_size,
                overlap: None,
                classes: None,
                fit: crate::tiles::FitSettings {
                    tolerance: opts.tolerance,
                    ..crate::tiles::FitSettings::default()
                },
            };
            let plan =
                crate::tiles::plan(&[survey.to_path_buf()], &options, &dir).map_err(tiles_err)?;
            let stitched = if tiled.slurm {
                let slurm = crate::tiles::slurm::SlurmOptions {
                    cpus: 1,
                    continuity: "c1".into(),
                    ..Default::default()
                };
                let files =
                    crate::tiles::slurm::write_jobs(&dir, &plan, &slurm).map_err(tiles_err)?;
                let jobs = crate::tiles::slurm::submit(&files).map_err(tiles_err)?;
                crate::tiles::slurm::wait(&jobs, std::time::Duration::from_secs(24 * 3600))
                    .map_err(tiles_err)?;
                let unfinished: Vec<_> = crate::tiles::fit::status(&dir, &plan)
                    .into_iter()
                    .filter(|(_, _, s)| *s != crate::tiles::fit::TileState::Done)
                    .map(|(_, t, s)| (t, s.word().to_string()))
                    .collect();
                if !unfinished.is_empty() {
                    return Err(tiles_err(crate::tiles::TilesError::Unfinished(unfinished)));
                }
                let text = std::fs::read_to_string(dir.join("stitched/report.json")).map_err(
                    |source| WorkflowError::Io {
                        path: dir.join("stitched/report.json"),
                        source,
                    },
                )?;
                serde_json::from_str::<serde_json::Value>(&text).unwrap_or_default()
            } else {
                crate::tiles::fit::fit_all(&dir, &plan, |_, _, _| {}).map_err(tiles_err)?;
                let r = stitch(&dir, &plan, Continuity::C1).map_err(tiles_err)?;
                serde_json::to_value(&r).expect("plain data")
            };
            let mut parts = Vec::with_capacity(plan.tiles.len());
            for t in &plan.tiles {
                let path = dir.join("stitched").join(format!("{}.lr", t.id.name()));
                parts.push(lr_of(&path)?.0);
            }
            let surface = crate::lr::LrSurface::union(&parts).ok_or(WorkflowError::TileGap {
                path: survey.to_path_buf(),
            })?;
            let georef = crate::terrain::Georef {
                origin: plan.grid.origin,
                crs: plan.crs.clone(),
            };
            // The error points, against the joined surface.
            let cloud = read_points(survey, None)?.reframed(plan.grid.origin);
            let eval = crate::lr::Evaluator::new(&surface).map_err(|e| WorkflowError::Tiles {
                path: survey.to_path_buf(),
                source: crate::tiles::TilesError::Stitch {
                    between: "the joined tiles".into(),
                    why: e.to_string(),
                },
            })?;
            let threshold = ERROR_POINTS_TOLERANCES * opts.tolerance;
            let mut errors_text = String::from(
                "# x y z error: the points in the CRS's coordinates, error = surface - z\n",
            );
            let (mut h, mut beyond, mut within, mut n) = ([0.0], 0usize, 0usize, 0usize);
            for (p, a) in cloud.relative().iter().zip(cloud.absolute_points()) {
                if eval.evaluate_into(p[0], p[1], 0, &mut h) {
                    let e = h[0] - p[2];
                    n += 1;
                    within += usize::from(e.abs() <= opts.tolerance);
                    if e.abs() >= threshold {
                        beyond += 1;
                        errors_text.push_str(&format!("{} {} {} {e}\n", a[0], a[1], a[2]));
                    }
                }
            }
            out.write(&lr, write_lr(&surface, &georef).as_bytes())?;
            let report_text = serde_json::to_string_pretty(&json!({
                "tiles": plan.tiles.len(),
                "sparse": plan.sparse.len(),
                "tile_size": tiled.tile_size,
                "stitch": stitched,
            }))
            .expect("plain data")
                + "\n";
            out.write(&report, report_text.as_bytes())?;
            out.write(&errors, errors_text.as_bytes())?;
            Ok(json!({
                "points": cloud.len(),
                "tiles": plan.tiles.len(),
                "functions": surface.num_basis(),
                "elements": surface.num_elements(),
                "within_tolerance": within as f64 / n.max(1) as f64,
                "beyond_2x_tolerance": beyond,
            }))
        },
    )?;
    Ok(())
}

fn trim_stage(runner: &mut Runner, k: usize, survey: &Path) -> Result<(), WorkflowError> {
    let name = format!("extent-{k}.geojson");
    let outputs = [name.clone()];
    runner.stage(
        &format!("trim-{k}"),
        &[survey.to_path_buf()],
        json!({}),
        &outputs,
        |out| {
            let cloud = read_points(survey, None)?;
            let extent = trim(&cloud, None).map_err(|source| WorkflowError::Trim {
                path: survey.to_path_buf(),
                source,
            })?;
            extent.write_geojson(&out.path(&name))?;
            let holes: usize = extent.polygons().iter().map(|p| p.holes.len()).sum();
            Ok(json!({
                "polygons": extent.polygons().len(),
                "holes": holes,
                "area_m2": extent.area(),
                "max_edge_m": extent.max_edge(),
            }))
        },
    )?;
    Ok(())
}

fn grid_stage(opts: &WorkflowOptions, runner: &mut Runner, k: usize) -> Result<(), WorkflowError> {
    let (lr, extent) = (
        runner.path(&format!("fit-{k}.lr")),
        runner.path(&format!("extent-{k}.geojson")),
    );
    let name = format!("dem-{k}.tif");
    let outputs = [name.clone()];
    let resolution = opts.resolution;
    runner.stage(
        &format!("grid-{k}"),
        &[lr.clone(), extent.clone()],
        json!({ "resolution": resolution }),
        &outputs,
        |out| {
            let (surface, georef) = lr_of(&lr)?;
            let extent = Extent::read_geojson(&extent)?;
            let dem = crate::terrain::grid::sample(&surface, &georef, resolution, Some(&extent))
                .map_err(|source| WorkflowError::Grid {
                    path: lr.clone(),
                    source,
                })?;
            dem.write(out.path(&name))?;
            let (lo, hi) = dem.finite_range();
            Ok(json!({
                "width": dem.width(),
                "height": dem.height(),
                "nodata_share": dem.nodata_count() as f64 / dem.values().len() as f64,
                "min_m": lo,
                "max_m": hi,
            }))
        },
    )?;
    Ok(())
}

fn correlate_stage(
    opts: &WorkflowOptions,
    runner: &mut Runner,
    k: usize,
    l: usize,
) -> Result<(), WorkflowError> {
    let (a, b) = (
        runner.path(&format!("dem-{k}.tif")),
        runner.path(&format!("dem-{l}.tif")),
    );
    let (exr, report) = (format!("disp-{k}-{l}.exr"), format!("disp-{k}-{l}.json"));
    let outputs = [exr.clone(), report.clone()];
    let params = serde_json::to_value(&opts.correlate).expect("plain data");
    runner.stage(
        &format!("correlate-{k}-{l}"),
        &[a.clone(), b.clone()],
        params,
        &outputs,
        |out| {
            let (da, db) = (Dem::read(&a)?, Dem::read(&b)?);
            let disp = correlate(&da, &db, &opts.correlate, |_| {}).map_err(|source| {
                WorkflowError::Correlate {
                    path: a.clone(),
                    source,
                }
            })?;
            disp.write_exr(&out.path(&exr))?;
            // The report's times vary from run to run; they stay in the JSON file and
            // the stage's own time, not in the figures compared across runs.
            let text = serde_json::to_string_pretty(&disp.report).expect("plain data") + "\n";
            out.write(&report, text.as_bytes())?;
            let r = &disp.report;
            Ok(json!({
                "nodes": r.nodes,
                "valid_fraction": r.valid_fraction,
                "median_east_m": r.median_east_m,
                "median_north_m": r.median_north_m,
                "median_dx_px": r.median_dx_px,
                "median_dy_px": r.median_dy_px,
                "median_correlation": r.median_correlation,
                "invalid": r.invalid,
                "rect_world": disp.rect_world(),
            }))
        },
    )?;
    Ok(())
}

/// The rectangle of the field of `correlate-K-L`, from its record.
fn field_rect(runner: &Runner, k: usize, l: usize) -> Result<[f64; 4], WorkflowError> {
    let correlated = format!("correlate-{k}-{l}");
    let rect: Option<[f64; 4]> = runner
        .record(&correlated)
        .and_then(|r| serde_json::from_value(r.figures["rect_world"].clone()).ok());
    rect.ok_or_else(|| WorkflowError::NoRect {
        path: runner.dir().join(super::cache::FILE),
        stage: correlated,
    })
}

fn rates_stage(
    runner: &mut Runner,
    intervals: &[(usize, usize)],
    dates: &[chrono::NaiveDate],
) -> Result<(), WorkflowError> {
    let fields: Vec<PathBuf> = intervals
        .iter()
        .map(|(k, l)| runner.path(&format!("disp-{k}-{l}.exr")))
        .collect();
    let rects = intervals
        .iter()
        .map(|&(k, l)| field_rect(runner, k, l))
        .collect::<Result<Vec<_>, _>>()?;
    let (exr, json_name) = ("rate.exr".to_string(), "rate.json".to_string());
    let outputs = [exr.clone(), json_name.clone()];
    let names: Vec<String> = dates.iter().map(ToString::to_string).collect();
    let stages_file = runner.dir().join(super::cache::FILE);
    runner.stage(
        "rates",
        &fields,
        json!({
            "dates": names,
            "intervals": intervals,
            "rects": rects,
            "rate": crate::correlate::rate::RateOptions::default(),
        }),
        &outputs,
        |out| {
            let mut series = Vec::with_capacity(intervals.len());
            for ((&(k, l), path), &rect) in intervals.iter().zip(&fields).zip(&rects) {
                series.push(crate::correlate::rate::Interval {
                    years: crate::terrain::dates::years_between(dates[k - 1], dates[l - 1]),
                    rect,
                    channels: crate::field::exr::read(path)?,
                });
            }
            let rates = crate::correlate::rate::fit(
                &series,
                0,
                &crate::correlate::rate::RateOptions::default(),
            )
            .map_err(|source| WorkflowError::Rates {
                path: stages_file.clone(),
                source,
            })?;
            crate::field::exr::write(&out.path(&exr), &rates.channels())?;
            let figures = json!({
                "dates": names,
                "intervals": intervals,
                "years": series.iter().map(|s| s.years).collect::<Vec<_>>(),
                "rect_world": rates.rect,
                "summary": rates.summary(),
            });
            let text = serde_json::to_string_pretty(&figures).expect("plain data") + "\n";
            out.write(&json_name, text.as_bytes())?;
            Ok(figures)
        },
    )?;
    Ok(())
}

fn surface_stage(
    opts: &WorkflowOptions,
    runner: &mut Runner,
    k: usize,
) -> Result<(), WorkflowError> {
    let lr = runner.path(&format!("fit-{k}.lr"));
    let errors = runner.path(&format!("errors-{k}.xyz"));
    let dem = runner.path(&format!("dem-{k}.tif"));
    let (toml, png) = (format!("surface-{k}.toml"), format!("surface-{k}.png"));
    let outputs = [toml.clone(), png.clone()];
    let threshold = ERROR_POINTS_TOLERANCES * opts.tolerance;
    let dir = runner.dir().to_path_buf();
    runner.stage(
        &format!("surface-{k}"),
        &[lr.clone(), errors.clone(), dem.clone()],
        json!({ "threshold": threshold, "scene": scenes::SURFACE_VERSION }),
        &outputs,
        |out| {
            let (surface, georef) = lr_of(&lr)?;
            let dem = Dem::read(&dem)?;
            let text = scenes::surface_scene(k, &surface, &georef, &dem, threshold);
            out.write(&toml, text.as_bytes())?;
            // The scene names its files relative to the folder they end up in.
            let scene = Scene::parse(&text, &dir.join(&toml))?;
            render_to(&scene, &out.path(&png), None)
        },
    )?;
    Ok(())
}

fn glyphs_stage(runner: &mut Runner, k: usize, l: usize) -> Result<(), WorkflowError> {
    let lr = runner.path(&format!("fit-{k}.lr"));
    let dem = runner.path(&format!("dem-{k}.tif"));
    let disp = runner.path(&format!("disp-{k}-{l}.exr"));
    let stem = format!("glyphs-{k}-{l}");
    let (field, toml, png) = (
        format!("{stem}.exr"),
        format!("{stem}.toml"),
        format!("{stem}.png"),
    );
    let outputs = [field.clone(), toml.clone(), png.clone()];
    let dir = runner.dir().to_path_buf();
    let rect = field_rect(runner, k, l)?;
    runner.stage(
        &stem,
        &[lr.clone(), dem.clone(), disp.clone()],
        json!({ "scene": scenes::GLYPHS_VERSION, "rect_world": rect }),
        &outputs,
        |out| {
            let (_, georef) = lr_of(&lr)?;
            let dem = Dem::read(&dem)?;
            let channels = crate::field::exr::read(&disp)?;
            let standing =
                scenes::standing_field(&channels, &dem, &georef, rect, scenes::glyph_lift(&dem));
            let text = scenes::glyph_scene(k, l, &dem, &channels, &georef, rect)?;
            write_scene(
                out,
                &dir,
                [&field, &toml, &png],
                &standing,
                &text,
                "correlation",
            )
        },
    )?;
    Ok(())
}

fn rate_map_stage(runner: &mut Runner) -> Result<(), WorkflowError> {
    let lr = runner.path("fit-1.lr");
    let dem = runner.path("dem-1.tif");
    let rate = runner.path("rate.exr");
    let field = scenes::RATE_FIELD.to_string();
    let (toml, png) = ("rates.toml".to_string(), "rates.png".to_string());
    let outputs = [field.clone(), toml.clone(), png.clone()];
    let dir = runner.dir().to_path_buf();
    let rect: Option<[f64; 4]> = runner
        .record("rates")
        .and_then(|r| serde_json::from_value(r.figures["rect_world"].clone()).ok());
    let rect = rect.ok_or_else(|| WorkflowError::NoRect {
        path: dir.join(super::cache::FILE),
        stage: "rates".into(),
    })?;
    runner.stage(
        "rate-map",
        &[lr.clone(), dem.clone(), rate.clone()],
        json!({ "scene": scenes::GLYPHS_VERSION, "rect_world": rect }),
        &outputs,
        |out| {
            let (_, georef) = lr_of(&lr)?;
            let dem = Dem::read(&dem)?;
            let channels = crate::field::exr::read_all(&rate)?;
            let standing =
                scenes::rate_field(&channels, &dem, &georef, rect, scenes::glyph_lift(&dem));
            let text = scenes::rate_scene(&dem, &standing, &georef, rect);
            write_scene(
                out,
                &dir,
                [&field, &toml, &png],
                &standing,
                &text,
                "speed (m/yr)",
            )
        },
    )?;
    Ok(())
}

fn crests_stage(
    runner: &mut Runner,
    n: usize,
    dates: Option<&[chrono::NaiveDate]>,
) -> Result<(), WorkflowError> {
    let dems: Vec<PathBuf> = (1..=n)
        .map(|k| runner.path(&format!("dem-{k}.tif")))
        .collect();
    let fields: Vec<PathBuf> = (1..n)
        .map(|k| runner.path(&format!("disp-{k}-{}.exr", k + 1)))
        .collect();
    let rects = (1..n)
        .map(|k| field_rect(runner, k, k + 1))
        .collect::<Result<Vec<_>, _>>()?;
    let names = [
        "crests.png",
        "crests.json",
        "crests.geojson",
        "crest-migration.png",
    ]
    .map(String::from);
    let [png, json_name, geojson_name, chart] = names.clone();
    let date_names: Option<Vec<String>> =
        dates.map(|d| d.iter().map(ToString::to_string).collect());
    runner.stage(
        "crests",
        &[dems.clone(), fields.clone()].concat(),
        json!({
            "crests": crests::VERSION,
            "tracking": crest_track::VERSION,
            "dates": date_names,
            "rects": rects,
        }),
        &names,
        |out| {
            let dems = dems.iter().map(Dem::read).collect::<Result<Vec<_>, _>>()?;
            let shifts = fields
                .iter()
                .zip(&rects)
                .map(|(f, &rect)| Ok(FieldShift::new(&crate::field::exr::read(f)?, rect)))
                .collect::<Result<Vec<_>, WorkflowError>>()?;
            let cells: Vec<Vec<[f64; 2]>> = dems.iter().map(crests::extract).collect();
            let traced: Vec<_> = dems.iter().map(crest_track::trace).collect();
            let cell = dems[0].geo().cell_width;
            let tracked = crest_track::track(&traced, &|e, p| shifts[e].at(p), cell);
            let drawn: Vec<crate::figures::crests::Tracked<'_>> = tracked
                .iter()
                .map(|l| crate::figures::crests::Tracked {
                    epoch: l.epoch,
                    id: l.id,
                    points: &l.points,
                    migration_m: l.migration_m,
                })
                .collect();
            crate::figures::crests::write_crest_chart(&out.path(&png), &dems[0], n, &drawn)?;
            let (times, unit) = match dates {
                Some(d) => (crate::terrain::dates::years_from_first(d), "years"),
                None => ((0..n).map(|e| e as f64).collect(), "epochs"),
            };
            crate::figures::crests::write_migration_chart(&out.path(&chart), &times, unit, &drawn)?;
            let text = crest_track::to_geojson(&tracked, dates, dems[0].crs());
            out.write(&geojson_name, text.as_bytes())?;
            let mut summary = crests::summary(&cells);
            summary["tracked"] = crest_track::summary(&tracked, n);
            let text = serde_json::to_string_pretty(&summary).expect("plain data") + "\n";
            out.write(&json_name, text.as_bytes())?;
            Ok(summary)
        },
    )?;
    Ok(())
}

/// The displacement of one interval at any point, for moving crest lines: at the node
/// nearest the point that measured something (the full vector, else the across-crest
/// component along its normal, the part that moves a crest line), within
/// [`FieldShift::REACH`] nodes; else the field's median.
struct FieldShift {
    width: usize,
    height: usize,
    rect: [f64; 4],
    vectors: Vec<Option<[f64; 2]>>,
    median: [f64; 2],
}

impl FieldShift {
    /// How far, in nodes, a point looks for a node that measured something.
    const REACH: isize = 3;

    fn new(ch: &crate::field::exr::FieldChannels, rect: [f64; 4]) -> FieldShift {
        let get = |n: &str| ch.channel(n).map(<[f32]>::to_vec);
        let count = ch.width * ch.height;
        let nan = vec![f32::NAN; count];
        let (east, north) = (
            get("east").unwrap_or_else(|| nan.clone()),
            get("north").unwrap_or_else(|| nan.clone()),
        );
        let (normal, angle) = (
            get("normal").unwrap_or_else(|| nan.clone()),
            get("normal_angle").unwrap_or(nan),
        );
        let vectors: Vec<Option<[f64; 2]>> = (0..count)
            .map(|i| {
                let (e, n) = (f64::from(east[i]), f64::from(north[i]));
                if e.is_finite() && n.is_finite() {
                    return Some([e, n]);
                }
                let (a, t) = (f64::from(normal[i]), f64::from(angle[i]).to_radians());
                (a.is_finite() && t.is_finite()).then(|| [a * libm::cos(t), a * libm::sin(t)])
            })
            .collect();
        let mut xs: Vec<f64> = vectors.iter().flatten().map(|v| v[0]).collect();
        let mut ys: Vec<f64> = vectors.iter().flatten().map(|v| v[1]).collect();
        let median = [
            crate::numeric::median(&mut xs).unwrap_or(0.0),
            crate::numeric::median(&mut ys).unwrap_or(0.0),
        ];
        FieldShift {
            width: ch.width,
            height: ch.height,
            rect,
            vectors,
            median,
        }
    }

    fn at(&self, p: [f64; 2]) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.rect;
        let (w, h) = (self.width as isize, self.height as isize);
        // Rows of the channels run bottom-up.
        let c = ((p[0] - x0) / (x1 - x0) * w as f64 - 0.5).round() as isize;
        let r = ((p[1] - y0) / (y1 - y0) * h as f64 - 0.5).round() as isize;
        for reach in 0..=Self::REACH {
            let mut best: Option<(isize, [f64; 2])> = None;
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    if dr.abs().max(dc.abs()) != reach {
                        continue;
                    }
                    let (cc, rr) = (c + dc, r + dr);
                    if cc < 0 || rr < 0 || cc >= w || rr >= h {
                        continue;
                    }
                    if let Some(v) = self.vectors[(rr * w + cc) as usize] {
                        let d = dr * dr + dc * dc;
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, v));
                        }
                    }
                }
            }
            if let Some((_, v)) = best {
                return v;
            }
        }
        self.median
    }
}

/// Writes a result scene's field and text into the stage, then renders the scene with
/// its colour bar titled `bar`. `names` are the field's, the scene's and the image's
/// file names; the scene names its field where it ends up, so it is rendered from a copy
/// of its text naming the staged file.
fn write_scene(
    out: &super::Staging,
    dir: &Path,
    [field, toml, png]: [&str; 3],
    standing: &crate::field::exr::FieldChannels,
    text: &str,
    bar: &str,
) -> Result<serde_json::Value, WorkflowError> {
    crate::field::exr::write(&out.path(field), standing)?;
    out.write(toml, text.as_bytes())?;
    let staged = text.replace(&format!("\"{field}\""), &format!("\".stage-{field}\""));
    let scene = Scene::parse(&staged, &dir.join(toml))?;
    render_to(&scene, &out.path(png), Some(bar))
}

/// Renders `scene` on the oracle into `path` (PNG) and says what it drew; with `bar`,
/// the glyphs' colour bar titled `bar` goes beside the image.
fn render_to(
    scene: &Scene,
    path: &Path,
    bar: Option<&str>,
) -> Result<serde_json::Value, WorkflowError> {
    let prepared = layers::prepare(scene)?;
    let frame = crate::render::render(scene, prepared.layers());
    match (bar, prepared.glyphs.as_ref()) {
        (Some(title), Some(g)) => crate::figures::glyphs::write_with_colorbar(
            path,
            &frame.framebuffer,
            g.uniforms.color_map,
            g.uniforms.range,
            title,
        )?,
        _ => frame.framebuffer.write_png(path)?,
    }
    Ok(json!({
        "glyphs": prepared.glyphs.as_ref().map_or(0, |g| g.instances.len()),
        "points": prepared.points.as_ref().map_or(0, |p| p.points.len()),
        "patches": prepared.surface.as_ref().map_or(0, |s| s.num_patches()),
        "triangles": frame.stats.triangles_in,
    }))
}
