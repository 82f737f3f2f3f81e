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

fn u16_at(b: &[u8], i: usize) -> usize {
    u16::from_le_bytes([b[i], b[i + 1]]) as usize
}

/// Decodes the `records` records of the compressed vector section at physical offset
/// `section`, whose prototype is `fields`, calling `emit` with each record's values in
/// prototype order.
pub(crate) fn decode(
    file: &LogicalFile,
    section: u64,
    records: u64,
    fields: &[FieldKind],
    mut emit: impl FnMut(&[f64]),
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
    let mut row = vec![0.0; fields.len()];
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
        for i in 0..ready {
            for (k, s) in streams.iter().enumerate() {
                row[k] = if s.bits == 0 {
                    constants[k]
                } else {
                    s.values[i]
                };
            }
            emit(&row);
        }
        for s in streams.iter_mut().filter(|s| s.bits > 0) {
            s.values.drain(..ready);
        }
        done += ready as u64;
    }
    Ok(())
}

/// CRC-32C (Castagnoli), slicing by 8.
fn crc32c(data: &[u8]) -> u32 {
    static TABLES: std::sync::OnceLock<[[u32; 256]; 8]> = std::sync::OnceLock::new();
    let t = TABLES.get_or_init(|| {
        let mut t = [[0u32; 256]; 8];
        for i in 0..256u32 {
            let mut c = i;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    (c >> 1) ^ 0x82F6_3B78
                } else {
                    c >> 1
                };
            }
            t[0][i as usize] = c;
        }
        for i in 0..256 {
            for k in 1..8 {
                let p = t[k - 1][i];
                t[k][i] = (p >> 8) ^ t[0][(p & 0xff) as usize];
            }
        }
        t
    });
    let mut crc = !0u32;
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        let lo = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) ^ crc;
        let hi = u32::from_le_bytes([c[4], c[5], c[6], c[7]]);
        crc = t[7][(lo & 0xff) as usize]
            ^ t[6][((lo >> 8) & 0xff) as usize]
            ^ t[5][((lo >> 16) & 0xff) as usize]
            ^ t[4][(lo >> 24) as usize]
            ^ t[3][(hi & 0xff) as usize]
            ^ t[2][((hi >> 8) & 0xff) as usize]
            ^ t[1][((hi >> 16) & 0xff) as usize]
            ^ t[0][(hi >> 24) as usize];
    }
    for &b in chunks.remainder() {
        crc = (crc >> 8) ^ t[0][((crc ^ b as u32) & 0xff) as usize];
    }
    !crc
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
