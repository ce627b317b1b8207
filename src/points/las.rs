//! The LAS and LAZ reader, over the `las` crate (with its `laz` feature).
//!
//! Coordinates are the `las` crate's: the stored integers times the header's scale plus its
//! offset, in `f64`. Points are read in batches, so memory follows the points actually present.
//!
//! Before the `las` crate sees the file, the header's sizes are checked against the file: point
//! count times record length must not overflow a file offset, an extended VLR must lie inside the
//! file, and a LAZ chunk table may not claim more chunks than the file could hold. Each of these
//! would otherwise make `las` or `laz` panic or attempt an allocation far larger than the file.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use glam::DVec3;
use las::PointDataBuilder;

use super::error::ReadError;
use super::ids::{IdError, LasIdColumn, TreeIds};
use super::{guard, Format};

/// Points decoded per call into the `las` crate.
const BATCH: u64 = 1 << 16;

/// At most this many bytes of raw records per batch: the `las` crate sizes its buffer as points
/// times record length before decoding, and a record length of up to 65,535 bytes in a corrupt
/// LAZ header would make that 4 GiB (found by fuzzing).
const BATCH_BYTES: u64 = 1 << 24;

/// Bytes of an extended VLR's header, before its data.
const EVLR_HEADER_LEN: u64 = 60;

/// Offset of the record length (a `u64`) within an extended VLR's header.
const EVLR_LENGTH_OFFSET: u64 = 20;

/// What a LAS or LAZ file holds for us: the points, each point's classification (the class
/// number, without the legacy formats' flag bits), and whether the file was compressed.
pub(crate) struct LasPoints {
    pub points: Vec<DVec3>,
    pub classes: Vec<u8>,
    pub format: Format,
    /// The coordinate reference system the header names ([`crs`]).
    pub crs: Option<String>,
    /// With `tree_ids` asked for: the ids, read from the same decoded batches as the points.
    pub ids: Option<Result<TreeIds, IdError>>,
}

/// Reads the points of a LAS or LAZ file of `file_len` bytes from `input` (positioned anywhere),
/// and whether it was compressed; with `tree_ids` `Some(name)`, also the tree ids of attribute
/// `name` (or the usual names). `path` is only used in errors.
pub(crate) fn read_las<R>(
    path: &Path,
    mut input: R,
    file_len: u64,
    tree_ids: Option<Option<&str>>,
) -> Result<LasPoints, ReadError>
where
    R: Read + Seek + Send + Sync + 'static,
{
    let raw = open_header(path, &mut input, file_len)?;
    let slot = std::sync::Mutex::new(Some(input));
    let decode = || {
        let taken = slot.lock().ok().and_then(|mut s| s.take());
        let Some(input) = taken else {
            return Err(ReadError::ParserPanicked {
                path: path.to_path_buf(),
                library: "las",
                message: "the decoder thread failed".into(),
            });
        };
        let input = StackBounded::new(input);
        guard(path, "las", || {
            read_checked(path, &raw, file_len, input, tree_ids)
        })
    };
    // On a thread of its own with a deep stack, so that `StackBounded` can stop a runaway
    // recursion in the decoder long before the stack ends. If no such thread can be made, decode
    // here: the bound then still stops a recursion that grows past it before the stack's end.
    std::thread::scope(|scope| {
        match std::thread::Builder::new()
            .name("las-decoder".into())
            .stack_size(DECODER_STACK)
            .spawn_scoped(scope, decode)
        {
            Ok(handle) => handle.join().unwrap_or_else(|_| {
                Err(ReadError::ParserPanicked {
                    path: path.to_path_buf(),
                    library: "las",
                    message: "the decoder thread failed".into(),
                })
            }),
            Err(_) => decode(),
        }
    })
}

/// The stack of the decoding thread: reserved, and only committed as far as it is used.
const DECODER_STACK: usize = 512 << 20;

