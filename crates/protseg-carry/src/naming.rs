//! Dense identities: the parts the embedding finds in a frame, named by the labels carried
//! densely from the previous frame (every voxel of it moved onto this one; docs/method.md 4).
//!
//! Takes, per voxel of the frame, the part it was `found` in (the tracker's clusters, whose
//! ids follow one propagated seed each and so can move when a limb moves far), the label
//! `carried` onto it from the previous frame's labels, and which found parts hold a tip.
//! Guarantees:
//! - each found part is named by the carried id it overlaps most, one found part per id (the
//!   largest overlaps matched first), and a voxel keeps its carried label: the tracker's own
//!   ids never reach the labels, so a seed that slips to the next branch moves no id;
//! - a carried id whose found part is gone (two parts in contact found as one) keeps its
//!   voxels: ids survive contacts;
//! - a found part no carried id names becomes a new part, with a split event, only when it
//!   comes off the body's core (most of its voxels carry the largest part's id; or off any
//!   part, when a part has vanished, whose id it then takes back), holds a tip, is no larger
//!   than the largest carried part but the core (a larger one is a piece of the core the
//!   embedding cut off: a quadruped's tail found with half its trunk), and stays unnamed for
//!   [`Naming::persistence`] consecutive frames; its voxels then take its id: that of a part
//!   which vanished (the one whose mean, relative to the core's, was nearest when last seen;
//!   none, and no birth, when the found part has more than [`REGROW`] times that part's
//!   voxels then),
//!   or, for a part off the core, of a remnant (a carried part no found part names, with
//!   fewer voxels than a [`REMNANT`] share of the new part's; its voxels go to the parts they
//!   were found in), or else an id never used before;
//! - voxels the embedding left out (off the largest component) are `-1`; a voxel with no
//!   carried label takes its part's name.
//!
//! Deliberately moves no voxel and fits nothing: the labels are carried by the caller
//! ([`crate::rigid`]). The found parts' own boundaries are
//! not used: they move from frame to frame, and every move costs consistency
//! (docs/experiments/2026-12-18-dense-naming.md).

use protseg_graph::distance2;
use protseg_track::birth::{Pending, persists};
use protseg_track::{Event, EventKind, NextId};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A carried part with fewer voxels than this share of a new found part's, and no found part
/// of its own, is what is left of a lost part: the new part may take its id back.
pub const REMNANT: f64 = 0.25;

/// A lost part's id goes back to a found part of at most this many times the voxels it had
/// when last seen.
pub const REGROW: f64 = 2.0;

/// What the naming carries from frame to frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Naming {
    /// The ids new parts take.
    pub next_id: NextId,
    /// Found parts (tracker ids) that no carried id named, and for how many consecutive
    /// frames.
    pub unnamed: Pending<u32>,
    /// Consecutive frames a found part must go unnamed before it becomes a new part.
    pub persistence: usize,
    /// Each part of the last frame and its mean less the core's (the largest part's).
    #[serde(default)]
    pub last: Vec<(u32, [f64; 3])>,
    /// Parts that have vanished, each with its mean less the core's when last seen: a new
    /// part takes the id of the nearest of them.
    #[serde(default)]
    pub lost: Vec<(u32, [f64; 3])>,
    /// Each part's voxels on the last frame it was seen.
    #[serde(default)]
    pub sizes: Vec<(u32, usize)>,
}

/// Each part's mean less that of the largest part, from each part's (id, mean, voxels).
fn offsets(means: &[(u32, [f64; 3], usize)]) -> Vec<(u32, [f64; 3])> {
    let Some(core) = means
        .iter()
        .max_by(|a, b| a.2.cmp(&b.2).then(b.0.cmp(&a.0)))
    else {
        return Vec::new();
    };
    let c = core.1;
    means
        .iter()
        .map(|(id, m, _)| (*id, [m[0] - c[0], m[1] - c[1], m[2] - c[2]]))
        .collect()
}

