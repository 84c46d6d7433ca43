//! The messages between Spindle and its FMU host process: length-prefixed frames of
//! little-endian fields.
//!
//! A frame is `u32 length` then `length` bytes: its kind (one byte) and its fields. The
//! parent sends requests (an [`Op`] and its arguments) in batches through the shared
//! memory ([`super::shared`]): the calls whose results it does not await, then the one
//! it awaits, whose reply the host writes back there. A log frame for every message the
//! FMU logs goes over the socket as it is logged (so a host that dies mid-call has
//! already delivered the messages before it died). Reals travel as their bits, so
//! values arrive unchanged.

use spindle_fmi::import::{CallError, LogMessage};
use spindle_fmi::types::fmi2Status;
use spindle_fmi::{FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS};

/// The first bytes the host writes: a process that does not send them is not a
/// Spindle FMU host (a wrong executable).
pub const HELLO: &[u8; 16] = b"spindle-fmuhost2";

/// A host-to-parent frame: a message the FMU logged.
pub const FRAME_LOG: u8 = 1;
/// A host-to-parent frame: the answer to the last request.
pub const FRAME_REPLY: u8 = 2;

/// Set in a request's first byte (with the [`Op`]) when the parent does not wait for
/// the result: the host answers only if the call fails, with the next awaited request.
pub const UNAWAITED: u8 = 0x80;

/// The largest frame either side accepts (a serialised FMU state is the big one).
pub const MAX_FRAME: usize = spindle_fmi::import::MAX_SERIALIZED_STATE + 4096;

/// The requests, one per FMI call the importer makes (and `Open`, which loads the FMU
/// and instantiates it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    Open = 1,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    DoStep,
    DoStepOrTerminate,
    GetReal,
    SetReal,
    GetInteger,
    SetInteger,
    GetBoolean,
    SetBoolean,
    SetString,
    EnterEventMode,
    EnterContinuousTimeMode,
    NewDiscreteStates,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    SaveState,
    RestoreSavedState,
    SerializeState,
    RestoreSerialized,
    GetDirectionalDerivative,
}

impl Op {
    const ALL: [Op; 30] = [
        Op::Open,
        Op::SetupExperiment,
        Op::EnterInitializationMode,
        Op::ExitInitializationMode,
        Op::Terminate,
        Op::Reset,
        Op::DoStep,
        Op::DoStepOrTerminate,
        Op::GetReal,
        Op::SetReal,
        Op::GetInteger,
        Op::SetInteger,
        Op::GetBoolean,
        Op::SetBoolean,
        Op::SetString,
        Op::EnterEventMode,
        Op::EnterContinuousTimeMode,
        Op::NewDiscreteStates,
        Op::CompletedIntegratorStep,
        Op::SetTime,
        Op::SetContinuousStates,
        Op::GetDerivatives,
        Op::GetEventIndicators,
        Op::GetContinuousStates,
        Op::GetNominalsOfContinuousStates,
        Op::SaveState,
        Op::RestoreSavedState,
        Op::SerializeState,
        Op::RestoreSerialized,
        Op::GetDirectionalDerivative,
    ];

    pub fn from_u8(b: u8) -> Option<Op> {
        Op::ALL.get(usize::from(b).checked_sub(1)?).copied()
    }

    /// The FMI function the request makes (the one that goes wrong names the error).
    pub fn function(self) -> &'static str {
        match self {
            Op::Open => "fmi2Instantiate",
            Op::SetupExperiment => "fmi2SetupExperiment",
            Op::EnterInitializationMode => "fmi2EnterInitializationMode",
            Op::ExitInitializationMode => "fmi2ExitInitializationMode",
            Op::Terminate => "fmi2Terminate",
            Op::Reset => "fmi2Reset",
            Op::DoStep | Op::DoStepOrTerminate => "fmi2DoStep",
            Op::GetReal => "fmi2GetReal",
            Op::SetReal => "fmi2SetReal",
            Op::GetInteger => "fmi2GetInteger",
            Op::SetInteger => "fmi2SetInteger",
            Op::GetBoolean => "fmi2GetBoolean",
            Op::SetBoolean => "fmi2SetBoolean",
            Op::SetString => "fmi2SetString",
            Op::EnterEventMode => "fmi2EnterEventMode",
            Op::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Op::NewDiscreteStates => "fmi2NewDiscreteStates",
            Op::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Op::SetTime => "fmi2SetTime",
            Op::SetContinuousStates => "fmi2SetContinuousStates",
            Op::GetDerivatives => "fmi2GetDerivatives",
            Op::GetEventIndicators => "fmi2GetEventIndicators",
            Op::GetContinuousStates => "fmi2GetContinuousStates",
            Op::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            Op::SaveState => "fmi2GetFMUstate",
            Op::RestoreSavedState => "fmi2SetFMUstate",
            Op::SerializeState => "fmi2SerializeFMUstate",
            Op::RestoreSerialized => "fmi2DeSerializeFMUstate",
            Op::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
        }
    }
}

