//! ASPRS LAS and LAZ point files, the airborne and multibeam surveys' exchange format,
//! read through the `las` crate (its `laz` feature decompresses LAZ).
//!
//! - Coordinates are the header's scale and offset applied to the stored integers, in
//!   f64, then put in the cloud's local frame ([`super::cloud`]).
//! - Classification: the ASPRS class byte of every point (the low 5 bits for formats
//!   0-5, the whole byte for 6-10), so a filter can keep ground (2) and water (9).
//! - CRS: the WKT VLR (`LASF_Projection` 2112) where there is one, as its text; else the
//!   GeoTIFF keys (`LASF_Projection` 34735): ProjectedCSTypeGeoKey (3072), or failing
//!   that GeographicTypeGeoKey (2048), as `EPSG:N` when the code is an EPSG code
//!   (1024-32766); else none. A GeoKey directory that does not parse is an error: a
//!   file that claims a CRS and garbles it should not pass as one without.
//! - Points are read in chunks, never all at once by the header's count, so a header
//!   that claims more points than the file holds is an error and not an allocation.
//! - A file cut short says after how many of its declared points: an uncompressed one
//!   by its record size; a LAZ one, which has lost the chunk table at its end and which
//!   the `las` reader then refuses to open, by decoding with laz up to the cut.
//! - Before the `las` reader sees the bytes, the sizes it would allocate or multiply
//!   blindly are checked against the file's length ([`preflight`]): the point count
//!   times the record length, the first EVLR's length, the LAZ chunk count and the
//!   LASzip VLR's items (at least one, their sizes adding up to the record). A file
//!   that fails is [`CloudError::Corrupt`]; without the check a few flipped bits would
//!   abort the process on an allocation of tens of gigabytes. Damage the checks do not
//!   foresee and that makes the decoder panic is caught and reported as `Corrupt` too.

use std::io::{BufReader, Cursor, Read, Seek, SeekFrom};
use std::ops::ControlFlow;
use std::path::Path;

use las::{PointDataBuilder, Reader};

use super::cloud::{CloudError, PointCloud};

/// What [`preflight`] found impossible in a LAS/LAZ file's sizes, or what the decoder
/// failed on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LasDamage {
    /// The point count times the record length overflows a file size.
    #[error("{points} points of {record} bytes do not fit in a 64-bit file size")]
    PointsOverflow {
        /// The header's point count.
        points: u64,
        /// Bytes per point record.
        record: u64,
    },
    /// The first EVLR is longer than the rest of the file.
    #[error("the first EVLR claims {claimed} bytes, the file has {left} after its header")]
    Evlr {
        /// The EVLR's length field.
        claimed: u64,
        /// Bytes after its header.
        left: u64,
    },
    /// The LAZ chunk table claims more chunks than the file has bytes.
    #[error("the LAZ chunk table claims {chunks} chunks in {len} bytes")]
    Chunks {
        /// The table's chunk count.
        chunks: u64,
        /// The file's length.
        len: u64,
    },
    /// The LASzip VLR is shorter than its fixed part.
    #[error("the LASzip VLR has {size} bytes, fewer than 34")]
    LaszipVlrSize {
        /// The VLR's length.
        size: u64,
    },
    /// The LASzip VLR lists no items, or more than it has room for.
    #[error("the LASzip VLR lists {items} items in {size} bytes")]
    LaszipItems {
        /// Items listed.
        items: u64,
        /// The VLR's length.
        size: u64,
    },
    /// The LASzip items' sizes do not add up to the header's record length.
    #[error("the LASzip items hold {items} bytes per point, the header says {record}")]
    LaszipRecord {
        /// Bytes per point by the items.
        items: u64,
        /// Bytes per point by the header.
        record: u64,
    },
    /// Damage the checks do not foresee made the decoder panic.
    #[error("the LAS/LAZ decoder failed: {0}")]
    Decoder(String),
}

/// Points decoded per read.
const CHUNK: u64 = 1 << 16;

/// EPSG codes as the GeoTIFF keys hold them.
const EPSG_CODES: std::ops::RangeInclusive<u16> = 1024..=32766;

/// Reads the LAS or LAZ file at `path`, keeping only the points of `classes` where
/// given.
pub fn read_las(path: &Path, classes: Option<&[u8]>) -> Result<PointCloud, CloudError> {
    let file = std::fs::File::open(path).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_from(BufReader::new(file), path, classes)
}

