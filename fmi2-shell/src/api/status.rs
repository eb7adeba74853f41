//! fmi2Get*Status, and the calls this FMU declares unsupported: answered
//! through [`guarded`] like every other call.

use super::{guarded, write};
use crate::instance::Instance;
use crate::model::Model;
use crate::states::Call;
use fmi_raw::fmi2::*;

/// Directional derivatives, input and output derivatives: declared unsupported in
/// modelDescription.xml, refused here with a message. Their arrays are not read.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn unsupported<M: Model>(c: fmi2Component, call: Call, why: &'static str) -> fmi2Status {
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, |_| Err(format!("{} is not supported: {why}", call.name()))) }
}

/// fmi2GetStatus, fmi2GetRealStatus and fmi2GetBooleanStatus: `answer` gives
/// the value for `kind`, or `None` when the kind has none for this synchronous
/// slave (then fmi2Discard, and `value` is not written).
///
/// # Safety
/// `c` is null or a live instance; `value` is null or valid for one write.
pub unsafe fn get_status_of<M: Model, V>(
    c: fmi2Component,
    call: Call,
    kind: fmi2StatusKind,
    value: *mut V,
    answer: fn(&Instance<M>, fmi2StatusKind) -> Option<V>,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if value.is_null() {
            return Err(format!("{}: value is NULL", call.name()));
        }
        let Some(v) = answer(inst, kind) else { return Ok(fmi2Status::fmi2Discard) };
        // SAFETY: `value` is null (checked above) or writable (the contract).
        unsafe { write(value, v, call, "value") }?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// fmi2GetStatus: a step never stays pending, so fmi2DoStepStatus is fmi2OK.
pub fn do_step_status<M: Model>(_: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Status> {
    (kind == fmi2DoStepStatus).then_some(fmi2Status::fmi2OK)
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime is the instance's time.
pub fn last_successful_time<M: Model>(inst: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Real> {
    (kind == fmi2LastSuccessfulTime).then_some(inst.s.time)
}

/// fmi2GetBooleanStatus: the slave never ends the simulation by itself.
pub fn terminated<M: Model>(_: &Instance<M>, kind: fmi2StatusKind) -> Option<fmi2Boolean> {
    (kind == fmi2Terminated).then_some(fmi2False)
}

/// fmi2GetIntegerStatus and fmi2GetStringStatus: the standard defines no status
/// they could report for a synchronous slave. Their `value` is not read.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn no_status<M: Model>(c: fmi2Component, call: Call) -> fmi2Status {
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, |_| Ok(fmi2Status::fmi2Discard)) }
}
