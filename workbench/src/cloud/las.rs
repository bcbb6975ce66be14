//! The cloud as LAS 1.4 (ASPRS LAS Specification 1.4 R15, 2019), written with the `las`
//! crate: point data record format 6 (§2.6.6: GPS time, 16-bit intensity, classification
//! 0–255, point source ID), coordinates in the WGS 84 UTM zone of the cloud's origin with a
//! scale of 1 mm and offsets at the data, the CRS as an OGC WKT VLR (§2.5,
//! `LASF_Projection`/2112, global encoding bit 4 set), GPS time as adjusted standard GPS time
//! (global encoding bit 0: GPS seconds − 10⁹), Z the WGS 84 ellipsoidal height.
//!
//! The las crate builds the header and the VLRs and writes them; the records are encoded
//! here in the layout of §2.6.6 and written as they are, with their count and bounds gathered
//! while encoding. The crate's per-[`Point`] path (`build_from_points`, then `write_to` field
//! by field) encodes 10 M points per CPU second on this machine against 26 M for the direct
//! encoding, and its `Writer::write_points` decodes every record again for the header's
//! statistics (`Header::add_point_data`, 29 M per CPU second): on two cores the two stages
//! held the export to 16 M points/s (measured 2026-12, release). Tests hold the records and
//! the whole file byte for byte equal to the crate's own writer. Encoding (on every core) and
//! writing (one thread) overlap.
//!
//! Intensity is the scanner's remission on 16 bits (§2.6.6 asks intensity to be normalised
//! to 0–65535); the point source ID names the scanner ([`super::Scanner`]: 1 LMS111,
//! 2 LMS400); classes are [`PointClass::code`] (ASPRS Table 17: 1 other, 11 road surface,
//! 17 bridge deck for every overhead structure; user classes 64 kerb, 65 marking, 66 wall).

use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

#[cfg(test)]
use las::point::Classification;
use las::point::Format;
use las::Point;
use las::{Builder, GpsTimeType, Header, Transform, Vector, Version};
#[cfg(test)]
use las::{PointDataBuilder, Writer};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::georef::LocalFrame;
use super::utm::{Utm, Zone};
use super::{Cloud, CloudError, CloudPoint, PointClass};
use crate::nav::earth::Geodetic;

/// Coordinate scale, m per unit (1 mm: the scanners' resolution is 1 mm, their noise 3–12 mm).
pub const SCALE_M: f64 = 0.001;
/// Adjusted standard GPS time is GPS time minus this, s (LAS 1.4 R15 §2.4, global encoding).
pub const ADJUSTED_GPS_OFFSET_S: f64 = 1e9;
/// Points encoded together (in parallel, then written as one slab).
const CHUNK_POINTS: usize = 1 << 16;
/// Bytes of a point data record format 6 (LAS 1.4 R15 Table 20).
pub const FORMAT6_RECORD_BYTES: usize = 30;
/// Encoded slabs queued for the writing thread.
const QUEUED_SLABS: usize = 8;
/// Side of the squares over which the projection is taken as affine, m: its curvature
/// terms (of order d²/R over half a diagonal, 45 m) stay below 0.5 mm.
pub const AFFINE_CELL_M: f64 = 64.0;
/// The LAS header's system identifier (§2.4: "hardware system that created the data").
const SYSTEM_IDENTIFIER: &str = "roadscan LMS111+LMS400";

/// What to write.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LasOptions {
    /// Every `every`-th point of those selected (0 and 1: all).
    pub every: usize,
    /// Only these classes; `None`: all.
    pub classes: Option<Vec<PointClass>>,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct LasSummary {
    pub path: PathBuf,
    pub points: u64,
    /// Points per class, in code order.
    pub by_class: BTreeMap<u8, u64>,
    pub zone: Zone,
    pub epsg: u32,
    pub crs_name: String,
    /// Bounds of the written coordinates: easting, northing, ellipsoidal height, m.
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
}

/// East/north/up of the cloud to UTM easting, northing and ellipsoidal height: exact at the
/// centre of each [`AFFINE_CELL_M`] square, affine (its Jacobian by central differences)
/// within it. The exact transform costs microseconds a point; this costs a few multiplies.
#[derive(Debug, Clone)]
pub struct Projector {
    frame: LocalFrame,
    utm: Utm,
    cells: std::collections::HashMap<(i32, i32), Affine>,
    last: Option<((i32, i32), Affine)>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Affine {
    centre_enu: Vector3<f64>,
    centre_out: Vector3<f64>,
    jacobian: Matrix3<f64>,
}

impl Projector {
    pub fn new(origin: Geodetic, utm: Utm) -> Self {
        Self {
            frame: LocalFrame::new(origin),
            utm,
            cells: std::collections::HashMap::new(),
            last: None,
        }
    }

