//! Reading and writing a child's pipes with a deadline: the pipes are non-blocking and every
//! wait is a `poll(2)` bounded by the time left, so a silent or stuck child never blocks the
//! caller past its deadline (and no thread is needed to watch it).

use std::os::fd::{AsRawFd, RawFd};
use std::time::Instant;

/// Why a read or write did not complete.
#[derive(Debug)]
pub(crate) enum PipeError {
    /// The deadline passed.
    Timeout,
    /// The other end is closed (the child exited or closed the stream).
    Closed,
    /// Another I/O error.
    Io(std::io::Error),
}

/// Makes `fd` non-blocking.
pub(crate) fn set_nonblocking(fd: &impl AsRawFd) -> std::io::Result<()> {
    let fd = fd.as_raw_fd();
    // SAFETY: fcntl on a descriptor this process owns; no memory is passed.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    // SAFETY: as above.
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// Waits until `fd` is ready for `events` or `deadline` passes (`None`: no deadline).
fn wait(fd: RawFd, events: i16, deadline: Option<Instant>) -> Result<(), PipeError> {
    loop {
        let timeout_ms = match deadline {
            None => -1,
            Some(d) => {
                let left = d.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Err(PipeError::Timeout);
                }
                // Round up, so a sub-millisecond rest does not spin.
                i32::try_from(left.as_micros().div_ceil(1000)).unwrap_or(i32::MAX)
            }
        };
        let mut p = libc::pollfd { fd, events, revents: 0 };
        // SAFETY: one valid pollfd.
        let n = unsafe { libc::poll(&mut p, 1, timeout_ms) };
        if n > 0 {
            // Readable, writable, or hung up: the next read/write says which.
            return Ok(());
        }
        if n == 0 {
            continue; // the loop re-checks the deadline
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(PipeError::Io(e));
        }
    }
}

/// Writes all of `bytes` to the non-blocking `fd` by `deadline`.
pub(crate) fn write_all(fd: RawFd, mut bytes: &[u8], deadline: Option<Instant>) -> Result<(), PipeError> {
    while !bytes.is_empty() {
        // SAFETY: `bytes` is a live slice of that length.
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        if n >= 0 {
            bytes = &bytes[n as usize..];
            continue;
        }
        let e = std::io::Error::last_os_error();
        match e.raw_os_error() {
            Some(libc::EAGAIN) => wait(fd, libc::POLLOUT, deadline)?,
            Some(libc::EINTR) => {}
            Some(libc::EPIPE) => return Err(PipeError::Closed),
            _ => return Err(PipeError::Io(e)),
        }
    }
    Ok(())
}

/// A buffered reader over the non-blocking `fd`.
pub(crate) struct Reader {
    fd: RawFd,
    buf: Vec<u8>,
    start: usize,
    end: usize,
}

impl Reader {
    /// A reader of `fd` (which the caller keeps open while the reader is used).
    pub(crate) fn new(fd: RawFd) -> Self {
        Self { fd, buf: vec![0; 64 * 1024], start: 0, end: 0 }
    }

    /// One `read(2)` into `out`, waiting for data by `deadline`; returns the bytes read (> 0).
    fn read_some(&self, out: &mut [u8], deadline: Option<Instant>) -> Result<usize, PipeError> {
        loop {
            // SAFETY: `out` is a live, writable slice of that length.
            let n = unsafe { libc::read(self.fd, out.as_mut_ptr().cast(), out.len()) };
            if n > 0 {
                return Ok(n as usize);
            }
            if n == 0 {
                return Err(PipeError::Closed);
            }
            let e = std::io::Error::last_os_error();
            match e.raw_os_error() {
                Some(libc::EAGAIN) => wait(self.fd, libc::POLLIN, deadline)?,
                Some(libc::EINTR) => {}
                _ => return Err(PipeError::Io(e)),
            }
        }
    }

    /// Fills `out` exactly by `deadline`: from the buffer first, large rests straight into `out`.
    pub(crate) fn read_exact(&mut self, out: &mut [u8], deadline: Option<Instant>) -> Result<(), PipeError> {
        let mut done = 0;
        while done < out.len() {
            if self.start < self.end {
                let n = (self.end - self.start).min(out.len() - done);
                out[done..done + n].copy_from_slice(&self.buf[self.start..self.start + n]);
                self.start += n;
                done += n;
                continue;
            }
            let rest = out.len() - done;
            if rest >= self.buf.len() {
                done += self.read_some(&mut out[done..], deadline)?;
            } else {
                let mut buf = std::mem::take(&mut self.buf);
                let got = self.read_some(&mut buf, deadline);
                self.buf = buf;
                self.start = 0;
                self.end = got?;
            }
        }
        Ok(())
    }
}
