//! The emulated encoder counters: one `count` file per channel, laid out like the Linux generic
//! counter interface (`.../counter0/count0/count`, one decimal integer and a newline), each kept
//! open and rewritten in place like a sysfs attribute ([`CountFile`]: a fixed-width record, one
//! `pwrite`, the same inode), so the daemon can keep its handle open; it reads a changed count
//! twice, so a read half-way through a write is never taken
//! ([`scomber_daemon::service::encoder_file`]). Dropping [`CounterFiles`] removes the files and
//! any directories it created, so to the daemon the encoders vanish with the plant.
//!
//! The plant writes and removes only what it owns: a path that already exists is taken over
//! only if it is a regular file holding nothing but a count (what a plant writes, e.g. left by
//! a crashed run); anything else is a start-up error, never overwritten. On exit a file is
//! removed only if it still holds a count.
//!
//! [`CounterWriter`] does the writing on its own thread at `plant.counter_write_hz`, from the
//! latest counts the real-time loop stores in atomics: file I/O can block (on ext4 mounted with
//! `discard`, replacing a file's inode waited for the discard, ~100 ms measured, when the files
//! were replaced by rename) and must never stall the physics.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::thread::JoinHandle;

use scomber_daemon::time::{monotonic_ns, sleep_until_ns};

use scomber_daemon::service::encoder_file::CountFile;

/// The two emulated `count` files.
#[derive(Debug)]
pub struct CounterFiles {
    fin: PathBuf,
    tail: PathBuf,
    /// The two files, held open (`None` until created).
    handles: Option<[CountFile; 2]>,
    /// Directories this process created, deepest first.
    created_dirs: Vec<PathBuf>,
}

impl CounterFiles {
    /// Creates the directories and writes a count of 0 to both files.
    pub fn create(fin: &Path, tail: &Path) -> io::Result<CounterFiles> {
        if fin == tail {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "the fin and tail count files are the same file {}",
                    fin.display()
                ),
            ));
        }
        for p in [fin, tail] {
            if !may_replace(p)? {
                return Err(io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!(
                        "{} exists and is not a counter file a plant wrote; refusing to \
                         replace it (point encoder_files.* elsewhere)",
                        p.display()
                    ),
                ));
            }
        }
        let mut files = CounterFiles {
            fin: fin.to_path_buf(),
            tail: tail.to_path_buf(),
            handles: None,
            created_dirs: Vec::new(),
        };
        for path in [fin, tail] {
            if let Some(parent) = path.parent() {
                files.create_dirs(parent)?;
            }
        }
        files.handles = Some([CountFile::open(fin)?, CountFile::open(tail)?]);
        files.write(0, 0)?;
        Ok(files)
    }

    fn create_dirs(&mut self, dir: &Path) -> io::Result<()> {
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d {
            if p.as_os_str().is_empty() || p.exists() {
                break;
            }
            missing.push(p.to_path_buf());
            d = p.parent();
        }
        std::fs::create_dir_all(dir)?;
        // `missing` is deepest first: the order to remove them in.
        for p in missing {
            if !self.created_dirs.contains(&p) {
                self.created_dirs.push(p);
            }
        }
        self.created_dirs
            .sort_by_key(|p| std::cmp::Reverse(p.components().count()));
        Ok(())
    }

    /// Rewrites both counts (one `pwrite` each).
    pub fn write(&self, fin_count: i64, tail_count: i64) -> io::Result<()> {
        let Some([fin, tail]) = &self.handles else {
            return Err(io::Error::other("counter files not created"));
        };
        fin.write(fin_count)?;
        tail.write(tail_count)
    }

    pub fn fin_path(&self) -> &Path {
        &self.fin
    }

    pub fn tail_path(&self) -> &Path {
        &self.tail
    }
}

/// Whether `path` is free, or a regular file holding only a count (a plant's own file).
fn may_replace(path: &Path) -> io::Result<bool> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(true),
        Err(e) => Err(e),
        Ok(meta) if !meta.file_type().is_file() || meta.len() > 32 => Ok(false),
        Ok(_) => Ok(std::fs::read(path)
            .ok()
            .and_then(|b| scomber_daemon::service::encoder_file::parse_count(&b))
            .is_some()),
    }
}