    /// Easting, northing, height of the point at `enu`, exactly (through ECEF and Krüger).
    pub fn exact(&self, enu: &Vector3<f64>) -> Vector3<f64> {
        let g = self.frame.geodetic_of(enu);
        let (e, n) = self.utm.forward_rad(g.lat_rad, g.lon_rad);
        Vector3::new(e, n, g.h_m)
    }

    fn affine(&self, key: (i32, i32)) -> Affine {
        let c = Vector3::new(
            (f64::from(key.0) + 0.5) * AFFINE_CELL_M,
            (f64::from(key.1) + 0.5) * AFFINE_CELL_M,
            0.0,
        );
        let d = 1.0;
        let col =
            |u: Vector3<f64>| (self.exact(&(c + u * d)) - self.exact(&(c - u * d))) / (2.0 * d);
        Affine {
            centre_enu: c,
            centre_out: self.exact(&c),
            jacobian: Matrix3::from_columns(&[
                col(Vector3::x()),
                col(Vector3::y()),
                col(Vector3::z()),
            ]),
        }
    }

    /// Easting, northing, height of the point at `enu`, m (affine within its square).
    pub fn project(&mut self, enu: &Vector3<f64>) -> Vector3<f64> {
        let key = (
            (enu.x / AFFINE_CELL_M).floor() as i32,
            (enu.y / AFFINE_CELL_M).floor() as i32,
        );
        let a = match self.last {
            Some((k, a)) if k == key => a,
            _ => {
                let a = match self.cells.get(&key) {
                    Some(a) => *a,
                    None => {
                        let a = self.affine(key);
                        self.cells.insert(key, a);
                        a
                    }
                };
                self.last = Some((key, a));
                a
            }
        };
        a.centre_out + a.jacobian * (enu - a.centre_enu)
    }
}

fn selected(p: &CloudPoint, classes: Option<&[PointClass]>) -> bool {
    classes.is_none_or(|c| c.contains(&p.class))
}

/// Writes `cloud` to `path` as LAS 1.4 (see the module doc). Never overwrites: an existing
/// `path` is [`CloudError::Exists`].
pub fn write(cloud: &Cloud, path: &Path, options: &LasOptions) -> Result<LasSummary, CloudError> {
    let o = cloud.origin;
    let zone = Zone::of(o.lat_deg, o.lon_deg)?;
    let utm = Utm::new(zone);
    let origin = Geodetic::from_deg(o.lat_deg, o.lon_deg, o.height_m);
    let every = options.every.max(1);
    let classes = options.classes.as_deref();
    let points: Vec<&CloudPoint> = cloud
        .points
        .iter()
        .filter(|p| selected(p, classes))
        .step_by(every)
        .collect();
    // Offsets at the data: the origin's easting and northing to the kilometre, its height to
    // the metre.
    let projector = Projector::new(origin, utm);
    let at_origin = projector.exact(&Vector3::zeros());
    let offset = [
        (at_origin.x / 1000.0).round() * 1000.0,
        (at_origin.y / 1000.0).round() * 1000.0,
        at_origin.z.round(),
    ];
    let header = header_for(zone, offset).map_err(|e| las_error(path, e))?;
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                CloudError::Exists { path: path.into() }
            } else {
                CloudError::Io {
                    path: path.into(),
                    source,
                }
            }
        })?;
    let written = encode_and_write(&points, &projector, &header, file, path);
    let extent = match written {
        Ok(e) => e,
        Err(e) => {
            // The file is this call's own (created above): no half-written cloud stays behind.
            let _ = std::fs::remove_file(path);
            return Err(e);
        }
    };
    let mut by_class: BTreeMap<u8, u64> = BTreeMap::new();
    for p in &points {
        *by_class.entry(p.class.code()).or_default() += 1;
    }
    let t = header.transforms();
    let bound = |i: usize, v: &[i32; 3]| {
        let t = [t.x, t.y, t.z][i];
        if extent.points == 0 {
            0.0
        } else {
            t.direct(v[i])
        }
    };
    Ok(LasSummary {
        path: path.into(),
        points: extent.points,
        by_class,
        zone,
        epsg: zone.epsg(),
        crs_name: zone.crs_name(),
        min_m: [0, 1, 2].map(|i| bound(i, &extent.min)),
        max_m: [0, 1, 2].map(|i| bound(i, &extent.max)),
    })
}