/// How deep the decoder may recurse (in bytes of stack) before its reads fail.
const DECODER_STACK_LIMIT: usize = 256 << 20;

/// An approximate address of the current stack top (a local's address; safe code).
#[inline(never)]
fn stack_address() -> usize {
    let marker = 0u8;
    std::hint::black_box(&marker) as *const u8 as usize
}

/// A reader that fails once the stack has grown [`DECODER_STACK_LIMIT`] beyond where it was
/// made. `laz`'s GPS-time decompressor recurses once per "switch sequence" symbol, and corrupt
/// data can decode millions of them in a row: a stack overflow (an abort, found by fuzzing)
/// instead of an error. The arithmetic decoder reads a byte from its source every few hundred
/// symbols at most, so the recursion meets this check while there is stack to spare, and the
/// error unwinds it through `?`.
struct StackBounded<R> {
    inner: R,
    base: usize,
}

impl<R> StackBounded<R> {
    fn new(inner: R) -> Self {
        StackBounded {
            inner,
            base: stack_address(),
        }
    }
}

impl<R: Read> Read for StackBounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.base.saturating_sub(stack_address()) > DECODER_STACK_LIMIT {
            return Err(std::io::Error::other(
                "the LAZ decoder recursed too deep: corrupt compressed data",
            ));
        }
        self.inner.read(buf)
    }
}

impl<R: Seek> Seek for StackBounded<R> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

fn header_error(path: &Path, problem: String) -> ReadError {
    ReadError::LasHeader {
        path: path.to_path_buf(),
        problem,
    }
}

/// Reads a little-endian `u64` (or `i64` bits) at `position`, if the file holds one there.
fn read_u64_at<R: Read + Seek>(input: &mut R, position: u64, file_len: u64) -> Option<u64> {
    if position.checked_add(8)? > file_len {
        return None;
    }
    input.seek(SeekFrom::Start(position)).ok()?;
    let mut buf = [0u8; 8];
    input.read_exact(&mut buf).ok()?;
    Some(u64::from_le_bytes(buf))
}

/// Checks the sizes in the header that the `las` and `laz` crates trust.
/// The raw header of a LAS/LAZ input, read from its start and checked against the file
/// ([`check_raw_header`]); the input is left at its start again, for the `las` reader. Both
/// readers ([`read_las`], [`read_laz_ids`]) open a file this way.
fn open_header<R: Read + Seek>(
    path: &Path,
    input: &mut R,
    file_len: u64,
) -> Result<las::raw::Header, ReadError> {
    let io = |e| ReadError::io(path, e);
    input.rewind().map_err(io)?;
    let raw = las::raw::Header::read_from(&mut *input).map_err(|source| ReadError::Las {
        path: path.to_path_buf(),
        point: None,
        source,
    })?;
    check_raw_header(path, &raw, file_len, input)?;
    input.rewind().map_err(io)?;
    Ok(raw)
}

fn check_raw_header<R: Read + Seek>(
    path: &Path,
    raw: &las::raw::Header,
    file_len: u64,
    input: &mut R,
) -> Result<(), ReadError> {
    let record_len = u64::from(raw.point_data_record_length);
    let legacy = u64::from(raw.number_of_point_records);
    let large = raw.large_file.map_or(0, |lf| lf.number_of_point_records);
    let count = legacy.max(large);
    let offset = u64::from(raw.offset_to_point_data);
    if count
        .checked_mul(record_len)
        .and_then(|bytes| bytes.checked_add(offset))
        .is_none()
    {
        return Err(header_error(
            path,
            format!("{count} points of {record_len} bytes overflow a 64-bit file offset"),
        ));
    }

    if let Some(evlr) = raw.evlr {
        let start = evlr.start_of_first_evlr;
        let outside = |what: &str| {
            header_error(
                path,
                format!(
                    "the first extended VLR (at byte {start}) {what} past the end of the file \
                     ({file_len} bytes)"
                ),
            )
        };
        let data_start = start
            .checked_add(EVLR_HEADER_LEN)
            .filter(|&end| end <= file_len)
            .ok_or_else(|| outside("starts"))?;
        let len = read_u64_at(input, start + EVLR_LENGTH_OFFSET, file_len)
            .ok_or_else(|| outside("starts"))?;
        if overflows_or_exceeds(data_start.checked_add(len), file_len) {
            return Err(outside("ends"));
        }
    }

    let compressed = raw.point_data_record_format & 0x80 != 0;
    if compressed {
        check_chunk_table(path, offset, file_len, input)?;
        check_layered_chunks(path, raw, file_len, input)?;
    }
    Ok(())
}

