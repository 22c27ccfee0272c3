#![no_main]
//! Any bytes: the binvox reader returns a value or an error, and never panics or hangs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(grid) = protseg_voxel::binvox::parse(data) { for c in grid.cells.iter().take(16) { let _ = grid.centre(*c); } }
});