/// The header of a cloud in `zone` with coordinate `offset`s: LAS 1.4, format 6, 1 mm scale,
/// standard GPS time, the zone's WKT; no points yet.
fn header_for(zone: Zone, offset: [f64; 3]) -> Result<Header, las::Error> {
    let mut builder = Builder::from(Version::new(1, 4));
    builder.point_format = Format::new(6)?;
    let t = |offset| Transform {
        scale: SCALE_M,
        offset,
    };
    builder.transforms = Vector {
        x: t(offset[0]),
        y: t(offset[1]),
        z: t(offset[2]),
    };
    builder.gps_time_type = GpsTimeType::Standard;
    builder.generating_software = format!("roadscan-workbench {}", env!("CARGO_PKG_VERSION"));
    builder.system_identifier = SYSTEM_IDENTIFIER.into();
    let mut header = builder.into_header()?;
    header.set_wkt_crs(zone.wkt().into_bytes())?;
    Ok(header)
}

/// Encodes `points` on every core and writes them to `file` on one thread as they come.
fn encode_and_write(
    points: &[&CloudPoint],
    projector: &Projector,
    header: &Header,
    file: std::fs::File,
    path: &Path,
) -> Result<Extent, CloudError> {
    let transforms = *header.transforms();
    let group = CHUNK_POINTS * 2 * rayon::current_num_threads().max(1);
    std::thread::scope(|scope| -> Result<Extent, CloudError> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<u8>, Extent)>(QUEUED_SLABS);
        // Written slabs come back to be filled again: fresh ones would cost a page fault
        // every 4 KiB (a tenth of the time of a write).
        let (back_tx, back_rx) = std::sync::mpsc::channel::<Vec<u8>>();
        let handle = scope.spawn(move || {
            let recycle = |mut b: Vec<u8>| {
                b.clear();
                let _ = back_tx.send(b);
            };
            let (w, extent) =
                write_records(BufWriter::with_capacity(1 << 20, file), header, rx, recycle)?;
            w.into_inner().map_err(|e| las::Error::Io(e.into_error()))?;
            Ok::<_, las::Error>(extent)
        });
        let mut failed = None;
        'groups: for block in points.chunks(group) {
            let buffers: Vec<Vec<u8>> = (0..block.len().div_ceil(CHUNK_POINTS))
                .map(|_| back_rx.try_recv().unwrap_or_default())
                .collect();
            let encoded: Vec<Result<(Vec<u8>, Extent), CloudError>> = block
                .par_chunks(CHUNK_POINTS)
                .zip(buffers)
                .map(|(chunk, mut bytes)| {
                    let mut proj = projector.clone();
                    bytes.reserve(chunk.len() * FORMAT6_RECORD_BYTES);
                    let mut extent = Extent::EMPTY;
                    for p in chunk {
                        let enu = Vector3::new(
                            f64::from(p.east_m),
                            f64::from(p.north_m),
                            f64::from(p.up_m),
                        );
                        let xyz = encode_format6(p, &proj.project(&enu), &transforms, &mut bytes)
                            .ok_or_else(|| CloudError::OutOfRange {
                            path: path.into(),
                            east_m: enu.x,
                            north_m: enu.y,
                        })?;
                        extent.add(xyz);
                    }
                    Ok((bytes, extent))
                })
                .collect();
            for e in encoded {
                match e {
                    // A closed channel: the writer failed, and says why when joined.
                    Ok(slab) => {
                        if tx.send(slab).is_err() {
                            break 'groups;
                        }
                    }
                    Err(e) => {
                        failed = Some(e);
                        break 'groups;
                    }
                }
            }
        }
        drop(tx);
        let written = handle
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            .map_err(|e| las_error(path, e));
        match failed {
            Some(e) => Err(e),
            None => written,
        }
    })
}

/// What the header says of the records: their count and their bounds in file units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extent {
    points: u64,
    min: [i32; 3],
    max: [i32; 3],
}

impl Extent {
    const EMPTY: Self = Self {
        points: 0,
        min: [i32::MAX; 3],
        max: [i32::MIN; 3],
    };

