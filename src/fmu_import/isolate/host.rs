//! The FMU host: the child process (`spindle fmu-host`, hidden) that loads one FMU,
//! makes one instance of it and serves the parent's requests, one FMI call per request,
//! in the batches the parent publishes in the memory it shares with this process (its
//! descriptor given by number), until the parent asks it to end. The socket on standard
//! input carries the greeting, the FMU's log messages and what is too large for the
//! shared areas. When the FMU crashes, only this process dies; the parent reports it.

use std::io::{Read, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use spindle_fmi::import::{CallError, Fmu, Interface, Slave};

use super::protocol::{
    frames, Dec, Enc, Malformed, Op, FRAME_LOG, FRAME_REPLY, HELLO, MAX_FRAME, REPLY_CALL_ERROR,
    REPLY_FAILED, REPLY_OK, UNAWAITED,
};
use super::shared::{Place, Shared, CAPACITY};

/// How often the host, waiting for a request, checks that its parent still runs.
const PARENT_CHECK: Duration = Duration::from_millis(200);

/// Serves the parent whose process id is `parent` through the shared memory of
/// descriptor `shared` and the socket on standard input; returns the exit status (0
/// when the parent asked it to end or is gone).
pub fn serve(parent: u32, shared: i32) -> i32 {
    if !die_with(parent) {
        return 0;
    }
    let Some(socket) = take_stdin_socket() else {
        eprintln!("fmu-host: standard input is not the parent's socket");
        return 2;
    };
    let shared = match take_shared(shared) {
        Ok(s) => Arc::new(s),
        Err(e) => {
            eprintln!("fmu-host: cannot map the memory shared with Spindle: {e}");
            return 2;
        }
    };
    // Read before the greeting: the parent publishes its first request after it.
    let mut seen = shared.to_host().value();
    let socket = Arc::new(socket);
    let socket_for_reading = socket.clone();
    if (&*socket).write_all(HELLO).is_err() {
        return 0;
    }
    let mut host = Host {
        socket,
        shared,
        slave: None,
        out: Vec::new(),
        unawaited_failure: None,
    };
    // Buffered: a frame's length and body arrive in one read.
    let mut incoming = std::io::BufReader::new(&*socket_for_reading);
    let mut batch = Vec::new();
    let mut parent_runs = || parent_alive(parent);
    while let Ok(number) = host
        .shared
        .to_host()
        .wait(seen, None, PARENT_CHECK, &mut parent_runs)
    {
        seen = number;
        let closing = host.shared.closing();
        let received = match host.shared.take_request(&mut batch) {
            Ok(Place::Here) => true,
            Ok(Place::Socket) => read_frame(&mut incoming, &mut batch, MAX_FRAME + CAPACITY),
            Err(m) => {
                eprintln!("fmu-host: {m}");
                false
            }
        };
        if !received {
            break;
        }
        let answer = host.answer_batch(&batch);
        if closing {
            break;
        }
        if let Some((outcome, body)) = answer {
            if !host.reply(number, outcome, &body) {
                break;
            }
        }
    }
    // The instance is freed (fmi2FreeInstance) before the process ends.
    drop(host.slave.take());
    0
}

/// Whether the process that started this one is still its parent.
fn parent_alive(parent: u32) -> bool {
    // SAFETY: getppid has no preconditions.
    unsafe { libc::getppid() as u32 == parent }
}

/// The shared memory of descriptor `fd`, inherited from the parent.
fn take_shared(fd: i32) -> std::io::Result<Shared> {
    if fd < 3 {
        return Err(std::io::Error::other(format!(
            "descriptor {fd} is not the area"
        )));
    }
    // SAFETY: `fd` was inherited for this purpose (the parent named it) and nothing
    // else in this process uses it; a number that is not open fails in `Shared::open`.
    Shared::open(unsafe { OwnedFd::from_raw_fd(fd) })
}

/// Asks the kernel to kill this process when its parent ends (so that a host busy in
/// an endless FMU call never outlives Spindle), and checks the parent is still the one
/// that started it; false when it is already gone.
fn die_with(parent: u32) -> bool {
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and changes only this
    // process's own setting; getppid has no preconditions.
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
        libc::getppid() as u32 == parent
    }
}

