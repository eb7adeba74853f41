//! `export_fmu3!`: the FMI 3.0 C ABI of one FMU, generated for a model.

/// Emits every function of the FMI 3.0 API, with the standard's signatures,
/// for the model type given; use it once per cdylib, in place of
/// `fmi2_shell::export_fmu!`. The co-simulation calls forward to
/// [`crate::api`]; those of Model Exchange, Scheduled Execution, event mode,
/// clocks, derivatives and the types these FMUs do not use return fmi3Error
/// with a message naming the function. `fmi3shell_model_description_xml`
/// returns the FMI 3.0 modelDescription.xml the packaging writes into the archive.
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty) => {
        $crate::fmi2_shell::impl_exported!($model);

        impl $crate::api::Exported3 for $model {
            fn xml3() -> &'static ::std::sync::OnceLock<::std::ffi::CString> {
                static XML: ::std::sync::OnceLock<::std::ffi::CString> = ::std::sync::OnceLock::new();
                &XML
            }
        }

        const _: () = {
            use $crate::api;
            use $crate::fmi2_shell::api as api2;
            use $crate::fmi_raw::fmi3::*;
            use $crate::states::Call;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi3shell_model_description_xml() -> *const ::std::ffi::c_char {
                api::model_description_xml3::<M>().as_ptr()
            }

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> fmi3String {
                fmi3Version.as_ptr()
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3SetDebugLogging.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                logging_on: fmi3Boolean,
                n: usize,
                categories: *const fmi3String,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `categories` is null or holds `n` strings
                // (fmi3SetDebugLogging's contract), which the FMI 2.0 shell reads as it reads its own.
                unsafe {
                    api::via_fmi2::<M>(c, Call::SetDebugLogging, || {
                        api2::set_debug_logging::<M>(c, logging_on as i32, n, categories)
                    })
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3InstantiateCoSimulation.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                instance_name: fmi3String,
                instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                _early_return_allowed: fmi3Boolean,
                _required_intermediate_variables: *const fmi3ValueReference,
                n_required_intermediate_variables: usize,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                // SAFETY: the strings are null or NUL-terminated and `log_message` outlives the instance
                // (fmi3InstantiateCoSimulation's contract).
                unsafe {
                    api::instantiate::<M>(
                        instance_name,
                        instantiation_token,
                        event_mode_used,
                        n_required_intermediate_variables,
                        instance_environment,
                        log_message,
                        logging_on,
                    )
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3InstantiateModelExchange.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _instance_name: fmi3String,
                _instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                // SAFETY: the logger is null or the master's callback (the contract).
                unsafe {
                    api::refuse_instantiate::<M>("fmi3InstantiateModelExchange", instance_environment, log_message)
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3InstantiateScheduledExecution.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _instance_name: fmi3String,
                _instantiation_token: fmi3String,
                _resource_path: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock_preemption: fmi3LockPreemptionCallback,
                _unlock_preemption: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                // SAFETY: the logger is null or the master's callback (the contract).
                unsafe {
                    api::refuse_instantiate::<M>("fmi3InstantiateScheduledExecution", instance_environment, log_message)
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3FreeInstance.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: `c` is null or an instance of this FMU, not used after this call; it is the FMI 2.0
                // shell's instance, freed (with its FMU states) by that shell.
                unsafe { api2::free_instance::<M>(c) }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3EnterInitializationMode.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                tolerance_defined: fmi3Boolean,
                tolerance: fmi3Float64,
                start_time: fmi3Float64,
                stop_time_defined: fmi3Boolean,
                stop_time: fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; the rest are plain values.
                unsafe {
                    api::enter_initialization_mode::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start_time,
                        stop_time_defined,
                        stop_time,
                    )
                }
            }

            $crate::fmi2_shell::export_simple!(
                "3.0",
                fmi3ExitInitializationMode,
                fmi3Instance,
                fmi3Status,
                ExitInitializationMode
            );
            $crate::fmi2_shell::export_simple!("3.0", fmi3Terminate, fmi3Instance, fmi3Status, Terminate);
            $crate::fmi2_shell::export_simple!("3.0", fmi3Reset, fmi3Instance, fmi3Status, Reset);

            $crate::export_get_set3!(M, fmi3GetFloat64, get_float64, *mut fmi3Float64);
            $crate::export_get_set3!(M, fmi3SetFloat64, set_float64, *const fmi3Float64);
            $crate::export_get_set3!(M, fmi3GetInt32, get_int32, *mut fmi3Int32);
            $crate::export_get_set3!(M, fmi3SetInt32, set_int32, *const fmi3Int32);
            $crate::export_get_set3!(M, fmi3GetInt64, get_int64, *mut fmi3Int64);
            $crate::export_get_set3!(M, fmi3SetInt64, set_int64, *const fmi3Int64);
            $crate::export_get_set3!(M, fmi3GetBoolean, get_boolean, *mut fmi3Boolean);
            $crate::export_get_set3!(M, fmi3SetBoolean, set_boolean, *const fmi3Boolean);
            $crate::export_get_set3!(M, fmi3GetString, get_string, *mut fmi3String);
            $crate::export_get_set3!(M, fmi3SetString, set_string, *const fmi3String);

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3GetFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `state` is null or a readable, writable
                // fmi3FMUState (the contract), the same pointer type as FMI 2.0's.
                unsafe { api::via_fmi2::<M>(c, Call::GetFMUState, || api2::get_fmu_state::<M>(c, state)) }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3SetFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `state` is dereferenced only once the shell's
                // registry knows it.
                unsafe { api::via_fmi2::<M>(c, Call::SetFMUState, || api2::set_fmu_state::<M>(c, state)) }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3FreeFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `state` is null or a readable, writable
                // fmi3FMUState (the contract).
                unsafe { api::via_fmi2::<M>(c, Call::FreeFMUState, || api2::free_fmu_state::<M>(c, state)) }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3SerializedFMUStateSize.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                state: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `size` is null or writable; `state` is checked
                // against the registry.
                unsafe {
                    api::via_fmi2::<M>(c, Call::SerializedFMUStateSize, || {
                        api2::serialized_fmu_state_size::<M>(c, state, size)
                    })
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3SerializeFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                state: fmi3FMUState,
                bytes: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `bytes` is null or holds `size` writable bytes
                // (the contract); a byte is a byte in both standards.
                unsafe {
                    api::via_fmi2::<M>(c, Call::SerializeFMUState, || {
                        api2::serialize_fmu_state::<M>(c, state, bytes as *mut _, size)
                    })
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3DeserializeFMUState.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                bytes: *const fmi3Byte,
                size: usize,
                state: *mut fmi3FMUState,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; `bytes` is null or holds `size` readable bytes and
                // `state` is null or a readable, writable fmi3FMUState (the contract).
                unsafe {
                    api::via_fmi2::<M>(c, Call::DeserializeFMUState, || {
                        api2::deserialize_fmu_state::<M>(c, bytes as *const _, size, state)
                    })
                }
            }

            /// # Safety
            /// The master follows the FMI 3.0 calling rules of fmi3DoStep.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                current_communication_point: fmi3Float64,
                communication_step_size: fmi3Float64,
                _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate_simulation: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; each out-pointer is null or writable (the contract).
                unsafe {
                    api::do_step::<M>(
                        c,
                        current_communication_point,
                        communication_step_size,
                        event_handling_needed,
                        terminate_simulation,
                        early_return,
                        last_successful_time,
                    )
                }
            }

            $crate::export_unsupported3!(M, "this FMU has no event mode (hasEventMode=\"false\")", [
                fmi3EnterEventMode(),
                fmi3EnterStepMode(),
                fmi3EvaluateDiscreteStates(),
                fmi3UpdateDiscreteStates(_a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _counters: *mut fmi3Boolean,
                    _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _f: *mut fmi3Float64),
            ]);
            $crate::export_unsupported3!(M, "this FMU has no variables of this type", [
                fmi3GetFloat32(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3Float32, _n: usize),
                fmi3SetFloat32(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3Float32, _n: usize),
                fmi3GetInt8(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3Int8, _n: usize),
                fmi3SetInt8(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3Int8, _n: usize),
                fmi3GetUInt8(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3UInt8, _n: usize),
                fmi3SetUInt8(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3UInt8, _n: usize),
                fmi3GetInt16(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3Int16, _n: usize),
                fmi3SetInt16(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3Int16, _n: usize),
                fmi3GetUInt16(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3UInt16, _n: usize),
                fmi3SetUInt16(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3UInt16, _n: usize),
                fmi3GetUInt32(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3UInt32, _n: usize),
                fmi3SetUInt32(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3UInt32, _n: usize),
                fmi3GetUInt64(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3UInt64, _n: usize),
                fmi3SetUInt64(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3UInt64, _n: usize),
                fmi3GetBinary(_vr: *const fmi3ValueReference, _nvr: usize, _s: *mut usize, _v: *mut fmi3Binary,
                    _n: usize),
                fmi3SetBinary(_vr: *const fmi3ValueReference, _nvr: usize, _s: *const usize, _v: *const fmi3Binary,
                    _n: usize),
            ]);
            $crate::export_unsupported3!(M, "this FMU has no clocks", [
                fmi3GetClock(_vr: *const fmi3ValueReference, _nvr: usize, _v: *mut fmi3Clock),
                fmi3SetClock(_vr: *const fmi3ValueReference, _nvr: usize, _v: *const fmi3Clock),
                fmi3GetIntervalDecimal(_vr: *const fmi3ValueReference, _nvr: usize, _i: *mut fmi3Float64,
                    _q: *mut fmi3IntervalQualifier),
                fmi3GetIntervalFraction(_vr: *const fmi3ValueReference, _nvr: usize, _counters: *mut fmi3UInt64,
                    _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier),
                fmi3GetShiftDecimal(_vr: *const fmi3ValueReference, _nvr: usize, _s: *mut fmi3Float64),
                fmi3GetShiftFraction(_vr: *const fmi3ValueReference, _nvr: usize, _counters: *mut fmi3UInt64,
                    _r: *mut fmi3UInt64),
                fmi3SetIntervalDecimal(_vr: *const fmi3ValueReference, _nvr: usize, _i: *const fmi3Float64),
                fmi3SetIntervalFraction(_vr: *const fmi3ValueReference, _nvr: usize, _counters: *const fmi3UInt64,
                    _r: *const fmi3UInt64),
                fmi3SetShiftDecimal(_vr: *const fmi3ValueReference, _nvr: usize, _s: *const fmi3Float64),
                fmi3SetShiftFraction(_vr: *const fmi3ValueReference, _nvr: usize, _counters: *const fmi3UInt64,
                    _r: *const fmi3UInt64),
                fmi3ActivateModelPartition(_clock: fmi3ValueReference, _t: fmi3Float64),
            ]);
            $crate::export_unsupported3!(
                M,
                "this FMU has no structural parameters (no configuration mode)",
                [fmi3EnterConfigurationMode(), fmi3ExitConfigurationMode(),]
            );
            $crate::export_unsupported3!(M, "this FMU declares no dependencies through the API (see ModelStructure)", [
                fmi3GetNumberOfVariableDependencies(_vr: fmi3ValueReference, _n: *mut usize),
                fmi3GetVariableDependencies(_vr: fmi3ValueReference, _ed: *mut usize, _i: *mut fmi3ValueReference,
                    _ei: *mut usize, _k: *mut fmi3DependencyKind, _n: usize),
            ]);
            $crate::export_unsupported3!(M, "this FMU provides no derivatives (providesDirectionalDerivatives, \
    providesAdjointDerivatives and maxOutputDerivativeOrder are off)", [
                fmi3GetDirectionalDerivative(_u: *const fmi3ValueReference, _nu: usize,
                    _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize,
                    _o: *mut fmi3Float64, _no: usize),
                fmi3GetAdjointDerivative(_u: *const fmi3ValueReference, _nu: usize,
                    _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize,
                    _o: *mut fmi3Float64, _no: usize),
                fmi3GetOutputDerivatives(_vr: *const fmi3ValueReference, _nvr: usize, _o: *const fmi3Int32,
                    _v: *mut fmi3Float64, _n: usize),
            ]);
            $crate::export_unsupported3!(M, "this is a co-simulation FMU, not Model Exchange", [
                fmi3EnterContinuousTimeMode(),
                fmi3CompletedIntegratorStep(_no_prior: fmi3Boolean, _e: *mut fmi3Boolean, _t: *mut fmi3Boolean),
                fmi3SetTime(_t: fmi3Float64),
                fmi3SetContinuousStates(_x: *const fmi3Float64, _n: usize),
                fmi3GetContinuousStateDerivatives(_x: *mut fmi3Float64, _n: usize),
                fmi3GetEventIndicators(_x: *mut fmi3Float64, _n: usize),
                fmi3GetContinuousStates(_x: *mut fmi3Float64, _n: usize),
                fmi3GetNominalsOfContinuousStates(_x: *mut fmi3Float64, _n: usize),
                fmi3GetNumberOfEventIndicators(_n: *mut usize),
                fmi3GetNumberOfContinuousStates(_n: *mut usize),
            ]);
        };
    };
}

/// One fmi3Get/Set function of [`export_fmu3!`], forwarding to [`crate::api`].
#[doc(hidden)]
#[macro_export]
macro_rules! export_get_set3 {
    ($model:ty, $name:ident, $f:ident, $values:ty) => {
        /// # Safety
        /// The master follows the FMI 3.0 calling rules of this getter or setter.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::fmi_raw::fmi3::fmi3Instance,
            vr: *const $crate::fmi_raw::fmi3::fmi3ValueReference,
            nvr: usize,
            values: $values,
            n_values: usize,
        ) -> $crate::fmi_raw::fmi3::fmi3Status {
            // SAFETY: `c` is null or an instance of this FMU; `vr` is null or holds `nvr` value references and
            // `values` is null or holds `n_values` elements (each string null or NUL-terminated), as the call's
            // contract requires.
            unsafe { $crate::api::$f::<$model>(c, vr, nvr, values, n_values) }
        }
    };
}

/// The functions of [`export_fmu3!`] this FMU does not support, each refused
/// with `why`; their arguments after the instance are never read.
#[doc(hidden)]
#[macro_export]
macro_rules! export_unsupported3 {
    ($model:ty, $why:expr, [$($name:ident($($arg:ident : $t:ty),* $(,)?)),* $(,)?]) => {
        $(
            /// # Safety
            /// The master follows the FMI 3.0 calling rules of this function.
            #[no_mangle]
            pub unsafe extern "C" fn $name(c: $crate::fmi_raw::fmi3::fmi3Instance, $($arg: $t),*)
                -> $crate::fmi_raw::fmi3::fmi3Status {
                // SAFETY: `c` is null or an instance of this FMU; no other argument is read.
                unsafe { $crate::api::unsupported::<$model>(c, stringify!($name), $why) }
            }
        )*
    };
}