/// The LASzip VLR's user id and record id.
const LASZIP_USER_ID: &[u8] = b"laszip encoded";
const LASZIP_RECORD_ID: u16 = 22204;

/// The LASzip VLR of a compressed file, if it can be found and parsed (if not, `las` reports it).
fn laszip_vlr<R: Read + Seek>(raw: &las::raw::Header, input: &mut R) -> Option<laz::LazVlr> {
    input
        .seek(SeekFrom::Start(u64::from(raw.header_size)))
        .ok()?;
    for _ in 0..raw.number_of_variable_length_records {
        let vlr = las::raw::Vlr::read_from(&mut *input, false).ok()?;
        if vlr.user_id.starts_with(LASZIP_USER_ID) && vlr.record_id == LASZIP_RECORD_ID {
            return laz::LazVlr::from_buffer(&vlr.data).ok();
        }
    }
    None
}

/// The layered LAZ compressors (point formats 6 to 10) start every chunk with its first point
/// raw, a point count and one byte size per layer, and `laz` allocates a buffer of each size
/// before reading the layer: a corrupt size is an allocation of up to 4 GiB per layer (found by
/// fuzzing). Walks the chunks as the decoder will (each one follows the previous one's layers)
/// and checks that every chunk's layers end inside the file.
fn check_layered_chunks<R: Read + Seek>(
    path: &Path,
    raw: &las::raw::Header,
    file_len: u64,
    input: &mut R,
) -> Result<(), ReadError> {
    use laz::LazItemType as T;
    let Some(vlr) = laszip_vlr(raw, input) else {
        return Ok(());
    };
    let mut layers = 0u64;
    let mut first_point = 0u64;
    let mut layered = false;
    for item in vlr.items() {
        first_point += u64::from(item.size());
        layers += match item.item_type() {
            T::Point14 => {
                layered = true;
                9
            }
            T::RGB14 | T::WavePacket14 => 1,
            T::RGBNIR14 => 2,
            T::Byte14(n) => u64::from(n),
            T::Byte(_) | T::Point10 | T::GpsTime | T::RGB12 | T::WavePacket13 => 0,
        };
    }
    if !layered {
        return Ok(());
    }
    let data_start = u64::from(raw.offset_to_point_data);
    let fixed = (!vlr.uses_variable_size_chunks()).then(|| u64::from(vlr.chunk_size()));
    // The decoder reads chunk after chunk until it has the declared points. With fixed-size
    // chunks so does this walk; with variable-size ones the counts come from the chunk table,
    // which follows the chunks, so the walk stops there (or at the end of the file).
    let end = match fixed {
        Some(_) => file_len,
        None => read_u64_at(input, data_start, file_len)
            .filter(|&t| t > data_start && t <= file_len)
            .unwrap_or(file_len),
    };
    let declared = u64::from(raw.number_of_point_records)
        .max(raw.large_file.map_or(0, |lf| lf.number_of_point_records));
    let header_len = first_point + 4 + 4 * layers;
    let mut pos = data_start + 8;
    let mut covered = 0u64;
    let mut chunk = 0u64;
    while covered < declared && pos.saturating_add(header_len) <= end {
        let mut head = vec![0u8; (4 + 4 * layers) as usize];
        if input.seek(SeekFrom::Start(pos + first_point)).is_err()
            || input.read_exact(&mut head).is_err()
        {
            return Ok(());
        }
        let word = |k: usize| {
            u64::from(u32::from_le_bytes([
                head[4 * k],
                head[4 * k + 1],
                head[4 * k + 2],
                head[4 * k + 3],
            ]))
        };
        let count = word(0);
        let bytes: u64 = (1..=layers as usize).map(word).sum();
        let chunk_end = pos + header_len + bytes;
        if chunk_end > file_len {
            return Err(header_error(
                path,
                format!(
                    "LAZ chunk {chunk} (at byte {pos}) declares {bytes} bytes of compressed layers, \
                     past the end of the file ({file_len} bytes)"
                ),
            ));
        }
        covered = covered.saturating_add(fixed.unwrap_or(count).max(1));
        pos = chunk_end;
        chunk += 1;
    }
    Ok(())
}

