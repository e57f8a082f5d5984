//! Every robot's sample decoders on arbitrary bytes: each input is read as
//! each wire type whose size it has (the first bytes choose which robot
//! first), then decoded as every robot's. Nothing may panic; an accepted
//! sample decodes to finite numbers (the decoders check it).

#![no_main]

use libfuzzer_sys::fuzz_target;
use messages::{from_bytes, CommandSample, EdgesSample, LinesSample, StateSample};
use robots::{with_robot, Kind};
use robots::Robot;

fn decode<R: Robot>(data: &[u8]) {
        // a short input is padded with itself, so every type gets tried
        let bytes: Vec<u8> = data.iter().copied().cycle().take(1 << 16).collect();
        let take = |n: usize| &bytes[..n.min(bytes.len())];
        if let Ok(w) = from_bytes::<StateSample>(take(std::mem::size_of::<StateSample>())) {
            let _ = R::decode_state(&w);
        }
        if let Ok(w) = from_bytes::<EdgesSample>(take(std::mem::size_of::<EdgesSample>())) {
            let _ = R::decode_edges(&w);
        }
        if let Ok(w) = from_bytes::<LinesSample>(take(std::mem::size_of::<LinesSample>())) {
            let _ = R::decode_lines(&w);
        }
        if let Ok(w) = from_bytes::<CommandSample>(take(std::mem::size_of::<CommandSample>())) {
            let _ = R::decode_command(&w);
        }
}

fuzz_target!(|data: &[u8]| {
    if data.is_empty() {
        return;
    }
    for kind in Kind::ALL {
        with_robot!(kind, R => decode::<R>(data));
    }
});
