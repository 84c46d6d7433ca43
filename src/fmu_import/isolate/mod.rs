//! An FMU instance in a child process: [`HostProxy`] starts the Spindle executable in
//! its host mode ([`host`]), which loads the FMU from the directory this process
//! unpacked it to and instantiates it, and forwards every FMI call to it ([`protocol`])
//! through memory both processes share ([`shared`]), the calls that only set values
//! batched with the next call that waits, so that one exchange carries what a solver
//! step needs; a Unix socket carries the greeting, the FMU's log messages and messages
//! too large for the shared areas. Each call has a time limit, kept here in the parent:
//! a host that does not answer in time is killed. A host that dies or is killed turns
//! the call into a [`CallError`] with `crash` set (how it ended: the signal or exit
//! status), the simulation time and the last messages the FMU logged; the host is
//! always reaped, and killed when the proxy is dropped. The kernel kills the host should Spindle itself
//! die (`PR_SET_PDEATHSIG`), so no host outlives its parent.

mod calls;
pub mod host;
pub mod protocol;
pub mod shared;
mod transport;

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::os::fd::{AsRawFd, OwnedFd};
use std::os::unix::net::UnixStream;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use spindle_fmi::import::{CallError, Fmu, Interface, LogMessage, LOG_KEPT};
use spindle_fmi::tempdir::TempDir;
use spindle_fmi::types::fmi2Status;

use protocol::{Dec, Enc, Malformed, Op, HELLO, REPLY_CALL_ERROR, REPLY_OK};
use shared::{Shared, CAPACITY};

/// The environment variable naming the Spindle executable to start as FMU host, for
/// programs other than `spindle` itself that use isolation (tests, the FMU runtime
/// inside another tool); without it the running executable is used.
pub const HOST_EXE_ENV: &str = "SPINDLE_EXE";

/// The hidden subcommand of the host mode.
pub const HOST_COMMAND: &str = "fmu-host";

/// How long a host that was asked to end (its socket closed) may take to free its
/// instance before it is killed.
const GRACE: Duration = Duration::from_secs(2);

/// The executable set by [`use_host_executable`], if any.
static HOST_EXE: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

/// Makes `spindle` (the path of a Spindle executable) the host of every FMU isolated
/// from now on in this process: for programs that use the library (tests, benchmarks),
/// whose own executable has no host mode. Takes precedence over `$SPINDLE_EXE`.
pub fn use_host_executable(spindle: impl Into<PathBuf>) {
    let mut exe = HOST_EXE.lock().unwrap_or_else(|p| p.into_inner());
    *exe = Some(spindle.into());
}

/// The executable started as host: the one set by [`use_host_executable`], else
/// `$SPINDLE_EXE`, else this process's own.
fn host_executable() -> Result<PathBuf, String> {
    let set = HOST_EXE.lock().map(|e| e.clone()).unwrap_or_default();
    if let Some(exe) = set {
        return Ok(exe);
    }
    match std::env::var_os(HOST_EXE_ENV) {
        Some(p) => Ok(PathBuf::from(p)),
        None => std::env::current_exe()
            .map_err(|e| format!("cannot find the Spindle executable to host the FMU: {e}")),
    }
}

/// An FMU instance living in a host process; the same calls as
/// [`spindle_fmi::import::Slave`].
pub struct HostProxy {
    child: RefCell<Option<Child>>,
    socket: UnixStream,
    shared: Shared,
    /// The frames of the calls not awaited since the last exchange, sent with the next
    /// call that waits.
    batch: RefCell<Vec<u8>>,
    /// How many log frames were read from the socket.
    logs_read: Cell<u32>,
    fmu: String,
    name: String,
    interface: Interface,
    timeout: Duration,
    time: Cell<Option<f64>>,
    log: RefCell<VecDeque<LogMessage>>,
    echo: Cell<bool>,
    out: RefCell<Vec<u8>>,
    reply: RefCell<Vec<u8>>,
    /// How the host ended, once it has.
    ended: RefCell<Option<String>>,
    /// The calls sent since the last awaited one, whose results were not awaited.
    unawaited: RefCell<Vec<Op>>,
    /// The Reals read after every step ([`HostProxy::read_after_steps`]) and their
    /// values after the last step, until the next call.
    after_steps: RefCell<Vec<u32>>,
    read_ahead: RefCell<Option<Vec<f64>>>,
    /// Keeps the unpacked FMU in place while the host reads it.
    _unpacked: Option<Arc<TempDir>>,
}

