//! Fast decoding of the binary part of an E57 scan: its compressed vector of point
//! records (ASTM E2807, sections 9.3-9.4), column by column.
//!
//! Why: the `e57` crate ([`super::e57`]), which reads everything else of an E57 file
//! (the XML, the scans' prototypes, poses and limits), decodes every value into a queue
//! of tagged values and every record into a freshly allocated vector. That caps its
//! reading at about 8 million records per second and core (`bench_formats`), well
//! under the 20 million this project asks for. The records themselves are simple: each
//! field is a
//! bytestream of little-endian bit-packed values of one fixed width, split into data
//! packets. This module unpacks each bytestream of a packet with 64-bit loads into a
//! column of f64, then hands out records.
//!
//! It handles what the standard allows in the data section: index and empty packets
//! (skipped), values straddling packets, fields of zero bits (`minimum == maximum`),
//! any field order. It works on the file's logical bytes ([`LogicalFile`]: pages with
//! their CRC-32C checked and removed). Any inconsistency is an `Err` with a message;
//! the caller then reads the scan with the crate, whose result the tests compare
//! against this one on every field type.

/// The type of one field of a record, as the scan's prototype declares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum FieldKind {
    /// 32-bit float.
    Single,
    /// 64-bit float.
    Double,
    /// Integer in `min..=max`, stored as `value - min` in the fewest bits.
    Integer {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// Scaled integer: `raw * scale + offset`, `raw` stored like [`FieldKind::Integer`].
    Scaled {
        /// Smallest raw value.
        min: i64,
        /// Largest raw value.
        max: i64,
        /// Scale factor.
        scale: f64,
        /// Offset.
        offset: f64,
    },
}

impl FieldKind {
    /// Bits per value.
    fn bits(&self) -> u32 {
        match *self {
            FieldKind::Single => 32,
            FieldKind::Double => 64,
            FieldKind::Integer { min, max } | FieldKind::Scaled { min, max, .. } => {
                let range = max as i128 - min as i128;
                if range > 0 {
                    range.ilog2() + 1
                } else {
                    0
                }
            }
        }
    }
}

/// The logical bytes of an E57 file: every page's data, its checksum verified and
/// removed.
pub(crate) struct LogicalFile {
    bytes: Vec<u8>,
    page: usize,
}

impl LogicalFile {
    /// From the file's bytes (`physical`, consumed) and its page size.
    #[cfg(any(test, not(unix)))]
    pub(crate) fn new(mut physical: Vec<u8>, page_size: u64) -> Result<Self, String> {
        let page = usize::try_from(page_size).map_err(|_| "page size too large".to_string())?;
        if page <= 4 || !physical.len().is_multiple_of(page) {
            return Err(format!(
                "file size {} is not a multiple of the page size {page}",
                physical.len()
            ));
        }
        let data = page - 4;
        let pages = physical.len() / page;
        // Checksums in parallel, 1024 pages per task; stored big-endian (as the
        // reference implementation writes them).
        let per = 1024;
        let bad: Vec<Option<usize>> = crate::parallel::map_indexed(pages.div_ceil(per), |t| {
            (t * per..((t + 1) * per).min(pages)).find(|&k| {
                let p = &physical[k * page..(k + 1) * page];
                let want = u32::from_be_bytes([p[data], p[data + 1], p[data + 2], p[data + 3]]);
                crc32c(&p[..data]) != want
            })
        });
        if let Some(k) = bad.into_iter().flatten().next() {
            return Err(format!("page {k}: checksum mismatch"));
        }
        for k in 0..pages {
            physical.copy_within(k * page..k * page + data, k * data);
        }
        physical.truncate(pages * data);
        Ok(LogicalFile {
            bytes: physical,
            page,
        })
    }

