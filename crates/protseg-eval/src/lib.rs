//! Scores of a segmentation against ground truth: coarsening, segmentation and consistency scores, purity, adjusted Rand index and NMI (METHOD.md 6; the paper's section 4.2).
//!
//! **Status: not implemented yet.** This crate reserves its place in the pipeline
//! (`voxel -> graph -> lle -> kwise -> track -> eval`, see `ARCHITECTURE.md`); it exports
//! nothing, so nothing can mistake it for a working stage.
