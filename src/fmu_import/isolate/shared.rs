//! The memory Spindle shares with an FMU host: a `memfd` mapping that holds a request
//! area (Spindle to host), a reply area (host to Spindle) and a header of atomic words.
//! Each direction has a *bell*, a counter the sender increments after writing its
//! message; the receiver spins on it briefly and then sleeps on it with a futex, in
//! timed slices, so that a deadline or the other side's death is still noticed while
//! it waits. A message too large for its area says so in its length word and travels
//! over the socket instead.
//!
//! Both processes treat what they read here as untrusted: a crashed or hostile peer may
//! leave anything in the mapping. Lengths are checked against the areas, messages are
//! copied out before they are decoded (so they cannot change under the decoder), and
//! the mapping is sealed against shrinking (so touching it can never fault).

use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::time::{Duration, Instant};

/// Bytes a message may have to travel through the shared areas (a batch of requests,
/// or a reply); larger ones go over the socket.
pub const CAPACITY: usize = 64 * 1024;

/// The length word's value for a message sent over the socket.
const ON_SOCKET: u32 = u32::MAX;

/// How long a waiting side spins before it sleeps: a call's answer usually comes back
/// within a few microseconds, far sooner than a sleep and wake-up would take.
const SPIN: Duration = Duration::from_micros(40);

// The header's words, by byte offset. Each direction's words share a cache line of
// their own, so that the two sides do not contend for one line.
/// Spindle to host: the number of the last request published (the host's bell).
const TO_HOST: usize = 0;
/// Non-zero while the host sleeps on its bell (so that ringing needs a wake-up call).
const HOST_ASLEEP: usize = 4;
/// The last request's length in the request area, or [`ON_SOCKET`].
const REQUEST_LEN: usize = 8;
/// Non-zero once Spindle asked the host to end after the last request.
const CLOSING: usize = 12;
/// Host to Spindle: counts replies and log messages (Spindle's bell).
const TO_PARENT: usize = 64;
/// Non-zero while Spindle sleeps on its bell.
const PARENT_ASLEEP: usize = 68;
/// The last reply's length in the reply area, or [`ON_SOCKET`].
const REPLY_LEN: usize = 72;
/// The number of the request the last reply answers.
const REPLY_TO: usize = 76;
/// How many log frames the host has written to the socket.
const LOGS_SENT: usize = 80;
const HEADER: usize = 128;
const REQUEST_AREA: usize = HEADER;
const REPLY_AREA: usize = HEADER + CAPACITY;
/// The mapping's size.
const SIZE: usize = HEADER + 2 * CAPACITY;

/// Where a received message is.
#[derive(Debug, PartialEq)]
pub enum Place {
    /// Copied out of the shared area.
    Here,
    /// To be read from the socket.
    Socket,
}

/// Why waiting on a bell ended without it ringing.
#[derive(Debug, PartialEq)]
pub enum Waited {
    TimedOut,
    /// The check of the other side said it is gone.
    PeerGone,
}

/// The shared mapping, unmapped when dropped.
pub struct Shared {
    base: NonNull<u8>,
}

// SAFETY: the mapping belongs to this value alone in this process, lives until it is
// dropped, and is only reached through atomics and bounded copies, which are sound from
// any thread.
unsafe impl Send for Shared {}
// SAFETY: as above; every method takes `&self` and touches the header through atomics.
unsafe impl Sync for Shared {}

impl Shared {
    /// A new zeroed mapping and its file descriptor (close-on-exec: the host gets it
    /// through the spawn), sealed at its size.
    pub fn create() -> io::Result<(Shared, OwnedFd)> {
        // Through the system call (not glibc's wrapper) for the glibc 2.17 baseline.
        // SAFETY: the name is a valid C string; the flags are memfd_create's own.
        let fd = unsafe {
            libc::syscall(
                libc::SYS_memfd_create,
                c"spindle-fmu-host".as_ptr(),
                libc::MFD_CLOEXEC | libc::MFD_ALLOW_SEALING,
            )
        };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        // SAFETY: the descriptor was just created and is owned by nobody else.
        let fd = unsafe { OwnedFd::from_raw_fd(fd as i32) };
        // SAFETY: ftruncate and fcntl act on the descriptor this function owns.
        let sized = unsafe {
            libc::ftruncate(fd.as_raw_fd(), SIZE as libc::off_t) == 0
                && libc::fcntl(
                    fd.as_raw_fd(),
                    libc::F_ADD_SEALS,
                    libc::F_SEAL_SHRINK | libc::F_SEAL_GROW | libc::F_SEAL_SEAL,
                ) == 0
        };
        if !sized {
            return Err(io::Error::last_os_error());
        }
        Ok((Shared::map(&fd)?, fd))
    }