/// What a received frame was.
enum Received {
    Log,
    Reply,
}

/// At most this many calls in a row are sent without waiting for their results.
const MAX_UNAWAITED: usize = 64;

/// How often a wait for the host checks that it still runs.
const ALIVE_CHECK: Duration = Duration::from_millis(5);

/// How receiving a reply failed.
enum Lost {
    TimedOut,
    Closed,
    Malformed(String),
}

impl HostProxy {
    /// Starts a host for `fmu` and instantiates it there as `name`; every call must
    /// return within `timeout`.
    pub fn spawn(
        fmu: &Fmu,
        name: &str,
        interface: Interface,
        logging: bool,
        timeout: Duration,
    ) -> Result<Self, String> {
        let exe = host_executable()?;
        let (ours, theirs) = UnixStream::pair()
            .map_err(|e| format!("cannot create the socket to an FMU host: {e}"))?;
        let (shared, shared_fd) = Shared::create()
            .map_err(|e| format!("cannot create the memory shared with an FMU host: {e}"))?;
        // The FMU's own prints to standard output go to Spindle's standard error, so
        // that they never mix with results written to standard output.
        let stdout = std::os::fd::AsFd::as_fd(&std::io::stderr())
            .try_clone_to_owned()
            .map(Stdio::from)
            .unwrap_or_else(|_| Stdio::null());
        let mut command = Command::new(&exe);
        command
            .arg(HOST_COMMAND)
            .arg(std::process::id().to_string())
            .arg(shared_fd.as_raw_fd().to_string())
            .stdin(Stdio::from(OwnedFd::from(theirs)))
            .stdout(stdout)
            .stderr(Stdio::inherit());
        inherit_in_child(&mut command, &shared_fd);
        let child = command
            .spawn()
            .map_err(|e| format!("cannot start {} as FMU host: {e}", exe.display()))?;
        // The child has its own descriptors of the socket and the area now: this side
        // closes its copies (the command holds the socket's), so that the child's end
        // closes when the child ends, and keeps only the mapping.
        drop(command);
        drop(shared_fd);
        let proxy = HostProxy {
            child: RefCell::new(Some(child)),
            socket: ours,
            shared,
            batch: RefCell::new(Vec::new()),
            logs_read: Cell::new(0),
            fmu: fmu.source.display().to_string(),
            name: name.to_string(),
            interface,
            timeout,
            time: Cell::new(None),
            log: RefCell::new(VecDeque::new()),
            echo: Cell::new(false),
            out: RefCell::new(Vec::new()),
            reply: RefCell::new(Vec::new()),
            ended: RefCell::new(None),
            unawaited: RefCell::new(Vec::new()),
            after_steps: RefCell::new(Vec::new()),
            read_ahead: RefCell::new(None),
            _unpacked: fmu.keep_unpacked(),
        };
        proxy.greet(&exe)?;
        let iface = match interface {
            Interface::CoSimulation => 0,
            Interface::ModelExchange => 1,
        };
        let dir = fmu.dir.to_string_lossy();
        let opened = proxy.call(
            Op::Open,
            |e| {
                e.str(&dir)
                    .str(&proxy.fmu)
                    .u8(iface)
                    .str(name)
                    .bool(logging);
            },
            |_| Ok(()),
        );
        match opened {
            Ok(()) => Ok(proxy),
            Err(e) if e.crash.is_none() && e.function == "fmi2Instantiate" => Err(e
                .messages
                .last()
                .map(|m| m.message.clone())
                .unwrap_or_else(|| e.to_string())),
            Err(e) => Err(format!("{}: {e}", proxy.fmu)),
        }
    }