/// The survey date in the header of the LAS or LAZ file at `path` (its creation day
/// and year), `None` where the header sets none. A file that does not open is an
/// error; a header that does not read gives `None` here, since reading the points
/// reports what is wrong with it.
pub fn survey_date(path: &Path) -> Result<Option<chrono::NaiveDate>, CloudError> {
    let file = std::fs::File::open(path).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut read = BufReader::new(file);
    Ok(las::raw::Header::read_from(&mut read).ok().and_then(|raw| {
        super::dates::from_year_day(raw.file_creation_year, raw.file_creation_day_of_year)
    }))
}

/// Parses LAS or LAZ bytes held in memory; `path` names them in errors.
pub fn parse_las(
    bytes: &[u8],
    path: &Path,
    classes: Option<&[u8]>,
) -> Result<PointCloud, CloudError> {
    read_from(Cursor::new(bytes.to_vec()), path, classes)
}

fn read_from<R: Read + Seek + Send + Sync + 'static>(
    read: R,
    path: &Path,
    classes: Option<&[u8]>,
) -> Result<PointCloud, CloudError> {
    // The last line of defence against a decoder panic that the preflight does not
    // foresee: the file is reported as undecodable instead of taking the caller down.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode(read, path, classes)))
        .unwrap_or_else(|panic| Err(decoder_panic(path, &panic)))
}

fn decode<R: Read + Seek + Send + Sync + 'static>(
    read: R,
    path: &Path,
    classes: Option<&[u8]>,
) -> Result<PointCloud, CloudError> {
    let mut points = Vec::new();
    let mut kinds = Vec::new();
    let stream = decode_chunks(read, path, |xyz, class| {
        points.extend_from_slice(xyz);
        kinds.extend_from_slice(class);
        ControlFlow::Continue(())
    })?;
    let all = PointCloud::from_absolute(&points, Some(kinds), stream.crs);
    let points_err = |source| CloudError::Points {
        path: path.to_path_buf(),
        source,
    };
    let all = all.map_err(points_err)?;
    match classes {
        None => Ok(all),
        Some(c) => all.select_classes(c).map_err(points_err),
    }
}

/// What a streamed LAS or LAZ file's header says.
#[derive(Clone, Debug)]
pub struct LasStream {
    /// The header as the `las` crate reads it (transforms, bounds, VLRs, point format).
    pub header: las::Header,
    /// The CRS as the module docs say.
    pub crs: Option<String>,
    /// Points handed to the callback.
    pub points: u64,
}

/// Reads the LAS or LAZ file at `path` chunk by chunk, handing `f` each chunk's absolute
/// coordinates and classes; memory stays at one chunk whatever the file's size. `f`
/// returning `Break` stops the read (what it has seen is then reported). The same
/// checks and errors as [`read_las`].
pub fn stream_las(
    path: &Path,
    mut f: impl FnMut(&[[f64; 3]], &[u8]) -> ControlFlow<()>,
) -> Result<LasStream, CloudError> {
    let file = std::fs::File::open(path).map_err(|source| CloudError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let read = BufReader::new(file);
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        decode_chunks(read, path, &mut f)
    }))
    .unwrap_or_else(|panic| Err(decoder_panic(path, &panic)))
}

fn decoder_panic(path: &Path, panic: &Box<dyn std::any::Any + Send>) -> CloudError {
    let message = panic
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "the decoder panicked".into());
    CloudError::Corrupt {
        path: path.to_path_buf(),
        what: LasDamage::Decoder(message),
    }
}

