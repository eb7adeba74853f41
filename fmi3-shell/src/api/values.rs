//! fmi3Get/Set of Float64, Int32, Int64 (enumerations), Boolean and String.
//!
//! Every variable of these FMUs is a scalar, so `nValues` must equal
//! `nValueReferences`. The values go through the FMI 2.0 shell's checked
//! get and set; what differs is the C layout (fmi3Boolean is one byte),
//! the independent variable `time`, and that FMI 3.0 reads enumerations as
//! Int64 and only true Int32 variables as Int32.

use super::{guarded, string, time_vr};
use crate::states::Call;
use fmi2_shell::instance::{CallResult, Instance};
use fmi2_shell::Model;
use fmi_raw::fmi2::fmi2Status;
use fmi_raw::fmi3::*;
use model_description::Kind;

/// The `n` elements at `p`; an error naming `what` if `p` is NULL and `n > 0`.
///
/// # Safety
/// `p` is null or points to `n` elements valid and unwritten for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize, call: Call, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{}: {what} is NULL but nValueReferences = {n}", call.name()));
    }
    // SAFETY: non-null, and by the contract `n` valid elements during `'a`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// As [`slice`], for an array the call writes.
///
/// # Safety
/// `p` is null or points to `n` writable elements nothing else accesses for `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, call: Call, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{}: {what} is NULL but nValueReferences = {n}", call.name()));
    }
    // SAFETY: non-null, and by the contract `n` writable, unaliased elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn scalars(call: Call, nvr: usize, n_values: usize) -> Result<(), String> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(format!(
            "{}: nValues = {n_values}, but nValueReferences = {nvr} and every variable of this FMU is a scalar",
            call.name()
        ))
    }
}

/// Int32 is for Integer variables, Int64 for enumerations: anything else of
/// the Integer family is refused here, with the function to use instead.
fn integer_family<M: Model>(call: Call, vrs: &[u32], enumeration: bool) -> Result<(), String> {
    for &vr in vrs {
        let Some(var) = M::info().by_vr(vr) else { continue };
        match (var.kind, enumeration) {
            (Kind::Enumeration { .. }, false) => {
                let other = if call.name().starts_with("fmi3Get") { "fmi3GetInt64" } else { "fmi3SetInt64" };
                return Err(format!(
                    "{}: {} (value reference {vr}) is an enumeration, accessed with {other}",
                    call.name(),
                    var.name
                ));
            }
            (Kind::Enumeration { .. }, true) | (_, false) => {}
            (_, true) => {
                return Err(format!(
                    "{}: {} (value reference {vr}) is not an enumeration; this FMU has Int64 variables only \
                     for enumerations",
                    call.name(),
                    var.name
                ))
            }
        }
    }
    Ok(())
}

/// The Int32 family's messages name the call the master made.
fn as_call(r: CallResult, fmi2_name: &str, call: Call) -> CallResult {
    r.map_err(|e| e.replace(fmi2_name, call.name()))
}

/// # Safety
/// `c` is null or a live instance; `vr` is null or holds `nvr` value
/// references, `value` is null or holds `n_values` writable doubles.
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
    n_values: usize,
) -> fmi3Status {
    let call = Call::GetFloat64;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, out) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice_mut(value, nvr, call, "values")?) };
        let time = time_vr::<M>();
        if !vrs.contains(&time) {
            return i.get_real(vrs, out);
        }
        for (&r, o) in vrs.iter().zip(out.iter_mut()) {
            if r == time {
                *o = i.s.time;
            } else {
                i.get_real(&[r], std::slice::from_mut(o))?;
            }
        }
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or hold `nvr` elements.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
    n_values: usize,
) -> fmi3Status {
    let call = Call::SetFloat64;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, xs) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice(value, nvr, call, "values")?) };
        let time = time_vr::<M>();
        if vrs.contains(&time) {
            return Err(format!(
                "{}: time (value reference {time}) is the independent variable and cannot be set",
                call.name()
            ));
        }
        i.set_real(vrs, xs)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` is null or holds `nvr` value
/// references, `value` is null or holds `n_values` writable elements.
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *mut i32,
    n_values: usize,
) -> fmi3Status {
    let call = Call::GetInt32;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, out) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice_mut(value, nvr, call, "values")?) };
        integer_family::<M>(call, vrs, false)?;
        i.get_integer(vrs, out)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or hold `nvr` elements.
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *const i32,
    n_values: usize,
) -> fmi3Status {
    let call = Call::SetInt32;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, xs) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice(value, nvr, call, "values")?) };
        integer_family::<M>(call, vrs, false)?;
        i.set_integer(vrs, xs)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` is null or holds `nvr` value
