//! ASTM E57: every scan (`data3D` entry) of a file, with its pose, its grid and its
//! intensity. The one file that uses the `e57` crate (pure Rust, no unsafe code).
//!
//! - **Pose.** Each scan's points are in its local (scanner) frame; its `pose`
//!   (unit quaternion `w x y z`, translation) maps them to the file frame:
//!   `p_file = R(q) p + t`. It is returned as [`RawScan::pose`], applied by
//!   [`super::load()`] in f64 (after any alignment file's transform), and checked there
//!   like every transform. The scanner sits at the local origin, which orients normals.
//! - **Coordinates.** Cartesian when the scan has them, else spherical (range, azimuth,
//!   elevation: `x = r cos(el) cos(az)`, `y = r cos(el) sin(az)`, `z = r sin(el)`).
//!   Points whose invalid state is 1 (a direction only) or 2 (no measurement) are not
//!   samples.
//! - **Grid.** When the scan has `rowIndex` and `columnIndex`, the raster spans the
//!   rows and columns of its samples (`width` = columns); cells without a valid sample
//!   are holes. Should two samples claim the same cell (several returns), the first
//!   keeps it and a warning says so; a raster more than 64 times larger than the scan
//!   is not made (warning), the scan stays a set of points.
//! - **Intensity** is normalised to 0..1 by the scan's `intensityLimits` (else the
//!   limits of its record type, else the range of the data), kept as `intensity` and
//!   used as the scanner's `confidence` (so weights favour strong returns;
//!   `rangefuse weights --no-confidence` leaves it out). A sample whose intensity is flagged invalid gets
//!   NaN, which the weights read as "no confidence known".
//! - **Colour.** `colorRed colorGreen colorBlue` become 8-bit colours
//!   ([`RawScan::colors`]), each channel mapped from its range onto 0..255: the scan's
//!   `colorLimits` (`colorRedMinimum` / `colorRedMaximum`, ...) when given, else the
//!   limits of the field's type (an `Integer` or `ScaledInteger`'s minimum and maximum,
//!   a float's when it declares them, else 0..1 for floats). Values beyond the range
//!   are clamped, with a warning. A sample whose `isColorInvalid` is 1 has no colour;
//!   since a range map's colours are one per sample or none, a scan with some such
//!   samples keeps no colour at all (with a warning saying how many lack it): making
//!   one up for them (black, grey) would blend a false colour onto the surface. A scan
//!   whose every colour is invalid simply has none. Images are ignored.
//!
//! The crate reads the file's XML (scans, prototypes, poses, limits). The points are
//! decoded by `io/e57_vector.rs` from the file read once, its page checksums
//! verified: about twice as fast as the crate's record reader (which allocates every
//! record) in `bench_formats`, where first touching the output arrays is most of the
//! rest; a scan it cannot decode is read again with
//! the crate's reader, which then reports what is wrong. Scans are decoded in
//! parallel. The crate is kept from panicking the process: a panic inside it becomes
//! a [`LoadError::Format`].

use std::path::Path;

use e57::{
    E57Reader, E57Writer, PointCloud, Quaternion, Record, RecordDataType, RecordName, RecordValue,
    Translation,
};

use super::atomic::temp_beside;
use super::color::{Channel, Quantizer};
use super::e57_vector::{self, Column, FieldKind, LogicalFile};
use super::error::{LoadError, WriteError};
use super::raw_scan::RawScan;
use crate::parallel;
use crate::scan::{Grid, Transform, Viewpoint};

/// Reads every scan of an E57 file, in file order.
pub fn read_e57(path: &Path) -> Result<Vec<RawScan>, LoadError> {
    read_e57_with(path, Decoder::Fast)
}

/// Which code decodes the points of the scans (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decoder {
    /// The column decoder of `io/e57_vector.rs`, falling back to the crate for a scan it cannot decode.
    Fast,
    /// The crate's record reader: the reference the tests compare the fast one with
    /// (several times slower).
    Crate,
}

/// [`read_e57`] with a choice of decoder.
pub fn read_e57_with(path: &Path, decoder: Decoder) -> Result<Vec<RawScan>, LoadError> {
    read_source(path, Source::File, decoder)
}

