//! Branch terminations, the number of clusters and k-wise (hypergraph) clustering of an embedded cloud, seeded (METHOD.md 2 and 3; the paper's sections 3.1 and 3.2).
//!
//! **Status: not implemented yet.** This crate reserves its place in the pipeline
//! (`voxel -> graph -> lle -> kwise -> track -> eval`, see `ARCHITECTURE.md`); it exports
//! nothing, so nothing can mistake it for a working stage.
