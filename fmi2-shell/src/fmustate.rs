//! FMU states: the in-memory handles of fmi2GetFMUstate and the serialized bytes.
//!
//! Serialized layout (all integers little-endian):
//! `b"FMI2SHST"` · format version (u32) · GUID length (u32) · GUID · payload
//! length (u64) · payload (postcard of [`Snapshot`]) · CRC-32 of everything before it.

use crate::instance::Snapshot;
use crate::model::{Model, Values};
use crate::states::State;
use std::collections::BTreeMap;
use std::sync::Mutex;

const MAGIC: &[u8; 8] = b"FMI2SHST";
/// Bump when [`Snapshot`] or a model's saved fields change meaning.
pub const FORMAT_VERSION: u32 = 3;

/// The live FMU-state handles of this library, each with the address of the
/// instance that made it. fmi2SetFMUstate and fmi2FreeFMUstate look a pointer
/// up here before touching it, so that a stale or foreign pointer is an error,
/// not undefined behaviour; fmi2FreeInstance frees the handles its instance
/// made and the master did not free (FMI 2.0 §2.1.5: it frees all memory the
/// instance allocated).
static LIVE: Mutex<BTreeMap<usize, usize>> = Mutex::new(BTreeMap::new());

/// The handle behind an `fmi2FMUstate`: the snapshot and the GUID it belongs to.
pub struct Handle<M: Model> {
    pub guid: &'static str,
    pub snapshot: Snapshot<M>,
}

pub fn register(ptr: usize, owner: usize) {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).insert(ptr, owner);
}

pub fn is_live(ptr: usize) -> bool {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).contains_key(&ptr)
}

pub fn unregister(ptr: usize) -> bool {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).remove(&ptr).is_some()
}

/// Unregisters and returns the handles `owner` made.
pub fn take_owned_by(owner: usize) -> Vec<usize> {
    let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    let owned: Vec<usize> = live.iter().filter(|(_, o)| **o == owner).map(|(p, _)| *p).collect();
    for p in &owned {
        live.remove(p);
    }
    owned
}

pub fn serialize<M: Model>(guid: &str, s: &Snapshot<M>) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(s).map_err(|e| format!("cannot serialize the FMU state: {e}"))?;
    let mut out = Vec::with_capacity(payload.len() + guid.len() + 32);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

fn take<'a>(bytes: &mut &'a [u8], n: usize, what: &str) -> Result<&'a [u8], String> {
    if bytes.len() < n {
        return Err(format!("the serialized FMU state is truncated (in its {what})"));
    }
    let (head, tail) = bytes.split_at(n);
    *bytes = tail;
    Ok(head)
}

pub fn deserialize<M: Model>(guid: &str, bytes: &[u8]) -> Result<Snapshot<M>, String> {
    if bytes.len() < MAGIC.len() + 4 + 4 + 8 + 4 {
        return Err(format!("the serialized FMU state is truncated ({} bytes)", bytes.len()));
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let mut rest = body;
    if take(&mut rest, 8, "header")? != MAGIC {
        return Err("the bytes are not a serialized FMU state of this shell (bad magic)".into());
    }
    let version = u32::from_le_bytes(take(&mut rest, 4, "version")?.try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(format!(
            "the serialized FMU state has format version {version}, this FMU reads version {FORMAT_VERSION}"
        ));
    }
    let expected = u32::from_le_bytes(crc.try_into().unwrap());
    if crc32fast::hash(body) != expected {
        return Err("the serialized FMU state is corrupt (checksum mismatch)".into());
    }
    let glen = u32::from_le_bytes(take(&mut rest, 4, "GUID length")?.try_into().unwrap()) as usize;
    let their_guid = take(&mut rest, glen, "GUID")?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "the serialized FMU state belongs to the FMU with GUID {}, not {guid}",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let plen = u64::from_le_bytes(take(&mut rest, 8, "payload length")?.try_into().unwrap());
    if plen != rest.len() as u64 {
        return Err(format!(
            "the serialized FMU state is truncated (payload of {} bytes, {} expected)",
            rest.len(),
            plen
        ));
    }
    let mut s: Snapshot<M> =
        postcard::from_bytes(rest).map_err(|e| format!("the serialized FMU state does not decode: {e}"))?;
    check_shape::<M>(&s)?;
    s.validate()?;
    Ok(s)
}

/// A decoded snapshot must fit this FMU's table, whatever the bytes said.
fn check_shape<M: Model>(s: &Snapshot<M>) -> Result<(), String> {
    let fresh = Values::from_start(M::info());
    let v = &s.values;
    if v.real.len() != fresh.real.len()
        || v.integer.len() != fresh.integer.len()
        || v.boolean.len() != fresh.boolean.len()
        || v.string.len() != fresh.string.len()
        || v.set_after_init.len() != fresh.set_after_init.len()
    {
        return Err("the serialized FMU state does not fit this FMU's variables".into());
    }
    if matches!(s.state, State::StepInProgress | State::Fatal) {
        return Err(format!("the serialized FMU state is in state {:?}, which cannot be restored", s.state));
    }
    if matches!(s.state, State::StepComplete | State::StepFailed | State::StepCanceled | State::Terminated)
        && s.model.is_none()
    {
        return Err("the serialized FMU state has no model data".into());
    }
    Ok(())
}
