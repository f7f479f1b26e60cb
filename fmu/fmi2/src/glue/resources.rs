//! The FMU's resources folder: its location URI, and the start values it may carry.

use std::path::PathBuf;

use crate::values::Values;

/// Applies the FMU's own start values, if its resources carry them (see `defaults`).
pub(super) fn own_starts(
    values: &mut Values,
    resource_dir: Option<&std::path::Path>,
) -> Result<(), String> {
    let Some(path) = resource_dir
        .map(|d| d.join(crate::START_VALUES_FILE))
        .filter(|p| p.is_file())
    else {
        return Ok(());
    };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::defaults::apply(values, &text)
}

/// Turns an `fmuResourceLocation` URI (`file:///a/b%20c`, `file:/a/b`, `file://localhost/a`)
/// into a path; `None` for anything else.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let (host, path) = r.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        path
    } else {
        rest
    };
    if !rest.starts_with('/') {
        return None;
    }
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    use std::os::unix::ffi::OsStringExt;
    Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_of_every_form_decode() {
        let want = Some(PathBuf::from("/tmp/a b/resources"));
        assert_eq!(resource_path("file:///tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file:/tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file://localhost/tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file://server/x"), None);
        assert_eq!(resource_path("http://x/y"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
        assert_eq!(resource_path("file:relative"), None);
    }
}
