//! fmi2Get* and fmi2Set*, written once: [`get`] and [`set`] are generic over the
//! four FMI base types ([`Real`], [`Integer`], [`Boolean`], [`Str`]), each of
//! which says how its C values reach the instance.

use super::{guarded, slice, slice_mut, string, Exported};
use crate::instance::{CallResult, Instance};
use crate::model::Model;
use crate::states::Call;
use fmi_raw::fmi2::*;

/// One FMI base type: its C element type and how the instance reads and writes
/// it. `get`/`set` receive the master's arrays already checked and sliced.
pub trait BaseType {
    /// The element type of the C arrays (`fmi2Real`, ...).
    type C: Copy;
    const GET: Call;
    const SET: Call;
    fn get<M: Model>(inst: &mut Instance<M>, vrs: &[u32], out: &mut [Self::C]) -> CallResult;
    /// # Safety
    /// For [`Str`], each pointer in `values` is null or NUL-terminated.
    unsafe fn set<M: Model>(inst: &mut Instance<M>, vrs: &[u32], values: &[Self::C]) -> CallResult;
}

pub enum Real {}
pub enum Integer {}
pub enum Boolean {}
/// fmi2String (`String` would shadow the Rust type).
pub enum Str {}

impl BaseType for Real {
    type C = fmi2Real;
    const GET: Call = Call::GetReal;
    const SET: Call = Call::SetReal;
    fn get<M: Model>(inst: &mut Instance<M>, vrs: &[u32], out: &mut [f64]) -> CallResult {
        inst.get_real(vrs, out)
    }
    unsafe fn set<M: Model>(inst: &mut Instance<M>, vrs: &[u32], values: &[f64]) -> CallResult {
        inst.set_real(vrs, values)
    }
}

impl BaseType for Integer {
    type C = fmi2Integer;
    const GET: Call = Call::GetInteger;
    const SET: Call = Call::SetInteger;
    fn get<M: Model>(inst: &mut Instance<M>, vrs: &[u32], out: &mut [i32]) -> CallResult {
        inst.get_integer(vrs, out)
    }
    unsafe fn set<M: Model>(inst: &mut Instance<M>, vrs: &[u32], values: &[i32]) -> CallResult {
        inst.set_integer(vrs, values)
    }
}

/// Up to this many booleans convert through a stack buffer, so a small get or set
/// does not allocate.
const SMALL: usize = 16;

impl BaseType for Boolean {
    type C = fmi2Boolean;
    const GET: Call = Call::GetBoolean;
    const SET: Call = Call::SetBoolean;
    fn get<M: Model>(inst: &mut Instance<M>, vrs: &[u32], out: &mut [fmi2Boolean]) -> CallResult {
        let mut small = [false; SMALL];
        let mut large = Vec::new();
        let buf = if out.len() <= SMALL {
            &mut small[..out.len()]
        } else {
            large.resize(out.len(), false);
            &mut large[..]
        };
        let st = inst.get_boolean(vrs, buf)?;
        for (o, &b) in out.iter_mut().zip(buf.iter()) {
            *o = b as fmi2Boolean;
        }
        Ok(st)
    }
    unsafe fn set<M: Model>(inst: &mut Instance<M>, vrs: &[u32], values: &[fmi2Boolean]) -> CallResult {
        if values.len() <= SMALL {
            let mut buf = [false; SMALL];
            for (b, &r) in buf.iter_mut().zip(values) {
                *b = r != fmi2False;
            }
            inst.set_boolean(vrs, &buf[..values.len()])
        } else {
            let vals: Vec<bool> = values.iter().map(|&b| b != fmi2False).collect();
            inst.set_boolean(vrs, &vals)
        }
    }
}

impl BaseType for Str {
    type C = fmi2String;
    const GET: Call = Call::GetString;
    const SET: Call = Call::SetString;
    /// The pointers written stay valid until the instance's next call (the
    /// instance keeps the strings).
    fn get<M: Model>(inst: &mut Instance<M>, vrs: &[u32], out: &mut [fmi2String]) -> CallResult {
        let strings = inst.get_string(vrs)?;
        for (o, s) in out.iter_mut().zip(strings) {
            *o = s.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    }
    unsafe fn set<M: Model>(inst: &mut Instance<M>, vrs: &[u32], values: &[fmi2String]) -> CallResult {
        let mut vals = Vec::with_capacity(values.len());
        for (i, &p) in values.iter().enumerate() {
            // SAFETY: each value is null or NUL-terminated (this function's contract).
            let s = unsafe { string(p) }.ok_or_else(|| format!("{}: value[{i}] is NULL", Self::SET.name()))?;
            vals.push(s);
        }
        inst.set_string(vrs, &vals)
    }
}

/// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString.
///
/// # Safety
/// `c` is null or a live instance; `vr` is null or points to `nvr` value
/// references, `value` null or to `nvr` writable elements.
pub unsafe fn get<M: Exported, T: BaseType>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T::C,
) -> fmi2Status {
    let call = T::GET;
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `vr` is null or holds `nvr` value references (the contract).
        let vrs = unsafe { slice(vr, nvr, call, "vr") }?;
        // SAFETY: `value` is null or holds `nvr` writable elements the master does
        // not touch during the call (the contract).
        let out = unsafe { slice_mut(value, nvr, call, "value") }?;
        T::get(inst, vrs, out)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// fmi2SetReal, fmi2SetInteger, fmi2SetBoolean, fmi2SetString.
///
/// # Safety
/// `c` is null or a live instance; `vr` and `value` are null or point to `nvr`
/// elements; for strings each is null or NUL-terminated.
pub unsafe fn set<M: Exported, T: BaseType>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T::C,
) -> fmi2Status {
    let call = T::SET;
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `vr` is null or holds `nvr` value references (the contract).
        let vrs = unsafe { slice(vr, nvr, call, "vr") }?;
        // SAFETY: `value` is null or holds `nvr` elements (the contract).
        let values = unsafe { slice(value, nvr, call, "value") }?;
        // SAFETY: string values are null or NUL-terminated (the contract).
        unsafe { T::set(inst, vrs, values) }
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}
