//! Encoder counts from the Linux generic counter interface
//! (`/sys/bus/counter/devices/counterN/countM/count`: one decimal integer).
//!
//! The reader keeps the file open and reads it from offset 0 each control tick (`pread`, no
//! allocation), as sysfs attributes are meant to be read (each read at offset 0 asks the driver
//! again). Before each read it `fstat`s the handle: a file with no name left (removed, or
//! replaced by rename) is closed and the path opened again at once (or the read fails: a
//! missing file is a read fault). Every [`CHECK_EVERY`]th read it also `stat`s the path, in case
//! the path names another file while the held one keeps a name (a re-pointed symlink). Any read
//! or parse failure also closes the handle, so the next read opens the path afresh. Two system
//! calls per file and tick, where opening it each tick took five. The file is opened
//! non-blocking and must be a regular file (sysfs attributes are): a FIFO or a device at the
//! path is a read fault at once, never a control thread blocked in `open` or `read`. The
//! caller turns an error into an encoder read fault.
//!
//! A count that differs from the previous one is read again and taken only when two reads in a
//! row agree (`agreed_count`): a file written in place (the emulated counters,
//! [`CountFile`]) can be read half-way through a write, which would mix the digits of two
//! counts; a sysfs read never is, and a second read there costs one system call per changed
//! count.
//!
//! The emulators write the count in place ([`CountFile`]: a fixed-width record, same inode)
//! rather than by rename: a kept-open reader of a renamed-over file would hold the last
//! reference to the replaced inode, and its close (on the control thread) would pay the inode's
//! eviction.

use std::fs::File;
use std::io::{self, Write};
use std::os::unix::fs::{FileExt, MetadataExt};
use std::path::{Path, PathBuf};

/// How often (in reads, i.e. control ticks) the reader checks that the path still names the
/// file it holds open: 10, i.e. every 100 ms at 100 Hz (a removed or renamed-over file is
/// noticed at the next read, by its link count).
pub const CHECK_EVERY: u32 = 10;

/// Most reads `agreed_count` makes of a changing count before it gives up.
pub const MAX_READS: usize = 4;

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

/// The open file and which file it is.
#[derive(Debug)]
struct Held {
    file: File,
    dev: u64,
    ino: u64,
}

/// One counter channel's `count` file.
#[derive(Debug)]
pub struct EncoderFile {
    path: PathBuf,
    buffer: [u8; 32],
    held: Option<Held>,
    /// Reads since the path was last checked.
    reads_since_check: u32,
    /// The last count read, if the last read succeeded.
    last: Option<i64>,
}

/// What one read of the file gave: its bytes, parsed or not.
enum Reading {
    Count(i64),
    Junk,
}

impl EncoderFile {
    /// Does not open yet: the first [`read_count`](Self::read_count) does, so a missing file at
    /// start-up is a reading error (a fault), not a crash.
    pub fn new(path: impl AsRef<Path>) -> EncoderFile {
        EncoderFile {
            path: path.as_ref().to_path_buf(),
            buffer: [0; 32],
            held: None,
            reads_since_check: 0,
            last: None,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads the current count.
    pub fn read_count(&mut self) -> Result<i64, EncoderFileError> {
        let result = self.read_held();
        match result {
            Ok(count) => self.last = Some(count),
            Err(_) => {
                self.held = None;
                self.last = None;
            }
        }
        result
    }

    fn read_held(&mut self) -> Result<i64, EncoderFileError> {
        if let Some(held) = &self.held {
            let still_named = if self.reads_since_check >= CHECK_EVERY {
                self.reads_since_check = 0;
                std::fs::metadata(&self.path)
                    .is_ok_and(|m| (m.dev(), m.ino()) == (held.dev, held.ino))
            } else {
                held.file.metadata().is_ok_and(|m| m.nlink() > 0)
            };
            if !still_named {
                self.held = None;
            }
        }
        let held = match self.held.as_ref() {
            Some(held) => held,
            None => {
                let held = self.open()?;
                self.reads_since_check = 0;
                self.held.insert(held)
            }
        };
        self.reads_since_check += 1;
        let buffer = &mut self.buffer;
        let mut n = 0;
        let agreed = agreed_count(self.last, || {
            n = held.file.read_at(buffer, 0)?;
            Ok(parse_count(&buffer[..n]).map_or(Reading::Junk, Reading::Count))
        });
        match agreed {
            Ok(Some(count)) => Ok(count),
            Ok(None) => Err(EncoderFileError::Parse {
                path: self.path.clone(),
                text: String::from_utf8_lossy(&self.buffer[..n]).into_owned(),
            }),
            Err(source) => Err(self.read_error(source)),
        }
    }

    fn read_error(&self, source: io::Error) -> EncoderFileError {
        EncoderFileError::Read {
            path: self.path.clone(),
            source,
        }
    }

    fn open(&self) -> Result<Held, EncoderFileError> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&self.path)
            .map_err(|source| EncoderFileError::Open {
                path: self.path.clone(),
                source,
            })?;
        match file.metadata() {
            Ok(m) if m.is_file() => Ok(Held {
                dev: m.dev(),
                ino: m.ino(),
                file,
            }),
            Ok(_) => Err(self.read_error(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a regular file",
            ))),
            Err(e) => Err(self.read_error(e)),
        }
    }
}

