//! Reading files with a size cap. The library writes no files: what it builds
//! (worlds, test sets, the datasets folder) it returns as bytes, and the
//! binaries write them (atomically, through `pathsearch-cli`).
//!
//! Every file worldgen reads goes through [`read_capped`]: `-` is standard
//! input, and a file or pipe longer than the cap (for example `/dev/zero`) is
//! refused after `cap + 1` bytes instead of being read until memory runs out.

use std::io::Read;
use std::path::Path;

/// Largest PNG world file read, in bytes (64 MiB: a 4096 x 4096 RGBA world
/// stored without compression is 64 MiB plus headers; real worlds are a few KB).
pub const MAX_PNG_BYTES: u64 = 64 << 20;

/// Largest test-set JSON file read, in bytes (64 MiB; the largest checked-in
/// set is 140 KB, 10,000 worlds with 10 starts each about 13 MB).
pub const MAX_TESTSET_BYTES: u64 = 64 << 20;

/// Why a capped read failed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file (or standard input) could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path as given (`-` for standard input).
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is a folder.
    #[error("cannot read {path}: it is a folder; give a file")]
    IsDir {
        /// The path as given.
        path: String,
    },
    /// The input is longer than the cap.
    #[error(
        "{path} is larger than {cap} bytes, the most accepted for {what}; give a smaller file"
    )]
    TooLarge {
        /// The path as given (`-` for standard input).
        path: String,
        /// The cap, in bytes.
        cap: u64,
        /// What was being read, for example `a PNG world`.
        what: &'static str,
    },
}

/// `text` on one line: control characters (a newline in a quoted file name or
/// JSON key) written as escapes, so an error message is always one line.
pub fn one_line(text: &str) -> String {
    text.chars()
        .flat_map(|c| {
            let escaped: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            escaped
        })
        .collect()
}

/// True if `path` means standard input (`-`).
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads all of `path` (`-`: standard input) into memory, refusing more than
/// `cap` bytes: at most `cap + 1` bytes are ever read, so an endless pipe or
/// `/dev/zero` gives [`ReadError::TooLarge`] instead of running out of memory.
/// `what` names the kind of file in the error (for example `a test set`).
pub fn read_capped(path: &Path, cap: u64, what: &'static str) -> Result<Vec<u8>, ReadError> {
    let name = one_line(&path.display().to_string());
    let io = |source| ReadError::Io {
        path: name.clone(),
        source,
    };
    let mut bytes = Vec::new();
    if is_stdin(path) {
        std::io::stdin()
            .lock()
            .take(cap.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(io)?;
    } else {
        if path.is_dir() {
            return Err(ReadError::IsDir { path: name });
        }
        std::fs::File::open(path)
            .map_err(io)?
            .take(cap.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(io)?;
    }
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge {
            path: if is_stdin(path) {
                "standard input".into()
            } else {
                name
            },
            cap,
            what,
        });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_capped_stops_at_the_cap() {
        let d = std::env::temp_dir().join(format!("fsutil-cap-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("ten.bin");
        std::fs::write(&f, [7u8; 10]).unwrap();
        assert_eq!(read_capped(&f, 10, "a file").unwrap(), vec![7u8; 10]);
        let e = read_capped(&f, 9, "a file").unwrap_err();
        assert!(matches!(e, ReadError::TooLarge { cap: 9, .. }), "{e}");
        assert!(matches!(
            read_capped(&d, 9, "a file"),
            Err(ReadError::IsDir { .. })
        ));
        assert!(matches!(
            read_capped(&d.join("missing"), 9, "a file"),
            Err(ReadError::Io { .. })
        ));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn read_capped_refuses_an_endless_file() {
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            let e = read_capped(zero, 1 << 20, "a PNG world").unwrap_err();
            assert!(e.to_string().contains("larger than 1048576 bytes"), "{e}");
        }
    }
}
