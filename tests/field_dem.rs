//! The GeoTIFF DEM reader: the real lidar DEM of `tests/data` reads with its grid,
//! georeferencing, CRS and height range; files written here cover the other sample
//! formats, nodata, PixelIsPoint and compression; every defect is a typed error naming
//! the file, and no bytes, random or a mutated real file, make the reader panic.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use dunetess::field::{Dem, DemError, GeoTransform, GridError};
use proptest::prelude::*;
use tiff::encoder::colortype::{self, ColorType};
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, TiffValue};
use tiff::tags::Tag;

fn lidar_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lidar-dem-minnesota-1m.tif")
}

/// The file's bytes, read once for all the property cases.
fn lidar_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| std::fs::read(lidar_path()).expect("tests/data/lidar-dem-minnesota-1m.tif"))
}

#[test]
fn the_minnesota_lidar_dem_reads_as_400_by_400_one_metre_cells_in_utm_15n() {
    let dem = Dem::read_geotiff(lidar_path()).expect("reads");
    assert_eq!((dem.width(), dem.height()), (400, 400));
    assert_eq!(dem.crs(), Some("EPSG:26915"));
    let g = dem.geo();
    assert_eq!((g.cell_width, g.cell_height), (1.0, 1.0));
    // The file's tie point: raster (0, 0) is the upper-left corner (PixelIsArea).
    assert_eq!((g.left, g.top), (429252.313370022, 5150885.424942633));
    assert_eq!(dem.nodata_count(), 0);
    let (lo, hi) = dem
        .values()
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert!((379.65..379.75).contains(&lo), "lowest {lo}");
    assert!((410.75..410.85).contains(&hi), "highest {hi}");
    assert_eq!(dem.cell_centre(0, 0), [g.left + 0.5, g.top - 0.5]);
    assert_eq!(dem.local_size(), [400.0, 400.0]);
    // Local y runs north from the lower edge; row 0 is the top row.
    assert_eq!(dem.local_cell_centre(0, 0), [0.5, 399.5]);
    assert_eq!(dem.local_cell_centre(399, 399), [399.5, 0.5]);
}

#[test]
fn local_sampling_hits_cell_values_at_centres_and_is_nan_outside() {
    let dem = Dem::read_geotiff(lidar_path()).expect("reads");
    for (col, row) in [(0, 0), (17, 250), (399, 399), (200, 3)] {
        let [x, y] = dem.local_cell_centre(col, row);
        let want = f64::from(dem.value(col, row).expect("inside"));
        assert_eq!(dem.sample_local(x, y), want, "cell ({col}, {row})");
    }
    // The outer half cell takes the edge cell's value (clamped onto the centres' hull).
    assert_eq!(
        dem.sample_local(0.0, 400.0),
        f64::from(dem.value(0, 0).expect("corner"))
    );
    assert!(dem.sample_local(-0.01, 10.0).is_nan());
    assert!(dem.sample_local(10.0, 400.01).is_nan());
    assert!(dem.sample_local(f64::NAN, 10.0).is_nan());
}

/// A GeoTIFF of one band written here: `tags` are (code, doubles) pairs for the
/// georeferencing tags, `keys` the GeoKey directory's shorts, `nodata` GDAL's tag.
struct Synthetic<'a> {
    pixel_scale: Option<&'a [f64]>,
    tiepoint: Option<&'a [f64]>,
    keys: Option<&'a [u16]>,
    nodata: Option<&'a str>,
    compression: Compression,
}

const SCALE: &[f64] = &[2.0, 3.0, 0.0];
const TIE: &[f64] = &[0.0, 0.0, 0.0, 1000.0, 5000.0, 0.0];

impl Default for Synthetic<'_> {
    fn default() -> Self {
        Synthetic {
            pixel_scale: Some(SCALE),
            tiepoint: Some(TIE),
            keys: None,
            nodata: None,
            compression: Compression::Uncompressed,
        }
    }
}

