//! What a finished protseg run shows, read from its directory through `protseg-run`: its
//! scores against ground truth and their plots ([`report`]), pictures and GIFs ([`pictures`]),
//! one HTML page to look through it ([`viewer`]), labelled PLY files ([`export`]) and the
//! motion: poses, joint angles and a BVH skeleton ([`motion`]).
//!
//! Deliberately writes nothing into a run directory and segments nothing; every file it writes
//! goes through the overwrite rule ([`protseg_run::target`]).

pub mod export;
pub mod motion;
pub mod motion_scores;
pub mod pictures;
pub mod report;
pub mod viewer;