/// What a found part is to the parts lost ([`Naming::restore`]).
enum Back {
    /// The lost part coming back: its id.
    Id(u32),
    /// Nearest a lost part but far larger than it was: a piece of the part it came off.
    Larger,
}

/// One frame as the naming reads it.
struct Frame<'a> {
    points: &'a [[f64; 3]],
    found: &'a [i32],
    carried: &'a [i32],
    tipped: &'a [u32],
}

/// How the found parts overlap the carried ones.
struct Overlaps {
    /// Voxels of each (found part, carried id).
    overlap: BTreeMap<(u32, u32), usize>,
    /// Voxels of each found part.
    sizes: BTreeMap<u32, usize>,
    /// Voxels of each carried id.
    carried_sizes: BTreeMap<u32, usize>,
    /// The body's core: the largest carried part.
    core: Option<u32>,
    /// The largest carried part but the core: a new protrusion is no larger (a found part
    /// bigger than that is a piece of the core the embedding cut off).
    largest_limb: Option<usize>,
}

impl Overlaps {
    fn of(found: &[i32], carried: &[i32]) -> Overlaps {
        let mut overlap: BTreeMap<(u32, u32), usize> = BTreeMap::new();
        let mut sizes: BTreeMap<u32, usize> = BTreeMap::new();
        for (&f, &c) in found.iter().zip(carried) {
            let Ok(f) = u32::try_from(f) else { continue };
            *sizes.entry(f).or_insert(0) += 1;
            if let Ok(c) = u32::try_from(c) {
                *overlap.entry((f, c)).or_insert(0) += 1;
            }
        }
        let mut carried_sizes: BTreeMap<u32, usize> = BTreeMap::new();
        for c in carried.iter().filter_map(|&c| u32::try_from(c).ok()) {
            *carried_sizes.entry(c).or_insert(0) += 1;
        }
        let core = carried_sizes
            .iter()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            .map(|(c, _)| *c);
        let largest_limb = carried_sizes
            .iter()
            .filter(|(c, _)| Some(**c) != core)
            .map(|(_, &n)| n)
            .max();
        Overlaps {
            overlap,
            sizes,
            carried_sizes,
            core,
            largest_limb,
        }
    }

    /// The carried id the found part `f` overlaps most.
    fn parent(&self, f: u32) -> Option<u32> {
        self.overlap
            .iter()
            .filter(|((g, _), _)| *g == f)
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            .map(|((_, c), _)| *c)
    }
}

/// The names given so far on a frame.
struct Names {
    /// Each named found part's id.
    name_of: BTreeMap<u32, u32>,
    /// The ids given, in order.
    named: Vec<u32>,
    /// The ids of the parts born on this frame.
    new: Vec<u32>,
}

impl Names {
    /// Each found part named by the carried id it overlaps most, one found part per id, the
    /// largest overlaps first (ties by found part, then carried id).
    fn matched(o: &Overlaps) -> Names {
        let mut pairs: Vec<((u32, u32), usize)> = o.overlap.iter().map(|(k, v)| (*k, *v)).collect();
        pairs.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut names = Names {
            name_of: BTreeMap::new(),
            named: Vec::new(),
            new: Vec::new(),
        };
        for ((f, c), _) in pairs {
            if !names.name_of.contains_key(&f) && !names.named.contains(&c) {
                names.name_of.insert(f, c);
                names.named.push(c);
            }
        }
        names
    }

    /// Each voxel's label: its carried one, but for a new part's voxels (and a voxel with no
    /// carried label), which take its found part's name; `-1` off the embedding.
    fn labels(&self, found: &[i32], carried: &[i32]) -> Vec<i32> {
        found
            .iter()
            .zip(carried)
            .map(|(&f, &c)| {
                let Ok(f) = u32::try_from(f) else { return -1 };
                match self.name_of.get(&f) {
                    Some(&id) if c < 0 || self.new.contains(&id) => id as i32,
                    // A remnant's voxels outside the part that took its id back.
                    Some(&id) if self.new.contains(&(c as u32)) => id as i32,
                    _ => c,
                }
            })
            .collect()
    }
}