/// The count from reads of a file that may be written while it is read: the first read if it
/// repeats `last` (the count before), else the first count two reads in a row agree on.
/// `Ok(None)`: two reads in a row were not a count (junk in the file). An error of `read` is
/// returned at once; [`MAX_READS`] reads without agreement are an error too.
fn agreed_count(
    last: Option<i64>,
    mut read: impl FnMut() -> io::Result<Reading>,
) -> io::Result<Option<i64>> {
    let mut previous: Option<Option<i64>> = None;
    for _ in 0..MAX_READS {
        let now = match read()? {
            Reading::Count(c) if Some(c) == last => return Ok(Some(c)),
            Reading::Count(c) => Some(c),
            Reading::Junk => None,
        };
        if previous == Some(now) {
            return Ok(now);
        }
        previous = Some(now);
    }
    Err(io::Error::other(format!(
        "the count changed between each of {MAX_READS} reads"
    )))
}

/// Parses the counter interface's text: optional sign, decimal digits, optional leading and
/// trailing whitespace (the emulators' fixed-width record pads with spaces). Anything else
/// (empty, overflow, junk) is `None`.
pub fn parse_count(bytes: &[u8]) -> Option<i64> {
    let text = std::str::from_utf8(bytes).ok()?.trim();
    if text.is_empty() {
        return None;
    }
    text.parse::<i64>().ok()
}

/// Bytes of the emulators' count record: an `i64` right-aligned in 20 characters and a newline.
pub const RECORD_LEN: usize = 21;

/// The writing side of an emulated counter file (the simulated plant's, the bench's, the test
/// rig's): the count written in place, as a fixed-width record at offset 0 (one `pwrite`), so
/// the file keeps its inode like a sysfs attribute and a kept-open reader sees every count.
#[derive(Debug)]
pub struct CountFile {
    file: File,
}

impl CountFile {
    /// Opens (creating) the file at `path` for writing, without truncating it: a reader never
    /// sees it empty. A longer file (not a record) is cut to a record's length.
    pub fn open(path: &Path) -> io::Result<CountFile> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)?;
        if file.metadata()?.len() > RECORD_LEN as u64 {
            file.set_len(RECORD_LEN as u64)?;
        }
        Ok(CountFile { file })
    }

    /// Writes `count` over the record (one `pwrite`).
    pub fn write(&self, count: i64) -> io::Result<()> {
        let mut record = [b' '; RECORD_LEN];
        writeln!(&mut record[..], "{count:>20}")?;
        self.file.write_all_at(&record, 0)
    }
}