    /// Reads the file at `path` (page size `page_size`) straight into its logical
    /// bytes: blocks of pages are read, checked and compacted in parallel, each into
    /// its own part of the result, so that the file is copied once and no thread waits
    /// for another (what [`LogicalFile::new`] does after a whole-file read, in one).
    #[cfg(unix)]
    pub(crate) fn read(path: &std::path::Path, page_size: u64) -> Result<Self, String> {
        use std::os::unix::fs::FileExt;
        let page = usize::try_from(page_size).map_err(|_| "page size too large".to_string())?;
        let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
        let len = f.metadata().map_err(|e| e.to_string())?.len();
        let len = usize::try_from(len).map_err(|_| "file too large".to_string())?;
        if page <= 4 || !len.is_multiple_of(page) {
            return Err(format!(
                "file size {len} is not a multiple of the page size {page}"
            ));
        }
        let data = page - 4;
        let pages = len / page;
        // 1 MiB of file per task: large reads, and enough tasks to balance.
        let per = ((1 << 20) / page).max(1);
        let mut bytes = vec![0u8; pages * data];
        let mut tasks: Vec<(usize, &mut [u8], Option<String>)> = bytes
            .chunks_mut(per * data)
            .enumerate()
            .map(|(t, d)| (t, d, None))
            .collect();
        crate::parallel::for_each_mut(&mut tasks, |(t, dst, failed)| {
            let first = *t * per;
            let count = dst.len() / data;
            let mut staging = vec![0u8; count * page];
            if let Err(e) = f.read_exact_at(&mut staging, (first * page) as u64) {
                *failed = Some(e.to_string());
                return;
            }
            for (k, (p, d)) in staging
                .chunks_exact(page)
                .zip(dst.chunks_exact_mut(data))
                .enumerate()
            {
                let want = u32::from_be_bytes([p[data], p[data + 1], p[data + 2], p[data + 3]]);
                if crc32c(&p[..data]) != want {
                    *failed = Some(format!("page {}: checksum mismatch", first + k));
                    return;
                }
                d.copy_from_slice(&p[..data]);
            }
        });
        if let Some(e) = tasks.iter_mut().find_map(|t| t.2.take()) {
            return Err(e);
        }
        drop(tasks);
        Ok(LogicalFile { bytes, page })
    }

    /// [`LogicalFile::new`] of the whole file, where positional reads are not at hand.
    #[cfg(not(unix))]
    pub(crate) fn read(path: &std::path::Path, page_size: u64) -> Result<Self, String> {
        LogicalFile::new(std::fs::read(path).map_err(|e| e.to_string())?, page_size)
    }

    /// Logical offset of a physical one.
    fn logical(&self, physical: u64) -> Result<usize, String> {
        let p = usize::try_from(physical).map_err(|_| "offset too large".to_string())?;
        let (k, r) = (p / self.page, p % self.page);
        if r >= self.page - 4 {
            return Err(format!("offset {physical} points into a checksum"));
        }
        Ok(k * (self.page - 4) + r)
    }

    fn slice(&self, at: usize, len: usize) -> Result<&[u8], String> {
        at.checked_add(len)
            .and_then(|end| self.bytes.get(at..end))
            .ok_or_else(|| format!("section runs past the end of the file (offset {at})"))
    }
}

/// One field's bytestream: bytes not yet consumed, and the values unpacked from them.
struct Stream {
    kind: FieldKind,
    bits: u32,
    /// Unconsumed bytes (the first `bit / 8` are consumed), then 16 zero bytes of
    /// padding so that 64- and 128-bit loads never run past the end.
    buf: Vec<u8>,
    /// Meaningful bytes in `buf` (without the padding).
    len: usize,
    /// Bit position of the next value in `buf`.
    bit: usize,
    /// Values unpacked and not yet handed out.
    values: Vec<f64>,
}

impl Stream {
    fn append(&mut self, data: &[u8]) {
        let consumed = self.bit / 8;
        self.buf.truncate(self.len);
        self.buf.drain(..consumed);
        self.bit -= consumed * 8;
        self.buf.extend_from_slice(data);
        self.len = self.buf.len();
        self.buf.extend_from_slice(&[0u8; 16]);
    }

