//! `fdem.v1.FieldArray`: an exchanged array, sparse-exact, and the protobuf descriptor the log
//! embeds as its schema so Foxglove and Python decode it without generated code.

use fdem_scene::{Error, Result};
use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FieldOptions, FileDescriptorProto, FileDescriptorSet,
};

/// Fully-qualified protobuf name of [`FieldArray`] (the MCAP schema name).
pub const FIELD_ARRAY_SCHEMA: &str = "fdem.v1.FieldArray";

/// One exchanged array in one window and iteration.
///
/// ```text
/// message FieldArray {            // package fdem.v1, proto3
///   uint64 window = 1;  uint32 iteration = 2;  double t0 = 3;  double t1 = 4;
///   uint64 size = 5;
///   repeated uint32 indices = 6 [packed = true];
///   repeated double values = 7 [packed = true];
/// }
/// ```
///
/// Sparse-exact encoding: with `indices` empty the array is dense (`values.len() == size`), or
/// all zeros when `values` is empty too; otherwise entry `indices[i]` is `values[i]` (indices
/// strictly increasing) and every other entry is exactly `+0.0`.
#[derive(Clone, PartialEq, Message)]
pub struct FieldArray {
    #[prost(uint64, tag = "1")]
    pub window: u64,
    #[prost(uint32, tag = "2")]
    pub iteration: u32,
    #[prost(double, tag = "3")]
    pub t0: f64,
    #[prost(double, tag = "4")]
    pub t1: f64,
    #[prost(uint64, tag = "5")]
    pub size: u64,
    #[prost(uint32, repeated, tag = "6")]
    pub indices: Vec<u32>,
    #[prost(double, repeated, tag = "7")]
    pub values: Vec<f64>,
}

/// Encodes an array, sparse when fewer than half of its entries are non-zero (an entry is left
/// out only when it is `+0.0` exactly, so `-0.0` and NaN payloads survive bit for bit).
pub fn encode_field(window: u64, iteration: u32, t0: f64, t1: f64, values: &[f64]) -> FieldArray {
    let n = values.len();
    // One pass: gather the non-zero entries while they are fewer than half, else go dense.
    let sparse_ok = n <= u32::MAX as usize + 1;
    let mut idx = Vec::new();
    let mut vals = Vec::new();
    let mut dense = !sparse_ok;
    if sparse_ok {
        for (i, v) in values.iter().enumerate() {
            if v.to_bits() != 0 {
                if 2 * (idx.len() + 1) >= n {
                    dense = true;
                    break;
                }
                idx.push(i as u32);
                vals.push(*v);
            }
        }
    }
    let (indices, vals) = if dense {
        (Vec::new(), values.to_vec())
    } else {
        (idx, vals)
    };
    FieldArray {
        window,
        iteration,
        t0,
        t1,
        size: n as u64,
        indices,
        values: vals,
    }
}

impl FieldArray {
    /// True when the array is stored sparse (or all zero).
    pub fn is_sparse(&self) -> bool {
        !self.indices.is_empty() || (self.values.is_empty() && self.size > 0)
    }

    /// The dense array. Errors on a size mismatch and on out-of-range or unsorted indices.
    pub fn to_dense(&self) -> Result<Vec<f64>> {
        let size = usize::try_from(self.size)
            .ok()
            .filter(|&s| s <= isize::MAX as usize / 8)
            .ok_or_else(|| bad(format!("size {} is too large", self.size)))?;
        if self.indices.is_empty() {
            if self.values.len() == size {
                return Ok(self.values.clone());
            }
            if self.values.is_empty() {
                return Ok(vec![0.0; size]);
            }
            return Err(bad(format!(
                "dense array has {} values but size {}",
                self.values.len(),
                size
            )));
        }
        if self.indices.len() != self.values.len() {
            return Err(bad(format!(
                "sparse array has {} indices but {} values",
                self.indices.len(),
                self.values.len()
            )));
        }
        if self.indices.len() > size {
            return Err(bad(format!(
                "sparse array has {} entries but size {}",
                self.indices.len(),
                size
            )));
        }
        let mut out = vec![0.0; size];
        let mut prev: Option<u32> = None;
        for (&i, &v) in self.indices.iter().zip(&self.values) {
            if prev.is_some_and(|p| i <= p) {
                return Err(bad(format!(
                    "sparse indices are not strictly increasing ({} after {})",
                    i,
                    prev.unwrap_or(0)
                )));
            }
            let slot = out
                .get_mut(i as usize)
                .ok_or_else(|| bad(format!("index {i} is out of range for size {size}")))?;
            *slot = v;
            prev = Some(i);
        }
        Ok(out)
    }

    /// Decodes a protobuf message.
    pub fn decode_bytes(data: &[u8]) -> Result<FieldArray> {
        FieldArray::decode(data).map_err(|e| bad(format!("not a protobuf FieldArray: {e}")))
    }
}

fn bad(msg: String) -> Error {
    Error::Other(format!("{FIELD_ARRAY_SCHEMA}: {msg}"))
}

/// The serialized `google.protobuf.FileDescriptorSet` of `fdem/v1/field_array.proto`, the
/// schema data of the FieldArray channels (MCAP schema encoding `protobuf`).
pub fn file_descriptor_set() -> Vec<u8> {
    fn field(name: &str, number: i32, ty: Type, repeated: bool) -> FieldDescriptorProto {
        FieldDescriptorProto {
            name: Some(name.to_string()),
            number: Some(number),
            label: Some(if repeated {
                Label::Repeated
            } else {
                Label::Optional
            } as i32),
            r#type: Some(ty as i32),
            json_name: Some(name.to_string()),
            options: repeated.then(|| FieldOptions {
                packed: Some(true),
                ..Default::default()
            }),
            ..Default::default()
        }
    }
    let message = DescriptorProto {
        name: Some("FieldArray".to_string()),
        field: vec![
            field("window", 1, Type::Uint64, false),
            field("iteration", 2, Type::Uint32, false),
            field("t0", 3, Type::Double, false),
            field("t1", 4, Type::Double, false),
            field("size", 5, Type::Uint64, false),
            field("indices", 6, Type::Uint32, true),
            field("values", 7, Type::Double, true),
        ],
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some("fdem/v1/field_array.proto".to_string()),
        package: Some("fdem.v1".to_string()),
        message_type: vec![message],
        syntax: Some("proto3".to_string()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}