/// references, `value` is null or holds `n_values` writable elements.
pub unsafe fn get_int64<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *mut i64,
    n_values: usize,
) -> fmi3Status {
    let call = Call::GetInt64;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, out) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice_mut(value, nvr, call, "values")?) };
        integer_family::<M>(call, vrs, true)?;
        let mut narrow = vec![0i32; vrs.len()];
        let s = as_call(i.get_integer(vrs, &mut narrow), "fmi2GetInteger", call)?;
        for (o, n) in out.iter_mut().zip(narrow) {
            *o = i64::from(n);
        }
        Ok(s)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or hold `nvr` elements.
pub unsafe fn set_int64<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *const i64,
    n_values: usize,
) -> fmi3Status {
    let call = Call::SetInt64;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, xs) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice(value, nvr, call, "values")?) };
        integer_family::<M>(call, vrs, true)?;
        let mut narrow = Vec::with_capacity(xs.len());
        for (&r, &x) in vrs.iter().zip(xs) {
            let name = M::info().by_vr(r).map_or("?", |v| v.name);
            // An enumeration item is a 32-bit value in the table; a wider one names no item.
            narrow.push(i32::try_from(x).map_err(|_| {
                format!("{}: {name} = {x} is not an item of its enumeration (out of the 32-bit range)", call.name())
            })?);
        }
        as_call(i.set_integer(vrs, &narrow), "fmi2SetInteger", call)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` is null or holds `nvr` value
/// references, `value` is null or holds `n_values` writable bools.
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *mut bool,
    n_values: usize,
) -> fmi3Status {
    let call = Call::GetBoolean;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, out) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice_mut(value, nvr, call, "values")?) };
        i.get_boolean(vrs, out)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or hold `nvr` elements.
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *const bool,
    n_values: usize,
) -> fmi3Status {
    let call = Call::SetBoolean;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // Read as bytes: a C master may pass any non-zero byte for true, which
        // would not be a valid Rust `bool`.
        // SAFETY: as this function's contract; bool and u8 have one layout.
        let (vrs, bytes) =
            unsafe { (slice(vr, nvr, call, "valueReferences")?, slice(value as *const u8, nvr, call, "values")?) };
        let xs: Vec<bool> = bytes.iter().map(|&b| b != 0).collect();
        i.set_boolean(vrs, &xs)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// The strings stay valid until the next fmi3GetString on this instance.
///
/// # Safety
/// `c` is null or a live instance; `vr` is null or holds `nvr` value
/// references, `value` is null or holds `n_values` writable pointers.
pub unsafe fn get_string<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    let call = Call::GetString;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, out) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice_mut(value, nvr, call, "values")?) };
        for (o, s) in out.iter_mut().zip(i.get_string(vrs)?) {
            *o = s.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or hold `nvr`
/// elements, each string null or NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: fmi3Instance,
    vr: *const u32,
    nvr: usize,
    value: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    let call = Call::SetString;
    let body = |i: &mut Instance<M>| {
        scalars(call, nvr, n_values)?;
        // SAFETY: as this function's contract.
        let (vrs, ps) = unsafe { (slice(vr, nvr, call, "valueReferences")?, slice(value, nvr, call, "values")?) };
        let mut xs = Vec::with_capacity(ps.len());
        for (k, &p) in ps.iter().enumerate() {
            // SAFETY: each string is null or NUL-terminated (the contract).
            xs.push(unsafe { string(p) }.ok_or_else(|| format!("{}: values[{k}] is NULL", call.name()))?);
        }
        i.set_string(vrs, &xs)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}
