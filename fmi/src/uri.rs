//! The `fmuResourceLocation` URI passed to `fmi2Instantiate`, to and from a path.
//!
//! Importers pass `file:///abs/path/resources` (RFC 8089), some `file:/abs/path` or
//! `file://localhost/abs/path`, with reserved characters and non-ASCII bytes
//! percent-encoded (`%20` for a space). A few pass a plain path; that is accepted too.

use std::path::PathBuf;

/// Decodes `%XX` escapes (bytes, so that UTF-8 sequences come back whole).
pub fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i} of {s:?}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("{s:?} does not decode to UTF-8"))
}

/// Encodes everything but unreserved characters and `/` as `%XX`.
pub fn percent_encode_path(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for &b in s.as_bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// The local directory a resource URI names.
pub fn resource_uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let uri = uri.trim();
    if uri.is_empty() {
        return Err("the resource location is empty".into());
    }
    let rest = match uri.get(..5) {
        Some(s) if s.eq_ignore_ascii_case("file:") => &uri[5..],
        _ => {
            if uri.contains("://") {
                return Err(format!("unsupported resource URI scheme in {uri:?}"));
            }
            // A plain path (some importers pass one).
            return Ok(PathBuf::from(uri));
        }
    };
    let path = if let Some(after) = rest.strip_prefix("//") {
        // file://host/path: host must be empty or localhost.
        let (host, path) = match after.find('/') {
            Some(p) => (&after[..p], &after[p..]),
            None => return Err(format!("no path in resource URI {uri:?}")),
        };
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("resource URI {uri:?} names a remote host {host:?}"));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("resource URI {uri:?} is not absolute"));
    }
    let path = path.split(['?', '#']).next().unwrap_or(path);
    Ok(PathBuf::from(percent_decode(path)?))
}

/// `file:///…` URI of an absolute local path (percent-encoded).
pub fn path_to_file_uri(path: &std::path::Path) -> String {
    format!("file://{}", percent_encode_path(&path.to_string_lossy()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_usual_forms() {
        let p = |s| resource_uri_to_path(s).unwrap();
        assert_eq!(
            p("file:///tmp/a%20b/resources"),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            p("file:/tmp/a%20b/resources/"),
            PathBuf::from("/tmp/a b/resources/")
        );
        assert_eq!(p("file://localhost/tmp/x"), PathBuf::from("/tmp/x"));
        assert_eq!(p("FILE:///tmp/%C3%A9t%C3%A9"), PathBuf::from("/tmp/été"));
        assert_eq!(
            p("/plain/path with space"),
            PathBuf::from("/plain/path with space")
        );
        assert_eq!(p("file:///tmp/a%2520b"), PathBuf::from("/tmp/a%20b"));
    }

    #[test]
    fn rejects_bad_uris() {
        for bad in [
            "",
            "http://x/y",
            "file://server/share",
            "file:relative",
            "file:///a%2",
            "file:///a%zz",
        ] {
            assert!(resource_uri_to_path(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn encode_then_decode_is_identity() {
        let path = std::path::Path::new("/tmp/sp ace/%odd#/été");
        let uri = path_to_file_uri(path);
        assert!(!uri.contains(' '));
        assert_eq!(resource_uri_to_path(&uri).unwrap(), path);
    }
}