/// Reads every scan of E57 bytes (the whole file, pages with their checksums), as
/// [`read_e57`] does a file; `path` only names the file in messages.
pub fn parse_e57(bytes: &[u8], path: &Path) -> Result<Vec<RawScan>, LoadError> {
    read_source(path, Source::Bytes(bytes), Decoder::Fast)
}

/// Where the E57 data is: the file at the path, or bytes in memory.
#[derive(Clone, Copy)]
enum Source<'a> {
    File,
    Bytes(&'a [u8]),
}

impl Source<'_> {
    /// Size of the source in bytes (`u64::MAX` when not known).
    fn len(self, path: &Path) -> u64 {
        match self {
            Source::File => std::fs::metadata(path).map_or(u64::MAX, |m| m.len()),
            Source::Bytes(b) => b.len() as u64,
        }
    }

    /// Runs `f` on the crate's reader of the source.
    fn with_reader<T>(
        self,
        path: &Path,
        f: impl FnOnce(&mut dyn CrateReader) -> e57::Result<T>,
    ) -> e57::Result<T> {
        match self {
            Source::File => f(&mut E57Reader::from_file(path)?),
            Source::Bytes(b) => f(&mut E57Reader::new(std::io::Cursor::new(b))?),
        }
    }
}

/// What is used of the crate's reader, whatever it reads from.
trait CrateReader {
    fn pointclouds_and_page_size(&self) -> (Vec<PointCloud>, u64);
    fn each_record(
        &mut self,
        pc: &PointCloud,
        f: &mut dyn FnMut(&[RecordValue]),
    ) -> e57::Result<()>;
}

impl<R: std::io::Read + std::io::Seek> CrateReader for E57Reader<R> {
    fn pointclouds_and_page_size(&self) -> (Vec<PointCloud>, u64) {
        (self.pointclouds(), self.header().page_size)
    }
    fn each_record(
        &mut self,
        pc: &PointCloud,
        f: &mut dyn FnMut(&[RecordValue]),
    ) -> e57::Result<()> {
        for values in self.pointcloud_raw(pc)? {
            f(&values?);
        }
        Ok(())
    }
}

fn read_source(
    path: &Path,
    source: Source<'_>,
    decoder: Decoder,
) -> Result<Vec<RawScan>, LoadError> {
    let (pcs, page_size) = guarded(path, "file", || {
        source.with_reader(path, |r| Ok(r.pointclouds_and_page_size()))
    })?;
    if pcs.is_empty() {
        return Err(LoadError::format(path, "data3D", "the file holds no scan"));
    }
    // The whole file once, its pages checked, shared by the scans' decoders.
    let logical = match decoder {
        Decoder::Fast => match source {
            Source::File => LogicalFile::read(path, page_size).ok(),
            Source::Bytes(b) => LogicalFile::new(b.to_vec(), page_size).ok(),
        },
        Decoder::Crate => None,
    };
    let many = pcs.len() > 1;
    let idx: Vec<usize> = (0..pcs.len()).collect();
    let scans = parallel::map_slice(&idx, |&i| {
        read_scan(path, source, i, &pcs[i], logical.as_ref())
    });
    let mut out = Vec::with_capacity(scans.len());
    for (i, s) in scans.into_iter().enumerate() {
        let mut s = s?;
        if many || pcs[i].name.is_some() {
            s.name = Some(pcs[i].name.clone().unwrap_or_else(|| format!("{i}")));
        }
        out.push(s);
    }
    Ok(out)
}

/// Runs a call into the crate, turning its error, or a panic, into a format error at
/// `location`.
fn guarded<T>(
    path: &Path,
    location: &str,
    f: impl FnOnce() -> e57::Result<T>,
) -> Result<T, LoadError> {
    match super::contain::contained(f) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(crate_error(path, location, &e)),
        Err(_) => Err(LoadError::format(
            path,
            location,
            "the E57 reader failed on this file (malformed data)",
        )),
    }
}

