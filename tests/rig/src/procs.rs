//! Processes a suite or the benchmark starts and the files it makes, each cleaned up on drop
//! (also when a test or a scenario fails half-way), and reading a process's CPU time and
//! resident memory from `/proc`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// A child process killed (SIGKILL) and reaped when dropped.
pub struct ChildGuard {
    child: Option<Child>,
    name: String,
}

impl ChildGuard {
    pub fn new(child: Child, name: impl Into<String>) -> ChildGuard {
        ChildGuard {
            child: Some(child),
            name: name.into(),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn child_mut(&mut self) -> Option<&mut Child> {
        self.child.as_mut()
    }

    /// Sends `signal` (libc::SIGTERM, SIGKILL, ...) to the child, if it was not reaped.
    pub fn signal(&self, signal: i32) {
        if let Some(child) = &self.child {
            // SAFETY: plain kill(2) on our own child's pid; it is not reaped yet, so the pid is
            // ours.
            unsafe {
                libc::kill(child.id() as libc::pid_t, signal);
            }
        }
    }

    /// Waits up to `timeout` (polling every `poll`) for the child to exit; `None` if it did not.
    pub fn wait_exit(&mut self, timeout: Duration, poll: Duration) -> Option<ExitStatus> {
        let child = self.child.as_mut()?;
        let end = Instant::now() + timeout;
        loop {
            if let Ok(Some(status)) = child.try_wait() {
                self.child = None;
                return Some(status);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(poll);
        }
    }

    /// SIGTERM, then wait up to `grace` for a clean exit before the drop's SIGKILL.
    pub fn terminate(&mut self, grace: Duration) -> Option<ExitStatus> {
        self.signal(libc::SIGTERM);
        self.wait_exit(grace, Duration::from_millis(5))
    }

    /// Takes the child out (the caller waits for it).
    pub fn into_child(mut self) -> Option<Child> {
        self.child.take()
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// `n` busy-loop processes (`sh -c 'while :; do :; done'`) competing for the CPUs; all are
/// killed when the guard drops.
pub struct LoadGuard {
    _children: Vec<ChildGuard>,
}

impl LoadGuard {
    pub fn start(n: usize) -> std::io::Result<LoadGuard> {
        let mut children = Vec::with_capacity(n);
        for i in 0..n {
            let child = Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()?;
            children.push(ChildGuard::new(child, format!("busy-loop {i}")));
        }
        Ok(LoadGuard {
            _children: children,
        })
    }
}

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    pub fn new(tag: &str) -> std::io::Result<TempDir> {
        let path =
            std::env::temp_dir().join(format!("scomber-{}-{tag}-{}", std::process::id(), unique()));
        std::fs::create_dir_all(&path)?;
        Ok(TempDir { path })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// A process-unique counter (bus prefixes, temp names).
pub fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// CPU time (user + system, clock ticks) from the text of `/proc/<pid>/stat`.
pub fn cpu_ticks_from_stat(stat: &str) -> Option<u64> {
    // The command name (field 2) may hold spaces and parentheses: split after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // After ')': field 3 (state) is index 0, so utime (14) is index 11 and stime (15) index 12.
    let utime: u64 = fields.get(11)?.parse().ok()?;
    let stime: u64 = fields.get(12)?.parse().ok()?;
    Some(utime + stime)
}

/// Resident memory, kB, from the text of `/proc/<pid>/status`.
pub fn vm_rss_kb_from_status(status: &str) -> Option<u64> {
    status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// CPU seconds (user + system) process `pid` has used so far.
pub fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // SAFETY: sysconf with a constant name.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    let hz = if hz > 0 { hz as f64 } else { 100.0 };
    Some(cpu_ticks_from_stat(&stat)? as f64 / hz)
}

/// Resident memory of process `pid`, MiB.
pub fn rss_mib(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    Some(vm_rss_kb_from_status(&status)? as f64 / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_stat_and_status_are_parsed() {
        let stat = "4242 (scom ber) d) S 1 4242 4242 0 -1 4194560 100 0 0 0 17 5 0 0 20 0 3 0";
        assert_eq!(cpu_ticks_from_stat(stat), Some(22));
        assert_eq!(cpu_ticks_from_stat("garbage"), None);
        let status = "Name:\tx\nVmPeak:\t 9000 kB\nVmRSS:\t    5120 kB\n";
        assert_eq!(vm_rss_kb_from_status(status), Some(5120));
        assert_eq!(vm_rss_kb_from_status("Name: x\n"), None);
    }

    #[test]
    fn own_process_is_readable_and_children_die_with_their_guard() {
        let me = std::process::id();
        assert!(cpu_seconds(me).is_some());
        assert!(rss_mib(me).is_some_and(|m| m > 0.0));
        let child = Command::new("sleep").arg("30").spawn().unwrap();
        let pid = child.id();
        drop(ChildGuard::new(child, "sleep"));
        // Reaped: /proc/<pid> is gone (pids are not reused this fast).
        assert!(!Path::new(&format!("/proc/{pid}")).exists());
        let dir = TempDir::new("t").unwrap();
        let p = dir.path().to_path_buf();
        assert!(p.is_dir());
        drop(dir);
        assert!(!p.exists());
    }
}
