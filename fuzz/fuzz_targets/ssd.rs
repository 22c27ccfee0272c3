#![no_main]
//! Any bytes: the SSD bone-weights reader returns a value or an error, and never panics or hangs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = protseg_voxel::ssd::parse(data);
});