fn crate_error(path: &Path, location: &str, e: &e57::Error) -> LoadError {
    if let e57::Error::Read {
        source: Some(s), ..
    } = e
    {
        if let Some(io) = s.downcast_ref::<std::io::Error>() {
            // The operating system's refusals are read errors; the rest is the content.
            if io.raw_os_error().is_some() {
                return LoadError::Read {
                    path: path.to_path_buf(),
                    source: std::io::Error::new(io.kind(), io.to_string()),
                };
            }
        }
    }
    let msg = e.to_string().replace(['\n', '\r'], " ");
    LoadError::format(path, location, msg)
}

/// Positions of the fields of a scan's records.
struct Fields {
    cartesian: Option<[usize; 3]>,
    cartesian_invalid: Option<usize>,
    spherical: Option<[usize; 3]>,
    spherical_invalid: Option<usize>,
    intensity: Option<usize>,
    intensity_invalid: Option<usize>,
    color: Option<[usize; 3]>,
    color_invalid: Option<usize>,
    row: Option<usize>,
    column: Option<usize>,
}

impl Fields {
    fn of(proto: &[Record]) -> Self {
        let f = |n: RecordName| proto.iter().position(|r| r.name == n);
        let three = |a, b, c| match (f(a), f(b), f(c)) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        Fields {
            cartesian: three(
                RecordName::CartesianX,
                RecordName::CartesianY,
                RecordName::CartesianZ,
            ),
            cartesian_invalid: f(RecordName::CartesianInvalidState),
            spherical: three(
                RecordName::SphericalRange,
                RecordName::SphericalAzimuth,
                RecordName::SphericalElevation,
            ),
            spherical_invalid: f(RecordName::SphericalInvalidState),
            intensity: f(RecordName::Intensity),
            intensity_invalid: f(RecordName::IsIntensityInvalid),
            color: three(
                RecordName::ColorRed,
                RecordName::ColorGreen,
                RecordName::ColorBlue,
            ),
            color_invalid: f(RecordName::IsColorInvalid),
            row: f(RecordName::RowIndex),
            column: f(RecordName::ColumnIndex),
        }
    }
}

/// The samples of a scan as its records are decoded.
#[derive(Default)]
struct Collected {
    points: Vec<[f64; 3]>,
    intensity: Vec<f32>,
    /// `(row, column)` of each sample; indices beyond `i32` saturate (and then make
    /// a raster too large to use).
    cells: Vec<[i32; 2]>,
    /// The colour of each sample (black where it has none), when the scan has colour
    /// fields and `quantizer` is set.
    colors: Vec<[u8; 3]>,
    /// Samples whose colour is flagged invalid.
    no_color: usize,
    /// The channels' scaling to 8 bits; `None` when the scan has no colour.
    quantizer: Option<Quantizer>,
}

impl Collected {
    /// Adds the record whose field `k` is `num(k)` (invalid states and indices are
    /// integers, exact in f64).
    #[inline]
    fn record(&mut self, f: &Fields, num: impl Fn(usize) -> f64) {
        let int = |k: Option<usize>| k.map_or(0, |k| num(k) as i64);
        let p = match (f.cartesian, f.spherical) {
            (Some(c), _) if int(f.cartesian_invalid) == 0 => [num(c[0]), num(c[1]), num(c[2])],
            (_, Some(s)) if int(f.spherical_invalid) == 0 => {
                let (r, az, el) = (num(s[0]), num(s[1]), num(s[2]));
                let (se, ce) = el.sin_cos();
                let (sa, ca) = az.sin_cos();
                [r * ce * ca, r * ce * sa, r * se]
            }
            _ => return,
        };
        self.points.push(p);
        if let Some(k) = f.intensity {
            self.intensity.push(if int(f.intensity_invalid) == 0 {
                num(k) as f32
            } else {
                f32::NAN
            });
        }
        if let (Some(c), Some(q)) = (f.color, self.quantizer.as_mut()) {
            if int(f.color_invalid) == 0 {
                let i = self.colors.len();
                self.colors.push(q.rgb(i, c.map(&num)));
            } else {
                self.colors.push([0; 3]);
                self.no_color += 1;
            }
        }
        if let (Some(r), Some(c)) = (f.row, f.column) {
            let clamp = |v: i64| v.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
            self.cells.push([clamp(int(Some(r))), clamp(int(Some(c)))]);
        }
    }
}