fn decode_chunks<R: Read + Seek + Send + Sync + 'static>(
    read: R,
    path: &Path,
    mut f: impl FnMut(&[[f64; 3]], &[u8]) -> ControlFlow<()>,
) -> Result<LasStream, CloudError> {
    let las_err = |source| CloudError::Las {
        path: path.to_path_buf(),
        source,
    };
    let mut read = read;
    preflight(&mut read).map_err(|what| CloudError::Corrupt {
        path: path.to_path_buf(),
        what,
    })?;
    let (declared_raw, records) = point_counts(&mut read).unzip();
    let records = records.flatten();
    // A LAZ file cut short has lost the chunk table at its end, and the `las` reader will
    // not start without it: the points before the cut are counted with laz directly.
    if let Some(declared) = declared_raw
        && let Some(read_before_cut) = count_before_lost_table(&mut read, declared)
    {
        return Err(CloudError::Truncated {
            path: path.to_path_buf(),
            read: read_before_cut,
            declared,
        });
    }
    let mut reader = Reader::new(read).map_err(|source| match &source {
        // The LAZ reader looks for its chunk table at the end first: a file cut short
        // fails here, before a point is decoded.
        las::Error::Io(e) | las::Error::LasZipError(laz::LasZipError::IoError(e))
            if e.kind() == std::io::ErrorKind::UnexpectedEof =>
        {
            CloudError::Truncated {
                path: path.to_path_buf(),
                read: None,
                declared: declared_raw.unwrap_or(0),
            }
        }
        _ => las_err(source),
    })?;
    let crs = crs(reader.header()).map_err(las_err)?;
    let declared = reader.header().number_of_points();
    // An uncompressed file holds its records at a fixed size: one cut short is known
    // before decoding, to the record.
    if let Some(records) = records
        && records < declared
    {
        return Err(CloudError::Truncated {
            path: path.to_path_buf(),
            read: Some(records),
            declared,
        });
    }
    let mut data = PointDataBuilder::new().for_header(reader.header()).build();
    let mut seen = 0u64;
    let mut xyz = Vec::new();
    let mut class = Vec::new();
    loop {
        let n = reader.fill_points(CHUNK, &mut data).map_err(|source| {
            // A file cut short fails inside a chunk; say how far it got.
            let eof = |e: &std::io::Error| e.kind() == std::io::ErrorKind::UnexpectedEof;
            match &source {
                las::Error::Io(e) | las::Error::LasZipError(laz::LasZipError::IoError(e))
                    if eof(e) =>
                {
                    CloudError::Truncated {
                        path: path.to_path_buf(),
                        read: Some(seen),
                        declared,
                    }
                }
                _ => las_err(source),
            }
        })?;
        if n == 0 {
            break;
        }
        xyz.clear();
        class.clear();
        xyz.extend(
            data.x()
                .zip(data.y())
                .zip(data.z())
                .map(|((x, y), z)| [x, y, z]),
        );
        class.extend(data.classification());
        seen += n;
        if f(&xyz, &class).is_break() {
            break;
        }
    }
    Ok(LasStream {
        header: reader.header().clone(),
        crs,
        points: seen,
    })
}

/// The header's CRS as the module docs say.
fn crs(header: &las::Header) -> Result<Option<String>, las::Error> {
    if let Some(wkt) = header.get_wkt_crs_bytes() {
        let text = String::from_utf8_lossy(wkt);
        let text = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
        if !text.is_empty() {
            return Ok(Some(text.to_string()));
        }
    }
    let Some(keys) = header.get_geotiff_crs()? else {
        return Ok(None);
    };
    let code = keys
        .get_projected_crs_geo_key_value()
        .filter(|c| EPSG_CODES.contains(c))
        .or_else(|| {
            keys.get_geodetic_crs_geo_key_value()
                .filter(|c| EPSG_CODES.contains(c))
        });
    Ok(code.map(|c| format!("EPSG:{c}")))
}

/// From the raw header: the point count it declares (the 64-bit one of LAS 1.4 where
/// set), and for an uncompressed file how many whole records it holds after its point
/// data offset, up to its first EVLR (`None` for LAZ, whose records have no fixed size).
/// `None` for a header that does not read. Leaves `read` at its start.
fn point_counts<R: Read + Seek>(read: &mut R) -> Option<(u64, Option<u64>)> {
    let counted = (|| {
        let len = read.seek(SeekFrom::End(0)).ok()?;
        read.seek(SeekFrom::Start(0)).ok()?;
        let raw = las::raw::Header::read_from(&mut *read).ok()?;
        let declared = raw
            .large_file
            .map(|l| l.number_of_point_records)
            .filter(|&n| n > 0)
            .unwrap_or(u64::from(raw.number_of_point_records));
        let record = u64::from(raw.point_data_record_length);
        let compressed =
            las::point::Format::new(raw.point_data_record_format).map_or(true, |f| f.is_compressed);
        let records = (!compressed && record > 0).then(|| {
            let end = raw.evlr.map_or(len, |e| e.start_of_first_evlr.min(len));
            end.saturating_sub(u64::from(raw.offset_to_point_data)) / record
        });
        Some((declared, records))
    })();
    let _ = read.seek(SeekFrom::Start(0));
    counted
}

/// Bytes of an EVLR's header: reserved (2), user id (16), record id (2), length (8),
/// description (32).
const EVLR_HEADER: u64 = 60;

/// Checks the sizes the `las` and `laz` readers trust (see the module docs) and leaves
/// `read` at its start. `Err` says what is impossible; a file this cannot read at all is
/// left for the reader to report.
pub fn preflight<R: Read + Seek>(read: &mut R) -> Result<(), LasDamage> {
    let checked = check_sizes(read);
    // Where the reader starts whatever was found; a failed seek shows up there too.
    let _ = read.seek(SeekFrom::Start(0));
    match checked {
        Ok(r) => r,
        Err(_) => Ok(()),
    }
}