/// `laz` allocates the chunk table for the count it reads before reading the entries. Every chunk
/// starts with one raw point record (20 bytes or more), so a file cannot hold more chunks than an
/// eighth of its size.
fn check_chunk_table<R: Read + Seek>(
    path: &Path,
    data_start: u64,
    file_len: u64,
    input: &mut R,
) -> Result<(), ReadError> {
    // Where `laz` looks for the table: at the start of the point data, or else in the last eight
    // bytes of the file. A missing table is left for `laz` to report.
    let after = |pos: Option<u64>| pos.filter(|&p| p as i64 > data_start as i64);
    let table = after(read_u64_at(input, data_start, file_len)).or_else(|| {
        let last = file_len.checked_sub(8)?;
        after(read_u64_at(input, last, file_len))
    });
    let Some(table) = table else { return Ok(()) };
    let Some(chunks) = table
        .checked_add(4)
        .and_then(|at| read_u64_at(input, at, file_len))
        .map(|word| word & 0xffff_ffff)
    else {
        // The table lies past the end: `laz` fails on it with an I/O error.
        return Ok(());
    };
    if chunks > file_len / 8 {
        return Err(header_error(
            path,
            format!("the LAZ chunk table claims {chunks} chunks in a file of {file_len} bytes"),
        ));
    }
    Ok(())
}

/// Whether an end offset overflowed (`None`) or lies past `limit`.
fn overflows_or_exceeds(end: Option<u64>, limit: u64) -> bool {
    end.is_none_or(|end| end > limit)
}

