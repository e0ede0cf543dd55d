//! The fmi3* functions this host calls, loaded by name from an FMU's shared library. The
//! signatures are those of fmi3FunctionTypes.h in the C names of [`fdem_fmu::types`].

use fdem_fmu::types::*;
use libloading::Library;

macro_rules! functions {
    ($($field:ident = $sym:literal : fn($($t:ty),*) $(-> $r:ty)?;)*) => {
        /// Function pointers into the loaded library (valid while [`Binding::library`] lives).
        pub struct Binding {
            $(pub $field: unsafe extern "C" fn($($t),*) $(-> $r)?,)*
            /// Keeps the code of the pointers above mapped.
            pub library: Library,
        }

        impl Binding {
            /// Loads `path` and resolves every function; a missing symbol is an error naming it.
            pub fn load(path: &std::path::Path) -> Result<Binding, String> {
                // SAFETY: loading runs the library's initialisers; an FMU's binary is trusted
                // code by the nature of co-simulation (the importer runs it anyway).
                let library = unsafe { Library::new(path) }
                    .map_err(|e| format!("{}: cannot load the FMU binary: {e}", path.display()))?;
                $(
                    // SAFETY: the symbol's type is the FMI 3.0 prototype of that name.
                    let $field = unsafe {
                        *library
                            .get::<unsafe extern "C" fn($($t),*) $(-> $r)?>(concat!($sym, "\0").as_bytes())
                            .map_err(|e| format!("{}: no {}: {e}", path.display(), $sym))?
                    };
                )*
                Ok(Binding { $($field,)* library })
            }
        }
    };
}

functions! {
    instantiate_co_simulation = "fmi3InstantiateCoSimulation": fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean,
        *const fmi3ValueReference, size_t, fmi3InstanceEnvironment, fmi3LogMessageCallback,
        fmi3IntermediateUpdateCallback) -> fmi3Instance;
    free_instance = "fmi3FreeInstance": fn(fmi3Instance);
    enter_initialization_mode = "fmi3EnterInitializationMode": fn(
        fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> fmi3Status;
    exit_initialization_mode = "fmi3ExitInitializationMode": fn(fmi3Instance) -> fmi3Status;
    terminate = "fmi3Terminate": fn(fmi3Instance) -> fmi3Status;
    do_step = "fmi3DoStep": fn(
        fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Boolean, *mut fmi3Float64) -> fmi3Status;
    get_float64 = "fmi3GetFloat64": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *mut fmi3Float64, size_t) -> fmi3Status;
    set_float64 = "fmi3SetFloat64": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *const fmi3Float64, size_t) -> fmi3Status;
    get_uint64 = "fmi3GetUInt64": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *mut fmi3UInt64, size_t) -> fmi3Status;
    get_boolean = "fmi3GetBoolean": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *mut fmi3Boolean, size_t) -> fmi3Status;
    set_boolean = "fmi3SetBoolean": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *const fmi3Boolean, size_t) -> fmi3Status;
    set_string = "fmi3SetString": fn(
        fmi3Instance, *const fmi3ValueReference, size_t, *const fmi3String, size_t) -> fmi3Status;
    get_fmu_state = "fmi3GetFMUState": fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    set_fmu_state = "fmi3SetFMUState": fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    free_fmu_state = "fmi3FreeFMUState": fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
}
