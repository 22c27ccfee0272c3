//! Neighbourhood graphs of voxel sets: the k nearest neighbours of every point with deterministic tie-breaking, radius neighbourhoods, connected components of the symmetrised k-NN graph, geodesic distances (METHOD.md 1.1, 1.6, 7; the paper's sections 2.1 and 4.4.1).
//!
//! **Status: not implemented yet.** This crate reserves its place in the pipeline
//! (`voxel -> graph -> lle -> kwise -> track -> eval`, see `ARCHITECTURE.md`); it exports
//! nothing, so nothing can mistake it for a working stage.
