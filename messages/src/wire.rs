//! The samples as bytes: what a recording stores and a replay reads back.
//!
//! Every wire type is plain old data (`bytemuck::Pod`: `#[repr(C)]`, no
//! padding, no invalid bit patterns), so its bytes are exactly what crossed
//! the shared memory. [`Wire`] names each type's layout in words, the schema
//! a recording carries beside the bytes; [`from_bytes`] checks the length
//! and copies (the bytes may sit at any alignment). Decoding the values is
//! still the robot's `decode_*`: bytes from a file are untrusted too.

use crate::windows::{WindowsSample, WireWindows};
use crate::{
    CommandSample, DecodeError, EdgesSample, FrameHeader, HeartbeatSample, LegEdgesWire, LegLineWire, LinesSample,
    StateSample,
};

/// A sample type with a stable name and a described layout.
pub trait Wire: bytemuck::Pod {
    /// The type name with its layout version (as its `#[type_name]`).
    const NAME: &'static str;
    /// The fields in order, one `type name` a line; arrays as `type[n]`,
    /// nested types by their name (described after).
    const FIELDS: &'static str;
}

/// The byte order of the samples this build writes and reads.
pub const ENDIANNESS: &str = if cfg!(target_endian = "little") { "little" } else { "big" };

/// The schema text of `T`: its name, size, byte order and fields (and the
/// nested types' fields).
pub fn layout<T: Wire>() -> String {
    let mut text = format!(
        "{} · #[repr(C)], {} bytes, {ENDIANNESS}-endian, no padding\n{}",
        T::NAME,
        std::mem::size_of::<T>(),
        T::FIELDS
    );
    for (nested, name, fields) in [
        (T::FIELDS.contains("LegEdgesWire"), LegEdgesWire::NAME, LegEdgesWire::FIELDS),
        (T::FIELDS.contains("LegLineWire"), LegLineWire::NAME, LegLineWire::FIELDS),
        (T::FIELDS.contains("WireWindows"), WireWindows::NAME, WireWindows::FIELDS),
    ] {
        if nested {
            text.push_str(&format!("\n{name}:\n{fields}"));
        }
    }
    text
}

/// The bytes of a sample, as on the wire.
pub fn to_bytes<T: Wire>(sample: &T) -> &[u8] {
    bytemuck::bytes_of(sample)
}

/// A sample from its bytes (any alignment); the length must be the type's.
pub fn from_bytes<T: Wire>(bytes: &[u8]) -> Result<T, DecodeError> {
    if bytes.len() != std::mem::size_of::<T>() {
        return Err(DecodeError::ByteLength { name: T::NAME, expected: std::mem::size_of::<T>(), found: bytes.len() });
    }
    Ok(bytemuck::pod_read_unaligned(bytes))
}

impl Wire for StateSample {
    const NAME: &'static str = "legservo.StateSample.v3";
    const FIELDS: &'static str = "u64 stamp_ns\nu64 sequence\nu32 joints\nu32 has_true_pose\nu32 robot\nu32 reserved\n\
                                  f64[6] q\nf64[6] qdot\nf64[6] true_pose";
}

impl Wire for CommandSample {
    const NAME: &'static str = "legservo.CommandSample.v2";
    const FIELDS: &'static str = "u64 state_stamp_ns\nu64 sequence\nu64 issued_ns\nu32 joints\nu32 robot\nf64[6] qdot";
}

impl Wire for FrameHeader {
    const NAME: &'static str = "legservo.FrameHeader.v3";
    const FIELDS: &'static str = "u64 sequence\nu64 state_stamp_ns\nu64 render_start_ns\nu64 render_end_ns\n\
                                  u32 width\nu32 height\nu64 shade_start_ns\nu64 samples_shaded\nu32 pixels_listed\n\
                                  u32 pixels_held\nWireWindows windows";
}

impl Wire for WireWindows {
    const NAME: &'static str = "legservo.WireWindows.v1";
    const FIELDS: &'static str = "u32 whole\nu32 count\ni32[1024] quads";
}