/// The socket on standard input, moved to a descriptor of its own; standard input then
/// reads /dev/null, so that an FMU reading it cannot consume the protocol.
fn take_stdin_socket() -> Option<UnixStream> {
    // SAFETY: dup, open and dup2 act on descriptors this process owns; the duplicate
    // is owned by the returned stream alone.
    unsafe {
        let fd = libc::dup(0);
        if fd < 0 {
            return None;
        }
        let null = libc::open(c"/dev/null".as_ptr(), libc::O_RDONLY);
        if null >= 0 {
            libc::dup2(null, 0);
            libc::close(null);
        }
        let socket = UnixStream::from_raw_fd(fd);
        // A pipe or file on standard input is not a socket: refuse it.
        socket.peer_addr().ok().map(|_| socket)
    }
}

/// Reads one frame of at most `most` bytes into `buf`; false at the end of the stream
/// or on a bad length.
fn read_frame(socket: &mut impl Read, buf: &mut Vec<u8>, most: usize) -> bool {
    let mut len = [0u8; 4];
    if socket.read_exact(&mut len).is_err() {
        return false;
    }
    let n = u32::from_le_bytes(len) as usize;
    if n == 0 || n > most {
        return false;
    }
    buf.resize(n, 0);
    socket.read_exact(buf).is_ok()
}

struct Host {
    socket: Arc<UnixStream>,
    shared: Arc<Shared>,
    slave: Option<Slave>,
    out: Vec<u8>,
    /// The failure of a call whose result the parent did not wait for: the answer to
    /// its next awaited request (the calls in between are skipped).
    unawaited_failure: Option<Outcome>,
}

/// What a request produced: a reply body written by `Ok`'s closure, or an error.
enum Outcome {
    Ok,
    Call(CallError),
    Failed(String),
}

impl Host {
    /// Serves the requests of a batch in order; the outcome and reply body of the
    /// awaited one (the last), if there is one.
    fn answer_batch(&mut self, batch: &[u8]) -> Option<(Outcome, Vec<u8>)> {
        let mut answer = None;
        for frame in frames(batch) {
            answer = match frame {
                Ok(frame) => self.answer(frame),
                Err(m) => Some((
                    Outcome::Failed(format!("malformed request: {}", m.0)),
                    vec![],
                )),
            };
        }
        answer
    }

    /// Serves one request; its outcome and reply body if it is awaited.
    fn answer(&mut self, frame: &[u8]) -> Option<(Outcome, Vec<u8>)> {
        let mut d = Dec::new(frame);
        let mut body = Vec::new();
        let first = d.u8().unwrap_or(0);
        let unawaited = first & UNAWAITED != 0;
        if unawaited && self.unawaited_failure.is_some() {
            return None;
        }
        let outcome = match self.unawaited_failure.take() {
            Some(failure) => failure,
            None => self.serve(first & !UNAWAITED, &mut d, &mut body),
        };
        if unawaited {
            if !matches!(outcome, Outcome::Ok) {
                self.unawaited_failure = Some(outcome);
            }
            return None;
        }
        Some((outcome, body))
    }

    /// Makes the call request `op` asks for.
    fn serve(&mut self, op: u8, d: &mut Dec, body: &mut Vec<u8>) -> Outcome {
        match Op::from_u8(op) {
            Some(Op::Open) => self.open(d).unwrap_or_else(|m| Outcome::Failed(m.0)),
            Some(op) => match &self.slave {
                Some(slave) => match call(slave, op, d, &mut Enc(body)) {
                    Ok(Ok(())) => Outcome::Ok,
                    Ok(Err(e)) => Outcome::Call(e),
                    Err(m) => Outcome::Failed(format!("malformed request: {}", m.0)),
                },
                None => Outcome::Failed("no FMU is open".into()),
            },
            None => Outcome::Failed("unknown request".into()),
        }
    }

