//! Small helpers: the names allowed in paths, UTC times without a calendar crate, random lease
//! tokens, constant-time comparison.

use std::hash::{BuildHasher, Hasher};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::ApiError;

/// Longest name of a saved scenario, run id or file: 80 characters.
pub const MAX_NAME_CHARS: usize = 80;

/// Whether `s` matches `^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$` and does not contain `..`.
#[must_use]
pub fn is_safe_name(s: &str) -> bool {
    let b = s.as_bytes();
    !b.is_empty()
        && b.len() <= MAX_NAME_CHARS
        && b[0].is_ascii_alphanumeric()
        && b.iter()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'-'))
        && !s.contains("..")
}

/// `s` if it is a safe name (see [`is_safe_name`]), else a 400 naming `what`.
///
/// # Errors
/// 400 with a message that quotes the name (cut to 100 characters).
pub fn check_name<'a>(what: &str, s: &'a str) -> Result<&'a str, ApiError> {
    if is_safe_name(s) {
        Ok(s)
    } else {
        let shown: String = s.chars().take(100).collect();
        Err(ApiError::bad_request(format!(
            "{what} `{shown}` is not allowed: use 1 to {MAX_NAME_CHARS} letters, digits, `_`, `.` or `-`, starting with a letter or digit, without `..`"
        )))
    }
}

/// A free-text name made into a safe name (other characters become `_`), at most `max` chars.
#[must_use]
pub fn sanitise(s: &str, max: usize) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(max)
        .collect();
    if out.is_empty() || !out.as_bytes()[0].is_ascii_alphanumeric() {
        out.insert(0, 'r');
        out.truncate(max);
    }
    out
}

/// Seconds since the Unix epoch.
#[must_use]
pub fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Year, month, day, hour, minute, second (UTC) of a Unix time.
#[must_use]
pub fn utc_parts(unix_s: f64) -> (i64, u32, u32, u32, u32, u32) {
    let secs = unix_s.floor() as i64;
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Days to civil date (proleptic Gregorian), after Howard Hinnant's public-domain algorithm.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = if m <= 2 { y + 1 } else { y };
    (
        y,
        m,
        d,
        (rem / 3600) as u32,
        (rem % 3600 / 60) as u32,
        (rem % 60) as u32,
    )
}

/// `YYYYMMDD-HHMMSS` (UTC).
#[must_use]
pub fn stamp(unix_s: f64) -> String {
    let (y, mo, d, h, mi, s) = utc_parts(unix_s);
    format!("{y:04}{mo:02}{d:02}-{h:02}{mi:02}{s:02}")
}

/// `HH:MM:SS` (UTC).
#[must_use]
pub fn clock_text(unix_s: f64) -> String {
    let (_, _, _, h, mi, s) = utc_parts(unix_s);
    format!("{h:02}:{mi:02}:{s:02} UTC")
}

/// An unguessable token: 128 bits from the system's random source (`/dev/urandom`), or from
/// the standard library's randomly keyed hasher where that cannot be read.
#[must_use]
pub fn random_token() -> String {
    let mut bytes = [0u8; 16];
    let ok = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut bytes))
        .is_ok();
    if !ok {
        for (i, chunk) in bytes.chunks_mut(8).enumerate() {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u128(
                SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos()),
            );
            h.write_usize(i);
            chunk.copy_from_slice(&h.finish().to_le_bytes());
        }
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Compares two secrets in time independent of where they differ.
#[must_use]
pub fn same_secret(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_names() {
        for ok in [
            "a",
            "fig14-dry-wet",
            "A.b_c-1",
            "20261215-204600-x",
            &"a".repeat(80),
        ] {
            assert!(is_safe_name(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            "../x",
            "a/../b",
            "a..b",
            "/etc",
            "a/b",
            "a\\b",
            "-x",
            ".hidden",
            "a b",
            "é",
            "a%2e",
            &"a".repeat(81),
            "a\0",
        ] {
            assert!(!is_safe_name(bad), "{bad}");
        }
    }

    #[test]
    fn utc_dates() {
        assert_eq!(stamp(0.0), "19700101-000000");
        // 2026-12-15 20:46:25 UTC
        assert_eq!(stamp(1_797_367_585.0), "20261215-204625");
        assert_eq!(stamp(951_782_400.0), "20000229-000000");
        assert_eq!(clock_text(3_661.0), "01:01:01 UTC");
    }

    #[test]
    fn tokens_are_long_and_differ() {
        let (a, b) = (random_token(), random_token());
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
        assert!(same_secret(&a, &a.clone()));
        assert!(!same_secret(&a, &b));
        assert!(!same_secret("ab", "abc"));
    }

    #[test]
    fn sanitised_names_are_safe() {
        for s in ["fig14 dry/wet", "../..", "", "ü", "-x"] {
            let n = sanitise(s, 40);
            assert!(is_safe_name(&n), "{s} -> {n}");
        }
    }
}