impl Synthetic<'_> {
    fn write<C: ColorType>(&self, width: u32, height: u32, data: &[C::Inner]) -> Vec<u8>
    where
        [C::Inner]: TiffValue,
    {
        let mut out = Cursor::new(Vec::new());
        let mut enc = TiffEncoder::new(&mut out)
            .expect("encoder")
            .with_compression(self.compression);
        let mut image = enc.new_image::<C>(width, height).expect("image");
        let dir = image.encoder();
        if let Some(s) = self.pixel_scale {
            dir.write_tag(Tag::Unknown(33550), s).expect("tag");
        }
        if let Some(t) = self.tiepoint {
            dir.write_tag(Tag::Unknown(33922), t).expect("tag");
        }
        if let Some(k) = self.keys {
            dir.write_tag(Tag::Unknown(34735), k).expect("tag");
        }
        if let Some(n) = self.nodata {
            dir.write_tag(Tag::Unknown(42113), n).expect("tag");
        }
        image.write_data(data).expect("data");
        out.into_inner()
    }
}

fn read(bytes: &[u8]) -> Result<Dem, DemError> {
    Dem::from_geotiff_bytes(bytes, Path::new("synthetic.tif"))
}

#[test]
fn int16_with_gdal_nodata_reads_nodata_as_nan() {
    let data: Vec<i16> = vec![10, -9999, 30, 40, 50, 60];
    for compression in [
        Compression::Uncompressed,
        Compression::Lzw,
        Compression::Deflate(DeflateLevel::Balanced),
    ] {
        let bytes = Synthetic {
            nodata: Some("-9999"),
            compression,
            ..Synthetic::default()
        }
        .write::<colortype::GrayI16>(3, 2, &data);
        let dem = read(&bytes).expect("reads");
        let v = dem.values();
        assert_eq!(v.len(), 6);
        assert!(v[1].is_nan());
        assert_eq!([v[0], v[2], v[5]], [10.0, 30.0, 60.0]);
        assert_eq!(dem.nodata_count(), 1);
        assert_eq!(
            dem.geo(),
            GeoTransform {
                left: 1000.0,
                top: 5000.0,
                cell_width: 2.0,
                cell_height: 3.0
            }
        );
        assert_eq!(dem.crs(), None);
        assert_eq!(dem.extent(), [1000.0, 4994.0, 1006.0, 5000.0]);
        // A tap that is nodata makes the sample nodata.
        assert!(dem.sample_local(2.5, 4.0).is_nan());
    }
}

