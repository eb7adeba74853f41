//! fmi2GetFMUstate and its companions. A state handle is a boxed
//! [`Handle`] registered in [`fmustate`], so a pointer is looked up before it is
//! dereferenced, and an instance's handles are freed with it.

use super::{guarded, guid, slice, slice_mut, write, Exported};
use crate::fmustate::{self, Handle};
use crate::instance::Instance;
use crate::states::Call;
use fmi_raw::fmi2::*;

/// Looks a handle up in the registry before dereferencing it.
///
/// # Safety
/// No other reference to the handle at `p` is live during `'a` (the master calls
/// an instance from one thread at a time).
unsafe fn handle<'a, M: Exported>(p: fmi2FMUstate, call: Call) -> Result<&'a mut Handle<M>, String> {
    if p.is_null() || !fmustate::is_live(p as usize) {
        return Err(format!("{}: FMUstate {p:?} is not a live FMU state of this FMU", call.name()));
    }
    // SAFETY: registered, so it is a live Box<Handle<_>> of this library; the GUID
    // check below tells the FMU types of this library apart.
    let h = unsafe { &mut *(p as *mut Handle<M>) };
    if h.guid != guid::<M>() {
        return Err(format!("{}: FMUstate belongs to the FMU with GUID {}", call.name(), h.guid));
    }
    Ok(h)
}

/// Stores `snapshot` in the handle at `*state`, or in a new handle owned by `c`
/// whose pointer is written to `*state`.
///
/// # Safety
/// `state` is non-null and valid for a read and a write of an `fmi2FMUstate`.
unsafe fn store<M: Exported>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
    snapshot: crate::instance::Snapshot<M>,
    call: Call,
) -> Result<(), String> {
    // SAFETY: non-null and readable (this function's contract).
    let existing = unsafe { *state };
    if existing.is_null() {
        let p = Box::into_raw(Box::new(Handle { guid: guid::<M>(), snapshot }));
        fmustate::register(p as usize, c as usize);
        // SAFETY: non-null and writable (this function's contract).
        unsafe { write(state, p as fmi2FMUstate, call, "FMUstate") }
    } else {
        // SAFETY: the master holds no reference into its state while calling us.
        unsafe { handle::<M>(existing, call) }?.snapshot = snapshot;
        Ok(())
    }
}

/// # Safety
/// `c` is null or a live instance; `state` is null or points to a readable and
/// writable `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: Exported>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let call = Call::GetFMUstate;
    let body = |inst: &mut Instance<M>| {
        if state.is_null() {
            return Err(format!("{}: FMUstate is NULL", call.name()));
        }
        // SAFETY: non-null (checked), readable and writable (the contract).
        unsafe { store(c, state, inst.snapshot(), call) }?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn set_fmu_state<M: Exported>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let call = Call::SetFMUstate;
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `handle` checks `state` against the registry; the master holds no
        // reference into it while calling us.
        let h = unsafe { handle::<M>(state, call) }?;
        inst.restore(&h.snapshot)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `state` is null or points to a readable and
/// writable `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Exported>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let call = Call::FreeFMUstate;
    let body = |_: &mut Instance<M>| {
        if state.is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        // SAFETY: non-null (checked) and readable (the contract).
        let p = unsafe { *state };
        // The standard: a NULL FMUstate is ignored.
        if p.is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        // SAFETY: checked against the registry; no other reference is live.
        unsafe { handle::<M>(p, call) }?;
        fmustate::unregister(p as usize);
        // SAFETY: registered until now, so a live Box<Handle<M>> from `store`, freed
        // once (it is no longer registered).
        drop(unsafe { Box::from_raw(p as *mut Handle<M>) });
        // SAFETY: non-null (checked) and writable (the contract).
        unsafe { write(state, std::ptr::null_mut(), call, "FMUstate") }?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `size` is null or writable.
pub unsafe fn serialized_fmu_state_size<M: Exported>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let call = Call::SerializedFMUstateSize;
    let body = |_: &mut Instance<M>| {
        if size.is_null() {
            return Err(format!("{}: size is NULL", call.name()));
        }
        // SAFETY: checked against the registry; no other reference is live.
        let h = unsafe { handle::<M>(state, call) }?;
        let n = fmustate::serialize(guid::<M>(), &h.snapshot)?.len();
        // SAFETY: `size` is non-null (checked) and writable (the contract).
        unsafe { write(size, n, call, "size") }?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `bytes` is null or points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Exported>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let call = Call::SerializeFMUstate;
    let body = |_: &mut Instance<M>| {
        // SAFETY: checked against the registry; no other reference is live.
        let h = unsafe { handle::<M>(state, call) }?;
        let data = fmustate::serialize(guid::<M>(), &h.snapshot)?;
        if size < data.len() {
            return Err(format!("{}: size = {size} bytes, but the state needs {}", call.name(), data.len()));
        }
        // SAFETY: `bytes` is null or has `size` >= data.len() writable bytes (the
        // contract and the check above).
        let out = unsafe { slice_mut(bytes as *mut u8, data.len(), call, "serializedState") }?;
        out.copy_from_slice(&data);
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `bytes` is null or points to `size` bytes;
/// `state` is null or points to a readable and writable `fmi2FMUstate`.
pub unsafe fn deserialize_fmu_state<M: Exported>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let call = Call::DeSerializeFMUstate;
    let body = |_: &mut Instance<M>| {
        if state.is_null() {
            return Err(format!("{}: FMUstate is NULL", call.name()));
        }
        // SAFETY: `bytes` is null or has `size` readable bytes (the contract).
        let data = unsafe { slice(bytes as *const u8, size, call, "serializedState") }?;
        let snapshot = fmustate::deserialize::<M>(guid::<M>(), data).map_err(|e| format!("{}: {e}", call.name()))?;
        // SAFETY: non-null (checked), readable and writable (the contract).
        unsafe { store(c, state, snapshot, call) }?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}