/// The static name of an FMI 2.0 function received as text (a `CallError` names its
/// function as `&'static str`); an unknown name reads as `"fmi2 (unknown function)"`.
pub fn function_name(name: &str) -> &'static str {
    FMI2_CS_FUNCTIONS
        .iter()
        .chain(FMI2_ME_FUNCTIONS.iter())
        .find(|f| **f == name)
        .copied()
        .unwrap_or("fmi2 (unknown function)")
}

/// The frames of a batch, in order; a length that overruns the batch is malformed and
/// ends it.
pub fn frames(batch: &[u8]) -> impl Iterator<Item = Result<&[u8], Malformed>> {
    let mut d = Dec::new(batch);
    std::iter::from_fn(move || {
        if d.at == d.b.len() {
            return None;
        }
        let frame = d.u32().and_then(|n| d.take(n as usize));
        if frame.is_err() {
            d.at = d.b.len();
        }
        Some(frame)
    })
}

/// How a reply begins.
pub const REPLY_OK: u8 = 0;
/// An FMI call failed: a [`CallError`] follows.
pub const REPLY_CALL_ERROR: u8 = 1;
/// The request could not be served (the FMU did not load, a malformed request): text.
pub const REPLY_FAILED: u8 = 2;

/// Appends fields to a frame being built.
pub struct Enc<'a>(pub &'a mut Vec<u8>);

impl Enc<'_> {
    /// Starts a frame in `buf` (cleared): room for the length, then the first byte.
    pub fn frame(buf: &mut Vec<u8>, kind: u8) -> Enc<'_> {
        buf.clear();
        buf.extend_from_slice(&[0, 0, 0, 0, kind]);
        Enc(buf)
    }
    /// Writes the length into the frame's first four bytes.
    pub fn finish(self) {
        let n = u32::try_from(self.0.len() - 4).unwrap_or(u32::MAX);
        self.0[..4].copy_from_slice(&n.to_le_bytes());
    }
    pub fn u8(&mut self, x: u8) -> &mut Self {
        self.0.push(x);
        self
    }
    pub fn bool(&mut self, x: bool) -> &mut Self {
        self.u8(u8::from(x))
    }
    pub fn u32(&mut self, x: u32) -> &mut Self {
        self.0.extend_from_slice(&x.to_le_bytes());
        self
    }
    pub fn i32(&mut self, x: i32) -> &mut Self {
        self.0.extend_from_slice(&x.to_le_bytes());
        self
    }
    pub fn f64(&mut self, x: f64) -> &mut Self {
        self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        self
    }
    pub fn opt_f64(&mut self, x: Option<f64>) -> &mut Self {
        self.bool(x.is_some()).f64(x.unwrap_or(0.0))
    }
    fn len(&mut self, n: usize) -> &mut Self {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX))
    }
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.len(b.len());
        self.0.extend_from_slice(b);
        self
    }
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }
    pub fn u32s(&mut self, x: &[u32]) -> &mut Self {
        self.len(x.len());
        x.iter().for_each(|&v| {
            self.u32(v);
        });
        self
    }
    pub fn i32s(&mut self, x: &[i32]) -> &mut Self {
        self.len(x.len());
        x.iter().for_each(|&v| {
            self.i32(v);
        });
        self
    }
    pub fn f64s(&mut self, x: &[f64]) -> &mut Self {
        self.len(x.len());
        x.iter().for_each(|&v| {
            self.f64(v);
        });
        self
    }
    pub fn bools(&mut self, x: &[bool]) -> &mut Self {
        self.len(x.len());
        x.iter().for_each(|&v| {
            self.bool(v);
        });
        self
    }
    pub fn log(&mut self, m: &LogMessage) -> &mut Self {
        self.str(&m.instance)
            .i32(m.status.0)
            .str(&m.category)
            .str(&m.message)
    }
    pub fn call_error(&mut self, e: &CallError) -> &mut Self {
        self.str(e.function).i32(e.status.0).opt_f64(e.time);
        self.len(e.messages.len());
        for m in &e.messages {
            self.log(m);
        }
        self
    }
}

/// A malformed frame: the other side is not speaking this protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct Malformed(pub String);