    fn add(&mut self, u: [i32; 3]) {
        self.merge(&Self {
            points: 1,
            min: u,
            max: u,
        });
    }

    fn merge(&mut self, o: &Self) {
        self.points += o.points;
        for i in 0..3 {
            self.min[i] = self.min[i].min(o.min[i]);
            self.max[i] = self.max[i].max(o.max[i]);
        }
    }
}

/// Writes `header` and its VLRs, the encoded records as they arrive, and then the header again
/// with their count and bounds: the crate's `Writer` layout, byte for byte (a test compares).
fn write_records<W: Write + Seek>(
    mut w: W,
    header: &Header,
    slabs: impl IntoIterator<Item = (Vec<u8>, Extent)>,
    mut recycle: impl FnMut(Vec<u8>),
) -> Result<(W, Extent), las::Error> {
    let start = w.stream_position()?;
    let mut empty = header.clone();
    empty.clear();
    empty.write_to(&mut w)?;
    let mut extent = Extent::EMPTY;
    for (bytes, e) in slabs {
        w.write_all(&bytes)?;
        extent.merge(&e);
        recycle(bytes);
    }
    w.write_all(header.point_padding())?;
    w.seek(SeekFrom::Start(start))?;
    final_header(header, &extent)?.write_to(&mut w)?;
    w.seek(SeekFrom::Start(start))?;
    Ok((w, extent))
}

/// The raw header of `header` holding `e`'s records, each return 1 of 1 ([`encode_format6`]):
/// what the crate's `Header::into_raw` gives once its statistics have seen every record
/// (bounds through the same `Transform::direct` and the crate's rounding to the file grid;
/// counts in the legacy fields while they fit 32 bits, as the crate writes them).
fn final_header(header: &Header, e: &Extent) -> Result<las::raw::Header, las::Error> {
    let mut h = header.clone();
    h.clear();
    if e.points > 0 {
        let t = *h.transforms();
        for u in [e.min, e.max] {
            h.add_point(&Point {
                x: t.x.direct(u[0]),
                y: t.y.direct(u[1]),
                z: t.z.direct(u[2]),
                return_number: 0,
                ..Point::default()
            });
        }
    }
    let mut raw = h.into_raw()?;
    let legacy = u32::try_from(e.points).unwrap_or(0);
    raw.number_of_point_records = legacy;
    raw.number_of_points_by_return = [legacy, 0, 0, 0, 0];
    let mut by_return = [0u64; 15];
    by_return[0] = e.points;
    raw.large_file = Some(las::raw::header::LargeFile {
        number_of_point_records: e.points,
        number_of_points_by_return: by_return,
    });
    Ok(raw)
}

/// A coordinate in the file's units; `None` outside an i32 (the crate's
/// `Transform::inverse`, same rounding).
#[inline]
fn units(v: f64, t: &Transform) -> Option<i32> {
    i32::try_from(round_half_away((v - t.offset) / t.scale)?).ok()
}

/// `x.round()` (half away from zero) as an integer, `None` for NaN and beyond ±2⁶², without
/// the libm call `f64::round` is on x86-64 without SSE4.1: truncation is one instruction, and
/// `x − trunc(x)` is exact (Sterbenz), so the half is decided exactly as `round` decides it.
#[inline]
fn round_half_away(x: f64) -> Option<i64> {
    /// Well inside i64, where every f64 is an integer already.
    const LIMIT: f64 = 4.6e18;
    if x.is_nan() || x.abs() >= LIMIT {
        return None;
    }
    let n = x as i64;
    let f = x - n as f64;
    Some(if f >= 0.5 {
        n + 1
    } else if f <= -0.5 {
        n - 1
    } else {
        n
    })
}

