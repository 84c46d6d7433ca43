//! An SSP package on disk. A `.ssp` is unpacked into a private temporary directory with
//! the FMU import's archive checks (`spindle_fmi::archive::extract`: relative entry
//! paths without `..`, no links or devices, entry count and size limits, CRCs); a bare
//! `.ssd` is read where it lies, its directory standing for the package. Every file a
//! description refers to (`source` of a component or a parameter binding) is resolved
//! here, and only inside the package.

use std::path::{Path, PathBuf};

use spindle_fmi::archive::{self, Limits};
use spindle_fmi::tempdir::TempDir;

use super::{Loc, SspError};

/// The name of the system structure description at a package's root.
pub const SSD_NAME: &str = "SystemStructure.ssd";

/// An opened package: its root directory and its system structure description's text.
#[derive(Debug)]
pub struct Package {
    /// The file given (`.ssp` or `.ssd`).
    pub path: PathBuf,
    root: PathBuf,
    /// The description's name in messages: `SystemStructure.ssd` inside a package, the
    /// file's own path for a bare `.ssd`.
    pub ssd_name: String,
    pub ssd_text: String,
    /// Holds the unpacked package for as long as the package is used.
    _unpacked: Option<TempDir>,
}

impl Package {
    /// Opens a `.ssp` (unpacked and checked) or a bare `.ssd`.
    pub fn open(path: &Path) -> Result<Package, SspError> {
        let shown = path.display().to_string();
        let whole = Loc::file(&shown);
        if !path.is_file() {
            return Err(whole.error("no such file"));
        }
        let is_ssd = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("ssd"));
        if is_ssd {
            let text = read_utf8(path, &whole)?;
            let root = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            return Ok(Package {
                path: path.to_path_buf(),
                root,
                ssd_name: shown,
                ssd_text: text,
                _unpacked: None,
            });
        }
        let dir = TempDir::new("spindle-ssp")
            .map_err(|e| whole.error(format!("cannot create a directory to unpack into: {e}")))?;
        archive::extract(path, dir.path(), &Limits::default())
            .map_err(|e| whole.error(format!("refused as an SSP package: {e}")))?;
        let ssd = dir.path().join(SSD_NAME);
        if !ssd.is_file() {
            return Err(whole.error(format!("the package has no {SSD_NAME} at its root")));
        }
        let text = read_utf8(&ssd, &Loc::file(SSD_NAME))?;
        Ok(Package {
            path: path.to_path_buf(),
            root: dir.path().to_path_buf(),
            ssd_name: SSD_NAME.to_string(),
            ssd_text: text,
            _unpacked: Some(dir),
        })
    }

    /// The directory the package's relative references start from.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The file a `source` URI names (relative to the package root, percent-decoded):
    /// its name inside the package and its path on disk. A URI with a scheme or an
    /// absolute path, one leaving the package (`..`) and a missing file are errors at
    /// `at`.
    pub fn resolve(&self, uri: &str, at: &Loc) -> Result<(String, PathBuf), SspError> {
        let name = inside_name(uri).map_err(|why| at.error(format!("source {uri:?}: {why}")))?;
        let path = self.root.join(&name);
        if !path.is_file() {
            return Err(at.error(format!("source {uri:?}: the package has no file {name}")));
        }
        Ok((name, path))
    }

    /// The text of a file the description refers to, with its name inside the package.
    pub fn read_source(&self, uri: &str, at: &Loc) -> Result<(String, String), SspError> {
        let (name, path) = self.resolve(uri, at)?;
        let text = read_utf8(&path, &Loc::file(&name))?;
        Ok((name, text))
    }
}

fn read_utf8(path: &Path, at: &Loc) -> Result<String, SspError> {
    let bytes = std::fs::read(path).map_err(|e| at.error(format!("cannot read: {e}")))?;
    String::from_utf8(bytes).map_err(|_| at.error("not UTF-8 text"))
}

/// A relative reference as a `/`-separated path inside the package, or why it is not one.
fn inside_name(uri: &str) -> Result<String, String> {
    let uri = uri.trim();
    if let Some(colon) = uri.find(':') {
        let scheme = &uri[..colon];
        if !scheme.is_empty()
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(format!(
                "a URI with the scheme `{scheme}:` leaves the package (only relative references are read)"
            ));
        }
    }
    let decoded = spindle_fmi::uri::percent_decode(uri)?;
    if decoded.starts_with('/') || decoded.contains('\\') {
        return Err("an absolute path leaves the package".into());
    }
    let mut parts = Vec::new();
    for part in decoded.split('/') {
        match part {
            "" | "." => {}
            ".." => return Err("`..` leaves the package".into()),
            p => parts.push(p),
        }
    }
    if parts.is_empty() {
        return Err("names no file".into());
    }
    let name = parts.join("/");
    archive::check_entry_path(&name)?;
    Ok(name)
}

#[cfg(test)]
mod tests {
    use super::inside_name;

    #[test]
    fn references_stay_inside_the_package() {
        assert_eq!(
            inside_name("resources/a%20b.fmu").unwrap(),
            "resources/a b.fmu"
        );
        assert_eq!(inside_name("./resources/x.fmu").unwrap(), "resources/x.fmu");
        for bad in [
            "../x.fmu",
            "resources/../../x.fmu",
            "/etc/passwd",
            "file:///tmp/x.fmu",
            "http://example.com/x.fmu",
            "%2e%2e/x.fmu",
        ] {
            assert!(inside_name(bad).is_err(), "{bad}");
        }
    }
}