    /// Publishes the reply to awaited request `number` (a reply too large for the
    /// shared area follows on the socket); false when the socket is gone.
    fn reply(&mut self, number: u32, outcome: Outcome, body: &[u8]) -> bool {
        let mut e = Enc::frame(&mut self.out, FRAME_REPLY);
        match outcome {
            Outcome::Ok => {
                e.u8(REPLY_OK);
                e.0.extend_from_slice(body);
            }
            Outcome::Call(err) => {
                e.u8(REPLY_CALL_ERROR).call_error(&err);
            }
            Outcome::Failed(m) => {
                e.u8(REPLY_FAILED).str(&m);
            }
        }
        e.finish();
        if self.out.len() - 4 <= CAPACITY {
            self.shared.publish_reply(number, Some(&self.out[4..]));
            return true;
        }
        // Published first: the parent reads the socket once it knows the reply is there.
        self.shared.publish_reply(number, None);
        (&*self.socket).write_all(&self.out).is_ok()
    }

    /// Loads the FMU from the directory the parent unpacked it to and instantiates it;
    /// every message it logs from then on goes to the parent as a log frame.
    fn open(&mut self, d: &mut Dec) -> Result<Outcome, Malformed> {
        let dir = d.str()?;
        let source = d.str()?;
        let interface = match d.u8()? {
            0 => Interface::CoSimulation,
            _ => Interface::ModelExchange,
        };
        let name = d.str()?;
        let logging = d.bool()?;
        if self.slave.is_some() {
            return Ok(Outcome::Failed("an FMU is already open".into()));
        }
        let mut fmu = match Fmu::open_dir(Path::new(&dir)) {
            Ok(f) => f,
            Err(e) => return Ok(Outcome::Failed(e.to_string().replacen(&dir, &source, 1))),
        };
        fmu.source = source.into();
        let slave = match fmu.instantiate_as(&name, interface, logging) {
            Ok(s) => s,
            Err(e) => return Ok(Outcome::Failed(e.to_string())),
        };
        let socket = self.socket.clone();
        let shared = self.shared.clone();
        slave.forward_log(Box::new(move |m| {
            let mut buf = Vec::new();
            let mut e = Enc::frame(&mut buf, FRAME_LOG);
            e.log(m);
            e.finish();
            // Counted once written whole, so that the parent reads only whole frames.
            // A parent that is gone ends this process at the next wait.
            if (&*socket).write_all(&buf).is_ok() {
                shared.logged();
            }
        }));
        self.slave = Some(slave);
        Ok(Outcome::Ok)
    }
}

