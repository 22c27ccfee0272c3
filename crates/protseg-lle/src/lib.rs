//! Locally linear embedding of voxel sets: reconstruction weights in scikit-learn's convention, the sparse matrix `M = (I - W)^T (I - W)` and the eigensolver for its smallest eigenpairs (METHOD.md 1; the paper's section 2.1).
//!
//! **Status: not implemented yet.** This crate reserves its place in the pipeline
//! (`voxel -> graph -> lle -> kwise -> track -> eval`, see `ARCHITECTURE.md`); it exports
//! nothing, so nothing can mistake it for a working stage.