impl Naming {
    /// A naming whose new parts take their ids from `ids`.
    pub fn new(ids: NextId, persistence: usize) -> Self {
        Naming {
            next_id: ids,
            unnamed: Pending::default(),
            persistence,
            last: Vec::new(),
            lost: Vec::new(),
            sizes: Vec::new(),
        }
    }

    /// The frame's labels and its split events, for the voxels at `points`; `tipped` lists
    /// the found parts that hold a tip (a protrusion's end).
    pub fn name(
        &mut self,
        points: &[[f64; 3]],
        found: &[i32],
        carried: &[i32],
        tipped: &[u32],
    ) -> (Vec<i32>, Vec<Event>) {
        let overlaps = Overlaps::of(found, carried);
        let mut names = Names::matched(&overlaps);
        let frame = Frame {
            points,
            found,
            carried,
            tipped,
        };
        let events = self.births(&frame, &overlaps, &mut names);
        let labels = names.labels(found, carried);
        let means = protseg_graph::label_means(points, &labels);
        let now = offsets(&means);
        let gone = self
            .last
            .iter()
            .filter(|(id, _)| !now.iter().any(|n| n.0 == *id));
        self.lost.extend(gone);
        self.lost.retain(|(id, _)| !now.iter().any(|n| n.0 == *id));
        self.last = now;
        for &(id, _, n) in &means {
            match self.sizes.iter_mut().find(|s| s.0 == id) {
                Some(s) => s.1 = n,
                None => self.sizes.push((id, n)),
            }
        }
        (labels, events)
    }

    /// The found parts no carried id names that become new parts on this frame (named in
    /// `names`), and their split events; the others are pending.
    fn births(&mut self, frame: &Frame<'_>, o: &Overlaps, names: &mut Names) -> Vec<Event> {
        let mut events = Vec::new();
        let mut unnamed = Vec::new();
        let lost: Vec<u32> = o
            .sizes
            .keys()
            .copied()
            .filter(|f| !names.name_of.contains_key(f))
            .collect();
        for f in lost {
            let streak = self.unnamed.seen(&f);
            let too_large = o.largest_limb.is_some_and(|n| o.sizes[&f] > n);
            let parent = o.parent(f);
            // Only the body's core (the largest carried part) grows new protrusions, and a
            // protrusion ends in a tip: a limb found in two pieces is still one limb, and the
            // core found in two pieces is still the core. A part that vanished into another
            // (a swung arm carried onto the leg) may come back from it, with its own id.
            if !persists(streak, self.persistence)
                || (parent != o.core && self.lost.is_empty())
                || !frame.tipped.contains(&f)
                || too_large
            {
                unnamed.push((f, streak));
                continue;
            }
            let remnants = if parent == o.core {
                self.remnants(o, names, o.sizes[&f])
            } else {
                Vec::new()
            };
            let restored = o
                .core
                .and_then(|core| self.restore(frame, (f, o.sizes[&f]), core, &remnants));
            let id = match restored {
                Some(Back::Id(id)) => id,
                Some(Back::Larger) => {
                    unnamed.push((f, streak));
                    continue;
                }
                None if parent != o.core => {
                    unnamed.push((f, streak));
                    continue;
                }
                None => self.next_id.take(),
            };
            if let Some(parent) = parent {
                events.push(Event {
                    kind: EventKind::Split,
                    clusters: vec![parent, id],
                    into: id,
                });
            }
            names.name_of.insert(f, id);
            names.named.push(id);
            names.new.push(id);
        }
        self.unnamed = Pending(unnamed);
        events
    }