/// Makes the FMI call `op` asks for with the arguments in `d`, its results written to
/// `out`.
fn call(s: &Slave, op: Op, d: &mut Dec, out: &mut Enc) -> Result<Result<(), CallError>, Malformed> {
    Ok(match op {
        Op::Open => Ok(()),
        Op::SetupExperiment => {
            let (tol, start, stop) = (d.opt_f64()?, d.f64()?, d.opt_f64()?);
            s.setup_experiment(tol, start, stop)
        }
        Op::EnterInitializationMode => s.enter_initialization_mode(),
        Op::ExitInitializationMode => s.exit_initialization_mode(),
        Op::Terminate => s.terminate(),
        Op::Reset => s.reset(),
        Op::DoStep => {
            let (t, h, after) = (d.f64()?, d.f64()?, d.u32s()?);
            s.do_step(t, h).map(|st| {
                out.i32(st.0);
                read_ahead(s, &after, out);
            })
        }
        Op::DoStepOrTerminate => {
            let (t, h, after) = (d.f64()?, d.f64()?, d.u32s()?);
            s.do_step_or_terminate(t, h).map(|last| {
                out.opt_f64(last);
                // After the FMU ended the simulation the parent may read nothing.
                read_ahead(s, if last.is_some() { &[] } else { &after }, out);
            })
        }
        Op::GetReal => s.get_real(&d.u32s()?).map(|v| {
            out.f64s(&v);
        }),
        Op::SetReal => {
            let (vrs, v) = (d.u32s()?, d.f64s()?);
            s.set_real(&vrs, &v)
        }
        Op::GetInteger => s.get_integer(&d.u32s()?).map(|v| {
            out.i32s(&v);
        }),
        Op::SetInteger => {
            let (vrs, v) = (d.u32s()?, d.i32s()?);
            s.set_integer(&vrs, &v)
        }
        Op::GetBoolean => s.get_boolean(&d.u32s()?).map(|v| {
            out.bools(&v);
        }),
        Op::SetBoolean => {
            let (vrs, v) = (d.u32s()?, d.bools()?);
            s.set_boolean(&vrs, &v)
        }
        Op::SetString => {
            let vrs = d.u32s()?;
            let n = d.u32()? as usize;
            let values = (0..n.min(vrs.len() + 1))
                .map(|_| d.str())
                .collect::<Result<Vec<_>, _>>()?;
            let refs: Vec<&str> = values.iter().map(String::as_str).collect();
            s.set_string(&vrs, &refs)
        }
        Op::EnterEventMode => s.enter_event_mode(),
        Op::EnterContinuousTimeMode => s.enter_continuous_time_mode(),
        Op::NewDiscreteStates => s.new_discrete_states().map(|i| {
            out.bool(i.new_discrete_states_needed)
                .bool(i.terminate_simulation)
                .bool(i.nominals_of_continuous_states_changed)
                .bool(i.values_of_continuous_states_changed)
                .opt_f64(i.next_event_time);
        }),
        Op::CompletedIntegratorStep => s.completed_integrator_step().map(|r| {
            out.bool(r.enter_event_mode).bool(r.terminate_simulation);
        }),
        Op::SetTime => s.set_time(d.f64()?),
        Op::SetContinuousStates => s.set_continuous_states(&d.f64s()?),
        Op::GetDerivatives
        | Op::GetEventIndicators
        | Op::GetContinuousStates
        | Op::GetNominalsOfContinuousStates => {
            let n = d.u32()? as usize;
            if n > MAX_FRAME / 8 {
                return Err(Malformed(format!("{n} values asked")));
            }
            let mut v = vec![0.0; n];
            let r = match op {
                Op::GetDerivatives => s.get_derivatives(&mut v),
                Op::GetEventIndicators => s.get_event_indicators(&mut v),
                Op::GetContinuousStates => s.get_continuous_states(&mut v),
                _ => s.get_nominals_of_continuous_states(&mut v),
            };
            r.map(|_| {
                out.f64s(&v);
            })
        }
        Op::SaveState => s.save_state(),
        Op::RestoreSavedState => s.restore_saved_state(),
        Op::SerializeState => s.serialize_state().map(|b| {
            out.bytes(&b);
        }),
        Op::RestoreSerialized => s.restore_serialized(d.bytes()?),
        Op::GetDirectionalDerivative => {
            let (unknowns, knowns, dv_known) = (d.u32s()?, d.u32s()?, d.f64s()?);
            let mut dv_unknown = vec![0.0; unknowns.len()];
            s.get_directional_derivative(&unknowns, &knowns, &dv_known, &mut dv_unknown)
                .map(|_| {
                    out.f64s(&dv_unknown);
                })
        }
    })
}

/// After a step, the Reals the parent reads after every step ([`Op::DoStep`]'s last
/// argument), sent with the step's reply: `true` and the values, or `false` when there
/// are none or the call failed (the parent then makes the call itself and gets the
/// error).
fn read_ahead(s: &Slave, vrs: &[u32], out: &mut Enc) {
    match (vrs.is_empty(), s.get_real(vrs)) {
        (false, Ok(v)) => {
            out.bool(true).f64s(&v);
        }
        _ => {
            out.bool(false);
        }
    }
}
