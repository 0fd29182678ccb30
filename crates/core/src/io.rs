//! Reading input files with a size bound: a regular file only (never a FIFO, a device or a
//! folder, which could block or never end), at most a given number of bytes.

use std::io::{self, Read};
use std::path::Path;

/// Reads `path` whole if it is a regular file of at most `max_bytes` bytes.
///
/// # Errors
///
/// `InvalidInput` for something that is not a regular file (a FIFO, `/dev/zero`, a folder), or a
/// file larger than `max_bytes` (read no further than one byte past the bound); any I/O error.
pub fn read_bounded(path: &Path, max_bytes: u64) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let mut buf = Vec::new();
    std::fs::File::open(path)?
        .take(max_bytes.saturating_add(1))
        .read_to_end(&mut buf)?;
    if buf.len() as u64 > max_bytes {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("larger than the limit of {max_bytes} bytes"),
        ));
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_devices_folders_and_large_files() {
        assert!(read_bounded(Path::new("/dev/zero"), 10).is_err());
        assert!(read_bounded(Path::new("/"), 10).is_err());
        let dir = std::env::temp_dir().join(format!("absbench-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("f");
        std::fs::write(&f, b"12345").unwrap();
        assert_eq!(read_bounded(&f, 5).unwrap(), b"12345");
        let e = read_bounded(&f, 4).unwrap_err().to_string();
        assert!(e.contains("limit of 4 bytes"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