/// Appends the format 6 record of `p` at UTM `xyz` (LAS 1.4 R15 Table 20: X, Y, Z i32;
/// intensity u16; return number and number of returns, 4 bits each; classification flags,
/// scanner channel, scan direction, edge of flight line; classification; user data; scan
/// angle i16 in 0.006°; point source ID u16; GPS time f64; all little-endian). `None` when a
/// coordinate does not fit the file's scale and offset; else the coordinates in file units.
#[inline]
pub fn encode_format6(
    p: &CloudPoint,
    xyz: &Vector3<f64>,
    t: &Vector<Transform>,
    out: &mut Vec<u8>,
) -> Option<[i32; 3]> {
    let (x, y, z) = (
        units(xyz.x, &t.x)?,
        units(xyz.y, &t.y)?,
        units(xyz.z, &t.z)?,
    );
    let mut r = [0u8; FORMAT6_RECORD_BYTES];
    r[0..4].copy_from_slice(&x.to_le_bytes());
    r[4..8].copy_from_slice(&y.to_le_bytes());
    r[8..12].copy_from_slice(&z.to_le_bytes());
    r[12..14].copy_from_slice(&p.intensity.to_le_bytes());
    // Return 1 of 1: the scanners report their first echo.
    r[14] = 0x11;
    // No classification flags, channel 0, scan direction and edge 0.
    r[15] = 0;
    r[16] = p.class.code();
    // User data 0, scan angle 0.
    r[20..22].copy_from_slice(&(p.scanner as u16).to_le_bytes());
    r[22..30].copy_from_slice(&(p.gps_time_s - ADJUSTED_GPS_OFFSET_S).to_le_bytes());
    out.extend_from_slice(&r);
    Some([x, y, z])
}

/// One LAS point of a cloud point at UTM `xyz`: the crate's own form of what
/// [`encode_format6`] encodes (the test's oracle).
#[cfg(test)]
fn las_point(p: &CloudPoint, xyz: &Vector3<f64>) -> Point {
    Point {
        x: xyz.x,
        y: xyz.y,
        z: xyz.z,
        intensity: p.intensity,
        // One echo per beam (the LMS111 and LMS400 report the first).
        return_number: 1,
        number_of_returns: 1,
        classification: class_of(p.class),
        point_source_id: p.scanner as u16,
        gps_time: Some(p.gps_time_s - ADJUSTED_GPS_OFFSET_S),
        ..Point::default()
    }
}

/// The las crate's classification of a class: every code of [`PointClass`] is a standard or
/// user-definable class (none is 12, which the crate refuses as "overlap").
#[cfg(test)]
fn class_of(c: PointClass) -> Classification {
    match c {
        PointClass::Other => Classification::Unclassified,
        PointClass::RoadSurface => Classification::RoadSurface,
        PointClass::Overhead => Classification::BridgeDeck,
        PointClass::Kerb | PointClass::Marking | PointClass::Wall => {
            Classification::UserDefinable(c.code())
        }
    }
}