    /// Maps the area Spindle created (the host's side); refused unless it is sealed at
    /// the expected size, so that it cannot shrink under either side.
    pub fn open(fd: OwnedFd) -> io::Result<Shared> {
        // SAFETY: fstat writes into the zeroed struct; fcntl reads the seals of the
        // descriptor owned here.
        let (size, seals) = unsafe {
            let mut st: libc::stat = std::mem::zeroed();
            if libc::fstat(fd.as_raw_fd(), &mut st) != 0 {
                return Err(io::Error::last_os_error());
            }
            (st.st_size, libc::fcntl(fd.as_raw_fd(), libc::F_GET_SEALS))
        };
        if size != SIZE as libc::off_t || seals < 0 || seals & libc::F_SEAL_SHRINK == 0 {
            return Err(io::Error::other(
                "the shared memory is not the sealed area of this Spindle version",
            ));
        }
        Shared::map(&fd)
    }

    fn map(fd: &OwnedFd) -> io::Result<Shared> {
        // SAFETY: a fresh shared mapping of the whole file; the kernel picks the address.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                SIZE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd.as_raw_fd(),
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return Err(io::Error::last_os_error());
        }
        NonNull::new(p.cast())
            .map(|base| Shared { base })
            .ok_or_else(|| io::Error::other("mmap returned a null address"))
    }

    /// The header word at byte offset `at`.
    fn word(&self, at: usize) -> &AtomicU32 {
        debug_assert!(at + 4 <= HEADER && at.is_multiple_of(4));
        // SAFETY: `at` is one of the header's offsets: in bounds and 4-aligned (the
        // mapping is page-aligned); the memory lives as long as `self` and is only
        // accessed atomically by both processes.
        unsafe { AtomicU32::from_ptr(self.base.as_ptr().add(at).cast()) }
    }

    fn bell(&self, word: usize, asleep: usize) -> Bell<'_> {
        Bell {
            word: self.word(word),
            asleep: self.word(asleep),
        }
    }
    /// The host's bell: rung with each request.
    pub fn to_host(&self) -> Bell<'_> {
        self.bell(TO_HOST, HOST_ASLEEP)
    }
    /// Spindle's bell: rung with each reply and each log message.
    pub fn to_parent(&self) -> Bell<'_> {
        self.bell(TO_PARENT, PARENT_ASLEEP)
    }

    /// Writes `message` into the area at `area` (when it fits; else it goes over the
    /// socket) and its length into the word at `len_at`.
    fn put(&self, area: usize, len_at: usize, message: Option<&[u8]>) {
        match message.filter(|m| m.len() <= CAPACITY) {
            Some(m) => {
                // SAFETY: `m` fits in the area, which lies inside the mapping; the
                // other side does not read it until the bell rings after this.
                unsafe {
                    std::ptr::copy_nonoverlapping(
                        m.as_ptr(),
                        self.base.as_ptr().add(area),
                        m.len(),
                    );
                }
                self.word(len_at).store(m.len() as u32, SeqCst);
            }
            None => self.word(len_at).store(ON_SOCKET, SeqCst),
        }
    }

    /// Copies the message in the area at `area` into `out`, its length checked.
    fn take(&self, area: usize, len_at: usize, out: &mut Vec<u8>) -> Result<Place, String> {
        let len = self.word(len_at).load(SeqCst);
        if len == ON_SOCKET {
            return Ok(Place::Socket);
        }
        let len = len as usize;
        if len > CAPACITY {
            return Err(format!(
                "a message of {len} bytes in a shared area of {CAPACITY}"
            ));
        }
        out.clear();
        out.extend((0..len).map(|i| {
            // SAFETY: `area + i` lies in the area (len ≤ CAPACITY). The read is
            // volatile because a misbehaving peer may write the bytes concurrently:
            // each byte is then some value, the copy is what gets decoded.
            unsafe { std::ptr::read_volatile(self.base.as_ptr().add(area + i)) }
        }));
        Ok(Place::Here)
    }

    /// Spindle: publishes a batch of requests (`None`, or one too large for the area:
    /// it follows on the socket) and rings the host; the request's number.
    pub fn publish_request(&self, batch: Option<&[u8]>) -> u32 {
        self.put(REQUEST_AREA, REQUEST_LEN, batch);
        self.to_host().ring()
    }
    /// Spindle: the last batch before the host is to end (its requests are made, none
    /// is answered).
    pub fn publish_closing(&self, batch: &[u8]) {
        self.word(CLOSING).store(1, SeqCst);
        self.publish_request(Some(batch));
    }
    /// The host: the last request's batch, copied into `out`.
    pub fn take_request(&self, out: &mut Vec<u8>) -> Result<Place, String> {
        self.take(REQUEST_AREA, REQUEST_LEN, out)
    }
    /// The host: whether Spindle asked it to end after the last request.
    pub fn closing(&self) -> bool {
        self.word(CLOSING).load(SeqCst) != 0
    }

    /// The host: publishes the reply to request `number` (`None`, or one too large for
    /// the area: it follows on the socket) and rings Spindle.
    pub fn publish_reply(&self, number: u32, reply: Option<&[u8]>) {
        self.put(REPLY_AREA, REPLY_LEN, reply);
        self.word(REPLY_TO).store(number, SeqCst);
        self.to_parent().ring();
    }
    /// Spindle: the number of the request last answered.
    pub fn replied_to(&self) -> u32 {
        self.word(REPLY_TO).load(SeqCst)
    }
    /// Spindle: the last reply, copied into `out`.
    pub fn take_reply(&self, out: &mut Vec<u8>) -> Result<Place, String> {
        self.take(REPLY_AREA, REPLY_LEN, out)
    }

    /// The host: one more log frame is on the socket.
    pub fn logged(&self) {
        self.word(LOGS_SENT).fetch_add(1, SeqCst);
        self.to_parent().ring();
    }
    /// How many log frames the host has sent.
    pub fn logs_sent(&self) -> u32 {
        self.word(LOGS_SENT).load(SeqCst)
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, with its size; no reference into it
        // outlives `self`.
        unsafe {
            libc::munmap(self.base.as_ptr().cast(), SIZE);
        }
    }
}

