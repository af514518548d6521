//! Bounded reads of input files: only regular files are read (a directory, a device such as
//! `/dev/zero` or a pipe is refused before reading), so no input can make a reader allocate
//! without bound.

use std::io::Read;
use std::path::Path;

/// Refuse anything but a regular file (symbolic links are followed), with an I/O error whose
/// message says what the path is instead.
pub fn ensure_regular_file(path: &Path) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        return Ok(meta.len());
    }
    let what = if meta.is_dir() { "a directory" } else { "not a regular file (a device, pipe or socket)" };
    Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("is {what}, expected a regular file")))
}

/// `std::fs::read` for input files: a regular file only, read up to its size on opening (a file
/// growing meanwhile is cut there).
pub fn read_input(path: &Path) -> std::io::Result<Vec<u8>> {
    let len = ensure_regular_file(path)?;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(len).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// `std::fs::read_to_string` for input files (see [`read_input`]).
pub fn read_input_to_string(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_input(path)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not valid UTF-8: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_directories_and_devices() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_input(dir.path()).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let e = read_input(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let p = dir.path().join("a.txt");
        std::fs::write(&p, b"abc\xff").unwrap();
        assert_eq!(read_input(&p).unwrap(), b"abc\xff");
        assert!(read_input_to_string(&p).unwrap_err().to_string().contains("not valid UTF-8"));
    }
}
