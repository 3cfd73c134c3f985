//! Encoder counts from the Linux generic counter interface
//! (`/sys/bus/counter/devices/counterN/countM/count`: one decimal integer).
//!
//! The file is opened, read and closed on every control tick (three syscalls, no allocation):
//! a kept-open handle would go on reading a replaced file forever (a driver reload, or the
//! simulated plant's atomic rename), which would look like a frozen encoder. A read or parse
//! failure is returned as an error; the caller turns it into an encoder read fault. The file
//! is opened non-blocking and must be a regular file (sysfs attributes are): a FIFO or a device
//! at the path is a read fault at once, never a control thread blocked in `open` or `read`.

use std::io;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

/// Why a count could not be read.
#[derive(Debug, thiserror::Error)]
pub enum EncoderFileError {
    #[error("cannot open encoder count file {path}: {source}")]
    Open { path: PathBuf, source: io::Error },
    #[error("cannot read encoder count file {path}: {source}")]
    Read { path: PathBuf, source: io::Error },
    #[error("encoder count file {path} does not hold a decimal integer: {text:?}")]
    Parse { path: PathBuf, text: String },
}

/// One counter channel's `count` file.
#[derive(Debug)]
pub struct EncoderFile {
    path: PathBuf,
    buffer: [u8; 32],
}

impl EncoderFile {
    /// Does not open yet: the first [`read_count`](Self::read_count) does, so a missing file at
    /// start-up is a reading error (a fault), not a crash.
    pub fn new(path: impl AsRef<Path>) -> EncoderFile {
        EncoderFile {
            path: path.as_ref().to_path_buf(),
            buffer: [0; 32],
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads the current count.
    pub fn read_count(&mut self) -> Result<i64, EncoderFileError> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&self.path)
            .map_err(|source| EncoderFileError::Open {
                path: self.path.clone(),
                source,
            })?;
        let regular = file.metadata().map(|m| m.is_file());
        if !matches!(regular, Ok(true)) {
            return Err(EncoderFileError::Read {
                path: self.path.clone(),
                source: regular.err().unwrap_or_else(|| {
                    io::Error::new(io::ErrorKind::InvalidInput, "not a regular file")
                }),
            });
        }
        let n = file
            .read_at(&mut self.buffer, 0)
            .map_err(|source| EncoderFileError::Read {
                path: self.path.clone(),
                source,
            })?;
        parse_count(&self.buffer[..n]).ok_or_else(|| EncoderFileError::Parse {
            path: self.path.clone(),
            text: String::from_utf8_lossy(&self.buffer[..n]).into_owned(),
        })
    }
}

/// Parses the counter interface's text: optional sign, decimal digits, optional trailing
/// newline/whitespace. Anything else (empty, overflow, junk) is `None`.
pub fn parse_count(bytes: &[u8]) -> Option<i64> {
    let text = std::str::from_utf8(bytes).ok()?.trim();
    if text.is_empty() {
        return None;
    }
    text.parse::<i64>().ok()
}

/// Writes a count the way the kernel presents it (used by the simulated plant's emulated
/// counters). Writes to a temporary file in the same directory and renames it over the target,
/// so a concurrent reader never sees a half-written number.
pub fn write_count_atomically(path: &Path, count: i64) -> io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, format!("{count}\n"))?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_kernel_formats_and_rejects_junk() {
        assert_eq!(parse_count(b"12345\n"), Some(12345));
        assert_eq!(parse_count(b"-7\n"), Some(-7));
        assert_eq!(parse_count(b"0"), Some(0));
        assert_eq!(parse_count(b""), None);
        assert_eq!(parse_count(b"\n"), None);
        assert_eq!(parse_count(b"12a\n"), None);
        assert_eq!(parse_count(b"99999999999999999999999\n"), None);
        assert_eq!(parse_count(&[0xff, 0xfe]), None);
    }

    #[test]
    fn a_fifo_at_the_path_is_a_read_error_not_a_blocked_thread() {
        let dir = std::env::temp_dir().join(format!("scomber-enc-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("count");
        let _ = std::fs::remove_file(&path);
        let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a NUL-terminated path we own.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let (tx, rx) = std::sync::mpsc::channel();
        let p = path.clone();
        std::thread::spawn(move || {
            let _ = tx.send(EncoderFile::new(&p).read_count().is_err());
        });
        let failed = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("reading a FIFO blocked");
        assert!(failed, "a FIFO must not yield a count");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reads_rewritten_counts_and_survives_the_file_vanishing() {
        let dir = std::env::temp_dir().join(format!("scomber-enc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("count");
        let mut enc = EncoderFile::new(&path);
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Open { .. })
        ));
        write_count_atomically(&path, 42).unwrap();
        assert_eq!(enc.read_count().unwrap(), 42);
        // The rename replaces the inode; the reader must see the new file's count.
        write_count_atomically(&path, -1000).unwrap();
        assert_eq!(enc.read_count().unwrap(), -1000);
        std::fs::write(&path, "garbage\n").unwrap();
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Parse { .. })
        ));
        std::fs::write(&path, "78\n").unwrap();
        assert_eq!(enc.read_count().unwrap(), 78);
        std::fs::remove_file(&path).unwrap();
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Open { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
