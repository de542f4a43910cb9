//! The figures of a correlation a user reads first (`--report r.json`): the typical
//! displacement and its spread over the valid nodes, how many nodes are valid, why the
//! others are not, and what each pyramid level cost.

use serde::{Deserialize, Serialize};

use super::{CorrelateOptions, Reason};

/// Counts of invalid nodes per [`Reason`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InvalidCounts {
    /// [`Reason::LowCorrelation`].
    pub low_correlation: usize,
    /// [`Reason::SearchBorder`].
    pub search_border: usize,
    /// [`Reason::LowTexture`].
    pub low_texture: usize,
    /// [`Reason::Ambiguous`].
    pub ambiguous: usize,
    /// [`Reason::Nodata`].
    pub nodata: usize,
    /// [`Reason::AlongCrest`]: only the across-crest component is measured.
    #[serde(default)]
    pub along_crest_unresolved: usize,
}

/// A level's channels, row-major, the same length each, that the report summarises.
pub(crate) struct Channels<'a> {
    pub dx: &'a [f32],
    pub dy: &'a [f32],
    pub east: &'a [f32],
    pub north: &'a [f32],
    pub correlation: &'a [f32],
    pub normal: &'a [f32],
    pub sigma_major: &'a [f32],
    pub sigma_minor: &'a [f32],
}

/// One pyramid level's size and time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelReport {
    /// 0 is the finest (epoch 1's own grid); level `l` has cells `2^l` times larger.
    pub level: usize,
    /// Nodes across and down.
    pub nodes: [usize; 2],
    /// Share of the level's nodes that are valid.
    pub valid_fraction: f64,
    /// Wall-clock seconds the level took (the only figure that varies between runs).
    pub seconds: f64,
}

/// The summary of a [`super::Displacement`]. Displacements are in epoch 1's pixels
/// (`dx` along columns, `dy` along rows) and metres (`east`, `north`); every statistic
/// is over the valid nodes and `None` (JSON `null`) when there are none.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Nodes in the grid.
    pub nodes: usize,
    /// Valid nodes.
    pub valid: usize,
    /// `valid / nodes`.
    pub valid_fraction: f64,
    /// Median of `dx`.
    pub median_dx_px: Option<f64>,
    /// Median of `dy`.
    pub median_dy_px: Option<f64>,
    /// 5th percentile of `dx`.
    pub p5_dx_px: Option<f64>,
    /// 95th percentile of `dx`.
    pub p95_dx_px: Option<f64>,
    /// 5th percentile of `dy`.
    pub p5_dy_px: Option<f64>,
    /// 95th percentile of `dy`.
    pub p95_dy_px: Option<f64>,
    /// Median of `east`.
    pub median_east_m: Option<f64>,
    /// Median of `north`.
    pub median_north_m: Option<f64>,
    /// Median correlation of the valid nodes.
    pub median_correlation: Option<f64>,
    /// Nodes giving at least the component across the crests (the valid ones and
    /// [`Reason::AlongCrest`]).
    #[serde(default)]
    pub across: usize,
    /// `across / nodes`.
    #[serde(default)]
    pub across_fraction: f64,
    /// Median of the across-crest component (`normal`, world units) over those nodes.
    #[serde(default)]
    pub median_normal_m: Option<f64>,
    /// Median and 95th percentile of the error ellipse's major and minor standard
    /// deviations (world units) over the valid nodes.
    #[serde(default)]
    pub sigma_major_m: [Option<f64>; 2],
    /// As `sigma_major_m`, the minor axis.
    #[serde(default)]
    pub sigma_minor_m: [Option<f64>; 2],
    /// As `sigma_minor_m` over the along-crest-unresolved nodes: the precision of
    /// their across-crest component.
    #[serde(default)]
    pub sigma_across_unresolved_m: [Option<f64>; 2],
    /// Invalid nodes by reason.
    pub invalid: InvalidCounts,
    /// The levels run, coarsest first.
    pub levels: Vec<LevelReport>,
    /// The options the run used.
    pub options: CorrelateOptions,
}

impl Report {
    /// The statistics of the channels of a level (row-major, same length each).
    pub(crate) fn of(ch: &Channels, valid: &[Reason], options: &CorrelateOptions) -> Report {
        let pick_of = |c: &[f32], want: &dyn Fn(Reason) -> bool| -> Vec<f64> {
            c.iter()
                .zip(valid)
                .filter(|(v, r)| want(**r) && v.is_finite())
                .map(|(v, _)| f64::from(*v))
                .collect()
        };
        let pick = |c: &[f32]| pick_of(c, &|r| r == Reason::Valid);
        let (mut x, mut y) = (pick(ch.dx), pick(ch.dy));
        let (mut e, mut n, mut c) = (pick(ch.east), pick(ch.north), pick(ch.correlation));
        let across_nodes = |r: Reason| matches!(r, Reason::Valid | Reason::AlongCrest);
        let mut normal = pick_of(ch.normal, &across_nodes);
        let two = |mut v: Vec<f64>| {
            [
                crate::numeric::percentile_of(&mut v, 0.5),
                crate::numeric::percentile_of(&mut v, 0.95),
            ]
        };
        let across = valid.iter().filter(|r| across_nodes(**r)).count();
        let mut invalid = InvalidCounts::default();
        for r in valid {
            match r {
                Reason::Valid => {}
                Reason::LowCorrelation => invalid.low_correlation += 1,
                Reason::SearchBorder => invalid.search_border += 1,
                Reason::LowTexture => invalid.low_texture += 1,
                Reason::Ambiguous => invalid.ambiguous += 1,
                Reason::Nodata => invalid.nodata += 1,
                Reason::AlongCrest => invalid.along_crest_unresolved += 1,
            }
        }
        let nodes = valid.len();
        Report {
            nodes,
            valid: x.len(),
            valid_fraction: if nodes == 0 {
                0.0
            } else {
                x.len() as f64 / nodes as f64
            },
            p5_dx_px: crate::numeric::percentile_of(&mut x, 0.05),
            p95_dx_px: crate::numeric::percentile_of(&mut x, 0.95),
            median_dx_px: crate::numeric::percentile_of(&mut x, 0.5),
            p5_dy_px: crate::numeric::percentile_of(&mut y, 0.05),
            p95_dy_px: crate::numeric::percentile_of(&mut y, 0.95),
            median_dy_px: crate::numeric::percentile_of(&mut y, 0.5),
            median_east_m: crate::numeric::percentile_of(&mut e, 0.5),
            median_north_m: crate::numeric::percentile_of(&mut n, 0.5),
            median_correlation: crate::numeric::percentile_of(&mut c, 0.5),
            across,
            across_fraction: if nodes == 0 {
                0.0
            } else {
                across as f64 / nodes as f64
            },
            median_normal_m: crate::numeric::percentile_of(&mut normal, 0.5),
            sigma_major_m: two(pick(ch.sigma_major)),
            sigma_minor_m: two(pick(ch.sigma_minor)),
            sigma_across_unresolved_m: two(pick_of(ch.sigma_minor, &|r| r == Reason::AlongCrest)),
            invalid,
            levels: Vec::new(),
            options: options.clone(),
        }
    }
}
