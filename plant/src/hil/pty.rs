//! The emulated motor driver's serial port: a pseudo-terminal whose slave side is reachable at
//! the configured device path through a symlink, so the daemon opens it exactly as it would
//! open `/dev/ttyS1` on the vehicle.
//!
//! The plant keeps the slave side open too, so the daemon closing and reopening the port (a
//! restart) does not hang up the master. Dropping the port removes the symlink: to the daemon
//! the line has vanished, as if the cable were pulled.

use std::io::{self, Read, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use serialport::{SerialPort, TTYPort};

/// The plant's end of the emulated serial line.
pub struct EmulatedPort {
    master: TTYPort,
    _slave: TTYPort,
    slave_path: PathBuf,
    link_path: PathBuf,
}

impl EmulatedPort {
    /// Creates a pty pair and points `link_path` at its slave. An existing symlink at
    /// `link_path` to a pty slave (`/dev/pts/N`, left by a crashed run) is replaced; anything
    /// else (a file, a device, a symlink to a real serial port) is an error: a plant never
    /// replaces what it did not create.
    pub fn create(link_path: &Path) -> io::Result<EmulatedPort> {
        let (mut master, slave) = TTYPort::pair().map_err(io::Error::other)?;
        // serialport's `read` polls for the port timeout (default 100 ms) before reading, even
        // on a non-blocking fd: a zero timeout makes `read_available` really non-blocking.
        master
            .set_timeout(std::time::Duration::ZERO)
            .map_err(io::Error::other)?;
        let slave_path = PathBuf::from(
            slave
                .name()
                .ok_or_else(|| io::Error::other("pty slave has no name"))?,
        );
        if let Some(parent) = link_path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        match std::fs::symlink_metadata(link_path) {
            Ok(meta)
                if meta.file_type().is_symlink()
                    && std::fs::read_link(link_path)
                        .is_ok_and(|t| t.starts_with(Path::new("/dev/pts"))) =>
            {
                std::fs::remove_file(link_path)?
            }
            Ok(meta) if meta.file_type().is_symlink() => {
                return Err(io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!(
                        "{} is a symlink to something other than a pty; refusing to replace it",
                        link_path.display()
                    ),
                ));
            }
            Ok(_) => {
                return Err(io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!(
                        "{} exists and is not a symlink; refusing to replace it",
                        link_path.display()
                    ),
                ));
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
        std::os::unix::fs::symlink(&slave_path, link_path)?;
        set_nonblocking(master.as_raw_fd())?;
        Ok(EmulatedPort {
            master,
            _slave: slave,
            slave_path,
            link_path: link_path.to_path_buf(),
        })
    }

    /// The pty slave device (e.g. `/dev/pts/7`).
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    /// The symlink the daemon opens.
    pub fn link_path(&self) -> &Path {
        &self.link_path
    }

    /// Reads whatever the daemon has written, without blocking; `Ok(0)` when nothing is there.
    pub fn read_available(&mut self, buffer: &mut [u8]) -> io::Result<usize> {
        match self.master.read(buffer) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }

    /// Writes the driver's replies to the daemon.
    pub fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut rest = bytes;
        while !rest.is_empty() {
            match self.master.write(rest) {
                Ok(n) => rest = &rest[n..],
                // Nobody is reading and the pty buffer is full: drop the reply, as a driver
                // talking to a disconnected host would.
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => return Ok(()),
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}

impl Drop for EmulatedPort {
    fn drop(&mut self) {
        // Remove the symlink only if it is still ours (a newer plant may have replaced it).
        if std::fs::read_link(&self.link_path).is_ok_and(|target| target == self.slave_path) {
            let _ = std::fs::remove_file(&self.link_path);
        }
    }
}

fn set_nonblocking(fd: i32) -> io::Result<()> {
    // SAFETY: fcntl on a file descriptor we own; no memory is passed.
    unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        if flags < 0 || libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) < 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_cross_the_symlinked_pty_and_the_link_vanishes_on_drop() {
        let dir = std::env::temp_dir().join(format!("scomber-pty-{}", std::process::id()));
        let link = dir.join("ttySABER");
        let mut port = EmulatedPort::create(&link).unwrap();
        assert_eq!(std::fs::read_link(&link).unwrap(), port.slave_path());

        let mut host = serialport::new(link.to_string_lossy(), 9600)
            .timeout(std::time::Duration::from_millis(500))
            .open_native()
            .unwrap();
        host.write_all(&[128, 0, 64, 64]).unwrap();
        host.flush().unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 16];
        for _ in 0..200 {
            let n = port.read_available(&mut buf).unwrap();
            got.extend_from_slice(&buf[..n]);
            if got.len() >= 4 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        assert_eq!(got, [128, 0, 64, 64]);
        port.write_all(&[73]).unwrap();
        let mut one = [0u8; 1];
        host.read_exact(&mut one).unwrap();
        assert_eq!(one, [73]);

        // A second port over a stale symlink replaces it; a regular file is never replaced.
        drop(host);
        let port2 = EmulatedPort::create(&link).unwrap();
        drop(port); // the old port must not remove the new port's link
        assert_eq!(std::fs::read_link(&link).unwrap(), port2.slave_path());
        drop(port2);
        assert!(std::fs::symlink_metadata(&link).is_err());
        std::fs::write(&link, "not a device").unwrap();
        let err = EmulatedPort::create(&link).err().unwrap();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        // Nor a symlink to a real device (someone's serial port).
        std::fs::remove_file(&link).unwrap();
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        let err = EmulatedPort::create(&link).err().unwrap();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("/dev/null"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
