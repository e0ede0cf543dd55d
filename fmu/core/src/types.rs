//! The FMI 3.0 platform types under their C names (fmi3PlatformTypes.h, fmi3FunctionTypes.h),
//! so that the exported signatures read like the header and [`crate::header_check`] can turn
//! them back into C prototypes.
#![allow(non_camel_case_types)]

use std::os::raw::{c_char, c_int, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool` (one byte, 0 or 1).
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const c_char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const u8;
pub type fmi3Clock = bool;
pub type size_t = usize;
/// C enum: fmi3OK = 0, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal.
pub type fmi3Status = c_int;
pub type fmi3DependencyKind = c_int;
pub type fmi3IntervalQualifier = c_int;
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

pub const OK: fmi3Status = 0;
pub const WARNING: fmi3Status = 1;
pub const DISCARD: fmi3Status = 2;
pub const ERROR: fmi3Status = 3;
pub const FATAL: fmi3Status = 4;

/// Sizes of the Rust types behind each C name, checked against the C compiler's by
/// [`crate::header_check`].
pub const SIZES: &[(&str, usize)] = &[
    ("fmi3Instance", std::mem::size_of::<fmi3Instance>()),
    ("fmi3FMUState", std::mem::size_of::<fmi3FMUState>()),
    (
        "fmi3ValueReference",
        std::mem::size_of::<fmi3ValueReference>(),
    ),
    ("fmi3Float32", std::mem::size_of::<fmi3Float32>()),
    ("fmi3Float64", std::mem::size_of::<fmi3Float64>()),
    ("fmi3Int8", std::mem::size_of::<fmi3Int8>()),
    ("fmi3UInt8", std::mem::size_of::<fmi3UInt8>()),
    ("fmi3Int16", std::mem::size_of::<fmi3Int16>()),
    ("fmi3UInt16", std::mem::size_of::<fmi3UInt16>()),
    ("fmi3Int32", std::mem::size_of::<fmi3Int32>()),
    ("fmi3UInt32", std::mem::size_of::<fmi3UInt32>()),
    ("fmi3Int64", std::mem::size_of::<fmi3Int64>()),
    ("fmi3UInt64", std::mem::size_of::<fmi3UInt64>()),
    ("fmi3Boolean", std::mem::size_of::<fmi3Boolean>()),
    ("fmi3Char", std::mem::size_of::<fmi3Char>()),
    ("fmi3String", std::mem::size_of::<fmi3String>()),
    ("fmi3Byte", std::mem::size_of::<fmi3Byte>()),
    ("fmi3Binary", std::mem::size_of::<fmi3Binary>()),
    ("fmi3Clock", std::mem::size_of::<fmi3Clock>()),
    ("fmi3Status", std::mem::size_of::<fmi3Status>()),
    (
        "fmi3DependencyKind",
        std::mem::size_of::<fmi3DependencyKind>(),
    ),
    (
        "fmi3IntervalQualifier",
        std::mem::size_of::<fmi3IntervalQualifier>(),
    ),
    (
        "fmi3LogMessageCallback",
        std::mem::size_of::<fmi3LogMessageCallback>(),
    ),
];
