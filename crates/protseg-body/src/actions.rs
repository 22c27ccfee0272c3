//! The action datasets: every motion of the human model played by several bodies, at two
//! speeds, each time with its own seed, heading and [`Style`], labelled by the motion's name.
//!
//! Two sets of the same make: the tuning set, on which an action classifier's options may be
//! chosen, and the validation set (other bodies, other seeds), which nobody tunes on. In each,
//! every action is played by six bodies, every frame and every second frame, twice: 24
//! sequences per action, 216 in all.

use crate::corrupt::{Corruption, Corruptions};
use crate::motion::Style;
use crate::rng::Rng;
use crate::sequence::{Spec, Variation};

/// Voxels of body height of every sequence, unless asked otherwise.
pub const HEIGHT: u32 = 48;

/// Which of the two sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Set {
    /// The set a classifier's options may be chosen on.
    Tuning,
    /// The set nobody tunes on.
    Validation,
}

impl Set {
    /// `tuning` or `validation`.
    pub fn name(self) -> &'static str {
        match self {
            Set::Tuning => "tuning",
            Set::Validation => "validation",
        }
    }

    /// The six bodies, as (limbs, girth) times the model's ([`Variation`]).
    pub fn bodies(self) -> [(f64, f64); 6] {
        match self {
            Set::Tuning => [
                (0.85, 0.9),
                (0.85, 1.15),
                (1.0, 1.0),
                (1.0, 1.25),
                (1.15, 0.9),
                (1.15, 1.1),
            ],
            Set::Validation => [
                (0.8, 1.0),
                (0.9, 1.2),
                (0.95, 0.85),
                (1.05, 1.1),
                (1.1, 0.95),
                (1.2, 1.2),
            ],
        }
    }

    fn first_seed(self) -> u64 {
        match self {
            Set::Tuning => 1000,
            Set::Validation => 5000,
        }
    }
}

/// One sequence of a set.
#[derive(Debug, Clone)]
pub struct ActionSpec {
    /// A name unique in the set: `ACTION-bBODY-eEVERY-sSEED`.
    pub name: String,
    /// The action (the human motion's name).
    pub action: &'static str,
    /// The body, an index into [`Set::bodies`].
    pub body: usize,
    /// What to generate.
    pub spec: Spec,
}

/// The style of the sequence with `seed`, drawn from it: the movement 0.75 to 1.05 times as
/// large, 0.8 to 1.25 times as long, every key jittered fully (up to 10 degrees and half its
/// gaps), left and right swapped half the time, a cycle started anywhere.
pub fn style(seed: u64) -> Style {
    let mut rng = Rng::keyed(seed, &[7]);
    let mut between = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
    Style {
        amplitude: between(0.75, 1.05),
        tempo: between(0.8, 1.25),
        jitter: 1.0,
        mirror: between(0.0, 1.0) < 0.5,
        phase: between(0.0, 1.0),
    }
}

/// Every sequence of `set` at `height` voxels of body height, by action, body, speed (every
/// frame, then every second frame) and repetition. Each has light boundary noise (0.1) and
/// faces a heading of its own.
pub fn action_set(set: Set, height: u32) -> Vec<ActionSpec> {
    let actions: Vec<&'static str> = crate::human::motions(&crate::human::model())
        .iter()
        .map(|m| m.name)
        .collect();
    let mut out = Vec::new();
    let mut seed = set.first_seed();
    for action in actions {
        for (body, &(limbs, girth)) in set.bodies().iter().enumerate() {
            for every in [1usize, 2] {
                for _ in 0..2 {
                    seed += 1;
                    let spec = Spec {
                        height,
                        every,
                        seed,
                        variation: Variation {
                            motion: Some(action.to_string()),
                            limbs,
                            girth,
                            facing: (seed as f64 * 137.508) % 360.0,
                            style: style(seed),
                        },
                        corruptions: Corruptions {
                            noise: Some(Corruption {
                                strength: 0.1,
                                seed: None,
                            }),
                            ..Default::default()
                        },
                        ..Spec::new("walk")
                    };
                    out.push(ActionSpec {
                        name: format!("{action}-b{body}-e{every}-s{seed}"),
                        action,
                        body,
                        spec,
                    });
                }
            }
        }
    }
    out
}