    /// Waits for the host's greeting: anything else is not a Spindle FMU host.
    fn greet(&self, exe: &std::path::Path) -> Result<(), String> {
        let mut hello = [0u8; HELLO.len()];
        let deadline = Instant::now() + self.timeout.max(Duration::from_secs(10));
        if self.read_until(deadline, &mut hello).is_ok() && &hello == HELLO {
            return Ok(());
        }
        let how = self.reap(true);
        Err(format!(
            "{} did not start as FMU host ({how}); isolation needs the Spindle executable: set {HOST_EXE_ENV} to its path",
            exe.display()
        ))
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn interface(&self) -> Interface {
        self.interface
    }
    /// The host's process id while it runs.
    pub fn host_pid(&self) -> Option<u32> {
        self.child.borrow().as_ref().map(Child::id)
    }
    pub fn echo_log(&self, on: bool) {
        self.echo.set(on);
    }
    pub fn take_log(&self) -> Vec<LogMessage> {
        self.log.borrow_mut().drain(..).collect()
    }

    /// Queues FMI call `op` without waiting for its result: it goes to the host with
    /// the next call that waits, which the host makes after it, and an error it returns
    /// comes back with that call (the host skips the calls in between, as an importer
    /// stops at the first error). At most [`MAX_UNAWAITED`] in a row, and no more than
    /// the shared area holds: beyond, the call waits itself.
    fn post(&self, op: Op, args: impl FnOnce(&mut Enc)) -> Result<(), CallError> {
        self.read_ahead.borrow_mut().take();
        if let Some(how) = self.ended.borrow().as_ref() {
            return Err(self.error(op, format!("the FMU host ended earlier: {how}")));
        }
        let mut out = self.out.borrow_mut();
        let mut e = Enc::frame(&mut out, op as u8 | protocol::UNAWAITED);
        args(&mut e);
        e.finish();
        let full = self.unawaited.borrow().len() >= MAX_UNAWAITED
            || self.batch.borrow().len() + out.len() > CAPACITY;
        if full {
            // Sent as the awaited call of its batch (the flag cleared).
            out[4] &= !protocol::UNAWAITED;
            self.batch.borrow_mut().extend_from_slice(&out);
            drop(out);
            return self.await_batch(op, |_| Ok(()));
        }
        self.batch.borrow_mut().extend_from_slice(&out);
        self.unawaited.borrow_mut().push(op);
        Ok(())
    }

    /// Makes FMI call `op`: sends it with the arguments `args` writes, collects the log
    /// messages the FMU sends meanwhile, and decodes the reply with `read`.
    fn call<R>(
        &self,
        op: Op,
        args: impl FnOnce(&mut Enc),
        read: impl FnOnce(&mut Dec) -> Result<R, Malformed>,
    ) -> Result<R, CallError> {
        self.read_ahead.borrow_mut().take();
        if let Some(how) = self.ended.borrow().as_ref() {
            return Err(self.error(op, format!("the FMU host ended earlier: {how}")));
        }
        {
            let mut out = self.out.borrow_mut();
            let mut e = Enc::frame(&mut out, op as u8);
            args(&mut e);
            e.finish();
            self.batch.borrow_mut().extend_from_slice(&out);
        }
        self.await_batch(op, read)
    }

    /// Sends the batch, whose last frame is call `op`, and decodes the reply to it.
    fn await_batch<R>(
        &self,
        op: Op,
        read: impl FnOnce(&mut Dec) -> Result<R, Malformed>,
    ) -> Result<R, CallError> {
        let deadline = Instant::now() + self.timeout;
        let exchanged = self.exchange(deadline);
        self.batch.borrow_mut().clear();
        if let Err(l) = exchanged {
            return Err(self.lost(op, l));
        }
        let reply = self.reply.borrow();
        let mut d = Dec::new(&reply[1..]);
        let outcome = self.outcome(op, &mut d, read);
        drop(reply);
        self.unawaited.borrow_mut().clear();
        match outcome {
            Ok(r) => r,
            Err(m) => Err(self.lost(op, Lost::Malformed(m.0))),
        }
    }

    /// A reply: the decoded result, the FMU's error (with the messages collected here),
    /// or the host's refusal.
    fn outcome<R>(
        &self,
        op: Op,
        d: &mut Dec,
        read: impl FnOnce(&mut Dec) -> Result<R, Malformed>,
    ) -> Result<Result<R, CallError>, Malformed> {
        match d.u8()? {
            REPLY_OK => read(d).map(Ok),
            REPLY_CALL_ERROR => {
                let mut e = d.call_error(&self.name)?;
                let mut messages = self.take_log();
                messages.append(&mut e.messages);
                e.messages = messages;
                Ok(Err(e))
            }
            _ => {
                let why = d.str()?;
                Ok(Err(self.error(op, why)))
            }
        }
    }

    fn logged(&self, m: LogMessage) {
        if self.echo.get() {
            eprintln!("{m}");
        }
        let mut log = self.log.borrow_mut();
        if log.len() == LOG_KEPT {
            log.pop_front();
        }
        log.push_back(m);
    }

    /// An error of call `op` that the FMU did not return itself.
    fn error(&self, op: Op, why: String) -> CallError {
        let mut messages = self.take_log();
        messages.push(LogMessage {
            instance: self.name.clone(),
            status: fmi2Status::fmi2Error,
            category: "importer".into(),
            message: why,
        });
        CallError {
            instance: self.name.clone(),
            function: op.function(),
            status: fmi2Status::fmi2Error,
            time: self.time.get(),
            messages,
            crash: None,
        }
    }

    /// The error of call `op` when the host stopped answering: killed after the time
    /// limit, dead, or talking nonsense (killed too). The host is reaped.
    fn lost(&self, op: Op, how: Lost) -> CallError {
        let (kill, cause) = match how {
            Lost::TimedOut => (
                true,
                format!(
                    "after the time limit of {} s the process running {} was killed",
                    self.timeout.as_secs_f64(),
                    self.fmu
                ),
            ),
            Lost::Closed => (false, format!("the process running {}", self.fmu)),
            Lost::Malformed(m) => (
                true,
                format!(
                    "the process running {} sent a malformed reply ({m}) and was killed",
                    self.fmu
                ),
            ),
        };
        let ended = self.reap(kill);
        self.drain_logs();
        let mut crash = if kill {
            cause
        } else {
            format!("{cause} {ended}")
        };
        let mut before: Vec<&str> = Vec::new();
        for o in self.unawaited.borrow_mut().drain(..) {
            if !before.contains(&o.function()) {
                before.push(o.function());
            }
        }
        if !before.is_empty() {
            crash.push_str(&format!(
                " (during it or the calls before it whose results were not awaited: {})",
                before.join(", ")
            ));
        }
        *self.ended.borrow_mut() = Some(crash.clone());
        CallError {
            instance: self.name.clone(),
            function: op.function(),
            status: fmi2Status::fmi2Fatal,
            time: self.time.get(),
            messages: self.take_log(),
            crash: Some(crash),
        }
    }

    /// Ends the host (killed at once with `kill`, else after [`GRACE`] if it has not
    /// ended by itself) and reaps it; how it ended, in words.
    fn reap(&self, kill: bool) -> String {
        let Some(mut child) = self.child.borrow_mut().take() else {
            return "had already ended".into();
        };
        if kill {
            let _ = child.kill();
        }
        let deadline = Instant::now() + GRACE;
        loop {
            match child.try_wait() {
                Ok(Some(status)) => return describe(status),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(1))
                }
                _ => {
                    let _ = child.kill();
                    return child
                        .wait()
                        .map(describe)
                        .unwrap_or_else(|e| format!("could not be reaped: {e}"));
                }
            }
        }
    }
}

