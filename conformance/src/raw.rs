//! Calls with raw pointers (NULL arrays, mismatched counts, arbitrary state
//! handles), for the misuse tests.

use crate::{fmi2FMUstate, CallbackFunctions, Fmu, Instance, Status};
use std::ffi::{c_char, c_int};

impl Instance {
    /// fmi2Get/SetXXX with raw pointers (NULL arrays, mismatched counts).
    ///
    /// # Safety
    /// Non-null pointers must point to `nvr` elements of the function's type.
    pub unsafe fn get_real_raw(&self, vr: *const u32, nvr: usize, value: *mut f64) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.get_real)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_real_raw(&self, vr: *const u32, nvr: usize, value: *const f64) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.set_real)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_integer_raw(&self, vr: *const u32, nvr: usize, value: *mut i32) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.get_integer)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_integer_raw(&self, vr: *const u32, nvr: usize, value: *const i32) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.set_integer)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_boolean_raw(&self, vr: *const u32, nvr: usize, value: *mut i32) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.get_boolean)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_boolean_raw(&self, vr: *const u32, nvr: usize, value: *const i32) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.set_boolean)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_string_raw(&self, vr: *const u32, nvr: usize, value: *mut *const c_char) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.get_string)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`]; each string non-null and NUL-terminated or NULL.
    pub unsafe fn set_string_raw(&self, vr: *const u32, nvr: usize, value: *const *const c_char) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.set_string)(self.c, vr, nvr, value) }
    }

    /// fmi2SetFMUstate with an arbitrary pointer.
    ///
    /// # Safety
    /// The FMU may dereference `p`; pass a pointer to readable memory or one the
    /// FMU is documented to check.
    pub unsafe fn set_state_raw(&self, p: fmi2FMUstate) -> Status {
        // SAFETY: the pointers meet this method's contract, which is the C
        // function's; `self.c` is a live instance.
        unsafe { (self.fmu.f.set_fmu_state)(self.c, p) }
    }
}

/// fmi2Instantiate with raw pointers, for the NULL-argument cases. Frees the
/// instance if one was returned, and reports whether it was.
///
/// # Safety
/// Each pointer is NULL or valid for the call (strings NUL-terminated, callbacks
/// readable).
pub unsafe fn instantiate_raw(
    fmu: &Fmu,
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    callbacks: *const CallbackFunctions,
) -> bool {
    // SAFETY: the pointers meet this function's contract, which is fmi2Instantiate's.
    let c = unsafe { (fmu.f.instantiate)(name, fmu_type, guid, resource_location, callbacks, 0, 0) };
    if c.is_null() {
        false
    } else {
        // SAFETY: a live instance, freed once.
        unsafe { (fmu.f.free_instance)(c) };
        true
    }
}