/// Reads the fields of a received frame in order.
pub struct Dec<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Dec<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| Malformed(format!("a frame of {} bytes ends early", self.b.len())))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], Malformed> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub fn u8(&mut self) -> Result<u8, Malformed> {
        Ok(self.take(1)?[0])
    }
    pub fn bool(&mut self) -> Result<bool, Malformed> {
        Ok(self.u8()? != 0)
    }
    pub fn u32(&mut self) -> Result<u32, Malformed> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn i32(&mut self) -> Result<i32, Malformed> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, Malformed> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }
    pub fn opt_f64(&mut self) -> Result<Option<f64>, Malformed> {
        let some = self.bool()?;
        let x = self.f64()?;
        Ok(some.then_some(x))
    }
    /// A length, checked against what remains of the frame (`size` bytes per element).
    fn len(&mut self, size: usize) -> Result<usize, Malformed> {
        let n = self.u32()? as usize;
        if n.saturating_mul(size) > self.b.len() - self.at {
            return Err(Malformed(format!("a length of {n} exceeds the frame")));
        }
        Ok(n)
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], Malformed> {
        let n = self.len(1)?;
        self.take(n)
    }
    pub fn str(&mut self) -> Result<String, Malformed> {
        Ok(String::from_utf8_lossy(self.bytes()?).into_owned())
    }
    pub fn u32s(&mut self) -> Result<Vec<u32>, Malformed> {
        let n = self.len(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    pub fn i32s(&mut self) -> Result<Vec<i32>, Malformed> {
        let n = self.len(4)?;
        (0..n).map(|_| self.i32()).collect()
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, Malformed> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// Reals into a caller's buffer, which must have exactly as many elements.
    pub fn f64s_into(&mut self, out: &mut [f64]) -> Result<(), Malformed> {
        let n = self.len(8)?;
        if n != out.len() {
            return Err(Malformed(format!("{n} values for {} asked", out.len())));
        }
        for x in out.iter_mut() {
            *x = self.f64()?;
        }
        Ok(())
    }
    pub fn bools(&mut self) -> Result<Vec<bool>, Malformed> {
        let n = self.len(1)?;
        (0..n).map(|_| self.bool()).collect()
    }
    pub fn log(&mut self) -> Result<LogMessage, Malformed> {
        Ok(LogMessage {
            instance: self.str()?,
            status: fmi2Status(self.i32()?),
            category: self.str()?,
            message: self.str()?,
        })
    }
    pub fn call_error(&mut self, instance: &str) -> Result<CallError, Malformed> {
        let function = function_name(&self.str()?);
        let status = fmi2Status(self.i32()?);
        let time = self.opt_f64()?;
        let n = self.len(1)?;
        let messages = (0..n).map(|_| self.log()).collect::<Result<_, _>>()?;
        Ok(CallError {
            instance: instance.to_string(),
            function,
            status,
            time,
            messages,
            crash: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_read_back_as_written_and_short_frames_are_malformed() {
        let mut buf = Vec::new();
        let mut e = Enc::frame(&mut buf, FRAME_REPLY);
        e.u8(7)
            .f64(-0.1)
            .opt_f64(None)
            .opt_f64(Some(f64::from_bits(0x7ff8_0000_0000_0001)))
            .str("x²")
            .u32s(&[1, 2])
            .i32s(&[-3])
            .bools(&[true, false]);
        e.finish();
        assert_eq!(
            u32::from_le_bytes(buf[..4].try_into().unwrap()) as usize,
            buf.len() - 4
        );
        let mut d = Dec::new(&buf[4..]);
        assert_eq!(d.u8().unwrap(), FRAME_REPLY);
        assert_eq!(d.u8().unwrap(), 7);
        assert_eq!(d.f64().unwrap().to_bits(), (-0.1f64).to_bits());
        assert_eq!(d.opt_f64().unwrap(), None);
        assert_eq!(
            d.opt_f64().unwrap().unwrap().to_bits(),
            0x7ff8_0000_0000_0001
        );
        assert_eq!(d.str().unwrap(), "x²");
        assert_eq!(d.u32s().unwrap(), vec![1, 2]);
        assert_eq!(d.i32s().unwrap(), vec![-3]);
        assert_eq!(d.bools().unwrap(), vec![true, false]);
        assert!(d.u8().is_err(), "reading past the end is an error");
        let mut huge = Dec::new(&[0xff, 0xff, 0xff, 0x7f, 1]);
        assert!(huge.f64s().is_err(), "a length beyond the frame is refused");
    }

    #[test]
    fn a_batch_splits_into_its_frames_and_an_overrunning_length_is_malformed() {
        let mut batch = Vec::new();
        for kind in [3u8, 4] {
            let mut frame = Vec::new();
            let mut e = Enc::frame(&mut frame, kind);
            e.f64(1.5);
            e.finish();
            batch.extend_from_slice(&frame);
        }
        let got: Vec<_> = frames(&batch).collect::<Result<_, _>>().unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!((got[0][0], got[1][0], got[1].len()), (3, 4, 9));
        batch.extend_from_slice(&[200, 0, 0, 0, 1]);
        let all: Vec<_> = frames(&batch).collect();
        assert_eq!(all.len(), 3, "the malformed frame ends the batch");
        assert!(all[2].is_err(), "{:?}", all[2]);
    }

    #[test]
    fn every_op_round_trips_through_its_byte_and_names_an_fmi_function() {
        for op in Op::ALL {
            assert_eq!(Op::from_u8(op as u8), Some(op));
            assert_eq!(function_name(op.function()), op.function(), "{op:?}");
        }
        assert_eq!(Op::from_u8(0), None);
        assert_eq!(Op::from_u8(200), None);
    }
}