impl Wire for WindowsSample {
    const NAME: &'static str = "legservo.WindowsSample.v1";
    const FIELDS: &'static str = "u64 after_sequence\nu32 robot\nu32 reserved\nWireWindows windows";
}

impl Wire for LegEdgesWire {
    const NAME: &'static str = "legservo.LegEdgesWire.v1";
    const FIELDS: &'static str = "f64[6] edges_px\nf64 residual_px\nu32 points\nu32 present";
}

impl Wire for EdgesSample {
    const NAME: &'static str = "legservo.EdgesSample.v2";
    const FIELDS: &'static str = "u64 state_stamp_ns\nu64 sequence\nu64 observe_start_ns\nu64 observe_end_ns\n\
                                  u32 leg_count\nu32 robot\nLegEdgesWire[6] legs";
}

impl Wire for LegLineWire {
    const NAME: &'static str = "legservo.LegLineWire.v1";
    const FIELDS: &'static str = "f64[3] u\nf64[3] h\nf64 residual_px\nu32 points\nu32 valid";
}

impl Wire for LinesSample {
    const NAME: &'static str = "legservo.LinesSample.v3";
    const FIELDS: &'static str = "u64 state_stamp_ns\nu64 sequence\nu64 estimate_start_ns\nu64 estimate_end_ns\n\
                                  u32 leg_count\nu32 has_end_effector\nf64[3] end_effector_b\nu32 has_pose\nu32 robot\n\
                                  f64[6] pose\nLegLineWire[6] legs";
}

impl Wire for HeartbeatSample {
    const NAME: &'static str = "legservo.HeartbeatSample.v4";
    const FIELDS: &'static str = "u32 stage\nu32 pid\nu64 sequence\nu64 stamp_ns\nu64 cycles\nu64 last_work_ns\n\
                                  u64 max_work_ns\nu64 missed_deadlines\nu64 rejected_samples\nu64 held_ticks\n\
                                  u64 source_id\nu32 hold\nu32 reserved";
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The size the described fields add up to.
    fn described_size(fields: &str) -> usize {
        fields
            .lines()
            .map(|line| {
                let ty = line.trim().split(' ').next().unwrap_or_default();
                let (base, n) = match ty.split_once('[') {
                    Some((b, rest)) => (b, rest.trim_end_matches(']').parse::<usize>().expect("array length")),
                    None => (ty, 1),
                };
                n * match base {
                    "u32" | "i32" => 4,
                    "WireWindows" => described_size(WireWindows::FIELDS),
                    "u64" | "f64" => 8,
                    "LegEdgesWire" => described_size(LegEdgesWire::FIELDS),
                    "LegLineWire" => described_size(LegLineWire::FIELDS),
                    other => panic!("unknown field type {other}"),
                }
            })
            .sum()
    }

    fn check<T: Wire>() {
        assert_eq!(described_size(T::FIELDS), std::mem::size_of::<T>(), "{}", T::NAME);
        assert!(layout::<T>().starts_with(T::NAME));
    }

    #[test]
    fn described_layouts_add_up_to_the_types() {
        check::<StateSample>();
        check::<CommandSample>();
        check::<FrameHeader>();
        check::<LegEdgesWire>();
        check::<EdgesSample>();
        check::<LegLineWire>();
        check::<LinesSample>();
        check::<HeartbeatSample>();
        check::<WireWindows>();
        check::<WindowsSample>();
        assert!(layout::<LinesSample>().contains("LegLineWire.v1:\nf64[3] u"));
    }

    #[test]
    fn bytes_round_trip_at_any_alignment_and_a_wrong_length_is_refused() {
        let s = StateSample::from_joints(7, 3, &[0.1, -0.2], &[1.0, 2.0], None);
        let mut shifted = vec![0u8];
        shifted.extend_from_slice(to_bytes(&s));
        assert_eq!(from_bytes::<StateSample>(&shifted[1..]).unwrap(), s);
        let err = from_bytes::<StateSample>(&shifted).unwrap_err();
        assert!(err.to_string().contains("legservo.StateSample.v3"), "{err}");
        assert!(from_bytes::<CommandSample>(&[]).is_err());
    }
}
