//! `export_fmu!`: the C ABI of one FMU, generated for a [`crate::Model`].

/// Emits every function an FMI 2.0 co-simulation FMU exports, with the standard's
/// exact signatures, for the model type given. Use it once per cdylib:
///
/// ```text
/// fmi2_shell::export_fmu!(MyModel);
/// ```
///
/// It also exports `fmi2shell_model_description_xml`, the modelDescription.xml
/// the packaging step writes into the archive, so the XML always comes from the
/// binary shipped.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        const _: () = {
            use $crate::api;
            use $crate::ffi::*;
            use $crate::states::Call;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2shell_model_description_xml() -> *const ::std::ffi::c_char {
                api::model_description_xml::<M>()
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
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                logging_on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: pointers come from the master under the FMI contract; the shell checks null.
                unsafe { api::set_debug_logging::<M>(c, logging_on, n, categories) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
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
                // SAFETY: as above.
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
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: as above.
                unsafe { api::free_instance::<M>(c) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start_time: fmi2Real,
                stop_time_defined: fmi2Boolean,
                stop_time: fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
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

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::simple::<M>(c, Call::EnterInitializationMode) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::simple::<M>(c, Call::ExitInitializationMode) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::simple::<M>(c, Call::Terminate) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::simple::<M>(c, Call::Reset) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_real::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_integer::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_boolean::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_string::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::set_real::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::set_integer::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::set_boolean::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::set_string::<M>(c, vr, nvr, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::set_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::free_fmu_state::<M>(c, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::serialized_fmu_state_size::<M>(c, state, size) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::serialize_fmu_state::<M>(c, state, bytes, size) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::deserialize_fmu_state::<M>(c, bytes, size, state) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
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
                // SAFETY: as above.
                unsafe {
                    api::unsupported::<M>(c, Call::GetDirectionalDerivative, "providesDirectionalDerivative=\"false\"")
                }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::unsupported::<M>(c, Call::SetRealInputDerivatives, "canInterpolateInputs=\"false\"") }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::unsupported::<M>(c, Call::GetRealOutputDerivatives, "maxOutputDerivativeOrder=\"0\"") }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current_communication_point: fmi2Real,
                communication_step_size: fmi2Real,
                no_set_fmu_state_prior: fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe {
                    api::do_step::<M>(c, current_communication_point, communication_step_size, no_set_fmu_state_prior)
                }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::simple::<M>(c, Call::CancelStep) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_status::<M>(c, kind, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_real_status::<M>(c, kind, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::no_status::<M>(c, Call::GetIntegerStatus) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::get_boolean_status::<M>(c, kind, value) }
            }

            /// # Safety
            /// The master follows the FMI 2.0 calling rules.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _kind: fmi2StatusKind,
                _value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: as above.
                unsafe { api::no_status::<M>(c, Call::GetStringStatus) }
            }
        };
    };
}
