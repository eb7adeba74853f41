//! `export_fmu!`: the C ABI of one FMU, generated for a [`crate::Model`].

/// Emits every function an FMI 2.0 co-simulation FMU exports, with the standard's
/// exact signatures, for the model type given. Use it once per cdylib:
///
/// ```text
/// fmi2_shell::export_fmu!(MyModel);
/// ```
///
/// It also holds the model's GUID and XML (through [`crate::impl_exported!`]) and
/// exports `fmi2shell_model_description_xml`, the modelDescription.xml the
/// packaging step writes into the archive, so the XML always comes from the
/// binary shipped.
///
/// Each function forwards to [`crate::api`], which checks every pointer for NULL
/// before use; the SAFETY comment of each forward names what the master must
/// pass for the call to be sound (FMI 2.0 §2.1, the calling rules of the call).
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::impl_exported!($model);

        const _: () = {
            use $crate::api;
            use $crate::fmi_raw::fmi2::*;
            use $crate::states::Call;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2shell_model_description_xml() -> *const ::std::ffi::c_char {
                api::model_description_xml::<M>().as_ptr()
            }

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                api::get_types_platform()
            }

            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                api::get_version()
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SetDebugLogging.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                logging_on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `categories` is null or holds `n` strings
                // (fmi2SetDebugLogging's contract).
                unsafe { api::set_debug_logging::<M>(c, logging_on, n, categories) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2Instantiate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: fmi2Type,
                guid: fmi2String,
                resource_location: fmi2String,
                callbacks: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: the strings are null or NUL-terminated and `callbacks` is null or a struct whose functions
                // outlive the instance (fmi2Instantiate's contract).
                unsafe {
                    api::instantiate::<M>(
                        instance_name,
                        fmu_type,
                        guid,
                        resource_location,
                        callbacks,
                        visible,
                        logging_on,
                    )
                }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2FreeInstance.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: `c` is null or an instance from fmi2Instantiate, not used after this call
                // (fmi2FreeInstance's contract).
                unsafe { api::free_instance::<M>(c) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SetupExperiment.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start_time: fmi2Real,
                stop_time_defined: fmi2Boolean,
                stop_time: fmi2Real,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; the rest are plain values.
                unsafe {
                    api::setup_experiment::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start_time,
                        stop_time_defined,
                        stop_time,
                    )
                }
            }

            $crate::export_simple!(
                "2.0",
                fmi2EnterInitializationMode,
                fmi2Component,
                fmi2Status,
                EnterInitializationMode
            );
            $crate::export_simple!(
                "2.0",
                fmi2ExitInitializationMode,
                fmi2Component,
                fmi2Status,
                ExitInitializationMode
            );
            $crate::export_simple!("2.0", fmi2Terminate, fmi2Component, fmi2Status, Terminate);
            $crate::export_simple!("2.0", fmi2Reset, fmi2Component, fmi2Status, Reset);

            $crate::export_get_set!(M, fmi2GetReal, fmi2SetReal, Real, fmi2Real);
            $crate::export_get_set!(M, fmi2GetInteger, fmi2SetInteger, Integer, fmi2Integer);
            $crate::export_get_set!(M, fmi2GetBoolean, fmi2SetBoolean, Boolean, fmi2Boolean);
            $crate::export_get_set!(M, fmi2GetString, fmi2SetString, Str, fmi2String);

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `state` is null or points to a readable,
                // writable fmi2FMUstate (fmi2GetFMUstate's contract).
                unsafe { api::get_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SetFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `state` is only dereferenced once the
                // shell's registry knows it.
                unsafe { api::set_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2FreeFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `state` is null or points to a readable,
                // writable fmi2FMUstate (fmi2FreeFMUstate's contract).
                unsafe { api::free_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SerializedFMUstateSize.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `size` is null or writable; `state` is
                // checked against the registry.
                unsafe { api::serialized_fmu_state_size::<M>(c, state, size) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SerializeFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `bytes` is null or holds `size` writable
                // bytes (fmi2SerializeFMUstate's contract).
                unsafe { api::serialize_fmu_state::<M>(c, state, bytes, size) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2DeSerializeFMUstate.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `bytes` is null or holds `size` readable
                // bytes and `state` is null or a readable, writable fmi2FMUstate (fmi2DeSerializeFMUstate's contract).
                unsafe { api::deserialize_fmu_state::<M>(c, bytes, size, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetDirectionalDerivative.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                _n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; the arrays are never read (the call is
                // refused).
                unsafe {
                    api::unsupported::<M>(c, Call::GetDirectionalDerivative, "providesDirectionalDerivative=\"false\"")
                }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2SetRealInputDerivatives.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; the arrays are never read (the call is
                // refused).
                unsafe { api::unsupported::<M>(c, Call::SetRealInputDerivatives, "canInterpolateInputs=\"false\"") }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetRealOutputDerivatives.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; the arrays are never written (the call is
                // refused).
                unsafe { api::unsupported::<M>(c, Call::GetRealOutputDerivatives, "maxOutputDerivativeOrder=\"0\"") }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2DoStep.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current_communication_point: fmi2Real,
                communication_step_size: fmi2Real,
                no_set_fmu_state_prior: fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; the rest are plain values.
                unsafe {
                    api::do_step::<M>(c, current_communication_point, communication_step_size, no_set_fmu_state_prior)
                }
            }

            $crate::export_simple!("2.0", fmi2CancelStep, fmi2Component, fmi2Status, CancelStep);

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetStatus.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `value` is null or writable
                // (fmi2GetStatus's contract).
                unsafe { api::get_status_of::<M, _>(c, Call::GetStatus, kind, value, api::do_step_status) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetRealStatus.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `value` is null or writable
                // (fmi2GetRealStatus's contract).
                unsafe { api::get_status_of::<M, _>(c, Call::GetRealStatus, kind, value, api::last_successful_time) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetIntegerStatus.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `value` is never written (no integer status
                // exists).
                unsafe { api::no_status::<M>(c, Call::GetIntegerStatus) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetBooleanStatus.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `value` is null or writable
                // (fmi2GetBooleanStatus's contract).
                unsafe { api::get_status_of::<M, _>(c, Call::GetBooleanStatus, kind, value, api::terminated) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules of fmi2GetStringStatus.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: `c` is null or an instance from fmi2Instantiate; `value` is never written (no string status
                // exists).
                unsafe { api::no_status::<M>(c, Call::GetStringStatus) }
            }
        };
    };
}

/// An exported function whose only argument is the instance, forwarded to
/// `api::simple` of the expanding shell (FMI `version`) with `Call::call`:
/// for [`export_fmu!`] and the FMI 3.0 shell's `export_fmu3!`.
#[doc(hidden)]
#[macro_export]
macro_rules! export_simple {
    ($version:literal, $name:ident, $instance:ty, $status:ty, $call:ident) => {
        /// # Safety
        #[doc = concat!("The master follows the FMI ", $version, " calling rules of ", stringify!($name), ".")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: $instance) -> $status {
            // SAFETY: `c` is null or an instance of this FMU, its only argument.
            unsafe { api::simple::<M>(c, Call::$call) }
        }
    };
}

/// fmi2Get<Type> and fmi2Set<Type> of one base type, for [`export_fmu!`]: both
/// forward to the generic [`crate::api::get`] / [`crate::api::set`].
#[doc(hidden)]
#[macro_export]
macro_rules! export_get_set {
    ($model:ty, $get:ident, $set:ident, $base:ident, $c:ty) => {
        /// # Safety
        /// The master follows the FMI 2.0 calling rules of fmi2Get<Type>.
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: $crate::fmi_raw::fmi2::fmi2Component,
            vr: *const $crate::fmi_raw::fmi2::fmi2ValueReference,
            nvr: usize,
            value: *mut $c,
        ) -> $crate::fmi_raw::fmi2::fmi2Status {
            // SAFETY: `c` is null or an instance from fmi2Instantiate; `vr` is null or
            // holds `nvr` value references and `value` is null or holds `nvr` writable
            // elements of this type, as fmi2Get<Type>'s contract requires.
            unsafe { $crate::api::get::<$model, $crate::api::$base>(c, vr, nvr, value) }
        }

        /// # Safety
        /// The master follows the FMI 2.0 calling rules of fmi2Set<Type>.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: $crate::fmi_raw::fmi2::fmi2Component,
            vr: *const $crate::fmi_raw::fmi2::fmi2ValueReference,
            nvr: usize,
            value: *const $c,
        ) -> $crate::fmi_raw::fmi2::fmi2Status {
            // SAFETY: `c` is null or an instance from fmi2Instantiate; `vr` and `value`
            // are null or hold `nvr` elements (each string null or NUL-terminated), as
            // fmi2Set<Type>'s contract requires.
            unsafe { $crate::api::set::<$model, $crate::api::$base>(c, vr, nvr, value) }
        }
    };
}
