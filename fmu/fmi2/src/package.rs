//! [`write_fmu`]: an `.fmu` archive from a model description, a binary and resources.

use std::fs::File;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::error::PackageError;

/// The content of one file under `resources/`.
#[derive(Debug, Clone)]
pub enum Resource<'a> {
    /// Bytes in memory.
    Bytes(&'a [u8]),
    /// A file to copy.
    Path(&'a Path),
}

/// How the files of an archive are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// Deflated: the smallest FMU, for one that is handed on.
    Deflated,
    /// Stored as they are, for an FMU unpacked on the same machine at once (a run's own):
    /// packing and unpacking are copies, where deflating the 15 MB controller binary took
    /// 4 G instructions and each unpacking 0.3 G.
    Stored,
}

/// Writes `out` as an FMU: `modelDescription.xml`, `binaries/linux64/<model_identifier>.so`
/// (a copy of `binary`) and `resources/<name>` for each resource, deflated.
pub fn write_fmu(
    out: &Path,
    model_description_xml: &str,
    binary: &Path,
    model_identifier: &str,
    resources: &[(&str, Resource<'_>)],
) -> Result<(), PackageError> {
    write_fmu_with(
        out,
        model_description_xml,
        binary,
        model_identifier,
        resources,
        Compression::Deflated,
    )
}

/// [`write_fmu`] with the files kept as `compression` says.
pub fn write_fmu_with(
    out: &Path,
    model_description_xml: &str,
    binary: &Path,
    model_identifier: &str,
    resources: &[(&str, Resource<'_>)],
    compression: Compression,
) -> Result<(), PackageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let zerr = |source| PackageError::Zip {
        path: out.to_path_buf(),
        source,
    };
    for (name, _) in resources {
        let p = Path::new(name);
        if name.is_empty()
            || name.contains('\\')
            || !p.components().all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(PackageError::ResourceName((*name).to_owned()));
        }
    }
    if model_identifier.is_empty() || model_identifier.contains(['/', '\\']) {
        return Err(PackageError::ResourceName(model_identifier.to_owned()));
    }
    let so = std::fs::read(binary).map_err(io(binary))?;
    let file = File::create(out).map_err(io(out))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(match compression {
        Compression::Deflated => zip::CompressionMethod::Deflated,
        Compression::Stored => zip::CompressionMethod::Stored,
    });
    let mut put = |name: &str, bytes: &[u8]| -> Result<(), PackageError> {
        zip.start_file(name, opts).map_err(zerr)?;
        zip.write_all(bytes).map_err(io(out))
    };
    put("modelDescription.xml", model_description_xml.as_bytes())?;
    put(&format!("binaries/linux64/{model_identifier}.so"), &so)?;
    for (name, content) in resources {
        let bytes = match content {
            Resource::Bytes(b) => b.to_vec(),
            Resource::Path(p) => std::fs::read(p).map_err(io(p))?,
        };
        put(&format!("resources/{name}"), &bytes)?;
    }
    zip.finish().map_err(zerr)?;
    Ok(())
}

/// The path of a binary inside an unpacked FMU.
pub(crate) fn binary_path(root: &Path, model_identifier: &str) -> PathBuf {
    root.join("binaries")
        .join("linux64")
        .join(format!("{model_identifier}.so"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn writes_the_fmu_layout_and_refuses_escaping_names() {
        let dir = tempfile::tempdir().unwrap();
        let so = dir.path().join("libx.so");
        std::fs::write(&so, b"ELF").unwrap();
        let out = dir.path().join("X.fmu");
        write_fmu(
            &out,
            "<fmiModelDescription/>",
            &so,
            "X",
            &[("a/b.txt", Resource::Bytes(b"hi"))],
        )
        .unwrap();
        let mut zip = zip::ZipArchive::new(File::open(&out).unwrap()).unwrap();
        let mut names: Vec<String> = zip.file_names().map(str::to_owned).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/linux64/X.so",
                "modelDescription.xml",
                "resources/a/b.txt"
            ]
        );
        let mut s = String::new();
        zip.by_name("resources/a/b.txt")
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        assert_eq!(s, "hi");
        let bad = write_fmu(&out, "", &so, "X", &[("../evil", Resource::Bytes(b""))]);
        assert!(matches!(bad, Err(PackageError::ResourceName(_))));
    }

    #[test]
    fn a_stored_fmu_holds_the_same_files_uncompressed() {
        let dir = tempfile::tempdir().unwrap();
        let so = dir.path().join("libx.so");
        std::fs::write(&so, [7u8; 4096]).unwrap();
        let out = dir.path().join("X.fmu");
        let res = [("r.txt", Resource::Bytes(b"hi"))];
        write_fmu_with(&out, "<x/>", &so, "X", &res, Compression::Stored).unwrap();
        let mut zip = zip::ZipArchive::new(File::open(&out).unwrap()).unwrap();
        let mut bin = zip.by_name("binaries/linux64/X.so").unwrap();
        assert_eq!(bin.compression(), zip::CompressionMethod::Stored);
        let mut bytes = Vec::new();
        bin.read_to_end(&mut bytes).unwrap();
        assert_eq!(bytes, [7u8; 4096]);
    }
}