    /// Carried ids no found part names, with fewer voxels than a [`REMNANT`] share of a new
    /// part's `size`, each with its mean less the core's on the last frame: what is left of a
    /// part that vanished into the core (a fast-swung arm carried onto the body but for its
    /// shoulder end), which a new part coming off the core may be.
    fn remnants(&self, o: &Overlaps, names: &Names, size: usize) -> Vec<(u32, [f64; 3])> {
        let small = |c: &u32| {
            o.carried_sizes
                .get(c)
                .is_some_and(|&n| (n as f64) < REMNANT * size as f64)
        };
        self.last
            .iter()
            .filter(|(c, _)| !names.named.contains(c) && small(c))
            .copied()
            .collect()
    }

    /// The vanished part whose mean, relative to the core's, was nearest to where the found
    /// part `f` (of `size` voxels) is now (relative to the voxels carrying the `core` id), taken off the list of
    /// lost parts; `remnants` (each with its mean less the core's last frame) are candidates
    /// too. [`Back::Larger`] when `f` has more than [`REGROW`] times the voxels that part had
    /// when last seen.
    fn restore(
        &mut self,
        frame: &Frame<'_>,
        (f, size): (u32, usize),
        core: u32,
        remnants: &[(u32, [f64; 3])],
    ) -> Option<Back> {
        let Frame {
            points,
            found,
            carried,
            ..
        } = *frame;
        if self.lost.is_empty() && remnants.is_empty() {
            return None;
        }
        let mean_where = |keep: &dyn Fn(usize) -> bool| {
            let (n, sum) = (0..points.len())
                .filter(|&i| keep(i))
                .fold((0usize, [0.0; 3]), |(n, s), i| {
                    (n + 1, [0, 1, 2].map(|k| s[k] + points[i][k]))
                });
            (n > 0).then(|| sum.map(|x| x / n as f64))
        };
        let here = mean_where(&|i| found[i] == f as i32)?;
        let centre = mean_where(&|i| carried[i] == core as i32)?;
        let offset: [f64; 3] = [0, 1, 2].map(|k| here[k] - centre[k]);
        let distance = |lost: &(u32, [f64; 3])| distance2(&lost.1, &offset);
        let nearest = *self
            .lost
            .iter()
            .chain(remnants)
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))?;
        // A lost part comes back about as large as it went: a found part far larger is the
        // embedding's cut of the part it came off (on the cow, a leg's id took 805 voxels of
        // trunk where the leg had last had 68).
        let went = self.sizes.iter().find(|s| s.0 == nearest.0).map(|s| s.1);
        if went.is_some_and(|n| size as f64 > REGROW * n as f64) {
            return Some(Back::Larger);
        }
        self.lost.retain(|l| l.0 != nearest.0);
        Some(Back::Id(nearest.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` points along x.
    fn line(n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|i| [i as f64, 0.0, 0.0]).collect()
    }

    #[test]
    fn the_carried_labels_name_the_parts_whatever_the_tracker_calls_them() {
        let mut naming = Naming::new(NextId(10), 2);
        // The tracker swapped its ids 1 and 2; the carried labels did not.
        let found = [2, 2, 2, 1, 1, 1, 3, 3];
        let carried = [5, 5, 5, 7, 7, 7, 9, 9];
        let (labels, events) = naming.name(&line(8), &found, &carried, &[1, 2, 3]);
        assert_eq!(labels, carried.to_vec());
        assert!(events.is_empty());
        // A voxel with no carried label takes its part's name; one the embedding left out
        // stays out.
        let (labels, _) = naming.name(&line(4), &[2, 2, 2, -1], &[5, -1, 5, 5], &[]);
        assert_eq!(labels, vec![5, 5, 5, -1]);
    }

    #[test]
    fn parts_in_contact_keep_their_ids_and_a_new_part_must_persist() {
        let mut naming = Naming::new(NextId(10), 2);
        // Two hands found as one part: each keeps its voxels.
        let (labels, _) = naming.name(&line(6), &[1, 1, 1, 1, 0, 0], &[5, 5, 6, 6, 0, 0], &[1]);
        assert_eq!(labels, vec![5, 5, 6, 6, 0, 0]);
        // A part no carried id names: carried labels for one frame, an id on the second, that
        // of the part which vanished (6) rather than a new one.
        let found = [1, 1, 4, 4, 0, 0];
        let carried = [5, 5, 5, 5, 0, 0];
        let (labels, events) = naming.name(&line(6), &found, &carried, &[4]);
        assert_eq!(labels, vec![5, 5, 5, 5, 0, 0]);
        assert!(events.is_empty());
        let (labels, events) = naming.name(&line(6), &found, &carried, &[4]);
        assert_eq!(labels, vec![5, 5, 6, 6, 0, 0]);
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].clusters, vec![5, 6]);
        // With no part lost, a new id.
        let found = [1, 1, 1, 7, 7, 0, 0, 0];
        let carried = [5, 5, 5, 5, 5, 6, 6, 0];
        naming.name(&line(8), &found, &carried, &[7]);
        let (labels, _) = naming.name(&line(8), &found, &carried, &[7]);
        assert_eq!(labels, vec![5, 5, 5, 10, 10, 6, 6, 0]);
    }

    #[test]
    fn a_found_part_larger_than_every_limb_is_not_a_new_part() {
        let mut naming = Naming::new(NextId(10), 1);
        // The core (5, eight voxels) and one limb (6, two voxels); the embedding cuts three
        // voxels off the core, tip and all.
        let found = [1, 1, 1, 1, 1, 7, 7, 7, 0, 0];
        let carried = [5, 5, 5, 5, 5, 5, 5, 5, 6, 6];
        for _ in 0..3 {
            let (labels, events) = naming.name(&line(10), &found, &carried, &[7]);
            assert_eq!(labels, carried.to_vec());
            assert!(events.is_empty());
        }
        // Two voxels, no larger than the limb: a new part.
        let found = [1, 1, 1, 1, 1, 1, 7, 7, 0, 0];
        let (labels, events) = naming.name(&line(10), &found, &carried, &[7]);
        assert_eq!(labels, vec![5, 5, 5, 5, 5, 5, 10, 10, 6, 6]);
        assert_eq!(events.len(), 1);
    }

    #[test]
    fn a_part_that_comes_back_gets_its_old_id() {
        let mut naming = Naming::new(NextId(10), 1);
        let points = line(8);
        // The core (0) and an arm (5) at its end.
        let (labels, _) = naming.name(
            &points,
            &[0, 0, 0, 0, 0, 0, 1, 1],
            &[0, 0, 0, 0, 0, 0, 5, 5],
            &[1],
        );
        assert_eq!(labels, vec![0, 0, 0, 0, 0, 0, 5, 5]);
        // The arm folds into the core: its id vanishes.
        let (labels, _) = naming.name(&points, &[0; 8], &[0; 8], &[]);
        assert_eq!(labels, vec![0; 8]);
        // It comes out again where it was: its old id, not a new one.
        let (labels, events) = naming.name(&points, &[0, 0, 0, 0, 0, 0, 1, 1], &[0; 8], &[1]);
        assert_eq!(labels, vec![0, 0, 0, 0, 0, 0, 5, 5]);
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].into, 5);
        assert_eq!(naming.next_id, NextId(10));
    }

    #[test]
    fn a_found_part_far_larger_than_the_lost_part_does_not_take_its_id() {
        let mut naming = Naming::new(NextId(10), 1);
        let points = line(8);
        // The core (0) and an arm (5) of two voxels at its end; the arm folds into the core.
        naming.name(
            &points,
            &[0, 0, 0, 0, 0, 0, 1, 1],
            &[0, 0, 0, 0, 0, 0, 5, 5],
            &[1],
        );
        naming.name(&points, &[0; 8], &[0; 8], &[]);
        // Five voxels found there: a piece of the core, not the arm back, and no new part.
        let (labels, events) = naming.name(&points, &[0, 0, 0, 1, 1, 1, 1, 1], &[0; 8], &[1]);
        assert_eq!(labels, vec![0; 8]);
        assert!(events.is_empty());
        assert_eq!(naming.next_id, NextId(10));
    }

    #[test]
    fn a_part_lost_but_for_a_remnant_comes_back_with_its_id() {
        let points = line(18);
        // The core (0), a leg (6) and an arm (5) of five voxels.
        let found = [0, 0, 0, 0, 0, 0, 0, 0, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1];
        let carried = [0, 0, 0, 0, 0, 0, 0, 0, 6, 6, 6, 6, 6, 5, 5, 5, 5, 5];
        // The arm carried onto the core but for one voxel, which the core's found part holds.
        let mut onto = carried;
        onto[13..].fill(0);
        onto[3] = 5;
        let mut naming = Naming::new(NextId(10), 1);
        naming.name(&points, &found, &carried, &[1, 2]);
        // The arm found where it went takes its id back, and the remnant goes to the core.
        let (labels, events) = naming.name(&points, &found, &onto, &[1, 2]);
        assert_eq!(labels, carried.to_vec());
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].into, 5);
        assert_eq!(naming.next_id, NextId(10));
        // A carried part of a quarter of the found part's voxels or more is no remnant: the
        // arm found in four voxels is a new part.
        let mut found = found;
        found[13] = 0;
        let mut naming = Naming::new(NextId(10), 1);
        naming.name(&points, &found, &carried, &[1, 2]);
        let (labels, _) = naming.name(&points, &found, &onto, &[1, 2]);
        let mut new = onto;
        new[14..].fill(10);
        assert_eq!(labels, new.to_vec());
    }

    #[test]
    fn only_a_part_off_the_core_takes_a_remnants_id() {
        let points = line(32);
        // The core (0), a leg (6) of twelve voxels and an arm (5); the arm is lost but for one
        // voxel, and the embedding finds five voxels of the leg on their own.
        let mut found = [0; 32];
        found[16..28].fill(2);
        found[28..].fill(1);
        let mut carried = [0; 32];
        carried[16..28].fill(6);
        carried[28..].fill(5);
        let mut naming = Naming::new(NextId(10), 1);
        naming.name(&points, &found, &carried, &[1, 2]);
        let mut onto = carried;
        onto[28..].fill(0);
        onto[3] = 5;
        let mut leg_piece = found;
        leg_piece[28..].fill(0);
        leg_piece[23..28].fill(3);
        let (labels, events) = naming.name(&points, &leg_piece, &onto, &[2, 3]);
        assert_eq!(labels, onto.to_vec());
        assert!(events.is_empty());
    }

    #[test]
    fn a_part_carried_onto_a_neighbour_comes_back_from_it() {
        let mut naming = Naming::new(NextId(10), 1);
        let points = line(12);
        // The core (0), a leg (6) and an arm (5).
        let found = [0, 0, 0, 0, 0, 0, 2, 2, 2, 2, 1, 1];
        let carried = [0, 0, 0, 0, 0, 0, 6, 6, 6, 6, 5, 5];
        naming.name(&points, &found, &carried, &[1, 2]);
        // The arm is carried onto the leg: its id vanishes.
        let onto = [0, 0, 0, 0, 0, 0, 6, 6, 6, 6, 6, 6];
        let one = [0, 0, 0, 0, 0, 0, 2, 2, 2, 2, 2, 2];
        let (labels, _) = naming.name(&points, &one, &onto, &[2]);
        assert_eq!(labels, onto.to_vec());
        // The embedding finds it again, inside the leg's carried voxels: its old id.
        let (labels, events) = naming.name(&points, &found, &onto, &[1, 2]);
        assert_eq!(labels, carried.to_vec());
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].clusters, vec![6, 5]);
        // With nothing lost, a limb found in two pieces stays one limb.
        let mut naming = Naming::new(NextId(10), 1);
        for _ in 0..2 {
            let (labels, events) = naming.name(&points, &found, &onto, &[1, 2]);
            assert_eq!(labels, onto.to_vec());
            assert!(events.is_empty());
        }
    }
}