fn read_checked<R>(
    path: &Path,
    raw: &las::raw::Header,
    file_len: u64,
    input: R,
    tree_ids: Option<Option<&str>>,
) -> Result<LasPoints, ReadError>
where
    R: Read + Seek + Send + Sync + 'static,
{
    let las_error = |point, source| ReadError::Las {
        path: path.to_path_buf(),
        point,
        source,
    };
    let declared_raw = u64::from(raw.number_of_point_records)
        .max(raw.large_file.map_or(0, |lf| lf.number_of_point_records));
    let mut reader = las::Reader::new(input).map_err(|e| {
        if ends_early(&e) {
            // The LAZ chunk table, read up front, is missing: the file was cut short.
            ReadError::LasTruncated {
                path: path.to_path_buf(),
                point: 0,
                declared: declared_raw,
            }
        } else {
            las_error(None, e)
        }
    })?;
    let header = reader.header();
    let crs = crs(header);
    let declared = header.number_of_points();
    let compressed = header.point_format().is_compressed;
    let record_len = u64::from(header.point_format().len());
    let mut batch = PointDataBuilder::new().for_header(header).build();
    let column = tree_ids.map(|name| LasIdColumn::choose(path, header, name));

    if !compressed {
        check_point_records(path, raw, file_len, declared, record_len)?;
    }
    // A capacity hint only: bounded by the file's size when compressed.
    let hint = if compressed {
        declared.min(file_len)
    } else {
        declared
    };
    let mut points = Vec::with_capacity(usize::try_from(hint).unwrap_or(0));
    let mut classes = Vec::with_capacity(points.capacity());
    let mut ids = Vec::with_capacity(match column {
        Some(Ok(_)) => points.capacity(),
        _ => 0,
    });
    let batch_points = (BATCH_BYTES / record_len.max(1)).clamp(1, BATCH);
    while (points.len() as u64) < declared {
        let first = points.len() as u64;
        let n = reader.fill_points(batch_points, &mut batch).map_err(|e| {
            if ends_early(&e) {
                ReadError::LasTruncated {
                    path: path.to_path_buf(),
                    point: first,
                    declared,
                }
            } else {
                las_error(Some(first), e)
            }
        })?;
        if n == 0 {
            break;
        }
        points.extend(
            batch
                .x()
                .zip(batch.y())
                .zip(batch.z())
                .map(|((x, y), z)| DVec3::new(x, y, z)),
        );
        classes.extend(batch.classification());
        if let Some(Ok(column)) = &column {
            column.extend(&batch, &mut ids);
        }
    }
    let found = points.len() as u64;
    if found != declared {
        return Err(ReadError::LasCountMismatch {
            path: path.to_path_buf(),
            declared,
            found,
        });
    }
    let format = if compressed { Format::Laz } else { Format::Las };
    Ok(LasPoints {
        points,
        classes,
        format,
        crs,
        ids: column.map(|c| c.map(|c| c.finish(ids))),
    })
}

/// The EPSG code a LAS header's GeoTIFF keys or WKT name, as `EPSG:N`.
fn crs(header: &las::Header) -> Option<String> {
    for vlr in header.all_vlrs() {
        let user = vlr.user_id.trim_end_matches('\0');
        if user != "LASF_Projection" {
            continue;
        }
        if vlr.record_id == 34735 {
            // GeoKeyDirectory: a header of 4 u16, then entries of 4 u16 (key, location, count,
            // value); 3072 is ProjectedCSTypeGeoKey, 2048 GeographicTypeGeoKey.
            let words: Vec<u16> = vlr
                .data
                .chunks_exact(2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]))
                .collect();
            for key in [3072, 2048] {
                let found = words
                    .get(4..)
                    .unwrap_or(&[])
                    .chunks_exact(4)
                    .find(|e| e[0] == key && e[1] == 0 && e[3] != 0 && e[3] != 32767);
                if let Some(e) = found {
                    return Some(format!("EPSG:{}", e[3]));
                }
            }
        }
        if vlr.record_id == 2112 {
            let wkt = String::from_utf8_lossy(&vlr.data);
            // The last AUTHORITY["EPSG","N"] is the whole system's.
            let at = wkt.rfind("AUTHORITY[\"EPSG\",\"")?;
            let rest = &wkt[at + 18..];
            let code: String = rest.chars().take_while(char::is_ascii_digit).collect();
            if !code.is_empty() {
                return Some(format!("EPSG:{code}"));
            }
        }
    }
    None
}

/// Whether a `las` error is the data running out.
fn ends_early(e: &las::Error) -> bool {
    let io = match e {
        las::Error::Io(io) | las::Error::LasZipError(laz::LasZipError::IoError(io)) => io,
        _ => return false,
    };
    io.kind() == std::io::ErrorKind::UnexpectedEof
}

