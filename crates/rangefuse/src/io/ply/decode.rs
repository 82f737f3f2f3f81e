//! Property decoding for the PLY reader: one value at a time from ASCII text (with line
//! numbers for errors) or from little- or big-endian binary (with byte offsets), behind
//! one [`Source`] so that the element readers are written once for all three encodings.

use super::header::Scalar;

/// A decoder of one scalar of type `s` at the start of `b`, as f64, with the bytes read
/// by `$from` (`from_le_bytes` or `from_be_bytes`): one body for both byte orders,
/// each its own function (no branch on the order per value).
macro_rules! scalar_decoder {
    ($(#[$doc:meta])* $name:ident, $from:ident) => {
        $(#[$doc])*
        pub(super) fn $name(b: &[u8], s: Scalar) -> f64 {
            match s {
                Scalar::I8 => b[0] as i8 as f64,
                Scalar::U8 => b[0] as f64,
                Scalar::I16 => i16::$from([b[0], b[1]]) as f64,
                Scalar::U16 => u16::$from([b[0], b[1]]) as f64,
                Scalar::I32 => i32::$from([b[0], b[1], b[2], b[3]]) as f64,
                Scalar::U32 => u32::$from([b[0], b[1], b[2], b[3]]) as f64,
                Scalar::F32 => f32::$from([b[0], b[1], b[2], b[3]]) as f64,
                Scalar::F64 => f64::$from([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
            }
        }
    };
}

scalar_decoder!(
    /// One little-endian scalar of type `s` at the start of `b`.
    scalar_le,
    from_le_bytes
);
scalar_decoder!(
    /// One big-endian scalar of type `s` at the start of `b`.
    scalar_be,
    from_be_bytes
);

pub(super) enum Source<'a> {
    Ascii(Ascii<'a>),
    Binary(Binary<'a>),
}

impl Source<'_> {
    pub(super) fn scalar(&mut self, s: Scalar) -> Result<f64, String> {
        match self {
            Source::Ascii(a) => a.number(),
            Source::Binary(b) => b.scalar(s),
        }
    }
    pub(super) fn remaining(&self) -> usize {
        match self {
            Source::Ascii(a) => a.b.len() - a.pos,
            Source::Binary(b) => b.b.len() - b.pos,
        }
    }
    pub(super) fn is_ascii(&self) -> bool {
        matches!(self, Source::Ascii(_))
    }
    pub(super) fn where_prefix(&self) -> String {
        match self {
            Source::Ascii(a) => format!("line {}, ", a.line),
            Source::Binary(b) => format!("byte {}, ", b.pos),
        }
    }
}

pub(super) struct Ascii<'a> {
    pub(super) b: &'a [u8],
    pub(super) pos: usize,
    pub(super) line: usize,
}

impl Ascii<'_> {
    pub(super) fn number(&mut self) -> Result<f64, String> {
        self.skip_whitespace()?;
        match fast_float2::parse_partial::<f64, _>(&self.b[self.pos..]) {
            Ok((v, n))
                if self.pos + n == self.b.len() || self.b[self.pos + n].is_ascii_whitespace() =>
            {
                self.pos += n;
                Ok(v)
            }
            _ => {
                let end = self.b[self.pos..]
                    .iter()
                    .position(|c| c.is_ascii_whitespace())
                    .map(|e| self.pos + e)
                    .unwrap_or(self.b.len());
                let tok =
                    String::from_utf8_lossy(&self.b[self.pos..end.min(self.pos + 40)]).into_owned();
                Err(format!("expected a number, found '{tok}'"))
            }
        }
    }
}

impl Ascii<'_> {
    /// Moves to the next token, counting lines; the end of the data is an error (a
    /// token was expected).
    fn skip_whitespace(&mut self) -> Result<(), String> {
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_whitespace() {
            if self.b[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.b.len() {
            return Err(
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            );
        }
        Ok(())
    }

    /// The next whitespace-separated token as an integer.
    pub(super) fn integer(&mut self) -> Result<i64, String> {
        self.skip_whitespace()?;
        let start = self.pos;
        let neg = self.b[self.pos] == b'-';
        if neg || self.b[self.pos] == b'+' {
            self.pos += 1;
        }
        let mut v: i64 = 0;
        let digits = self.pos;
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_digit() {
            v = v
                .saturating_mul(10)
                .saturating_add((self.b[self.pos] - b'0') as i64);
            self.pos += 1;
        }
        if self.pos == digits
            || (self.pos < self.b.len() && !self.b[self.pos].is_ascii_whitespace())
        {
            let end = self.b[start..]
                .iter()
                .position(|c| c.is_ascii_whitespace())
                .map(|e| start + e)
                .unwrap_or(self.b.len());
            let tok = String::from_utf8_lossy(&self.b[start..end.min(start + 40)]).into_owned();
            self.pos = start;
            return Err(format!("expected an integer, found '{tok}'"));
        }
        Ok(if neg { -v } else { v })
    }
}

pub(super) struct Binary<'a> {
    pub(super) b: &'a [u8],
    pub(super) pos: usize,
    pub(super) big: bool,
}

impl Binary<'_> {
    pub(super) fn scalar(&mut self, s: Scalar) -> Result<f64, String> {
        let n = s.size();
        if self.b.len() - self.pos < n {
            return Err(
                "file ends early (truncated, or the header announces more rows than there are)"
                    .into(),
            );
        }
        let v = if self.big {
            scalar_be(&self.b[self.pos..], s)
        } else {
            scalar_le(&self.b[self.pos..], s)
        };
        self.pos += n;
        Ok(v)
    }
}
