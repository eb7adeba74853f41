//! FMU states: fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate and the
//! serialization functions, and the handle they pass around.

use crate::{fmi2FMUstate, Fmu, Instance, Status, OK};
use std::ffi::c_char;

impl Instance {
    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> (Status, FmuState) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance and a writable state pointer.
        let s = unsafe { (self.fmu.f.get_fmu_state)(self.c, &mut st) };
        (s, FmuState { fmu: self.fmu, p: st })
    }

    /// fmi2GetFMUstate into an existing state (overwriting it).
    pub fn get_state_into(&self, st: &mut FmuState) -> Status {
        // SAFETY: a live instance and a writable state pointer.
        unsafe { (self.fmu.f.get_fmu_state)(self.c, &mut st.p) }
    }

    pub fn set_state(&self, st: &FmuState) -> Status {
        // SAFETY: a live instance; the FMU checks the state pointer.
        unsafe { (self.fmu.f.set_fmu_state)(self.c, st.p) }
    }

    /// fmi2FreeFMUstate through this instance.
    pub fn free_state(&self, st: &mut FmuState) -> Status {
        // SAFETY: a live instance and a writable state pointer.
        unsafe { (self.fmu.f.free_fmu_state)(self.c, &mut st.p) }
    }

    /// fmi2FreeFMUstate with `*state == NULL` or `state == NULL`.
    pub fn free_state_null(&self, outer_null: bool) -> Status {
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        let pp: *mut fmi2FMUstate = if outer_null { std::ptr::null_mut() } else { &mut p };
        // SAFETY: NULL or a writable pointer to NULL.
        unsafe { (self.fmu.f.free_fmu_state)(self.c, pp) }
    }

    pub fn serialized_size(&self, st: &FmuState) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: a live instance and a writable size.
        let s = unsafe { (self.fmu.f.serialized_fmu_state_size)(self.c, st.p, &mut n) };
        (s, n)
    }

    /// fmi2SerializedFMUstateSize then fmi2SerializeFMUstate.
    pub fn serialize(&self, st: &FmuState) -> (Status, Vec<u8>) {
        let (s, n) = self.serialized_size(st);
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; n];
        // SAFETY: `buf` has `n` writable bytes.
        let s = unsafe { (self.fmu.f.serialize_fmu_state)(self.c, st.p, buf.as_mut_ptr() as *mut c_char, n) };
        (s, buf)
    }

    /// fmi2SerializeFMUstate into a buffer of `size` bytes (possibly too small).
    pub fn serialize_into(&self, st: &FmuState, buf: &mut [u8]) -> Status {
        // SAFETY: `buf` has `len` writable bytes (NULL when empty is not passed: a
        // dangling but aligned pointer with size 0 is never written).
        unsafe { (self.fmu.f.serialize_fmu_state)(self.c, st.p, buf.as_mut_ptr() as *mut c_char, buf.len()) }
    }

    /// fmi2DeSerializeFMUstate into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (Status, FmuState) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` has `len` readable bytes; `st` is writable.
        let s = unsafe {
            (self.fmu.f.de_serialize_fmu_state)(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut st)
        };
        (s, FmuState { fmu: self.fmu, p: st })
    }
}

/// An `fmi2FMUstate` handle. Not freed automatically: the standard frees it
/// through an instance (fmi2FreeFMUstate), which [`FmuState::free_with`] does.
pub struct FmuState {
    pub fmu: &'static Fmu,
    pub p: fmi2FMUstate,
}

impl FmuState {
    pub fn null(fmu: &'static Fmu) -> FmuState {
        FmuState { fmu, p: std::ptr::null_mut() }
    }

    pub fn is_null(&self) -> bool {
        self.p.is_null()
    }

    /// Frees the state through `inst` and asserts it was freed.
    pub fn free_with(mut self, inst: &Instance) {
        if !self.p.is_null() {
            assert_eq!(inst.free_state(&mut self), OK, "fmi2FreeFMUstate: {}", inst.last());
            assert!(self.p.is_null(), "fmi2FreeFMUstate did not set the state to NULL");
        }
    }
}

// SAFETY: the handle is an opaque pointer the FMU owns; the FMU's states are not
// tied to a thread.
unsafe impl Send for FmuState {}