/// In an uncompressed file the point records fill the bytes from the point data offset to the
/// first extended VLR (or internal waveform data, or the end of the file): their number must be
/// the header's count. Less than one record of padding is tolerated; where extended VLRs follow,
/// padding of any length is (the format allows it), so only a shortfall is an error.
fn check_point_records(
    path: &Path,
    raw: &las::raw::Header,
    file_len: u64,
    declared: u64,
    record_len: u64,
) -> Result<(), ReadError> {
    if record_len == 0 {
        return Err(header_error(path, "point record length is 0".to_string()));
    }
    let offset = u64::from(raw.offset_to_point_data);
    let evlr_start = raw.evlr.map(|e| e.start_of_first_evlr);
    // Global encoding bit 1: waveform data packets inside this file.
    let waveform_start = raw
        .start_of_waveform_data_packet_record
        .filter(|_| raw.global_encoding & 2 != 0);
    let end = [evlr_start, waveform_start]
        .into_iter()
        .flatten()
        .filter(|&p| p > offset && p <= file_len)
        .fold(file_len, u64::min);
    let found = end.saturating_sub(offset) / record_len;
    let followed = end < file_len;
    if found < declared || (found > declared && !followed) {
        return Err(ReadError::LasCountMismatch {
            path: path.to_path_buf(),
            declared,
            found,
        });
    }
    Ok(())
}

/// What the forest's index pass needs of a LAZ file, read without its coordinates: its points,
/// its CRS and its tree ids.
pub(crate) struct LazIds {
    pub points: usize,
    pub crs: Option<String>,
    pub ids: Result<TreeIds, IdError>,
}

/// The tree ids of a LAZ file in one of LAS 1.4's layered point formats (6 to 10), decoding
/// only the layers the ids are in (and the x, y layer, which the format always decodes): the
/// index pass of a catalogue reads every tile twice, and this makes its first read cheaper.
/// `None` where that does not apply (not LAZ, an older point format, no LASzip record) or where
/// the header's scale and offset would let a coordinate out of the accepted range: there the
/// caller reads the file whole, so that every check still happens in the first read.
///
/// # Errors
/// As [`read_las`]'s, for the parts of the file read here.
pub(crate) fn read_laz_ids(
    path: &Path,
    tree_id: Option<&str>,
) -> Result<Option<LazIds>, ReadError> {
    let io = |e| ReadError::io(path, e);
    let mut file = std::fs::File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let raw = open_header(path, &mut file, file_len)?;
    let Ok(reader) = guard(path, "las", || {
        las::Reader::new(std::io::BufReader::new(file)).map_err(|source| ReadError::Las {
            path: path.to_path_buf(),
            point: None,
            source,
        })
    }) else {
        return Ok(None);
    };
    let header = reader.header();
    let format = *header.point_format();
    let layered = format.to_u8().is_ok_and(|f| f >= 6);
    if !format.is_compressed || !layered || !coordinates_in_range(header) {
        return Ok(None);
    }
    let Some(laszip) = header.all_vlrs().find(|v| {
        v.user_id.trim_end_matches('\0') == laz::LazVlr::USER_ID
            && v.record_id == laz::LazVlr::RECORD_ID
    }) else {
        return Ok(None);
    };
    let Ok(laszip) = laz::LazVlr::from_buffer(&laszip.data) else {
        return Ok(None);
    };
    let declared = header.number_of_points();
    if declared == 0 {
        return Ok(None);
    }
    let crs = crs(header);
    let points = usize::try_from(declared).unwrap_or(usize::MAX);
    let column = match LasIdColumn::choose(path, header, tree_id) {
        Ok(c) => c,
        Err(e) => {
            return Ok(Some(LazIds {
                points,
                crs,
                ids: Err(e),
            }))
        }
    };
    let record_len = usize::from(format.len());
    let mut input = std::fs::File::open(path).map_err(io)?;
    input
        .seek(SeekFrom::Start(u64::from(raw.offset_to_point_data)))
        .map_err(io)?;
    let values = guard(path, "laz", || {
        let truncated = |point| ReadError::LasTruncated {
            path: path.to_path_buf(),
            point,
            declared,
        };
        let mut decoder = laz::LasZipDecompressor::selective(
            std::io::BufReader::new(input),
            laszip,
            column.layers(),
        )
        .map_err(|_| truncated(0))?;
        let batch = (BATCH_BYTES / record_len.max(1) as u64).clamp(1, BATCH);
        let mut values = Vec::with_capacity(points.min(file_len as usize));
        let mut buffer = vec![0u8; batch as usize * record_len];
        let mut read = 0u64;
        while read < declared {
            let n = (declared - read).min(batch) as usize;
            let records = &mut buffer[..n * record_len];
            decoder.decompress_many(records).map_err(|e| {
                if e.kind() == std::io::ErrorKind::UnexpectedEof {
                    truncated(read)
                } else {
                    ReadError::Las {
                        path: path.to_path_buf(),
                        point: Some(read),
                        source: las::Error::Io(e),
                    }
                }
            })?;
            column.extend_raw(records, record_len, &mut values);
            read += n as u64;
        }
        Ok(values)
    })?;
    Ok(Some(LazIds {
        points,
        crs,
        ids: Ok(column.finish(values)),
    }))
}

