//! Helpers shared by the text readers: a line iterator over bytes, encoding checks, number
//! parsing with located errors.

use super::error::{clip, ReadErrorKind};

/// Checks the start of a text file: empty, UTF-16 byte-order marks. Returns the body without a
/// UTF-8 byte-order mark.
pub(crate) fn text_body(bytes: &[u8]) -> Result<&[u8], ReadErrorKind> {
    if bytes.is_empty() {
        return Err(ReadErrorKind::Empty);
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(ReadErrorKind::Utf16);
    }
    Ok(bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes))
}

/// Iterates over the lines of a byte buffer: `(1-based line number, byte offset, line)`, with
/// the `\n` and a trailing `\r` removed.
pub(crate) struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Self {
            data,
            pos: 0,
            line: 0,
        }
    }

    /// Byte offset of the next line.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    /// Bytes not yet returned.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// Number of the last line returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);
    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.data.len() {
            return None;
        }
        let rest = &self.data[self.pos..];
        let (mut line, adv) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        if let Some(l) = line.strip_suffix(b"\r") {
            line = l;
        }
        self.pos += adv;
        self.line += 1;
        Some((self.line, line))
    }
}

/// Cuts a `#` comment off a line and checks the rest: no NUL byte, valid UTF-8. Bytes in the
/// comment are not checked (comments in Latin-1 are common and harmless).
pub(crate) fn decode_line(line: &[u8]) -> Result<&str, ReadErrorKind> {
    let content = match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    };
    if content.contains(&0) {
        return Err(ReadErrorKind::NulByte);
    }
    std::str::from_utf8(content).map_err(|_| ReadErrorKind::NotUtf8)
}

/// Parses a floating-point token. NaN and infinities parse (as `inf`, `nan`, or as a literal
/// too large for `f64`); the caller decides whether they are allowed.
pub(crate) fn parse_f64(token: &str) -> Result<f64, ReadErrorKind> {
    token
        .parse::<f64>()
        .map_err(|_| ReadErrorKind::MalformedNumber(clip(token)))
}

/// Parses a signed integer token.
pub(crate) fn parse_i64(token: &str) -> Result<i64, ReadErrorKind> {
    token
        .parse::<i64>()
        .map_err(|_| ReadErrorKind::MalformedNumber(clip(token)))
}

/// Parses a non-negative count.
pub(crate) fn parse_count(token: &str) -> Result<u64, ReadErrorKind> {
    token
        .parse::<u64>()
        .map_err(|_| ReadErrorKind::MalformedNumber(clip(token)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_strip_crlf_and_count() {
        let v: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
    }

    #[test]
    fn comments_are_not_decoded() {
        assert_eq!(decode_line(b"v 1 2 3 # caf\xe9").unwrap(), "v 1 2 3 ");
        assert!(matches!(
            decode_line(b"v 1 \xe9"),
            Err(ReadErrorKind::NotUtf8)
        ));
        assert!(matches!(
            decode_line(b"v\x001"),
            Err(ReadErrorKind::NulByte)
        ));
    }
}
