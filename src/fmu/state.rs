//! FMU states (`fmi2FMUstate`, `fmi3FMUState`): a complete copy of an instance's
//! dynamic state, and its self-describing serialized form.

use super::instance::Mode;

/// An FMU state: a complete copy of an instance's dynamic state.
pub struct SavedState {
    pub guid: String,
    pub mode: Mode,
    pub time: f64,
    pub last_successful_time: f64,
    pub terminated: bool,
    pub backend: Vec<u8>,
}

/// The serialized form starts with this header: magic, format version, and the length
/// of the whole serialization (header included), all checked before anything else.
const STATE_MAGIC: &[u8; 8] = b"SPNDLFMS";
const STATE_VERSION: u32 = 2;
const HEADER_LEN: usize = 8 + 4 + 8;

impl SavedState {
    /// Self-describing bytes: the header, then the GUID, mode, times (bit patterns) and
    /// backend bytes, each length-prefixed.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut body = Vec::with_capacity(64 + self.backend.len());
        body.extend_from_slice(&(self.guid.len() as u64).to_le_bytes());
        body.extend_from_slice(self.guid.as_bytes());
        body.push(self.mode.code());
        body.extend_from_slice(&self.time.to_bits().to_le_bytes());
        body.extend_from_slice(&self.last_successful_time.to_bits().to_le_bytes());
        body.push(u8::from(self.terminated));
        body.extend_from_slice(&(self.backend.len() as u64).to_le_bytes());
        body.extend_from_slice(&self.backend);
        let mut b = Vec::with_capacity(HEADER_LEN + body.len());
        b.extend_from_slice(STATE_MAGIC);
        b.extend_from_slice(&STATE_VERSION.to_le_bytes());
        b.extend_from_slice(&((HEADER_LEN + body.len()) as u64).to_le_bytes());
        b.extend_from_slice(&body);
        b
    }

    /// Reads [`SavedState::to_bytes`]'s form back. Every length is checked against the
    /// bytes actually given before it is used, so a truncated, padded or garbage buffer
    /// is an error (never an allocation of a size it claims).
    pub fn from_bytes(b: &[u8]) -> Result<Self, String> {
        check_header(b)?;
        let bad = |what: &str| format!("the serialized FMU state is damaged ({what})");
        let mut p = HEADER_LEN;
        let mut take = |n: usize, what: &str| -> Result<&[u8], String> {
            let end = p.checked_add(n).ok_or_else(|| bad(what))?;
            let s = b.get(p..end).ok_or_else(|| bad(what))?;
            p = end;
            Ok(s)
        };
        let u64_of = |s: &[u8]| u64::from_le_bytes(s.try_into().expect("8 bytes"));
        let len_of = |s: &[u8]| usize::try_from(u64_of(s)).map_err(|_| bad("a length"));
        let glen = len_of(take(8, "GUID length")?)?;
        let guid = String::from_utf8(take(glen, "GUID")?.to_vec()).map_err(|_| bad("GUID"))?;
        let mode = Mode::from_code(take(1, "mode")?[0]).ok_or_else(|| bad("mode"))?;
        let time = f64::from_bits(u64_of(take(8, "time")?));
        let last_successful_time = f64::from_bits(u64_of(take(8, "time")?));
        let terminated = take(1, "flag")?[0] != 0;
        let blen = len_of(take(8, "model state length")?)?;
        let backend = take(blen, "model state")?.to_vec();
        if p != b.len() {
            return Err(bad("bytes after the end"));
        }
        Ok(Self {
            guid,
            mode,
            time,
            last_successful_time,
            terminated,
            backend,
        })
    }
}

/// The header of a serialized state: this library's magic and version, and a length
/// equal to the buffer's.
fn check_header(b: &[u8]) -> Result<(), String> {
    let (Some(magic), Some(version), Some(length)) =
        (b.get(..8), b.get(8..12), b.get(12..HEADER_LEN))
    else {
        return Err(format!(
            "{} bytes are too few for a serialized FMU state of this FMU",
            b.len()
        ));
    };
    if magic != STATE_MAGIC {
        return Err("the bytes are not a serialized FMU state of this FMU".to_string());
    }
    let version = u32::from_le_bytes(version.try_into().expect("4 bytes"));
    if version != STATE_VERSION {
        return Err(format!(
            "the serialized FMU state has format version {version}; this FMU reads version {STATE_VERSION}"
        ));
    }
    let length = u64::from_le_bytes(length.try_into().expect("8 bytes"));
    if length != b.len() as u64 {
        return Err(format!(
            "the serialized FMU state says it has {length} bytes but {} were given (truncated or padded)",
            b.len()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> SavedState {
        SavedState {
            guid: "{guid}".into(),
            mode: Mode::from_code(0).expect("a mode"),
            time: 0.25,
            last_successful_time: 0.2,
            terminated: false,
            backend: vec![1, 2, 3, 4, 5],
        }
    }

    #[test]
    fn a_state_survives_its_bytes() {
        let b = state().to_bytes();
        let s = SavedState::from_bytes(&b).unwrap();
        assert_eq!(s.to_bytes(), b);
        assert_eq!(
            (s.guid.as_str(), s.time, s.backend.len()),
            ("{guid}", 0.25, 5)
        );
    }

    /// Why `b` is refused.
    fn refusal(b: &[u8]) -> String {
        SavedState::from_bytes(b).err().expect("refused")
    }

    #[test]
    fn truncated_padded_and_garbage_bytes_are_refused() {
        let b = state().to_bytes();
        for n in 0..b.len() {
            assert!(SavedState::from_bytes(&b[..n]).is_err(), "cut at {n}");
        }
        let mut padded = b.clone();
        padded.push(0);
        assert!(refusal(&padded).contains("truncated or padded"));
        let mut other_version = b.clone();
        other_version[8] = 9;
        assert!(refusal(&other_version).contains("version 9"));
        // A header that matches but an inner length that points past the end.
        let mut long_guid = b.clone();
        long_guid[HEADER_LEN..HEADER_LEN + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(refusal(&long_guid).contains("damaged"));
        let garbage: Vec<u8> = (0..200u32).map(|i| (i * 37 % 251) as u8).collect();
        assert!(SavedState::from_bytes(&garbage).is_err());
    }
}