#[test]
fn other_sample_formats_read_as_f32_heights() {
    let plain = Synthetic::default();
    let u8s = plain.write::<colortype::Gray8>(2, 2, &[1, 2, 3, 255]);
    assert_eq!(read(&u8s).expect("u8").values(), &[1.0, 2.0, 3.0, 255.0]);
    let u16s = plain.write::<colortype::Gray16>(2, 1, &[7, 65535]);
    assert_eq!(read(&u16s).expect("u16").values(), &[7.0, 65535.0]);
    let i32s = plain.write::<colortype::GrayI32>(2, 1, &[-7, 123456]);
    assert_eq!(read(&i32s).expect("i32").values(), &[-7.0, 123456.0]);
    let f64s = plain.write::<colortype::Gray64Float>(2, 1, &[-0.25, 1e3]);
    assert_eq!(read(&f64s).expect("f64").values(), &[-0.25, 1000.0]);
    let f32s = Synthetic {
        nodata: Some("-3.4028230000000000e+38 "),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(3, 1, &[1.5, -3.402823e38, f32::NAN]);
    let v = read(&f32s).expect("f32").values().to_vec();
    assert_eq!(v[0], 1.5);
    assert!(
        v[1].is_nan(),
        "the nodata value written with more digits than f32 has"
    );
    assert!(v[2].is_nan(), "a NaN sample is nodata");
}

#[test]
fn geo_keys_give_the_projected_crs_and_pixel_is_point_shifts_the_corner() {
    // Header (version 1, revision 1.0, 3 keys), then GTRasterTypeGeoKey = PixelIsPoint,
    // GeographicTypeGeoKey = 4269 and ProjectedCSTypeGeoKey = 26915.
    let keys = [
        1, 1, 0, 3, 1025, 0, 1, 2, 2048, 0, 1, 4269, 3072, 0, 1, 26915,
    ];
    let bytes = Synthetic {
        keys: Some(&keys),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(2, 2, &[1.0; 4]);
    let dem = read(&bytes).expect("reads");
    assert_eq!(dem.crs(), Some("EPSG:26915"));
    let g = dem.geo();
    assert_eq!((g.left, g.top), (999.0, 5001.5));
    assert_eq!(dem.cell_centre(0, 0), [1000.0, 5000.0]);

    let geographic = [1, 1, 0, 1, 2048, 0, 1, 4326];
    let bytes = Synthetic {
        keys: Some(&geographic),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert_eq!(read(&bytes).expect("reads").crs(), Some("EPSG:4326"));

    let user_defined = [1, 1, 0, 1, 3072, 0, 1, 32767];
    let bytes = Synthetic {
        keys: Some(&user_defined),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert_eq!(read(&bytes).expect("reads").crs(), None);
}

#[test]
fn defects_are_typed_errors_that_name_the_file() {
    let no_scale = Synthetic {
        pixel_scale: None,
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    let e = read(&no_scale).expect_err("no pixel scale");
    assert!(
        matches!(e, DemError::MissingTag { code: 33550, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("synthetic.tif: no ModelPixelScaleTag")
    );

    let no_tie = Synthetic {
        tiepoint: None,
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert!(matches!(
        read(&no_tie),
        Err(DemError::MissingTag { code: 33922, .. })
    ));

    let short_tie = Synthetic {
        tiepoint: Some(&[0.0, 0.0, 0.0]),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert!(matches!(
        read(&short_tie),
        Err(DemError::BadTag { code: 33922, .. })
    ));

    let south_up = Synthetic {
        pixel_scale: Some(&[1.0, -1.0, 0.0]),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert!(matches!(
        read(&south_up),
        Err(DemError::BadTag { code: 33550, .. })
    ));

    let words = Synthetic {
        nodata: Some("none"),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert!(matches!(
        read(&words),
        Err(DemError::BadTag { code: 42113, .. })
    ));

    let short_keys = Synthetic {
        keys: Some(&[1, 1, 0, 5, 3072, 0, 1, 26915]),
        ..Synthetic::default()
    }
    .write::<colortype::Gray32Float>(1, 1, &[1.0]);
    assert!(matches!(
        read(&short_keys),
        Err(DemError::BadTag { code: 34735, .. })
    ));

    let rgb = Synthetic::default().write::<colortype::RGB8>(1, 1, &[1, 2, 3]);
    let e = read(&rgb).expect_err("three bands");
    assert!(matches!(e, DemError::Bands { .. }), "{e:?}");

    let e = read(b"not a tiff at all").expect_err("garbage");
    assert!(matches!(e, DemError::Tiff { .. }), "{e:?}");
    assert!(e.to_string().starts_with("synthetic.tif: "));

    let e = Dem::read_geotiff("tests/data/no-such-file.tif").expect_err("missing");
    assert!(matches!(e, DemError::Io { .. }));
    assert!(e.to_string().contains("no-such-file.tif"));
}

#[test]
fn new_refuses_grids_it_cannot_hold() {
    let geo = GeoTransform {
        left: 0.0,
        top: 0.0,
        cell_width: 1.0,
        cell_height: 1.0,
    };
    assert_eq!(
        Dem::new(0, 3, vec![], geo, None),
        Err(GridError::Empty {
            width: 0,
            height: 3
        })
    );
    assert_eq!(
        Dem::new(2, 2, vec![0.0; 3], geo, None),
        Err(GridError::ValueCount {
            width: 2,
            height: 2,
            got: 3
        })
    );
    assert!(matches!(
        Dem::new(usize::MAX, 2, vec![], geo, None),
        Err(GridError::TooLarge { .. })
    ));
    let flat = GeoTransform {
        cell_height: 0.0,
        ..geo
    };
    assert_eq!(
        Dem::new(1, 1, vec![0.0], flat, None),
        Err(GridError::Transform(flat))
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = read(&bytes);
        // A valid header in front of random bytes reaches the directory parser.
        let mut tiff = b"II*\0\x08\0\0\0".to_vec();
        tiff.extend_from_slice(&bytes);
        let _ = read(&tiff);
    }

    #[test]
    fn a_truncated_real_file_never_panics(len in 0usize..1_049_975) {
        let bytes = lidar_bytes();
        let _ = read(&bytes[..len.min(bytes.len())]);
    }

    #[test]
    fn a_mutated_real_file_never_panics(
        // Most of the structure (header, directory, tag values, offsets) is in the first
        // 2 KiB; the rest is samples and tile data.
        edits in proptest::collection::vec((0usize..2048, any::<u8>()), 1..8),
        far in proptest::collection::vec((0usize..1_049_975, any::<u8>()), 0..4),
    ) {
        let mut bytes = lidar_bytes().to_vec();
        let n = bytes.len();
        for (at, b) in edits.into_iter().chain(far) {
            bytes[at % n] = b;
        }
        let _ = read(&bytes);
    }
}
