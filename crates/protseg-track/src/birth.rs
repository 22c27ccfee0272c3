//! Births: the one rule by which every method that finds new parts makes one (the tracker's
//! splits in the `topology` module, the default's new parts in `protseg-carry`'s naming).
//!
//! - Evidence for a change (a branch without a seed, a found part no carried id names, a
//!   merge) is acted on only once it has been seen for `persistence` consecutive frames
//!   ([`Pending`]): a tip that flickers on a coarse frame makes nothing.
//! - A new part takes an id never used before in its sequence ([`NextId`]), but for a part that
//!   vanished and comes back, which takes its own (decided by the caller).
//!
//! Deliberately decides nothing about what counts as evidence: that is each caller's.

use serde::{Deserialize, Serialize};

/// The next id a new part takes: every id below it has been used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NextId(pub u32);

impl NextId {
    /// The first id after every id in `labels` (`-1` and other negative labels are none).
    pub fn after(labels: &[i32]) -> NextId {
        NextId(labels.iter().max().map_or(0, |&m| (m + 1).max(0) as u32))
    }

    /// A new id, never given before.
    pub fn take(&mut self) -> u32 {
        self.0 += 1;
        self.0 - 1
    }
}

/// Evidence seen on the last frames and not yet acted on: each key with the number of
/// consecutive frames, up to the last one, it has been seen in.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Pending<K>(pub Vec<(K, usize)>);

impl<K> Default for Pending<K> {
    fn default() -> Self {
        Pending(Vec::new())
    }
}

impl<K: PartialEq> Pending<K> {
    /// For how many consecutive frames `key` has been seen, counting the frame now: one more
    /// than on the last frame, or 1 if it was not pending then.
    pub fn seen(&self, key: &K) -> usize {
        1 + self.0.iter().find(|(k, _)| k == key).map_or(0, |(_, n)| *n)
    }
}

/// Whether evidence seen for `streak` consecutive frames is acted on, under `persistence`.
pub fn persists(streak: usize, persistence: usize) -> bool {
    streak >= persistence
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_never_given_twice_and_start_after_the_labels() {
        let mut ids = NextId::after(&[-1, 3, 0, 2]);
        assert_eq!((ids.take(), ids.take()), (4, 5));
        assert_eq!(NextId::after(&[-1, -1]), NextId(0));
        assert_eq!(NextId::after(&[]), NextId(0));
    }

    #[test]
    fn evidence_counts_consecutive_frames() {
        let pending = Pending(vec![(vec![3u32], 2), (vec![5], 1)]);
        assert_eq!(pending.seen(&vec![3]), 3);
        assert_eq!(pending.seen(&vec![4]), 1);
        assert!(persists(2, 2) && !persists(1, 2));
    }
}
