//! The exported FMI 3.0 functions. [`export_fmi3!`](crate::export_fmi3) expands, in an FMU's
//! cdylib, to every fmi3* symbol of fmi3Functions.h (unsupported ones log and return
//! fmi3Error) and to `FMI3_PROTOTYPES`, the same signatures as text, which
//! [`crate::header_check`] compiles against the official headers.

/// Generates the exports for a [`crate::Model`] type. Every body calls into [`crate::abi`],
/// which catches panics.
#[macro_export]
macro_rules! export_fmi3 {
    ($m:ty) => {
        $crate::__fmi3_functions! {
            fn fmi3GetVersion() -> *const fmi3Char { $crate::abi::get_version() }
            fn fmi3SetDebugLogging(instance: fmi3Instance, loggingOn: fmi3Boolean, nCategories: size_t, categories: *const fmi3String) -> fmi3Status { $crate::abi::set_debug_logging::<$m>(instance, loggingOn, nCategories, categories) }
            fn fmi3InstantiateModelExchange(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback) -> fmi3Instance { $crate::abi::no_instance(instanceEnvironment, logMessage, "fmi3InstantiateModelExchange: this FMU supports co-simulation only") }
            fn fmi3InstantiateCoSimulation(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean, requiredIntermediateVariables: *const fmi3ValueReference, nRequiredIntermediateVariables: size_t, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, intermediateUpdate: fmi3IntermediateUpdateCallback) -> fmi3Instance { $crate::abi::instantiate::<$m>(instanceName, instantiationToken, resourcePath, loggingOn, eventModeUsed, instanceEnvironment, logMessage) }
            fn fmi3InstantiateScheduledExecution(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, clockUpdate: fmi3ClockUpdateCallback, lockPreemption: fmi3LockPreemptionCallback, unlockPreemption: fmi3UnlockPreemptionCallback) -> fmi3Instance { $crate::abi::no_instance(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only") }
            fn fmi3FreeInstance(instance: fmi3Instance) -> () { $crate::abi::free_instance::<$m>(instance) }
            fn fmi3EnterInitializationMode(instance: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64, startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) -> fmi3Status { $crate::abi::enter_initialization_mode::<$m>(instance, startTime) }
            fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::exit_initialization_mode::<$m>(instance) }
            fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3EnterEventMode") }
            fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status { $crate::abi::terminate::<$m>(instance) }
            fn fmi3Reset(instance: fmi3Instance) -> fmi3Status { $crate::abi::reset::<$m>(instance) }
            fn fmi3GetFloat32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Float32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetFloat32 (no Float32 variables)") }
            fn fmi3GetFloat64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Float64, nValues: size_t) -> fmi3Status { $crate::abi::get::<$m, f64>(instance, "fmi3GetFloat64", valueReferences, nValueReferences, values, nValues) }
            fn fmi3GetInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Int8, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetInt8 (no Int8 variables)") }
            fn fmi3GetUInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3UInt8, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetUInt8 (no UInt8 variables)") }
            fn fmi3GetInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Int16, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetInt16 (no Int16 variables)") }
            fn fmi3GetUInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3UInt16, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetUInt16 (no UInt16 variables)") }
            fn fmi3GetInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Int32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetInt32 (no Int32 variables)") }
            fn fmi3GetUInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3UInt32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetUInt32 (no UInt32 variables)") }
            fn fmi3GetInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Int64, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetInt64 (no Int64 variables)") }
            fn fmi3GetUInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3UInt64, nValues: size_t) -> fmi3Status { $crate::abi::get::<$m, u64>(instance, "fmi3GetUInt64", valueReferences, nValueReferences, values, nValues) }
            fn fmi3GetBoolean(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Boolean, nValues: size_t) -> fmi3Status { $crate::abi::get::<$m, bool>(instance, "fmi3GetBoolean", valueReferences, nValueReferences, values, nValues) }
            fn fmi3GetString(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3String, nValues: size_t) -> fmi3Status { $crate::abi::get_string::<$m>(instance, valueReferences, nValueReferences, values, nValues) }
            fn fmi3GetBinary(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, valueSizes: *mut size_t, values: *mut fmi3Binary, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetBinary (no Binary variables)") }
            fn fmi3GetClock(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *mut fmi3Clock) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetClock (no clocks)") }
            fn fmi3SetFloat32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Float32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetFloat32 (no Float32 variables)") }
            fn fmi3SetFloat64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Float64, nValues: size_t) -> fmi3Status { $crate::abi::set::<$m, f64>(instance, "fmi3SetFloat64", valueReferences, nValueReferences, values, nValues) }
            fn fmi3SetInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Int8, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetInt8 (no Int8 variables)") }
            fn fmi3SetUInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3UInt8, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetUInt8 (no UInt8 variables)") }
            fn fmi3SetInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Int16, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetInt16 (no Int16 variables)") }
            fn fmi3SetUInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3UInt16, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetUInt16 (no UInt16 variables)") }
            fn fmi3SetInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Int32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetInt32 (no Int32 variables)") }
            fn fmi3SetUInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3UInt32, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetUInt32 (no UInt32 variables)") }
            fn fmi3SetInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Int64, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetInt64 (no Int64 variables)") }
            fn fmi3SetUInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3UInt64, nValues: size_t) -> fmi3Status { $crate::abi::set::<$m, u64>(instance, "fmi3SetUInt64", valueReferences, nValueReferences, values, nValues) }
            fn fmi3SetBoolean(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Boolean, nValues: size_t) -> fmi3Status { $crate::abi::set::<$m, bool>(instance, "fmi3SetBoolean", valueReferences, nValueReferences, values, nValues) }
            fn fmi3SetString(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3String, nValues: size_t) -> fmi3Status { $crate::abi::set_string::<$m>(instance, valueReferences, nValueReferences, values, nValues) }
            fn fmi3SetBinary(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, valueSizes: *const size_t, values: *const fmi3Binary, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetBinary (no Binary variables)") }
            fn fmi3SetClock(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, values: *const fmi3Clock) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetClock (no clocks)") }
            fn fmi3GetNumberOfVariableDependencies(instance: fmi3Instance, valueReference: fmi3ValueReference, nDependencies: *mut size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetNumberOfVariableDependencies") }
            fn fmi3GetVariableDependencies(instance: fmi3Instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut size_t, independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut size_t, dependencyKinds: *mut fmi3DependencyKind, nDependencies: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetVariableDependencies") }
            fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status { $crate::abi::get_fmu_state::<$m>(instance, FMUState) }
            fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status { $crate::abi::set_fmu_state::<$m>(instance, FMUState) }
            fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status { $crate::abi::free_fmu_state::<$m>(instance, FMUState) }
            fn fmi3SerializedFMUStateSize(instance: fmi3Instance, FMUState: fmi3FMUState, size: *mut size_t) -> fmi3Status { $crate::abi::serialized_size::<$m>(instance, FMUState, size) }
            fn fmi3SerializeFMUState(instance: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: size_t) -> fmi3Status { $crate::abi::serialize::<$m>(instance, FMUState, serializedState, size) }
            fn fmi3DeserializeFMUState(instance: fmi3Instance, serializedState: *const fmi3Byte, size: size_t, FMUState: *mut fmi3FMUState) -> fmi3Status { $crate::abi::deserialize::<$m>(instance, serializedState, size, FMUState) }
            fn fmi3GetDirectionalDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: size_t, knowns: *const fmi3ValueReference, nKnowns: size_t, seed: *const fmi3Float64, nSeed: size_t, sensitivity: *mut fmi3Float64, nSensitivity: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetDirectionalDerivative") }
            fn fmi3GetAdjointDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: size_t, knowns: *const fmi3ValueReference, nKnowns: size_t, seed: *const fmi3Float64, nSeed: size_t, sensitivity: *mut fmi3Float64, nSensitivity: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetAdjointDerivative") }
            fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::enter_configuration_mode::<$m>(instance) }
            fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::exit_configuration_mode::<$m>(instance) }
            fn fmi3GetIntervalDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetIntervalDecimal (no clocks)") }
            fn fmi3GetIntervalFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetIntervalFraction (no clocks)") }
            fn fmi3GetShiftDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, shifts: *mut fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetShiftDecimal (no clocks)") }
            fn fmi3GetShiftFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetShiftFraction (no clocks)") }
            fn fmi3SetIntervalDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, intervals: *const fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetIntervalDecimal (no clocks)") }
            fn fmi3SetIntervalFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetIntervalFraction (no clocks)") }
            fn fmi3SetShiftDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, shifts: *const fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetShiftDecimal (no clocks)") }
            fn fmi3SetShiftFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetShiftFraction (no clocks)") }
            fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3EvaluateDiscreteStates (no event mode)") }
            fn fmi3UpdateDiscreteStates(instance: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3UpdateDiscreteStates (no event mode)") }
            fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3EnterContinuousTimeMode (co-simulation only)") }
            fn fmi3CompletedIntegratorStep(instance: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3CompletedIntegratorStep (co-simulation only)") }
            fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetTime (co-simulation only)") }
            fn fmi3SetContinuousStates(instance: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3SetContinuousStates (co-simulation only)") }
            fn fmi3GetContinuousStateDerivatives(instance: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetContinuousStateDerivatives (co-simulation only)") }
            fn fmi3GetEventIndicators(instance: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetEventIndicators (co-simulation only)") }
            fn fmi3GetContinuousStates(instance: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetContinuousStates (co-simulation only)") }
            fn fmi3GetNominalsOfContinuousStates(instance: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetNominalsOfContinuousStates (co-simulation only)") }
            fn fmi3GetNumberOfEventIndicators(instance: fmi3Instance, nEventIndicators: *mut size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetNumberOfEventIndicators (co-simulation only)") }
            fn fmi3GetNumberOfContinuousStates(instance: fmi3Instance, nContinuousStates: *mut size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetNumberOfContinuousStates (co-simulation only)") }
            fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3EnterStepMode (no event mode)") }
            fn fmi3GetOutputDerivatives(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: size_t, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: size_t) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3GetOutputDerivatives (canGetOutputDerivatives = false)") }
            fn fmi3DoStep(instance: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) -> fmi3Status { $crate::abi::do_step::<$m>(instance, currentCommunicationPoint, communicationStepSize, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) }
            fn fmi3ActivateModelPartition(instance: fmi3Instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64) -> fmi3Status { $crate::abi::unsupported::<$m>(instance, "fmi3ActivateModelPartition (scheduled execution is not supported)") }
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_functions {
    ($(fn $name:ident($($arg:ident: $t:ty),*) -> $ret:ty $body:block)*) => {
        /// The exported FMI 3.0 functions.
        #[allow(non_snake_case, unused_variables, clippy::missing_safety_doc, clippy::too_many_arguments, clippy::unused_unit)]
        pub mod fmi3 {
            use $crate::types::*;
            $(
                #[no_mangle]
                pub unsafe extern "C" fn $name($($arg: $t),*) -> $ret $body
            )*
        }
        /// The exported signatures as (name, return type, [(argument, type)]) text.
        pub const FMI3_PROTOTYPES: &[(&str, &str, &[(&str, &str)])] = &[
            $((stringify!($name), stringify!($ret), &[$((stringify!($arg), stringify!($t))),*])),*
        ];
    };
}
