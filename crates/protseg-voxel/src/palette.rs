//! The fixed label palette: cluster id `i` has the same colour in every frame and every file.
//!
//! The first seven colours are Okabe and Ito's set, distinguishable under the common colour
//! vision deficiencies; the next seventeen are Paul Tol's "muted" and "light" qualitative
//! schemes. Ids beyond 24 repeat the cycle. Unassigned voxels (negative ids) are grey.

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// The colour of unassigned voxels (label `-1`).
pub const UNASSIGNED: Rgb = [160, 160, 160];

/// The cycle of label colours.
pub const COLOURS: [Rgb; 24] = [
    [230, 159, 0],   // orange
    [86, 180, 233],  // sky blue
    [0, 158, 115],   // bluish green
    [240, 228, 66],  // yellow
    [0, 114, 178],   // blue
    [213, 94, 0],    // vermillion
    [204, 121, 167], // reddish purple
    [204, 102, 119], // rose
    [51, 34, 136],   // indigo
    [221, 204, 119], // sand
    [17, 119, 51],   // green
    [136, 204, 238], // cyan
    [136, 34, 85],   // wine
    [68, 170, 153],  // teal
    [153, 153, 51],  // olive
    [170, 68, 153],  // purple
    [119, 170, 221], // light blue
    [238, 136, 102], // light orange
    [255, 170, 187], // pink
    [170, 170, 0],   // light olive
    [187, 204, 51],  // pear
    [68, 187, 153],  // mint
    [238, 221, 136], // light yellow
    [153, 221, 255], // light cyan
];

/// The colour of label `label`.
pub fn colour(label: i32) -> Rgb {
    match usize::try_from(label) {
        Ok(i) => COLOURS[i % COLOURS.len()],
        Err(_) => UNASSIGNED,
    }
}