impl Drop for HostProxy {
    fn drop(&mut self) {
        // The calls still queued are made, then the host frees the instance and exits.
        if self.ended.borrow().is_none() {
            self.shared.publish_closing(&self.batch.borrow());
        }
        let _ = self.socket.shutdown(std::net::Shutdown::Both);
        self.reap(false);
    }
}

/// Makes the shared area's descriptor (close-on-exec, so that no other child started
/// meanwhile gets it) survive into this one child's program.
fn inherit_in_child(command: &mut Command, fd: &OwnedFd) {
    use std::os::unix::process::CommandExt;
    let fd = fd.as_raw_fd();
    // SAFETY: the closure runs in the forked child before exec and calls only fcntl
    // (async-signal-safe) on a descriptor the child inherited; it allocates nothing.
    unsafe {
        command.pre_exec(move || {
            if libc::fcntl(fd, libc::F_SETFD, 0) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

/// How a host process ended: "exited with status 3", "was killed by signal 11 (SIGSEGV)".
fn describe(status: ExitStatus) -> String {
    if let Some(sig) = status.signal() {
        let name = match sig {
            libc::SIGSEGV => " (SIGSEGV)",
            libc::SIGABRT => " (SIGABRT)",
            libc::SIGBUS => " (SIGBUS)",
            libc::SIGFPE => " (SIGFPE)",
            libc::SIGILL => " (SIGILL)",
            libc::SIGKILL => " (SIGKILL)",
            libc::SIGTERM => " (SIGTERM)",
            _ => "",
        };
        return format!("was killed by signal {sig}{name}");
    }
    match status.code() {
        Some(c) => format!("exited with status {c}"),
        None => "ended".into(),
    }
}