fn las_error(path: &Path, e: las::Error) -> CloudError {
    CloudError::Las {
        path: path.into(),
        source: Box::new(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rounding is `f64::round`'s, at the halves, near the limits and at random.
    #[test]
    fn rounding_to_the_grid_is_rounding_half_away_from_zero() {
        let mut cases = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            -4503599627370495.5,
            9.007199254740993e15,
            1e18,
            -1e18,
        ];
        let mut rng = crate::vision::rng::Rng::seeded(7);
        cases.extend((0..100_000).map(|_| (rng.uniform() - 0.5) * 4e9));
        cases.extend((0..1000).map(|k| f64::from(k) / 2.0 - 250.0));
        for x in cases {
            assert_eq!(round_half_away(x), Some(x.round() as i64), "{x}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 5e18, -5e18] {
            assert_eq!(round_half_away(x), None, "{x}");
        }
        let t = Transform {
            scale: SCALE_M,
            offset: 0.0,
        };
        assert_eq!(units(2_147_483.647, &t), Some(i32::MAX));
        assert_eq!(units(2_147_483.648, &t), None);
        assert_eq!(units(-2_147_483.648, &t), Some(i32::MIN));
    }

    /// The direct encoding is the crate's, byte for byte.
    #[test]
    fn records_encode_as_the_crate_encodes_them() {
        let mut b = Builder::from(Version::new(1, 4));
        b.point_format = Format::new(6).unwrap();
        let t = |offset| Transform {
            scale: SCALE_M,
            offset,
        };
        b.transforms = Vector {
            x: t(335_000.0),
            y: t(6_248_000.0),
            z: t(40.0),
        };
        let header = b.into_header().unwrap();
        let mut ours = Vec::new();
        let mut theirs = Vec::new();
        for k in 0..600u16 {
            let f = f64::from(k);
            let p = CloudPoint {
                east_m: 0.0,
                north_m: 0.0,
                up_m: 0.0,
                gps_time_s: 1_456_000_000.123_456 + f * 0.02,
                intensity: k.wrapping_mul(109),
                scanner: if k % 3 == 0 {
                    super::super::Scanner::Lms400
                } else {
                    super::super::Scanner::Lms111
                },
                class: PointClass::ALL[usize::from(k) % PointClass::ALL.len()],
            };
            let xyz = Vector3::new(
                335_000.0 + (f * 0.77).sin() * 900.0,
                6_248_000.0 - f * 1.0005,
                40.0 + (f * 0.31).cos() * 3.0004,
            );
            encode_format6(&p, &xyz, header.transforms(), &mut ours).unwrap();
            theirs.push(las_point(&p, &xyz));
        }
        let crate_slab = PointDataBuilder::new()
            .for_header(&header)
            .build_from_points(theirs)
            .unwrap();
        assert_eq!(crate_slab.raw_bytes(), &ours[..]);
        let far = Vector3::new(335_000.0 + 3e6, 0.0, 0.0);
        assert!(encode_format6(
            &CloudPoint {
                east_m: 0.0,
                north_m: 0.0,
                up_m: 0.0,
                gps_time_s: 0.0,
                intensity: 0,
                scanner: super::super::Scanner::Lms111,
                class: PointClass::Other,
            },
            &far,
            header.transforms(),
            &mut ours
        )
        .is_none());
    }

    /// The whole file — header, CRS VLR, records, counts and bounds — is what the crate's own
    /// `Writer` makes of the same records, for a cloud and for an empty one.
    #[test]
    fn files_are_the_crate_writers_byte_for_byte() {
        let zone = Zone::of(-33.89, 151.22).unwrap();
        let header = header_for(zone, [335_000.0, 6_248_000.0, 40.0]).unwrap();
        for n in [0usize, 1, 1000, 70_000] {
            let mut slabs = Vec::new();
            let mut all = Vec::new();
            for chunk in (0..n).collect::<Vec<_>>().chunks(CHUNK_POINTS) {
                let (mut bytes, mut extent) = (Vec::new(), Extent::EMPTY);
                for &k in chunk {
                    let f = k as f64;
                    let p = CloudPoint {
                        east_m: 0.0,
                        north_m: 0.0,
                        up_m: 0.0,
                        gps_time_s: 1_456_000_000.5 + f * 1e-4,
                        intensity: (k as u16).wrapping_mul(31),
                        scanner: super::super::Scanner::Lms111,
                        class: PointClass::ALL[k % PointClass::ALL.len()],
                    };
                    let xyz = Vector3::new(
                        335_000.0 + (f * 0.013).sin() * 400.0,
                        6_248_000.0 + f * 0.0137,
                        40.0 - (f * 0.7).cos() * 6.0,
                    );
                    extent.add(encode_format6(&p, &xyz, header.transforms(), &mut bytes).unwrap());
                }
                all.extend_from_slice(&bytes);
                slabs.push((bytes, extent));
            }
            let (ours, extent) =
                write_records(std::io::Cursor::new(Vec::new()), &header, slabs, drop).unwrap();
            assert_eq!(extent.points, n as u64);
            let mut theirs = Writer::new(std::io::Cursor::new(Vec::new()), header.clone()).unwrap();
            let slab = PointDataBuilder::new()
                .for_header(theirs.header())
                .build_from_bytes(all)
                .unwrap();
            theirs.write_points(&slab).unwrap();
            let theirs = theirs.into_inner().unwrap();
            assert!(
                ours.get_ref() == theirs.get_ref(),
                "{n} points: the files differ"
            );
        }
    }

    #[test]
    fn classes_keep_their_codes_through_the_crate() {
        for c in PointClass::ALL {
            assert_eq!(u8::from(class_of(c)), c.code(), "{c:?}");
        }
    }

    /// The affine squares agree with the exact transform to well under the 1 mm scale, up to
    /// 10 km from the origin.
    #[test]
    fn the_affine_projection_stays_within_half_a_millimetre() {
        let origin = Geodetic::from_deg(-33.89, 151.22, 40.0);
        let mut p = Projector::new(origin, Utm::for_position(-33.89, 151.22).unwrap());
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let f = f64::from(k);
            let enu = Vector3::new(
                (f * 7.31).sin() * 10_000.0,
                (f * 3.17).cos() * 10_000.0,
                (f * 1.3).sin() * 50.0,
            );
            worst = worst.max((p.project(&enu) - p.exact(&enu)).norm());
        }
        assert!(worst < 5e-4, "{worst}");
    }
}