/// Writes `count` in place at `path` (opening, creating if missing, and closing it):
/// [`CountFile`] for one write.
pub fn write_count(path: &Path, count: i64) -> io::Result<()> {
    CountFile::open(path)?.write(count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_kernel_formats_and_rejects_junk() {
        assert_eq!(parse_count(b"12345\n"), Some(12345));
        assert_eq!(parse_count(b"-7\n"), Some(-7));
        assert_eq!(parse_count(b"0"), Some(0));
        assert_eq!(parse_count(b"                 -42\n"), Some(-42));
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
    fn reads_counts_written_in_place_and_follows_a_replaced_or_removed_file() {
        let dir = std::env::temp_dir().join(format!("scomber-enc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("count");
        let mut enc = EncoderFile::new(&path);
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Open { .. })
        ));
        write_count(&path, 42).unwrap();
        assert_eq!(enc.read_count().unwrap(), 42);
        // In place: the held file shows the new count at the next read.
        write_count(&path, -1000).unwrap();
        assert_eq!(enc.read_count().unwrap(), -1000);
        std::fs::write(&path, "garbage\n").unwrap();
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Parse { .. })
        ));
        write_count(&path, 78).unwrap();
        assert_eq!(enc.read_count().unwrap(), 78);
        // Replaced by rename, removed: noticed at the next read.
        let tmp = dir.join("count.tmp");
        std::fs::write(&tmp, "5\n").unwrap();
        std::fs::rename(&tmp, &path).unwrap();
        assert_eq!(enc.read_count().unwrap(), 5);
        std::fs::remove_file(&path).unwrap();
        assert!(matches!(
            enc.read_count(),
            Err(EncoderFileError::Open { .. })
        ));
        write_count(&path, 9).unwrap();
        assert_eq!(enc.read_count().unwrap(), 9);
        // The path re-pointed (a symlink) while the held file keeps its name: the held file is
        // read until the path check, at most CHECK_EVERY reads later.
        let (a, b, link) = (dir.join("a"), dir.join("b"), dir.join("link"));
        write_count(&a, 1).unwrap();
        write_count(&b, 2).unwrap();
        std::os::unix::fs::symlink(&a, &link).unwrap();
        let mut enc = EncoderFile::new(&link);
        assert_eq!(enc.read_count().unwrap(), 1);
        let tmp = dir.join("link.tmp");
        std::os::unix::fs::symlink(&b, &tmp).unwrap();
        std::fs::rename(&tmp, &link).unwrap();
        assert_eq!(enc.read_count().unwrap(), 1, "the file is kept open");
        let reads: Vec<i64> = (0..CHECK_EVERY)
            .map(|_| enc.read_count().unwrap())
            .collect();
        assert_eq!(reads.last(), Some(&2), "{reads:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_written_record_is_fixed_width_in_place_and_cuts_a_longer_file() {
        let dir = std::env::temp_dir().join(format!("scomber-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("count");
        std::fs::write(&path, "x".repeat(100)).unwrap();
        let ino = std::fs::metadata(&path).unwrap().ino();
        let file = CountFile::open(&path).unwrap();
        for count in [0, -5, i64::MIN, i64::MAX, 123] {
            file.write(count).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(bytes.len(), RECORD_LEN, "{count}");
            assert_eq!(parse_count(&bytes), Some(count));
        }
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{:>20}\n", 123)
        );
        assert_eq!(std::fs::metadata(&path).unwrap().ino(), ino, "same inode");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Reads scripted for [`agreed_count`]: `Some(c)` a count, `None` junk; how many were made.
    fn agree(last: Option<i64>, script: &[Option<i64>]) -> (io::Result<Option<i64>>, usize) {
        let mut made = 0;
        let result = agreed_count(last, || {
            let r = script[made];
            made += 1;
            Ok(r.map_or(Reading::Junk, Reading::Count))
        });
        (result, made)
    }

    #[test]
    fn a_changed_count_is_taken_only_when_two_reads_agree() {
        // Unchanged: one read.
        assert_eq!(agree(Some(7), &[Some(7)]).0.unwrap(), Some(7));
        assert_eq!(agree(Some(7), &[Some(7)]).1, 1);
        // Changed: read again; a read mixing two counts' digits is not taken.
        let (r, made) = agree(Some(1999), &[Some(2999), Some(2000), Some(2000)]);
        assert_eq!((r.unwrap(), made), (Some(2000), 3));
        let (r, made) = agree(None, &[None, Some(12), Some(12)]);
        assert_eq!((r.unwrap(), made), (Some(12), 3));
        // The count before, read back after a junk read: taken at once.
        assert_eq!(agree(Some(3), &[None, Some(3)]).0.unwrap(), Some(3));
        // Junk twice: junk (a parse error for the caller).
        assert_eq!(agree(Some(3), &[None, None]).0.unwrap(), None);
        // Never agreeing: an error after MAX_READS reads.
        let (r, made) = agree(None, &[Some(1), Some(2), Some(3), Some(4)]);
        assert!(r.is_err());
        assert_eq!(made, MAX_READS);
        // A failed read fails at once.
        let r = agreed_count(None, || Err(io::Error::other("gone")));
        assert!(r.is_err());
    }
}
