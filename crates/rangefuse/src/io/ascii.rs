//! Line-by-line reading of the ascii scan formats (PTX, XYZ, PTS): lines with their
//! numbers, and the numbers of a line.

/// The lines of a text, each with its 1-based number, `\r\n` or `\n` ended.
pub(crate) struct Lines<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    /// Lines of `b` from the start, the first numbered 1.
    pub(crate) fn new(b: &'a [u8]) -> Self {
        Lines { b, pos: 0, line: 0 }
    }

    /// Byte offset of the next line.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    /// Number of the last line returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The next line that is not blank, with its number.
    pub(crate) fn next_nonblank(&mut self) -> Option<(usize, &'a [u8])> {
        loop {
            let (n, l) = self.next()?;
            if !is_blank(l) {
                return Some((n, l));
            }
        }
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.b.len() {
            return None;
        }
        let rest = &self.b[self.pos..];
        let end = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        self.pos += (end + 1).min(rest.len());
        self.line += 1;
        let mut l = &rest[..end];
        if l.last() == Some(&b'\r') {
            l = &l[..l.len() - 1];
        }
        Some((self.line, l))
    }
}

/// True when the line holds only whitespace.
pub(crate) fn is_blank(l: &[u8]) -> bool {
    l.iter().all(|c| c.is_ascii_whitespace())
}

fn is_separator(c: u8) -> bool {
    c.is_ascii_whitespace() || c == b',' || c == b';'
}

/// Appends the numbers of `line` (separated by whitespace, commas or semicolons) to
/// `out`. `Err` quotes the first word that is not a number.
pub(crate) fn numbers(line: &[u8], out: &mut Vec<f64>) -> Result<(), String> {
    let mut i = 0;
    while i < line.len() {
        if is_separator(line[i]) {
            i += 1;
            continue;
        }
        match fast_float2::parse_partial::<f64, _>(&line[i..]) {
            Ok((v, n)) if i + n == line.len() || is_separator(line[i + n]) => {
                out.push(v);
                i += n;
            }
            _ => {
                let end = line[i..]
                    .iter()
                    .position(|&c| is_separator(c))
                    .map(|e| i + e)
                    .unwrap_or(line.len());
                let word = String::from_utf8_lossy(&line[i..end.min(i + 40)]);
                return Err(format!("expected a number, found '{word}'"));
            }
        }
    }
    Ok(())
}

/// The words of `line` (for header lines), separated like numbers.
pub(crate) fn words(line: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(line)
        .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|w| !w.is_empty())
        .map(|w| w.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_numbers() {
        let text = b"1 2 3\r\n\n4,5;6 \n7 x";
        let mut l = Lines::new(text);
        assert_eq!(l.next(), Some((1, &b"1 2 3"[..])));
        assert_eq!(l.next_nonblank(), Some((3, &b"4,5;6 "[..])));
        let mut v = Vec::new();
        numbers(b"4,5;6 ", &mut v).unwrap();
        assert_eq!(v, [4.0, 5.0, 6.0]);
        let (n, last) = l.next().unwrap();
        assert_eq!(n, 4);
        assert_eq!(
            numbers(last, &mut v).unwrap_err(),
            "expected a number, found 'x'"
        );
        assert_eq!(l.next(), None);
        assert_eq!(words(b"//X Y,Z"), ["//X", "Y", "Z"]);
    }
}