/// [`preflight`]'s checks; the outer `Err` is an I/O failure, left to the reader.
fn check_sizes<R: Read + Seek>(read: &mut R) -> std::io::Result<Result<(), LasDamage>> {
    let len = read.seek(SeekFrom::End(0))?;
    read.seek(SeekFrom::Start(0))?;
    let Ok(raw) = las::raw::Header::read_from(&mut *read) else {
        return Ok(Ok(()));
    };
    let record = u64::from(raw.point_data_record_length);
    let counts = [
        Some(u64::from(raw.number_of_point_records)),
        raw.large_file.map(|l| l.number_of_point_records),
    ];
    for n in counts.into_iter().flatten() {
        let end = n
            .checked_mul(record)
            .and_then(|b| b.checked_add(u64::from(raw.offset_to_point_data)));
        if end.is_none() {
            return Ok(Err(LasDamage::PointsOverflow { points: n, record }));
        }
    }
    if let Some(evlr) = raw.evlr
        && let Some(body) = evlr.start_of_first_evlr.checked_add(EVLR_HEADER)
        && body <= len
    {
        read.seek(SeekFrom::Start(evlr.start_of_first_evlr + 20))?;
        let size = read_u64(read)?;
        if size > len - body {
            return Ok(Err(LasDamage::Evlr {
                claimed: size,
                left: len - body,
            }));
        }
    }
    let compressed = las::point::Format::new(raw.point_data_record_format)
        .map(|f| f.is_compressed)
        .unwrap_or(false);
    if compressed {
        if let Some(e) = check_laszip_vlr(read, &raw, len)? {
            return Ok(Err(e));
        }
        // Where laz looks for the chunk table: the offset at the start of the point
        // data, or at the file's end when the writer could not go back to fill it in.
        let data = u64::from(raw.offset_to_point_data);
        read.seek(SeekFrom::Start(data))?;
        let mut table = read_u64(read)? as i64;
        if table <= data as i64 {
            read.seek(SeekFrom::End(-8))?;
            table = read_u64(read)? as i64;
        }
        if table > data as i64 && (table as u64).saturating_add(8) <= len {
            read.seek(SeekFrom::Start(table as u64 + 4))?;
            let mut b = [0u8; 4];
            read.read_exact(&mut b)?;
            let chunks = u64::from(u32::from_le_bytes(b));
            // Each chunk holds at least one byte of compressed points.
            if chunks > len {
                return Ok(Err(LasDamage::Chunks { chunks, len }));
            }
        }
    }
    Ok(Ok(()))
}

/// Bytes of a VLR's header: reserved (2), user id (16), record id (2), length (2),
/// description (32).
const VLR_HEADER: u64 = 54;

/// `None` unless `read` is a LAZ file whose chunk table offset points past its end (the
/// file was cut short after it was written); then `Some` of how many points decode
/// before the cut, itself `None` where that cannot be known (variable-size chunks, whose
/// sizes only the table holds, or a LASzip VLR that does not parse). Leaves `read` at its
/// start.
fn count_before_lost_table<R: Read + Seek + Send + Sync>(
    read: &mut R,
    declared: u64,
) -> Option<Option<u64>> {
    let counted = (|| {
        let len = read.seek(SeekFrom::End(0)).ok()?;
        read.seek(SeekFrom::Start(0)).ok()?;
        let raw = las::raw::Header::read_from(&mut *read).ok()?;
        let compressed =
            las::point::Format::new(raw.point_data_record_format).is_ok_and(|f| f.is_compressed);
        if !compressed {
            return None;
        }
        let data = u64::from(raw.offset_to_point_data);
        read.seek(SeekFrom::Start(data)).ok()?;
        let table = read_u64(read).ok()? as i64;
        // An offset not past the data start means the writer put it at the file's end;
        // a file cut short then has lost it too, but its last bytes do not say so. Only
        // an offset that points beyond the end is known to be a cut.
        if table <= data as i64 || (table as u64).saturating_add(8) <= len {
            return None;
        }
        let Some((at, size)) = laszip_vlr_at(read, &raw, len).ok().flatten() else {
            return Some(None);
        };
        read.seek(SeekFrom::Start(at + VLR_HEADER)).ok()?;
        let mut body = vec![0u8; size as usize];
        read.read_exact(&mut body).ok()?;
        let Ok(vlr) = laz::LazVlr::read_from(body.as_slice()) else {
            return Some(None);
        };
        if vlr.uses_variable_size_chunks() {
            return Some(None);
        }
        read.seek(SeekFrom::Start(data)).ok()?;
        Some(decode_until_cut(&mut *read, data, vlr, declared))
    })();
    let _ = read.seek(SeekFrom::Start(0));
    counted
}

