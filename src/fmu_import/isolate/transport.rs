//! How requests and replies travel between an isolated instance and its host: the
//! batch of requests and the reply through the shared memory, waited for with the
//! call's deadline; log frames and messages too large for the shared areas over the
//! socket.

use std::os::fd::AsRawFd;
use std::time::Instant;

use super::protocol::{Dec, FRAME_LOG, FRAME_REPLY, MAX_FRAME};
use super::shared::{Place, Waited, CAPACITY};
use super::{HostProxy, Lost, Received, ALIVE_CHECK};

impl HostProxy {
    /// Reads exactly `buf.len()` bytes before `deadline`.
    pub(super) fn read_until(&self, deadline: Instant, buf: &mut [u8]) -> Result<(), Lost> {
        let mut got = 0;
        while got < buf.len() {
            // What has arrived is taken without waiting (no poll for the rest of a
            // frame whose start was read).
            // SAFETY: the pointer and length describe the unread rest of `buf`.
            let n = unsafe {
                libc::recv(
                    self.socket.as_raw_fd(),
                    buf[got..].as_mut_ptr().cast(),
                    buf.len() - got,
                    libc::MSG_DONTWAIT,
                )
            };
            if n > 0 {
                got += n as usize;
                continue;
            }
            if n == 0 {
                return Err(Lost::Closed);
            }
            match std::io::Error::last_os_error().kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted => {}
                _ => return Err(Lost::Closed),
            }
            let left = deadline.saturating_duration_since(Instant::now());
            let mut pfd = libc::pollfd {
                fd: self.socket.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = i32::try_from(left.as_millis()).unwrap_or(i32::MAX);
            // SAFETY: one valid pollfd for the duration of the call.
            let ready = unsafe { libc::poll(&mut pfd, 1, ms) };
            if ready == 0 {
                return Err(Lost::TimedOut);
            }
            if ready < 0
                && std::io::Error::last_os_error().kind() != std::io::ErrorKind::Interrupted
            {
                return Err(Lost::Closed);
            }
        }
        Ok(())
    }

    /// Sends `frame` before `deadline`. While the host cannot take more (it is busy
    /// with earlier requests whose results are not awaited and may itself wait for
    /// this side to read its log messages), the log frames it sent are read.
    fn send(&self, frame: &[u8], deadline: Instant) -> Result<(), Lost> {
        let mut sent = 0;
        while sent < frame.len() {
            // SAFETY: the pointer and length describe the unsent rest of `frame`;
            // MSG_NOSIGNAL makes a closed peer an error instead of SIGPIPE.
            let n = unsafe {
                libc::send(
                    self.socket.as_raw_fd(),
                    frame[sent..].as_ptr().cast(),
                    frame.len() - sent,
                    libc::MSG_NOSIGNAL | libc::MSG_DONTWAIT,
                )
            };
            if n >= 0 {
                sent += n as usize;
                continue;
            }
            match std::io::Error::last_os_error().kind() {
                std::io::ErrorKind::Interrupted => {}
                std::io::ErrorKind::WouldBlock => self.wait_writable(deadline)?,
                _ => return Err(Lost::Closed),
            }
        }
        Ok(())
    }

    /// Waits until the socket takes more bytes, reading the host's log frames meanwhile.
    fn wait_writable(&self, deadline: Instant) -> Result<(), Lost> {
        let left = deadline.saturating_duration_since(Instant::now());
        let mut pfd = libc::pollfd {
            fd: self.socket.as_raw_fd(),
            events: libc::POLLIN | libc::POLLOUT,
            revents: 0,
        };
        let ms = i32::try_from(left.as_millis()).unwrap_or(i32::MAX);
        // SAFETY: one valid pollfd for the duration of the call.
        match unsafe { libc::poll(&mut pfd, 1, ms) } {
            0 => Err(Lost::TimedOut),
            r if r < 0 => Ok(()),
            _ if pfd.revents & libc::POLLIN != 0 => {
                let mut frame = Vec::new();
                match self.receive(deadline, &mut frame)? {
                    Received::Log => Ok(()),
                    Received::Reply => Err(Lost::Malformed("a reply nobody waited for".into())),
                }
            }
            _ => Ok(()),
        }
    }

