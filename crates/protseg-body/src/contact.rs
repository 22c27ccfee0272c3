//! Visible protrusions: a protrusion is visible when, in the voxelised frame, it touches no
//! other part of the body away from its own base.

use crate::grid::{EMPTY, LabelGrid, neighbours26};
use crate::model::Body;
use crate::shape::Transform;
use protseg_graph::UnionFind;

/// Fraction of a protrusion's length, measured from its base joint, within which contact
/// with the body is the protrusion's own attachment (a thigh against the other thigh at the
/// crotch, an upper arm against the chest at the shoulder) and does not count.
pub const BASE_CLEARANCE: f64 = 0.3;

/// Counts the visible protrusions of a voxelised frame.
///
/// Protrusions that touch each other (hands in a clap, legs held together) are seen as one;
/// a protrusion that touches the core of the body (an arm resting on the torso), or touches
/// one that does, is not seen at all; a protrusion with no voxels (a missing head) is not
/// seen. Two cells touch when they are among each other's 26 neighbours.
pub fn visible_protrusions(grid: &LabelGrid, model: &Body, world: &[Transform]) -> u32 {
    let n = model.protrusions.len();
    let mut group = vec![n; model.links.len()]; // n = the core
    for (p, prot) in model.protrusions.iter().enumerate() {
        for &l in &prot.links {
            group[l] = p;
        }
    }
    let clearance: Vec<f64> = model
        .protrusion_lengths()
        .iter()
        .map(|len| BASE_CLEARANCE * len)
        .collect();
    let bases: Vec<_> = model
        .protrusions
        .iter()
        .map(|p| world[p.links[0]].translation)
        .collect();
    let away_from_base =
        |cell: [i32; 3], p: usize| (grid.centre(cell) - bases[p]).norm() > clearance[p];

    let mut sets = UnionFind::new(n);
    let mut touches_core = vec![false; n];
    let mut present = vec![false; n];
    for (i, &label) in grid.labels.iter().enumerate() {
        if label < 0 {
            continue;
        }
        let a = group[label as usize];
        if a < n {
            present[a] = true;
        }
        let c = grid.cell(i);
        for o in neighbours26() {
            let d = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
            let other = grid.label(d);
            if other == EMPTY || other < 0 {
                continue;
            }
            let b = group[other as usize];
            if a == b || a == n {
                continue;
            }
            if !away_from_base(c, a) {
                continue;
            }
            if b == n {
                touches_core[a] = true;
            } else if away_from_base(d, b) {
                sets.union(a, b);
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|p| sets.find(p)).collect();
    let mut hidden = vec![false; n];
    for (&root, &touches) in roots.iter().zip(&touches_core) {
        hidden[root] |= touches;
    }
    let mut counted = vec![false; n];
    for (&root, &here) in roots.iter().zip(&present) {
        if here && !hidden[root] {
            counted[root] = true;
        }
    }
    counted.iter().filter(|&&c| c).count() as u32
}
