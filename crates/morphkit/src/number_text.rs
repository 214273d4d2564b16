//! Numbers in text files (meshes, point files, lattice and triangulation JSON): parsing
//! tokens (finite only) and writing f64 so that it parses back to the same value.
//!
//! Writing uses Rust's shortest round-trip formatting (`{}`), switching to exponent form
//! (`{:e}`, also shortest) for magnitudes below 10⁻⁵ or from 10¹⁶ on, so `1e300` is not
//! written as 301 digits. Every reader of these formats (strtod, `str::parse`) reads both.

use std::fmt::Write;

/// A finite f64 as a JSON number that parses back to the same value (`null` for NaN and ±∞,
/// which JSON cannot hold).
///
/// ```
/// assert_eq!(morphkit::number_text::json_number(0.1), "0.1");
/// assert_eq!(morphkit::number_text::json_number(f64::NAN), "null");
/// ```
pub fn json_number(x: f64) -> String {
    serde_json::Number::from_f64(x).map_or_else(|| "null".into(), |n| n.to_string())
}

/// Appends `x` in shortest round-trip form.
pub(crate) fn push_f64(out: &mut String, x: f64) {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

/// Appends `x` in shortest round-trip form for f32.
pub(crate) fn push_f32(out: &mut String, x: f32) {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

/// [`push_f64`] into bytes.
pub(crate) fn push_f64_bytes(out: &mut Vec<u8>, x: f64) {
    use std::io::Write;
    let a = x.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// [`push_f32`] into bytes.
pub(crate) fn push_f32_bytes(out: &mut Vec<u8>, x: f32) {
    use std::io::Write;
    let a = x.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// Parses a token as a finite f64.
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(token).ok()?;
    let x: f64 = s.parse().ok()?;
    x.is_finite().then_some(x)
}

/// Quoted input is cut to this many characters in messages.
const SHOWN_CHARS: usize = 40;

/// Text from an input, for quoting in a message: cut to 40 characters (and `…`), so that a
/// 100 MB token is not printed back.
///
/// ```
/// use morphkit::number_text::shorten;
/// assert_eq!(shorten("1.5"), "1.5");
/// assert_eq!(shorten(&"9".repeat(1000)).chars().count(), 41);
/// ```
pub fn shorten(text: &str) -> String {
    match text.char_indices().nth(SHOWN_CHARS) {
        Some((cut, _)) => format!("{}…", &text[..cut]),
        None => text.to_string(),
    }
}

/// A number for a message, short: `1e308`, not 309 digits (the form of [`push_f64`]).
///
/// ```
/// assert_eq!(morphkit::number_text::shown_number(1e308), "1e308");
/// assert_eq!(morphkit::number_text::shown_number(-0.25), "-0.25");
/// ```
pub fn shown_number(x: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, x);
    s
}

/// The token as text for messages, cut to a readable length ([`shorten`]).
pub(crate) fn show(token: &[u8]) -> String {
    shorten(&String::from_utf8_lossy(token))
}

/// Splits a line into whitespace-separated tokens.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// Iterates over the lines of `bytes` as (1-based line number, line without its `\n` or
/// `\r\n`).
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut it = (!bytes.is_empty()).then_some(body.split(|&b| b == b'\n'));
    std::iter::from_fn(move || it.as_mut()?.next())
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
        .enumerate()
        .map(|(i, l)| (i + 1, l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_exponents() {
        for x in [
            0.1, -2.5e-300, 1e300, 123456.789, 1.0, -0.0, 1e-5, 9.99e15, 1e16,
        ] {
            let mut s = String::new();
            push_f64(&mut s, x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() < 26, "{s}");
        }
        let mut s = String::new();
        push_f32(&mut s, 0.1f32);
        assert_eq!(s, "0.1");
        let mut b = Vec::new();
        push_f64_bytes(&mut b, 1e300);
        push_f32_bytes(&mut b, 0.25);
        assert_eq!(b, b"1e3000.25");
        assert_eq!(parse_f64(b"nan"), None);
        assert_eq!(parse_f64(b"inf"), None);
        assert_eq!(parse_f64(b"1e3"), Some(1000.0));
    }

    #[test]
    fn line_splitting() {
        let l: Vec<_> = lines(b"a\r\nb\n\nc").collect();
        assert_eq!(l, vec![(1, &b"a"[..]), (2, b"b"), (3, b""), (4, b"c")]);
        assert_eq!(lines(b"").count(), 0);
        assert_eq!(lines(b"x\n").count(), 1);
    }
}