    /// Reads one frame into `frame`; a log frame is kept (and echoed) at once.
    fn receive(&self, deadline: Instant, frame: &mut Vec<u8>) -> Result<Received, Lost> {
        let mut len = [0u8; 4];
        self.read_until(deadline, &mut len)?;
        let n = u32::from_le_bytes(len) as usize;
        if n == 0 || n > MAX_FRAME {
            return Err(Lost::Malformed(format!("a frame of {n} bytes")));
        }
        frame.resize(n, 0);
        self.read_until(deadline, frame)?;
        let mut d = Dec::new(frame);
        match d.u8() {
            Ok(FRAME_LOG) => {
                let m = d.log().map_err(|m| Lost::Malformed(m.0))?;
                self.logs_read.set(self.logs_read.get().wrapping_add(1));
                self.logged(m);
                Ok(Received::Log)
            }
            Ok(FRAME_REPLY) => Ok(Received::Reply),
            _ => Err(Lost::Malformed("an unknown frame".into())),
        }
    }

    /// Sends the batch of requests and waits until the host has answered its last one
    /// (the reply is then in `self.reply`), reading the log frames it sends meanwhile.
    pub(super) fn exchange(&self, deadline: Instant) -> Result<(), Lost> {
        let bell = self.shared.to_parent();
        let number = {
            let batch = self.batch.borrow();
            let fits = batch.len() <= CAPACITY;
            // Published before a large batch is written to the socket, so that the host
            // reads it while it is written.
            let number = self.shared.publish_request(fits.then_some(&batch[..]));
            if !fits {
                let len = u32::try_from(batch.len()).unwrap_or(u32::MAX);
                self.send(&len.to_le_bytes(), deadline)?;
                self.send(&batch, deadline)?;
            }
            number
        };
        loop {
            let seen = bell.value();
            self.read_logs(deadline)?;
            let answered = self.shared.replied_to();
            if answered == number {
                break;
            }
            if answered != number.wrapping_sub(1) {
                return Err(Lost::Malformed(format!(
                    "a reply to request {answered} while {number} was awaited"
                )));
            }
            let mut alive = || self.host_runs();
            bell.wait(seen, Some(deadline), ALIVE_CHECK, &mut alive)
                .map_err(|w| match w {
                    Waited::TimedOut => Lost::TimedOut,
                    Waited::PeerGone => Lost::Closed,
                })?;
        }
        // The log frames sent before the reply belong before it.
        self.read_logs(deadline)?;
        let mut reply = self.reply.borrow_mut();
        match self.shared.take_reply(&mut reply) {
            Ok(Place::Here) if reply.first() == Some(&FRAME_REPLY) => Ok(()),
            Ok(Place::Here) => Err(Lost::Malformed("a reply that is not one".into())),
            Ok(Place::Socket) => match self.receive(deadline, &mut reply)? {
                Received::Reply => Ok(()),
                Received::Log => Err(Lost::Malformed("more log messages than counted".into())),
            },
            Err(m) => Err(Lost::Malformed(m)),
        }
    }

    /// Reads the log frames the host has counted in the shared header but this side has
    /// not read yet.
    fn read_logs(&self, deadline: Instant) -> Result<(), Lost> {
        let mut frame = Vec::new();
        while (self.shared.logs_sent().wrapping_sub(self.logs_read.get()) as i32) > 0 {
            if let Received::Reply = self.receive(deadline, &mut frame)? {
                return Err(Lost::Malformed(
                    "a reply on the socket nobody asked for".into(),
                ));
            }
        }
        Ok(())
    }

    /// After the host ended: the log frames it sent before, what the socket still holds.
    pub(super) fn drain_logs(&self) {
        let mut frame = Vec::new();
        let deadline = Instant::now() + std::time::Duration::from_millis(100);
        while let Ok(Received::Log) = self.receive(deadline, &mut frame) {}
    }

    /// Whether the host process still runs (a dead one is reaped here).
    fn host_runs(&self) -> bool {
        match self.child.borrow_mut().as_mut() {
            Some(c) => matches!(c.try_wait(), Ok(None)),
            None => false,
        }
    }
}
