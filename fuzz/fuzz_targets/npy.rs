#![no_main]
//! Any bytes: the npy reader returns a value or an error, and never panics or hangs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = protseg_voxel::npy::decode(data); let _ = protseg_voxel::npy::decode_i32(data);
});
