//! Temporally coherent segmentation of sequences: seed propagation, merge and split of clusters, stable cluster identities and events (METHOD.md 4; the paper's sections 3.3 to 3.5).
//!
//! **Status: not implemented yet.** This crate reserves its place in the pipeline
//! (`voxel -> graph -> lle -> kwise -> track -> eval`, see `ARCHITECTURE.md`); it exports
//! nothing, so nothing can mistake it for a working stage.
