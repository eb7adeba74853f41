//! Calls with raw pointers (NULL arrays, mismatched counts, arbitrary state
//! handles), for the misuse tests.

use crate::{fmi2FMUstate, CallbackFunctions, Fmu, Instance, Status};
use std::ffi::{c_char, c_int};

/// fmi2Get/SetXXX with raw pointers (NULL arrays, mismatched counts): one method
/// per function, `<field>_raw`, calling the table's `<field>`.
macro_rules! raw_get_set {
    ($($method:ident => $field:ident($value:ty);)*) => {$(
        /// # Safety
        /// Non-null pointers must point to `nvr` elements of the function's type
        /// (for strings set: each NULL or NUL-terminated).
        pub unsafe fn $method(&self, vr: *const u32, nvr: usize, value: $value) -> Status {
            // SAFETY: the pointers meet this method's contract, which is the C
            // function's; `self.c` is a live instance.
            unsafe { (self.fmu.f.$field)(self.c, vr, nvr, value) }
        }
    )*};
}

impl Instance {
    raw_get_set! {
        get_real_raw => get_real(*mut f64);
        set_real_raw => set_real(*const f64);
        get_integer_raw => get_integer(*mut i32);
        set_integer_raw => set_integer(*const i32);
        get_boolean_raw => get_boolean(*mut i32);
        set_boolean_raw => set_boolean(*const i32);
        get_string_raw => get_string(*mut *const c_char);
        set_string_raw => set_string(*const *const c_char);
    }

    /// fmi2SetFMUstate with an arbitrary pointer.
    ///
    /// # Safety
    /// The FMU may dereference `p`; pass a pointer to readable memory or one the
    /// FMU is documented to check.
    pub unsafe fn set_state_raw(&self, p: fmi2FMUstate) -> Status {
        // SAFETY: `p` meets this method's contract; `self.c` is a live instance.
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
