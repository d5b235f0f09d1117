//! Files: atomic writes (a temporary file beside the target, then a rename, so a failed run
//! never leaves a partial file) and safe file names built from input.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Errors raised while writing.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Writing failed.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: io::Error,
    },
}

impl ExportError {
    /// What kind of failure this is (always I/O).
    pub fn class(&self) -> crate::error::ErrorClass {
        crate::error::ErrorClass::Io
    }
}

/// A file stem made from input text (a robot's name): letters, digits, `.`, `-`, `_` and `+`
/// kept, anything else (path separators, spaces, control characters) replaced by `_`, no
/// leading dot, at most 100 characters; `robot` if nothing is left. The result never names
/// another folder.
pub fn safe_file_stem(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_' | '+') {
                c
            } else {
                '_'
            }
        })
        .take(100)
        .collect();
    while out.starts_with('.') {
        out.remove(0);
    }
    if out.chars().all(|c| c == '_') {
        out = "robot".to_string();
    }
    out
}

/// Writes a file atomically: into a temporary file beside it, then renamed over it, so that a
/// failed run never leaves a partial file. Creates the parent folder if needed.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), ExportError> {
    let tmp = write_temporary(path, write)?;
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        ExportError::Io {
            path: path.display().to_string(),
            source,
        }
    })
}

/// Writes two files (a figure and its JSON) so that either both are there or neither is: both
/// go to temporary files first, and a failure at any step removes what was written.
pub fn write_atomic_pair(
    first: &Path,
    write_first: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    second: &Path,
    write_second: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), ExportError> {
    let tmp1 = write_temporary(first, write_first)?;
    let tmp2 = match write_temporary(second, write_second) {
        Ok(t) => t,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp1);
            return Err(e);
        }
    };
    let fail = |path: &Path, source| ExportError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Err(source) = std::fs::rename(&tmp1, first) {
        let _ = std::fs::remove_file(&tmp1);
        let _ = std::fs::remove_file(&tmp2);
        return Err(fail(first, source));
    }
    if let Err(source) = std::fs::rename(&tmp2, second) {
        let _ = std::fs::remove_file(&tmp2);
        let _ = std::fs::remove_file(first);
        return Err(fail(second, source));
    }
    Ok(())
}

/// Writes `path`'s content to a temporary file beside it (creating the folder) and returns its
/// path; nothing is left behind on failure.
fn write_temporary(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<PathBuf, ExportError> {
    let err = |source| ExportError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp: PathBuf = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let f = std::fs::File::create(&tmp)?;
        let mut bw = io::BufWriter::new(f);
        write(&mut bw)?;
        bw.flush()?;
        bw.into_inner().map_err(|e| e.into_error())?.sync_all()
    })();
    match result {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(err(e))
        }
    }
}

#[cfg(test)]
mod stem_tests {
    use super::safe_file_stem;

    /// Regression: a robot named `../../escaped/x` wrote its figure outside `out/`.
    #[test]
    fn names_become_safe_file_stems() {
        assert_eq!(safe_file_stem("../../escaped/x"), "_.._escaped_x");
        assert_eq!(safe_file_stem("kntu8"), "kntu8");
        assert_eq!(safe_file_stem("my robot\n"), "my_robot_");
        assert_eq!(safe_file_stem("..."), "robot");
        assert_eq!(safe_file_stem(""), "robot");
        assert!(!safe_file_stem("/etc/passwd").contains('/'));
    }
}