impl Collected {
    /// Adds a block of `n` records, field `k` in `columns[k]`: what [`Collected::record`]
    /// does for each, column by column where no invalid state can drop a record.
    fn block(&mut self, f: &Fields, columns: &[Column<'_>], n: usize) {
        let valid = |k: Option<usize>| match k.map(|k| columns[k]) {
            None => true,
            Some(Column::Constant(v)) => v as i64 == 0,
            Some(Column::Values(_)) => false,
        };
        let Some([x, y, z]) = f.cartesian.filter(|_| valid(f.cartesian_invalid)) else {
            for i in 0..n {
                self.record(f, |k| columns[k].at(i));
            }
            return;
        };
        // Every record is a sample with cartesian coordinates.
        let (x, y, z) = (columns[x], columns[y], columns[z]);
        match (x, y, z) {
            (Column::Values(x), Column::Values(y), Column::Values(z)) => self
                .points
                .extend(x.iter().zip(y).zip(z).map(|((&x, &y), &z)| [x, y, z])),
            _ => self
                .points
                .extend((0..n).map(|i| [x.at(i), y.at(i), z.at(i)])),
        }
        if let Some(k) = f.intensity {
            let v = columns[k];
            match (v, f.intensity_invalid.map(|k| columns[k])) {
                (Column::Values(v), None) => self.intensity.extend(v.iter().map(|&x| x as f32)),
                (_, bad) => self.intensity.extend((0..n).map(|i| {
                    if bad.is_none_or(|b| b.at(i) as i64 == 0) {
                        v.at(i) as f32
                    } else {
                        f32::NAN
                    }
                })),
            }
        }
        if let (Some(c), Some(q)) = (f.color, self.quantizer.as_mut()) {
            let c = c.map(|k| columns[k]);
            let bad = f.color_invalid.map(|k| columns[k]);
            for i in 0..n {
                if bad.is_none_or(|b| b.at(i) as i64 == 0) {
                    let s = self.colors.len();
                    self.colors.push(q.rgb(s, c.map(|v| v.at(i))));
                } else {
                    self.colors.push([0; 3]);
                    self.no_color += 1;
                }
            }
        }
        if let (Some(r), Some(c)) = (f.row, f.column) {
            let (r, c) = (columns[r], columns[c]);
            let clamp = |v: f64| (v as i64).clamp(i32::MIN as i64, i32::MAX as i64) as i32;
            self.cells
                .extend((0..n).map(|i| [clamp(r.at(i)), clamp(c.at(i))]));
        }
    }
}

fn field_kind(dt: &RecordDataType) -> FieldKind {
    match *dt {
        RecordDataType::Single { .. } => FieldKind::Single,
        RecordDataType::Double { .. } => FieldKind::Double,
        RecordDataType::Integer { min, max } => FieldKind::Integer { min, max },
        RecordDataType::ScaledInteger {
            min,
            max,
            scale,
            offset,
        } => FieldKind::Scaled {
            min,
            max,
            scale,
            offset,
        },
    }
}

fn read_scan(
    path: &Path,
    source: Source<'_>,
    i: usize,
    pc: &PointCloud,
    logical: Option<&LogicalFile>,
) -> Result<RawScan, LoadError> {
    let location = match &pc.name {
        Some(n) => format!("data3D {i} ('{n}')"),
        None => format!("data3D {i}"),
    };
    let fields = Fields::of(&pc.prototype);
    if fields.cartesian.is_none() && fields.spherical.is_none() {
        return Err(LoadError::format(
            path,
            &location,
            "the scan has neither cartesian nor spherical coordinates",
        ));
    }
    // No more than the file has bytes: a count beyond what the file can hold (a
    // corrupt one) reserves nothing for it; the records decoded are what counts.
    let n = usize::try_from(pc.records.min(source.len(path))).unwrap_or(usize::MAX);
    let reserve = n.min(1 << 26);
    let new_collected = || {
        let mut c = Collected {
            points: Vec::with_capacity(reserve),
            ..Default::default()
        };
        if fields.intensity.is_some() {
            c.intensity.reserve(reserve);
        }
        if fields.row.is_some() && fields.column.is_some() {
            c.cells.reserve(reserve);
        }
        if let Some(rgb) = fields.color {
            c.colors.reserve(reserve);
            c.quantizer = Some(Quantizer::new(color_channels(pc, rgb)));
        }
        c
    };
    let gridded = fields.row.is_some() && fields.column.is_some();
    let proto = &pc.prototype;
    let fast = logical.and_then(|file| {
        let kinds: Vec<FieldKind> = proto.iter().map(|r| field_kind(&r.data_type)).collect();
        let mut c = new_collected();
        let run = super::contain::contained(|| {
            e57_vector::decode(file, pc.file_offset, pc.records, &kinds, |columns, n| {
                c.block(&fields, columns, n)
            })
        });
        matches!(run, Ok(Ok(()))).then_some(c)
    });
    let collected = match fast {
        Some(c) => c,
        None => read_records_with_crate(path, source, &location, pc, &fields, new_collected())?,
    };
    let Collected {
        points,
        mut intensity,
        cells,
        colors,
        no_color,
        quantizer,
    } = collected;

    let mut scan = RawScan::from_points(points);
    scan.viewpoint = Some(Viewpoint::Position([0.0; 3]));
    if let Some(t) = &pc.transform {
        let q = &t.rotation;
        let r = Transform::quaternion_matrix([q.x, q.y, q.z, q.w]);
        let tr = &t.translation;
        scan.pose = Transform::from_rotation_translation(r, [tr.x, tr.y, tr.z]);
        let norm = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
        if norm.is_nan() || norm <= 1e-12 || ![tr.x, tr.y, tr.z].iter().all(|v| v.is_finite()) {
            return Err(LoadError::Transform {
                path: path.to_path_buf(),
                location: format!("{location} pose"),
                message: "the pose's quaternion is zero or not finite".into(),
            });
        }
        if (norm - 1.0).abs() > 1e-3 {
            scan.warnings.push(format!(
                "{}: {location} pose: quaternion has norm {norm:.6}, normalised",
                path.display()
            ));
        }
    }
    scan.pose_location = format!("{location} pose");
    if let Some(k) = fields.intensity {
        normalise_intensity(&mut intensity, pc, &proto[k].data_type);
        scan.attributes = vec![
            ("intensity".into(), intensity.clone()),
            ("confidence".into(), intensity),
        ];
    }
    if let Some(q) = quantizer {
        let n = colors.len();
        if no_color == 0 {
            scan.warnings
                .extend(q.warning(path, |i| format!("{location} sample {i}")));
            scan.colors = Some(colors);
        } else if no_color < n {
            scan.warnings.push(format!(
                "{}: {location}: {no_color} of {n} samples have no colour (isColorInvalid); the scan's colours are not used",
                path.display()
            ));
        }
    }
    if gridded && !scan.is_empty() {
        let bounds = pc
            .index_bounds
            .as_ref()
            .map(|b| [b.row_max.unwrap_or(0), b.column_max.unwrap_or(0)])
            .unwrap_or([0, 0]);
        scan.grid = make_grid(&cells, bounds, path, &location, &mut scan.warnings);
    }
    Ok(scan)
}

/// Decodes the records of a scan with the crate's reader.
fn read_records_with_crate(
    path: &Path,
    source: Source<'_>,
    location: &str,
    pc: &PointCloud,
    fields: &Fields,
    mut c: Collected,
) -> Result<Collected, LoadError> {
    let proto = &pc.prototype;
    // Each field's scale and offset, looked up once (not per value).
    let scaled: Vec<(f64, f64)> = proto
        .iter()
        .map(|r| match r.data_type {
            RecordDataType::ScaledInteger { scale, offset, .. } => (scale, offset),
            _ => (1.0, 0.0),
        })
        .collect();
    let num = |v: &[RecordValue], k: usize| -> f64 {
        match v[k] {
            RecordValue::Single(x) => x as f64,
            RecordValue::Double(x) => x,
            RecordValue::ScaledInteger(i) => i as f64 * scaled[k].0 + scaled[k].1,
            RecordValue::Integer(i) => i as f64,
        }
    };
    guarded(path, location, || {
        source.with_reader(path, |r| {
            r.each_record(pc, &mut |v| c.record(fields, |k| num(v, k)))
        })
    })?;
    Ok(c)
}

/// The value of a limit (`intensityMinimum`, `colorRedMaximum`, ...) of a field of
/// type `dt`: a scaled integer limit is a raw value of the field's scale and offset.
fn limit_value(r: &Option<RecordValue>, dt: &RecordDataType) -> Option<f64> {
    match r.as_ref()? {
        RecordValue::Single(s) => Some(*s as f64),
        RecordValue::Double(d) => Some(*d),
        RecordValue::Integer(i) => Some(*i as f64),
        RecordValue::ScaledInteger(i) => match dt {
            RecordDataType::ScaledInteger { scale, offset, .. } => Some(*i as f64 * scale + offset),
            _ => None,
        },
    }
}

/// The range of values a field's type declares: an integer's, a scaled integer's
/// (scaled), a float's when it gives both ends.
fn type_range(dt: &RecordDataType) -> Option<(f64, f64)> {
    match *dt {
        RecordDataType::Single {
            min: Some(a),
            max: Some(b),
        } => Some((a as f64, b as f64)),
        RecordDataType::Double {
            min: Some(a),
            max: Some(b),
        } => Some((a, b)),
        RecordDataType::ScaledInteger {
            min,
            max,
            scale,
            offset,
        } => Some((min as f64 * scale + offset, max as f64 * scale + offset)),
        RecordDataType::Integer { min, max } => Some((min as f64, max as f64)),
        _ => None,
    }
}

/// The ranges of the colour fields `rgb` (indices into the prototype) of a scan (see
/// the module docs).
fn color_channels(pc: &PointCloud, rgb: [usize; 3]) -> [Channel; 3] {
    let limits = pc.color_limits.as_ref().map(|l| {
        [
            (&l.red_min, &l.red_max),
            (&l.green_min, &l.green_max),
            (&l.blue_min, &l.blue_max),
        ]
    });
    let mut out = [Channel::UNIT; 3];
    for k in 0..3 {
        let dt = &pc.prototype[rgb[k]].data_type;
        let from_limits =
            limits.and_then(|l| Some((limit_value(l[k].0, dt)?, limit_value(l[k].1, dt)?)));
        let float = matches!(
            dt,
            RecordDataType::Single { .. } | RecordDataType::Double { .. }
        );
        out[k] = [from_limits, type_range(dt)]
            .into_iter()
            .flatten()
            .find_map(|(lo, hi)| Channel::new(lo, hi))
            .unwrap_or(if float { Channel::UNIT } else { Channel::BYTE });
    }
    out
}

/// Maps intensities to 0..1 (see the module docs for which limits).
fn normalise_intensity(v: &mut [f32], pc: &PointCloud, dt: &RecordDataType) {
    let from_limits = pc.intensity_limits.as_ref().and_then(|l| {
        Some((
            limit_value(&l.intensity_min, dt)?,
            limit_value(&l.intensity_max, dt)?,
        ))
    });
    let from_type = type_range(dt);
    let from_data = || {
        let (lo, hi) = v
            .iter()
            .filter(|x| x.is_finite())
            .fold((f64::MAX, f64::MIN), |(a, b), &x| {
                (a.min(x as f64), b.max(x as f64))
            });
        (lo <= hi).then_some((lo, hi))
    };
    let usable = |r: Option<(f64, f64)>| r.filter(|(a, b)| a.is_finite() && b.is_finite() && b > a);
    let Some((lo, hi)) = usable(from_limits)
        .or(usable(from_type))
        .or_else(|| usable(from_data()))
    else {
        // All intensities equal (or none valid): every sample counts the same.
        v.iter_mut()
            .filter(|x| x.is_finite())
            .for_each(|x| *x = 1.0);
        return;
    };
    let inv = 1.0 / (hi - lo);
    for x in v.iter_mut() {
        if x.is_finite() {
            *x = ((*x as f64 - lo) * inv).clamp(0.0, 1.0) as f32;
        }
    }
}

/// The raster of a scan's `(row, column)` indices (one per sample). Indices are
/// zero-based: the raster starts at row and column 0 (unless an index is negative) and
/// reaches the largest index of the samples or of the scan's `indexBounds`
/// (`max_index`, row then column), so that its edge is the scanner's.
fn make_grid(
    cells: &[[i32; 2]],
    max_index: [i64; 2],
    path: &Path,
    location: &str,
    warnings: &mut Vec<String>,
) -> Option<Grid> {
    let (mut r0, mut r1, mut c0, mut c1) = (0, max_index[0], 0, max_index[1]);
    for &[r, c] in cells {
        let (r, c) = (r as i64, c as i64);
        r0 = r0.min(r);
        r1 = r1.max(r);
        c0 = c0.min(c);
        c1 = c1.max(c);
    }
    let width = (c1 as i128 - c0 as i128 + 1) as u128;
    let height = (r1 as i128 - r0 as i128 + 1) as u128;
    let area = width * height;
    if area > 64 * cells.len() as u128 + (1 << 20) || area >= u32::MAX as u128 {
        warnings.push(format!(
            "{}: {location}: row and column indices span {height} x {width} cells for {} samples; the grid is not used",
            path.display(),
            cells.len()
        ));
        return None;
    }
    let (width, height) = (width as usize, height as usize);
    let mut grid = vec![Grid::HOLE; width * height];
    let mut shared = 0usize;
    for (i, &[r, c]) in cells.iter().enumerate() {
        let k = (r as i64 - r0) as usize * width + (c as i64 - c0) as usize;
        if grid[k] == Grid::HOLE {
            grid[k] = i as u32;
        } else {
            shared += 1;
        }
    }
    if shared > 0 {
        warnings.push(format!(
            "{}: {location}: {shared} samples share a grid cell with another (several returns); the first keeps the cell",
            path.display()
        ));
    }
    Some(Grid {
        width,
        height,
        cells: grid,
    })
}

/// One scan to write with [`write_e57`].
#[derive(Debug, Clone, Default)]
pub struct E57Scan {
    /// Scan name.
    pub name: String,
    /// `#P by 3` positions in the scan frame (metres).
    pub points: Vec<[f64; 3]>,
    /// `#P` intensities in 0..1, or empty.
    pub intensity: Vec<f32>,
    /// `#P` RGB colours, or empty; written as integers 0..255 with `colorLimits`
    /// 0..255.
    pub colors: Vec<[u8; 3]>,
    /// `#P` `(row, column)` grid indices, or empty.
    pub row_column: Vec<[u32; 2]>,
    /// Unit quaternion `(x, y, z, w)` of the pose.
    pub rotation: [f64; 4],
    /// Translation of the pose.
    pub translation: [f64; 3],
    /// `(rows, columns)` of the scanner's raster, written as the scan's index bounds;
    /// `None`: the bounds of `row_column`.
    pub grid_size: Option<[u32; 2]>,
    /// `Some(step)`: store coordinates as integers of `step` metres (scaled integers,
    /// as many scanners export); `None`: as doubles.
    pub step: Option<f64>,
}

/// Writes scans to an E57 file (cartesian coordinates as doubles), for tests, examples
/// and export. Written to a temporary name and renamed when complete.
pub fn write_e57(path: &Path, scans: &[E57Scan]) -> Result<(), WriteError> {
    let io = |source: std::io::Error| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let invalid = |message: String| WriteError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let tmp = temp_beside(path, ".e57.part")?;
    // The writer needs Read + Write + Seek: a second handle on the temporary file.
    let file = tmp.reopen().map_err(io)?;
    let e = |e: e57::Error| invalid(e.to_string());
    let mut w = E57Writer::new(file, "rangefuse").map_err(e)?;
    for (s_i, s) in scans.iter().enumerate() {
        let n = s.points.len();
        if (!s.intensity.is_empty() && s.intensity.len() != n)
            || (!s.colors.is_empty() && s.colors.len() != n)
            || (!s.row_column.is_empty() && s.row_column.len() != n)
        {
            return Err(invalid(format!(
                "scan {s_i}: attribute lengths differ from the {n} points"
            )));
        }
        let coord = |k: usize| match s.step {
            Some(step) => {
                let (lo, hi) = s
                    .points
                    .iter()
                    .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p[k]), b.max(p[k])));
                RecordDataType::ScaledInteger {
                    min: (lo / step).floor() as i64 - 1,
                    max: (hi / step).ceil() as i64 + 1,
                    scale: step,
                    offset: 0.0,
                }
            }
            None => RecordDataType::Double {
                min: None,
                max: None,
            },
        };
        let mut proto = vec![
            Record {
                name: RecordName::CartesianX,
                data_type: coord(0),
            },
            Record {
                name: RecordName::CartesianY,
                data_type: coord(1),
            },
            Record {
                name: RecordName::CartesianZ,
                data_type: coord(2),
            },
        ];
        if !s.intensity.is_empty() {
            proto.push(Record {
                name: RecordName::Intensity,
                data_type: RecordDataType::Single {
                    min: Some(0.0),
                    max: Some(1.0),
                },
            });
        }
        if !s.colors.is_empty() {
            for name in [
                RecordName::ColorRed,
                RecordName::ColorGreen,
                RecordName::ColorBlue,
            ] {
                proto.push(Record {
                    name,
                    data_type: RecordDataType::Integer { min: 0, max: 255 },
                });
            }
        }
        if !s.row_column.is_empty() {
            let rmax = s.row_column.iter().map(|v| v[0]).max().unwrap_or(0) as i64;
            let cmax = s.row_column.iter().map(|v| v[1]).max().unwrap_or(0) as i64;
            proto.push(Record {
                name: RecordName::RowIndex,
                data_type: RecordDataType::Integer {
                    min: 0,
                    max: rmax.max(1),
                },
            });
            proto.push(Record {
                name: RecordName::ColumnIndex,
                data_type: RecordDataType::Integer {
                    min: 0,
                    max: cmax.max(1),
                },
            });
        }
        let mut pc = w
            .add_pointcloud(&format!("rangefuse-scan-{s_i}"), proto)
            .map_err(e)?;
        pc.set_name(Some(s.name.clone()));
        if !s.colors.is_empty() {
            let zero = || Some(RecordValue::Integer(0));
            let top = || Some(RecordValue::Integer(255));
            pc.set_color_limits(Some(e57::ColorLimits {
                red_min: zero(),
                red_max: top(),
                green_min: zero(),
                green_max: top(),
                blue_min: zero(),
                blue_max: top(),
            }));
        }
        let q = s.rotation;
        pc.set_transform(Some(e57::Transform {
            rotation: Quaternion {
                x: q[0],
                y: q[1],
                z: q[2],
                w: q[3],
            },
            translation: Translation {
                x: s.translation[0],
                y: s.translation[1],
                z: s.translation[2],
            },
        }));
        for i in 0..n {
            let p = s.points[i];
            let mut v: Vec<RecordValue> = match s.step {
                Some(step) => p
                    .iter()
                    .map(|x| RecordValue::ScaledInteger((x / step).round() as i64))
                    .collect(),
                None => p.iter().map(|x| RecordValue::Double(*x)).collect(),
            };
            if !s.intensity.is_empty() {
                v.push(RecordValue::Single(s.intensity[i].clamp(0.0, 1.0)));
            }
            if let Some(c) = s.colors.get(i) {
                v.extend(c.map(|c| RecordValue::Integer(c as i64)));
            }
            if !s.row_column.is_empty() {
                v.push(RecordValue::Integer(s.row_column[i][0] as i64));
                v.push(RecordValue::Integer(s.row_column[i][1] as i64));
            }
            pc.add_point(v).map_err(e)?;
        }
        if let Some([rows, cols]) = s.grid_size {
            pc.set_index_bounds(Some(e57::IndexBounds {
                row_min: Some(0),
                row_max: Some(rows as i64 - 1),
                column_min: Some(0),
                column_max: Some(cols as i64 - 1),
                return_min: None,
                return_max: None,
            }));
        }
        pc.finalize().map_err(e)?;
    }
    w.finalize().map_err(e)?;
    drop(w);
    tmp.persist(path)
}

#[cfg(test)]
mod tests;