impl Drop for CounterFiles {
    fn drop(&mut self) {
        self.handles = None;
        for p in [&self.fin, &self.tail] {
            if std::fs::symlink_metadata(p).is_ok() && may_replace(p).unwrap_or(false) {
                let _ = std::fs::remove_file(p);
            }
        }
        for dir in &self.created_dirs {
            // Only if empty: someone else's files are never removed.
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// State shared between the real-time loop and the writer thread.
#[derive(Debug, Default)]
struct Shared {
    fin: AtomicI64,
    tail: AtomicI64,
    stop: AtomicBool,
    writes: AtomicU64,
    errors: AtomicU64,
}

/// Writes the latest counts to the [`CounterFiles`] at a fixed rate on its own thread; dropping
/// it stops the thread and removes the files.
#[derive(Debug)]
pub struct CounterWriter {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    fin_path: PathBuf,
    tail_path: PathBuf,
}

impl CounterWriter {
    /// Creates the files (count 0) here, so a bad path is a start-up error, then starts the
    /// writer at `rate_hz` (validated by the caller, > 0).
    pub fn start(fin: &Path, tail: &Path, rate_hz: f64) -> io::Result<CounterWriter> {
        let files = CounterFiles::create(fin, tail)?;
        let shared = Arc::new(Shared::default());
        let period_ns = (1e9 / rate_hz).round().max(1.0) as u64;
        let thread = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("scomber-counters".into())
                .spawn(move || write_loop(files, &shared, period_ns))?
        };
        Ok(CounterWriter {
            shared,
            thread: Some(thread),
            fin_path: fin.to_path_buf(),
            tail_path: tail.to_path_buf(),
        })
    }

    /// Hands the latest counts to the writer (two atomic stores; never blocks).
    pub fn update(&self, fin_count: i64, tail_count: i64) {
        self.shared.fin.store(fin_count, Ordering::Relaxed);
        self.shared.tail.store(tail_count, Ordering::Relaxed);
    }

    /// Completed writes and failed writes so far.
    pub fn stats(&self) -> (u64, u64) {
        (
            self.shared.writes.load(Ordering::Relaxed),
            self.shared.errors.load(Ordering::Relaxed),
        )
    }

    pub fn fin_path(&self) -> &Path {
        &self.fin_path
    }

    pub fn tail_path(&self) -> &Path {
        &self.tail_path
    }
}

fn write_loop(files: CounterFiles, shared: &Shared, period_ns: u64) {
    let mut deadline_ns = monotonic_ns();
    while !shared.stop.load(Ordering::Acquire) {
        deadline_ns += period_ns;
        sleep_until_ns(deadline_ns);
        let now_ns = monotonic_ns();
        if now_ns > deadline_ns + 10 * period_ns {
            deadline_ns = now_ns; // a slow write: skip, do not burst
        }
        let (fin, tail) = (
            shared.fin.load(Ordering::Relaxed),
            shared.tail.load(Ordering::Relaxed),
        );
        match files.write(fin, tail) {
            Ok(()) => shared.writes.fetch_add(1, Ordering::Relaxed),
            Err(e) => {
                if shared.errors.fetch_add(1, Ordering::Relaxed) == 0 {
                    tracing::warn!("counter file write failed: {e}");
                }
                0
            }
        };
    }
    drop(files);
}

impl Drop for CounterWriter {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::service::encoder_file::parse_count;

    /// The count a file holds (`None`: missing or not a count).
    fn count_in(path: &Path) -> Option<i64> {
        std::fs::read(path).ok().and_then(|b| parse_count(&b))
    }

    #[test]
    fn files_are_created_rewritten_and_removed_with_their_directories() {
        let root = std::env::temp_dir().join(format!("scomber-counters-{}", std::process::id()));
        let fin = root.join("counter0/count0/count");
        let tail = root.join("counter0/count1/count");
        let files = CounterFiles::create(&fin, &tail).unwrap();
        assert_eq!(count_in(&fin), Some(0));
        let ino = |p: &Path| std::os::unix::fs::MetadataExt::ino(&std::fs::metadata(p).unwrap());
        let (fin_ino, tail_ino) = (ino(&fin), ino(&tail));
        files.write(1234, -5).unwrap();
        assert_eq!((count_in(&fin), count_in(&tail)), (Some(1234), Some(-5)));
        // Written in place, like a sysfs attribute: a reader's open handle stays valid.
        assert_eq!((ino(&fin), ino(&tail)), (fin_ino, tail_ino));
        drop(files);
        assert!(!fin.exists() && !tail.exists());
        assert!(!root.exists(), "created directories are removed");
        assert!(CounterFiles::create(&fin, &fin).is_err());
    }

    #[test]
    fn files_the_plant_did_not_write_are_never_replaced_or_removed() {
        let root = std::env::temp_dir().join(format!("scomber-clobber-{}", std::process::id()));
        std::fs::create_dir_all(&root).unwrap();
        let fin = root.join("fin");
        let tail = root.join("tail");
        let precious = "do not lose this\n";
        std::fs::write(&fin, precious).unwrap();
        let err = CounterFiles::create(&fin, &tail).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists, "{err}");
        assert_eq!(std::fs::read_to_string(&fin).unwrap(), precious);
        assert!(!tail.exists(), "nothing created after the refusal");
        // A count left by a crashed plant is taken over and cleaned up.
        std::fs::write(&fin, "42\n").unwrap();
        let files = CounterFiles::create(&fin, &tail).unwrap();
        assert_eq!(count_in(&fin), Some(0));
        // Replaced behind the plant's back by someone's file: left alone on exit.
        std::fs::write(&tail, precious).unwrap();
        drop(files);
        assert!(!fin.exists());
        assert_eq!(std::fs::read_to_string(&tail).unwrap(), precious);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn the_writer_thread_writes_the_latest_counts_and_cleans_up() {
        let root = std::env::temp_dir().join(format!("scomber-cwriter-{}", std::process::id()));
        let fin = root.join("count0/count");
        let tail = root.join("count1/count");
        let writer = CounterWriter::start(&fin, &tail, 200.0).unwrap();
        writer.update(77, -3);
        let mut seen = (None, None);
        for _ in 0..500 {
            // The two files are written one after the other, and the write is counted after
            // both: wait for the files and the count.
            seen = (count_in(&fin), count_in(&tail));
            if seen == (Some(77), Some(-3)) && writer.stats().0 >= 1 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        assert_eq!(seen, (Some(77), Some(-3)));
        assert!(writer.stats().0 >= 1);
        drop(writer);
        assert!(!fin.exists() && !root.exists());
    }
}