    /// Unpacks every complete value in the buffer.
    fn unpack(&mut self) {
        let b = self.bits as usize;
        if b == 0 {
            return;
        }
        let n = (self.len * 8 - self.bit) / b;
        self.values.reserve(n);
        let buf = &self.buf;
        let mut bit = self.bit;
        match self.kind {
            FieldKind::Single => {
                for _ in 0..n {
                    let i = bit / 8;
                    let v = f32::from_le_bytes([buf[i], buf[i + 1], buf[i + 2], buf[i + 3]]);
                    self.values.push(v as f64);
                    bit += 32;
                }
            }
            FieldKind::Double => {
                for _ in 0..n {
                    let i = bit / 8;
                    let mut w = [0u8; 8];
                    w.copy_from_slice(&buf[i..i + 8]);
                    self.values.push(f64::from_le_bytes(w));
                    bit += 64;
                }
            }
            FieldKind::Integer { min, .. } | FieldKind::Scaled { min, .. } => {
                let (scale, offset) = match self.kind {
                    FieldKind::Scaled { scale, offset, .. } => (scale, offset),
                    _ => (1.0, 0.0),
                };
                if b <= 56 {
                    let mask = (1u64 << b) - 1;
                    for _ in 0..n {
                        let i = bit / 8;
                        let mut w = [0u8; 8];
                        w.copy_from_slice(&buf[i..i + 8]);
                        let raw = (u64::from_le_bytes(w) >> (bit % 8)) & mask;
                        // raw <= max - min, so min + raw fits (wrapping only on
                        // corrupt data, never a panic).
                        let v = min.wrapping_add(raw as i64) as f64;
                        self.values.push(v * scale + offset);
                        bit += b;
                    }
                } else {
                    let mask = if b >= 64 { u64::MAX } else { (1u64 << b) - 1 };
                    for _ in 0..n {
                        let i = bit / 8;
                        let mut w = [0u8; 16];
                        w.copy_from_slice(&buf[i..i + 16]);
                        let raw = ((u128::from_le_bytes(w) >> (bit % 8)) as u64) & mask;
                        let v = (raw as i128 + min as i128) as f64;
                        self.values.push(v * scale + offset);
                        bit += b;
                    }
                }
            }
        }
        self.bit = bit;
    }

    /// The constant value of a zero-bit field.
    fn constant(&self) -> f64 {
        match self.kind {
            FieldKind::Integer { min, .. } => min as f64,
            FieldKind::Scaled {
                min, scale, offset, ..
            } => min as f64 * scale + offset,
            _ => 0.0,
        }
    }
}

/// One field's values for a block of records.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Column<'a> {
    /// One value per record.
    Values(&'a [f64]),
    /// A field of zero bits: the same value in every record.
    Constant(f64),
}

impl Column<'_> {
    /// The value of record `i` of the block.
    #[inline]
    pub(crate) fn at(&self, i: usize) -> f64 {
        match self {
            Column::Values(v) => v[i],
            Column::Constant(c) => *c,
        }
    }
}

fn u16_at(b: &[u8], i: usize) -> usize {
    u16::from_le_bytes([b[i], b[i + 1]]) as usize
}