/// Whether every coordinate the header's scales and offsets allow is inside the accepted range
/// ([`super::range`]): below the largest magnitude, and zero or above the smallest.
fn coordinates_in_range(header: &las::Header) -> bool {
    let t = header.transforms();
    [t.x, t.y, t.z].iter().all(|t| {
        let largest = t.offset.abs() + t.scale.abs() * f64::from(i32::MAX) + 1.0;
        largest < super::range::MAX_COORDINATE
            && t.scale.abs() >= 1e-20
            && (t.offset == 0.0 || t.offset.abs() >= 1e-10)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::read_points;
    use las::{Builder, Point, Transform, Vector, Writer};
    use std::path::PathBuf;

    /// cm-rounded coordinates around a georeferenced offset.
    fn sample(n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let i = i as f64;
                DVec3::new(
                    121_907.39 + (i * 7.0 % 1201.0) / 100.0,
                    487_427.91 + (i * 13.0 % 1277.0) / 100.0,
                    1.86 + (i * 3.0 % 1451.0) / 100.0,
                )
            })
            .collect()
    }

    fn write(path: &Path, points: &[DVec3], version: (u8, u8)) {
        let mut builder = Builder::from(version);
        builder.point_format = las::point::Format::new(if version.1 >= 4 { 7 } else { 3 }).unwrap();
        let t = |offset| Transform {
            scale: 0.01,
            offset,
        };
        builder.transforms = Vector {
            x: t(121_907.0),
            y: t(487_427.0),
            z: t(0.0),
        };
        let header = builder.into_header().unwrap();
        let mut writer = Writer::from_path(path, header).unwrap();
        for p in points {
            writer
                .write_point(Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                    gps_time: Some(1.0),
                    color: Some(las::Color::new(1, 2, 3)),
                    ..Default::default()
                })
                .unwrap();
        }
        writer.close().unwrap();
    }

    /// What the `las` crate's own point iterator gives: the reference.
    fn reference(path: &Path) -> Vec<DVec3> {
        let mut reader = las::Reader::from_path(path).unwrap();
        let data = reader.read_all().unwrap();
        data.points()
            .map(|p| {
                let p = p.unwrap();
                DVec3::new(p.x, p.y, p.z)
            })
            .collect()
    }

    fn temp(name: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        (dir, path)
    }

    #[test]
    fn las_and_laz_written_by_the_las_crate_round_trip() {
        // More than one batch, and a partial last one.
        let points = sample(2 * BATCH as usize + 123);
        for (name, version, format) in [
            ("a.las", (1, 2), Format::Las),
            ("b.LAZ", (1, 2), Format::Laz),
            ("c.las", (1, 4), Format::Las),
            ("d.laz", (1, 4), Format::Laz),
        ] {
            let (_dir, path) = temp(name);
            write(&path, &points, version);
            let cloud = read_points(&path).unwrap();
            assert_eq!(cloud.format, format, "{name}");
            assert_eq!(cloud.points.len(), points.len(), "{name}");
            assert_eq!(cloud.points, reference(&path), "{name}");
            for (got, want) in cloud.points.iter().zip(&points) {
                // x*scale+offset of the rounded integer: within half a scale step of the input.
                assert!(
                    (*got - *want).abs().max_element() <= 0.005 + 1e-9,
                    "{name}: {got} {want}"
                );
            }
        }
    }

    #[test]
    fn a_truncated_las_file_is_an_error() {
        let (_dir, path) = temp("t.las");
        write(&path, &sample(100), (1, 2));
        let bytes = std::fs::read(&path).unwrap();
        // Point format 3 records are 34 bytes: cut two and a half.
        std::fs::write(&path, &bytes[..bytes.len() - 85]).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::LasCountMismatch {
                    declared: 100,
                    found: 97,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("declares 100 points"), "{err}");
    }

    #[test]
    fn a_header_count_below_the_records_is_an_error() {
        let (_dir, path) = temp("u.las");
        write(&path, &sample(100), (1, 2));
        let mut bytes = std::fs::read(&path).unwrap();
        // Legacy point count at byte 107.
        bytes[107..111].copy_from_slice(&90u32.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::LasCountMismatch {
                    declared: 90,
                    found: 100,
                    ..
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn absurd_header_numbers_are_errors_not_panics() {
        let (_dir, path) = temp("v.las");
        write(&path, &sample(10), (1, 4));
        let good = std::fs::read(&path).unwrap();

        // LAS 1.4: large-file point count (byte 247) of 2^62.
        let mut bytes = good.clone();
        bytes[107..111].copy_from_slice(&0u32.to_le_bytes());
        bytes[247..255].copy_from_slice(&(1u64 << 62).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(matches!(err, ReadError::LasHeader { .. }), "{err:?}");

        // An extended VLR said to start past the end of the file.
        let mut bytes = good.clone();
        bytes[235..243].copy_from_slice(&(good.len() as u64 + 10).to_le_bytes());
        bytes[243..247].copy_from_slice(&1u32.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(matches!(err, ReadError::LasHeader { .. }), "{err:?}");

        // Not a LAS file at all.
        std::fs::write(&path, b"LASF but not really").unwrap();
        assert!(matches!(read_points(&path), Err(ReadError::Las { .. })));
        std::fs::write(&path, b"").unwrap();
        assert!(matches!(read_points(&path), Err(ReadError::Empty { .. })));
    }

    #[test]
    fn a_truncated_laz_file_is_an_error() {
        let (_dir, path) = temp("t.laz");
        write(&path, &sample(5000), (1, 2));
        let bytes = std::fs::read(&path).unwrap();
        // Cut inside the point data: the specific error, naming the header's count.
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let err = read_points(&path).unwrap_err();
        assert!(
            matches!(err, ReadError::LasTruncated { declared: 5000, .. }),
            "{err:?}"
        );
        assert!(
            err.to_string().contains("the point data ends early"),
            "{err}"
        );
        for keep in [bytes.len() - 8, bytes.len() / 2, 400, 240] {
            std::fs::write(&path, &bytes[..keep]).unwrap();
            let err = read_points(&path).unwrap_err();
            assert!(
                matches!(
                    err,
                    ReadError::Las { .. }
                        | ReadError::LasTruncated { .. }
                        | ReadError::LasCountMismatch { .. }
                        | ReadError::LasHeader { .. }
                ),
                "keep {keep}: {err:?}"
            );
        }
    }

    #[test]
    fn an_empty_las_file_holds_no_points() {
        let (_dir, path) = temp("e.las");
        write(&path, &[], (1, 2));
        assert!(matches!(
            read_points(&path),
            Err(ReadError::NoPoints { .. })
        ));
    }
}