/// Points laz decodes from `read`, positioned at the point data (`data`), before the
/// bytes run out, at most `declared`.
fn decode_until_cut<R: Read + Seek + Send + Sync>(
    read: &mut R,
    data: u64,
    vlr: laz::LazVlr,
    declared: u64,
) -> Option<u64> {
    let record = vlr.items_size() as usize;
    let source = WithheldTableOffset {
        inner: read,
        at: data,
        data,
        withheld: false,
    };
    let mut decoder = laz::LasZipDecompressor::new(source, vlr).ok()?;
    let mut point = vec![0u8; record];
    let mut n = 0;
    while n < declared && decoder.decompress_one(&mut point).is_ok() {
        n += 1;
    }
    Some(n)
}

/// A reader whose first read at the point data's start fails. laz reads the chunk table
/// offset there and, for fixed-size chunks, decodes without a table when that read fails
/// and leaves the reader where it was; when the offset reads and the table it points at
/// does not, it has already moved on and decodes from the wrong byte.
struct WithheldTableOffset<R> {
    inner: R,
    at: u64,
    data: u64,
    withheld: bool,
}

impl<R: Read> Read for WithheldTableOffset<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if !self.withheld && self.at == self.data {
            self.withheld = true;
            return Err(std::io::Error::other("the chunk table is cut off"));
        }
        let n = self.inner.read(buf)?;
        self.at += n as u64;
        Ok(n)
    }
}

impl<R: Seek> Seek for WithheldTableOffset<R> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.at = self.inner.seek(pos)?;
        Ok(self.at)
    }
}

/// Where the LASzip VLR starts and how many bytes of data it holds, `None` where there is
/// none.
fn laszip_vlr_at<R: Read + Seek>(
    read: &mut R,
    raw: &las::raw::Header,
    len: u64,
) -> std::io::Result<Option<(u64, u64)>> {
    let mut at = u64::from(raw.header_size);
    for _ in 0..raw.number_of_variable_length_records {
        if at + VLR_HEADER > len {
            return Ok(None);
        }
        read.seek(SeekFrom::Start(at))?;
        let mut head = [0u8; VLR_HEADER as usize];
        read.read_exact(&mut head)?;
        let user = &head[2..18];
        let record = u16::from_le_bytes([head[18], head[19]]);
        let size = u64::from(u16::from_le_bytes([head[20], head[21]]));
        if user.starts_with(b"laszip encoded") && record == 22204 {
            return Ok(Some((at, size)));
        }
        at += VLR_HEADER + size;
    }
    Ok(None)
}

/// The LASzip VLR's items: at least one (laz panics on none), their sizes adding up to
/// the header's record length (laz slices records by them). `num_items` sits 32 bytes
/// into the VLR's data, 6 bytes per item after it.
fn check_laszip_vlr<R: Read + Seek>(
    read: &mut R,
    raw: &las::raw::Header,
    len: u64,
) -> std::io::Result<Option<LasDamage>> {
    let Some((at, size)) = laszip_vlr_at(read, raw, len)? else {
        return Ok(None);
    };
    if size < 34 {
        return Ok(Some(LasDamage::LaszipVlrSize { size }));
    }
    read.seek(SeekFrom::Start(at + VLR_HEADER + 32))?;
    let mut n = [0u8; 2];
    read.read_exact(&mut n)?;
    let items = u64::from(u16::from_le_bytes(n));
    if items == 0 || 34 + 6 * items > size {
        return Ok(Some(LasDamage::LaszipItems { items, size }));
    }
    // Each item: type, size, version (u16 each); the sizes add up to the record.
    let mut bytes = 0u64;
    for _ in 0..items {
        let mut item = [0u8; 6];
        read.read_exact(&mut item)?;
        bytes += u64::from(u16::from_le_bytes([item[2], item[3]]));
    }
    let record = u64::from(raw.point_data_record_length);
    Ok((bytes != record).then_some(LasDamage::LaszipRecord {
        items: bytes,
        record,
    }))
}

fn read_u64<R: Read>(read: &mut R) -> std::io::Result<u64> {
    let mut b = [0u8; 8];
    read.read_exact(&mut b)?;
    Ok(u64::from_le_bytes(b))
}
