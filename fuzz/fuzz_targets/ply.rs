#![no_main]
//! Any bytes: the ply reader returns a value or an error, and never panics or hangs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = protseg_voxel::ply::parse(data);
});