/// One direction's bell: a counter in the shared header and the flag its receiver
/// raises while it sleeps.
pub struct Bell<'a> {
    word: &'a AtomicU32,
    asleep: &'a AtomicU32,
}

impl Bell<'_> {
    /// The count so far.
    pub fn value(&self) -> u32 {
        self.word.load(SeqCst)
    }

    /// Counts one more message (written before this) and wakes the receiver if it
    /// sleeps; the new count. Both sides order their accesses sequentially: either
    /// the receiver sees the new count before it sleeps, or this sees it asleep.
    fn ring(&self) -> u32 {
        let n = self.word.fetch_add(1, SeqCst).wrapping_add(1);
        if self.asleep.load(SeqCst) != 0 {
            futex_wake(self.word);
        }
        n
    }

    /// Waits until the count differs from `seen` and returns it: spinning first, then
    /// sleeping in slices of at most `slice`, asking `alive` after each whether the
    /// other side still runs. Gives up at `deadline`, if any.
    pub fn wait(
        &self,
        seen: u32,
        deadline: Option<Instant>,
        slice: Duration,
        alive: &mut dyn FnMut() -> bool,
    ) -> Result<u32, Waited> {
        let spin_end = Instant::now() + SPIN;
        let mut rounds = 0u32;
        loop {
            for _ in 0..64 {
                let v = self.value();
                if v != seen {
                    return Ok(v);
                }
                std::hint::spin_loop();
            }
            if Instant::now() >= spin_end {
                break;
            }
            rounds += 1;
            if rounds > 8 {
                // Past the first microseconds the core is offered to others: the other
                // side may be waiting for this very core, which a pure spin would hold
                // until it is preempted.
                // SAFETY: sched_yield has no preconditions.
                unsafe {
                    libc::sched_yield();
                }
            }
        }
        loop {
            let now = Instant::now();
            let nap = match deadline {
                Some(d) if now >= d => return Err(Waited::TimedOut),
                Some(d) => slice.min(d - now),
                None => slice,
            };
            self.asleep.store(1, SeqCst);
            if self.value() == seen {
                futex_wait(self.word, seen, nap);
            }
            self.asleep.store(0, SeqCst);
            let v = self.value();
            if v != seen {
                return Ok(v);
            }
            if !alive() {
                return Err(Waited::PeerGone);
            }
        }
    }
}

/// Sleeps while `word` holds `expected`, at most `timeout` (a wake-up, a signal or a
/// spurious return end it earlier; callers re-check).
fn futex_wait(word: &AtomicU32, expected: u32, timeout: Duration) {
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `word` is an aligned u32 in a mapping shared with the other process (so
    // no FUTEX_PRIVATE_FLAG) that outlives the call; `ts` lives for the call; the
    // remaining arguments are unused by FUTEX_WAIT.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            expected,
            &ts as *const libc::timespec,
            std::ptr::null::<u32>(),
            0u32,
        );
    }
}

/// Wakes the side sleeping on `word`.
fn futex_wake(word: &AtomicU32) {
    // SAFETY: `word` is an aligned u32 in the shared mapping; FUTEX_WAKE reads no
    // other argument than the count.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE,
            i32::MAX,
            std::ptr::null::<libc::timespec>(),
            std::ptr::null::<u32>(),
            0u32,
        );
    }
}

#[cfg(test)]
mod tests;