/// Decodes the `records` records of the compressed vector section at physical offset
/// `section`, whose prototype is `fields`, calling `emit` with blocks of records in
/// file order: one [`Column`] per field in prototype order, and the block's length.
pub(crate) fn decode(
    file: &LogicalFile,
    section: u64,
    records: u64,
    fields: &[FieldKind],
    mut emit: impl FnMut(&[Column<'_>], usize),
) -> Result<(), String> {
    if fields.is_empty() {
        return Err("the prototype has no field".into());
    }
    let head = file.slice(file.logical(section)?, 32)?;
    if head[0] != 1 {
        return Err("not a compressed vector section".into());
    }
    let data_physical = u64::from_le_bytes(head[16..24].try_into().unwrap_or([0; 8]));
    let mut at = file.logical(data_physical)?;
    let mut streams: Vec<Stream> = fields
        .iter()
        .map(|k| Stream {
            kind: *k,
            bits: k.bits(),
            buf: vec![0; 16],
            len: 0,
            bit: 0,
            values: Vec::new(),
        })
        .collect();
    if streams.iter().all(|s| s.bits == 0) {
        return Err("every field has zero bits".into());
    }
    let constants: Vec<f64> = streams.iter().map(|s| s.constant()).collect();
    let mut done = 0u64;
    while done < records {
        let h = file.slice(at, 4)?;
        let (kind, length) = (h[0], u16_at(h, 2) + 1);
        if length % 4 != 0 {
            return Err(format!(
                "packet at {at}: length {length} is not a multiple of 4"
            ));
        }
        let packet = file.slice(at, length)?;
        at += length;
        match kind {
            0 | 2 => continue,
            1 => {}
            k => {
                return Err(format!(
                    "packet at {}: unknown packet type {k}",
                    at - length
                ))
            }
        }
        if packet.len() < 6 {
            return Err("data packet too short".into());
        }
        let count = u16_at(packet, 4);
        if count != streams.len() {
            return Err(format!(
                "data packet has {count} bytestreams, the prototype {} fields",
                streams.len()
            ));
        }
        let mut off = 6 + 2 * count;
        if off > packet.len() {
            return Err("data packet too short for its bytestream lengths".into());
        }
        for (k, s) in streams.iter_mut().enumerate() {
            let n = u16_at(packet, 6 + 2 * k);
            let data = packet
                .get(off..off + n)
                .ok_or_else(|| "bytestream runs past its packet".to_string())?;
            s.append(data);
            s.unpack();
            off += n;
        }
        let ready = streams
            .iter()
            .filter(|s| s.bits > 0)
            .map(|s| s.values.len())
            .min()
            .unwrap_or(0);
        let ready = (ready as u64).min(records - done) as usize;
        if ready > 0 {
            let columns: Vec<Column<'_>> = streams
                .iter()
                .zip(&constants)
                .map(|(s, &c)| {
                    if s.bits == 0 {
                        Column::Constant(c)
                    } else {
                        Column::Values(&s.values[..ready])
                    }
                })
                .collect();
            emit(&columns, ready);
        }
        for s in streams.iter_mut().filter(|s| s.bits > 0) {
            s.values.drain(..ready);
        }
        done += ready as u64;
    }
    Ok(())
}

/// CRC-32C (Castagnoli) of `data` ([`super::checksum`]): with the processor's CRC
/// instruction, many times the speed of a table, whose checksums were the largest part
/// of reading.
fn crc32c(data: &[u8]) -> u32 {
    super::checksum::crc32c(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_check_value() {
        // The standard check value of CRC-32C.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
    }

    #[test]
    fn parallel_read_of_the_pages_equals_the_whole_file_read() {
        let page = 1024usize;
        let pages = 2500usize;
        let mut physical = Vec::with_capacity(page * pages);
        let r = crate::random::Stream::new(7, &[]);
        for k in 0..pages {
            let data: Vec<u8> = (0..page - 4)
                .map(|i| (r.unit((k * page + i) as u64) * 256.0) as u8)
                .collect();
            physical.extend_from_slice(&data);
            physical.extend_from_slice(&crc32c(&data).to_be_bytes());
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("pages.e57");
        std::fs::write(&path, &physical).unwrap();
        let whole = LogicalFile::new(physical.clone(), page as u64).unwrap();
        let read = LogicalFile::read(&path, page as u64).unwrap();
        assert_eq!(read.bytes.len(), pages * (page - 4));
        assert!(read.bytes == whole.bytes);
        // A damaged page is named, the first one when several are.
        physical[2100 * page + 17] ^= 1;
        physical[2400 * page + 3] ^= 1;
        std::fs::write(&path, &physical).unwrap();
        let e = LogicalFile::read(&path, page as u64).err().unwrap();
        assert_eq!(e, "page 2100: checksum mismatch");
        std::fs::write(&path, &physical[..physical.len() - 1]).unwrap();
        let e = LogicalFile::read(&path, page as u64).err().unwrap();
        assert!(e.contains("not a multiple of the page size"), "{e}");
    }

    #[test]
    fn unpacks_straddling_values() {
        // Two 5-bit values (3 and 30) and the start of a third split across appends.
        let mut s = Stream {
            kind: FieldKind::Integer { min: -1, max: 30 },
            bits: 5,
            buf: vec![0; 16],
            len: 0,
            bit: 0,
            values: Vec::new(),
        };
        // raw 4 (=3+1), raw 31 (=30+1), raw 17 (=16+1): bits 00100 11111 10001.
        let bits: u32 = 4 | (31 << 5) | (17 << 10);
        s.append(&[(bits & 0xff) as u8]);
        s.unpack();
        assert_eq!(s.values, [3.0]);
        s.append(&[((bits >> 8) & 0xff) as u8]);
        s.unpack();
        assert_eq!(s.values, [3.0, 30.0, 16.0]);
    }
}
