//! Tests of the synthetic bodies against what they are built to be.
#![allow(clippy::unwrap_used)]

use protseg_body::grid::LabelGrid;
use protseg_body::sequence::{model_and_motion, placed_pose};
use protseg_body::shape::Primitive;
use protseg_body::{Corruption, Corruptions, FIXTURES, Spec, Up, generate, hand, human, quadruped};
use protseg_voxel::fixture::encode_fixture;
use std::f64::consts::PI;

fn spec(name: &str, height: u32, frames: Option<usize>) -> Spec {
    let mut s = Spec::new(name);
    s.height = height;
    s.frames = frames;
    s
}

/// Voxelising a convex solid K with cubes of edge h gives a volume N h^3 between the volumes
/// of K shrunk and grown by the half-diagonal d = h sqrt(3) / 2: every cube of an inside
/// centre lies in K grown by d, and the cubes cover K shrunk by d. For a capsule of radius r
/// those are the capsules of radii r - d and r + d; for an ellipsoid with smallest semi-axis
/// a, K grown by d lies in K scaled by 1 + d / a about its centre, and K scaled by 1 - d / a
/// lies in K shrunk by d.
#[test]
fn link_volumes_match_closed_form_within_voxelisation_error() {
    for model in [human::model(), hand::model(), quadruped::model()] {
        let world = model.forward(&model.rest);
        for height in [100u32, 200, 400] {
            let h = model.extent() / height as f64;
            let d = h * 3f64.sqrt() / 2.0;
            for (id, link) in model.links.iter().enumerate() {
                let [shape] = link.shapes.as_slice() else {
                    continue; // unions of primitives have no closed-form volume
                };
                let shape = shape.transformed(&world[id]);
                let (lo, hi) = shape.aabb();
                let mut grid = LabelGrid::covering(lo, hi, h, 1);
                grid.rasterise(id, &shape);
                let volume = grid.labels.iter().filter(|&&l| l >= 0).count() as f64 * h.powi(3);
                let (low, high) = match &shape {
                    Primitive::Capsule { a, b, radius } => {
                        let v = |r: f64| PI * r * r * (a - b).norm() + 4.0 / 3.0 * PI * r.powi(3);
                        (v((radius - d).max(0.0)), v(radius + d))
                    }
                    Primitive::Ellipsoid { semi_axes, .. } => {
                        let s = d / semi_axes.min();
                        let v = shape.volume();
                        (v * (1.0 - s).max(0.0).powi(3), v * (1.0 + s).powi(3))
                    }
                };
                assert!(
                    volume >= low && volume <= high,
                    "{} {} at height {height}: voxel volume {volume:.3e} outside [{low:.3e}, {high:.3e}] (closed form {:.3e})",
                    model.name,
                    link.name,
                    shape.volume()
                );
            }
        }
    }
}

#[test]
fn every_fixture_is_consistent() {
    for (name, _, _) in FIXTURES {
        let seq = generate(&spec(name, 48, Some(3))).unwrap();
        let m = &seq.manifest;
        assert_eq!(m.frames.len(), 3);
        assert_eq!(m.visible_protrusions.len(), 3);
        assert_eq!(m.joint_positions.len(), 3);
        for frame in &seq.frames {
            assert_eq!(frame.points.len(), frame.truth.len(), "{name}");
        }
        for link in 0..m.links.len() as i32 {
            assert!(
                seq.frames[0].truth.contains(&link),
                "{name}: link {} absent from frame 0",
                m.links[link as usize]
            );
        }
        for segmentation in ["limbs", "extremities", "bulk"] {
            let map = &m.apriori[segmentation];
            for link in &m.links {
                assert!(
                    map.contains_key(link),
                    "{name}: {segmentation} misses {link}"
                );
            }
        }
    }
}

#[test]
fn motions_have_the_advertised_lengths() {
    for (name, _, _) in FIXTURES {
        let (_, motion) = model_and_motion(name).unwrap();
        assert!(
            (25..=70).contains(&motion.frames),
            "{name}: {} frames",
            motion.frames
        );
    }
}

#[test]
fn grounded_motions_stand_on_the_floor() {
    for name in ["walk", "surf", "wake-up", "quadruped"] {
        let (model, motion) = model_and_motion(name).unwrap();
        for f in 0..motion.frames {
            let (lo, _) = model.bounds(&placed_pose(&model, &motion, f));
            assert!(
                lo.z.abs() < 1e-9,
                "{name} frame {f}: lowest point at {}",
                lo.z
            );
        }
    }
}

#[test]
fn clapping_hands_hide_one_protrusion() {
    let seq = generate(&spec("clap", 200, None)).unwrap();
    let visible = &seq.manifest.visible_protrusions;
    assert_eq!(visible[0], 5);
    let (model, motion) = model_and_motion("clap").unwrap();
    // The frame in the middle of the clap, where the keyframes hold the hands together.
    let middle = motion.frames / 2;
    let world = model.forward(&placed_pose(&model, &motion, middle));
    let (l, r) = (model.link("l_hand"), model.link("r_hand"));
    let gap = (world[l].translation - world[r].translation).norm();
    assert!(gap < 0.05, "hands {gap} m apart at frame {middle}");
    assert_eq!(visible[middle], 4, "{visible:?}");
    assert_eq!(*visible.last().unwrap(), 5);
}

#[test]
fn topology_changes_are_counted() {
    let arm = generate(&spec("arm-to-torso", 200, None)).unwrap();
    let v = &arm.manifest.visible_protrusions;
    assert_eq!((v[0], v[v.len() / 2], v[v.len() - 1]), (5, 4, 5), "{v:?}");
    let wake = generate(&spec("wake-up", 200, Some(6))).unwrap();
    assert!(
        wake.manifest.visible_protrusions.iter().all(|&n| n == 4),
        "legs together: {:?}",
        wake.manifest.visible_protrusions
    );
    let fist = generate(&spec("hand", 120, None)).unwrap();
    let v = &fist.manifest.visible_protrusions;
    assert_eq!(v[0], 5);
    assert!(v.iter().any(|&n| n <= 1), "a fist hides the fingers: {v:?}");
    let dog = generate(&spec("quadruped", 100, Some(4))).unwrap();
    assert_eq!(dog.manifest.visible_protrusions[0], 6);
}

#[test]
fn same_arguments_give_the_same_bytes() {
    let mut s = spec("walk", 64, Some(4));
    s.corruptions = Corruptions {
        dropout: Some(Corruption {
            strength: 0.05,
            seed: Some(3),
        }),
        noise: Some(Corruption {
            strength: 0.1,
            seed: None,
        }),
        clutter: Some(Corruption {
            strength: 2.0,
            seed: None,
        }),
        ..Corruptions::default()
    };
    let bytes = |s: &Spec| {
        let seq = generate(s).unwrap();
        encode_fixture(&seq.manifest, &seq.frames).unwrap()
    };
    assert_eq!(bytes(&s), bytes(&s));
    let mut other = s.clone();
    other.seed = 9;
    assert_ne!(bytes(&s), bytes(&other), "the seed must matter");
}

#[test]
fn a_reversed_motion_plays_the_same_frames_backwards() {
    let forward = generate(&spec("arm-to-torso", 32, Some(6))).unwrap();
    let mut s = spec("arm-to-torso", 32, Some(6));
    s.reverse = true;
    let backward = generate(&s).unwrap();
    for (f, frame) in backward.frames.iter().enumerate() {
        let twin = &forward.frames[5 - f];
        assert_eq!(frame.points, twin.points, "frame {f}");
        assert_eq!(frame.truth, twin.truth, "frame {f}");
    }
    let mut visible = forward.manifest.visible_protrusions.clone();
    visible.reverse();
    assert_eq!(backward.manifest.visible_protrusions, visible);
}

fn corrupted(name: &str, height: u32, frames: usize, c: Corruptions) -> protseg_body::Generated {
    let mut s = spec(name, height, Some(frames));
    s.corruptions = c;
    generate(&s).unwrap()
}

#[test]
fn dropout_removes_the_asked_fraction() {
    let clean = generate(&spec("walk", 100, Some(1))).unwrap();
    let p = 0.2;
    let noisy = corrupted(
        "walk",
        100,
        1,
        Corruptions {
            dropout: Some(Corruption {
                strength: p,
                seed: None,
            }),
            ..Corruptions::default()
        },
    );
    let n = clean.frames[0].points.len() as f64;
    let kept = noisy.frames[0].points.len() as f64;
    // Binomial: the kept count has standard deviation sqrt(n p (1 - p)); allow six of them.
    let sd = (n * p * (1.0 - p)).sqrt();
    assert!(
        (kept - n * (1.0 - p)).abs() < 6.0 * sd,
        "kept {kept} of {n}"
    );
}

#[test]
fn clutter_is_unlabelled_and_away_from_the_body() {
    let seq = corrupted(
        "walk",
        100,
        2,
        Corruptions {
            clutter: Some(Corruption {
                strength: 4.0,
                seed: None,
            }),
            ..Corruptions::default()
        },
    );
    for frame in &seq.frames {
        let body: Vec<_> = frame
            .points
            .iter()
            .zip(&frame.truth)
            .filter(|(_, l)| **l >= 0)
            .map(|(p, _)| *p)
            .collect();
        let blobs: Vec<_> = frame
            .points
            .iter()
            .zip(&frame.truth)
            .filter(|(_, l)| **l == -1)
            .map(|(p, _)| *p)
            .collect();
        assert!(!blobs.is_empty());
        for b in &blobs {
            let near = body
                .iter()
                .any(|p| (0..3).all(|k| (p[k] - b[k]).abs() <= 1));
            assert!(!near, "a clutter voxel touches the body");
        }
    }
}

#[test]
fn missing_head_and_holes_and_fused_legs() {
    let head = human::model().link("head") as i32;
    let seq = corrupted(
        "walk",
        80,
        10,
        Corruptions {
            missing: Some(Corruption {
                strength: 0.3,
                seed: None,
            }),
            ..Corruptions::default()
        },
    );
    let without: usize = seq
        .frames
        .iter()
        .filter(|f| !f.truth.contains(&head))
        .count();
    assert_eq!(without, 3);
    assert!(seq.manifest.visible_protrusions.contains(&4));

    // A two-voxel gap across both wrists cuts the hands off: neither hand is in the component
    // of the head any more.
    let model = human::model();
    let cut = corrupted(
        "walk",
        200,
        1,
        Corruptions {
            holes: Some(Corruption {
                strength: 2.0,
                seed: None,
            }),
            ..Corruptions::default()
        },
    );
    let frame = &cut.frames[0];
    let component = components(&frame.points);
    let of = |link: &str| {
        let id = model.link(link) as i32;
        let set: std::collections::BTreeSet<usize> = frame
            .truth
            .iter()
            .zip(&component)
            .filter(|(l, _)| **l == id)
            .map(|(_, c)| *c)
            .collect();
        set
    };
    let head = of("head");
    assert_eq!(head.len(), 1);
    for hand in ["l_hand", "r_hand"] {
        assert!(of(hand).is_disjoint(&head), "{hand} still attached");
    }
    let clean = generate(&spec("walk", 200, Some(1))).unwrap();
    assert_eq!(components(&clean.frames[0].points).iter().max(), Some(&0));

    let fused = corrupted(
        "walk",
        120,
        2,
        Corruptions {
            fuse: Some(Corruption {
                strength: 0.9,
                seed: None,
            }),
            ..Corruptions::default()
        },
    );
    let clean = generate(&spec("walk", 120, Some(2))).unwrap();
    assert!(fused.frames[0].points.len() > clean.frames[0].points.len());
    assert_eq!(
        fused.manifest.visible_protrusions[0], 4,
        "fused legs count as one protrusion"
    );
}

#[test]
fn y_up_output_is_a_rotation_of_z_up() {
    let z = generate(&spec("walk", 60, Some(1))).unwrap();
    let mut s = spec("walk", 60, Some(1));
    s.up = Up::Y;
    let y = generate(&s).unwrap();
    assert_eq!(y.manifest.up.as_deref(), Some("y"));
    let mapped: Vec<[i32; 3]> = z.frames[0]
        .points
        .iter()
        .map(|p| [p[0], p[2], -p[1]])
        .collect();
    assert_eq!(mapped, y.frames[0].points);
    assert_eq!(z.frames[0].truth, y.frames[0].truth);
}

#[test]
fn surface_mode_keeps_a_shell() {
    let solid = generate(&spec("walk", 100, Some(1))).unwrap();
    let mut s = spec("walk", 100, Some(1));
    s.surface = true;
    let shell = generate(&s).unwrap();
    let n = shell.frames[0].points.len();
    assert!(n < solid.frames[0].points.len() / 2 && n > 0);
}

#[test]
fn bad_specifications_are_errors() {
    assert!(generate(&Spec::new("moonwalk")).is_err());
    assert!(generate(&spec("walk", 4, None)).is_err());
    assert!(generate(&spec("walk", 64, Some(0))).is_err());
    assert!("x".parse::<Corruption>().is_err());
    assert!("-1".parse::<Corruption>().is_err());
    assert!("0.1@y".parse::<Corruption>().is_err());
    assert_eq!(
        "0.1@7".parse::<Corruption>().unwrap(),
        Corruption {
            strength: 0.1,
            seed: Some(7)
        }
    );
}

/// The 26-connected component id of every point.
fn components(points: &[[i32; 3]]) -> Vec<usize> {
    let index: std::collections::HashMap<[i32; 3], usize> =
        points.iter().enumerate().map(|(i, p)| (*p, i)).collect();
    let mut id = vec![usize::MAX; points.len()];
    let mut next = 0;
    for start in 0..points.len() {
        if id[start] != usize::MAX {
            continue;
        }
        id[start] = next;
        let mut stack = vec![start];
        while let Some(i) = stack.pop() {
            let c = points[i];
            for o in protseg_body::grid::neighbours26() {
                if let Some(&j) = index.get(&[c[0] + o[0], c[1] + o[1], c[2] + o[2]])
                    && id[j] == usize::MAX
                {
                    id[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    id
}

/// The extent of a frame's voxels along each axis.
fn extent(points: &[[i32; 3]]) -> [i32; 3] {
    let mut lo = [i32::MAX; 3];
    let mut hi = [i32::MIN; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    [0, 1, 2].map(|a| hi[a] - lo[a] + 1)
}

#[test]
fn variations_change_the_body_its_motion_and_its_heading_and_nothing_by_default() {
    let base = spec("walk", 64, Some(3));
    let plain = generate(&base).unwrap();
    let same = generate(&Spec {
        variation: protseg_body::Variation::default(),
        ..base.clone()
    })
    .unwrap();
    assert_eq!(plain.frames[0].points, same.frames[0].points);
    let vary = |v: protseg_body::Variation| {
        generate(&Spec {
            variation: v,
            ..base.clone()
        })
        .unwrap()
    };
    // Longer, thicker limbs: more voxels.
    let big = vary(protseg_body::Variation {
        limbs: 1.15,
        girth: 1.2,
        ..Default::default()
    });
    assert!(big.frames[0].points.len() > plain.frames[0].points.len());
    // Facing 90 degrees swaps the body's width and depth.
    let turned = vary(protseg_body::Variation {
        facing: 90.0,
        ..Default::default()
    });
    let (a, b) = (
        extent(&plain.frames[0].points),
        extent(&turned.frames[0].points),
    );
    assert!(
        (a[0] - b[1]).abs() <= 2 && (a[1] - b[0]).abs() <= 2,
        "{a:?} {b:?}"
    );
    // The human's other motions, by name; an unknown one is an error naming the known ones.
    for motion in ["kick", "squat"] {
        let g = vary(protseg_body::Variation {
            motion: Some(motion.into()),
            ..Default::default()
        });
        assert_eq!(g.frames.len(), 3);
    }
    let e = generate(&Spec {
        variation: protseg_body::Variation {
            motion: Some("fly".into()),
            ..Default::default()
        },
        ..base
    })
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.contains("no motion 'fly'") && e.contains("squat"), "{e}");
}

#[test]
fn a_style_mirrors_scales_stretches_jitters_and_shifts_a_motion() {
    let wave = |style: protseg_body::Style, seed: u64| {
        generate(&Spec {
            seed,
            variation: protseg_body::Variation {
                motion: Some("wave".into()),
                style,
                ..Default::default()
            },
            ..spec("walk", 64, None)
        })
        .unwrap()
    };
    // Height of a joint above the pelvis at frame `f` (voxels; z is up).
    let above = |g: &protseg_body::Generated, joint: &str, f: usize| {
        let m = &g.manifest;
        let at =
            |name: &str| m.joint_positions[f][m.joints.iter().position(|j| j == name).unwrap()];
        at(joint)[2] - at("pelvis")[2]
    };
    let plain = wave(protseg_body::Style::default(), 0);
    // A third of the way through, the right hand is overhead.
    assert!(above(&plain, "r_hand", 11) > 30.0 && above(&plain, "l_hand", 11) < 0.0);
    let mirrored = wave(
        protseg_body::Style {
            mirror: true,
            ..Default::default()
        },
        0,
    );
    assert!((above(&mirrored, "l_hand", 11) - above(&plain, "r_hand", 11)).abs() < 1e-6);
    assert!((above(&mirrored, "r_hand", 11) - above(&plain, "l_hand", 11)).abs() < 1e-6);
    // Half the amplitude: the hand rises less; a quarter slower: a quarter more frames.
    let small = wave(
        protseg_body::Style {
            amplitude: 0.5,
            ..Default::default()
        },
        0,
    );
    assert!(above(&small, "r_hand", 11) < above(&plain, "r_hand", 11) - 10.0);
    let slow = wave(
        protseg_body::Style {
            tempo: 1.25,
            ..Default::default()
        },
        0,
    );
    assert_eq!((plain.frames.len(), slow.frames.len()), (36, 45));
    // Jitter: another seed, another performance; the same seed, the same frames.
    let jittered = |seed| {
        wave(
            protseg_body::Style {
                jitter: 1.0,
                ..Default::default()
            },
            seed,
        )
    };
    let (a, b) = (jittered(1), jittered(2));
    assert_eq!(a.frames[11].points, jittered(1).frames[11].points);
    assert_ne!(a.frames[11].points, b.frames[11].points);
    assert_ne!(a.frames[11].points, plain.frames[11].points);
    // A cyclic motion started half-way: its first frame is the plain walk's 20th.
    let walk = |phase: f64| {
        generate(&Spec {
            variation: protseg_body::Variation {
                style: protseg_body::Style {
                    phase,
                    ..Default::default()
                },
                ..Default::default()
            },
            ..spec("walk", 64, None)
        })
        .unwrap()
    };
    let (whole, half) = (walk(0.0), walk(0.5));
    for joint in ["l_foot", "r_foot", "r_hand", "head"] {
        assert!((above(&half, joint, 0) - above(&whole, joint, 20)).abs() < 1e-6);
    }
    // Out of range: an error that says so.
    let e = generate(&Spec {
        variation: protseg_body::Variation {
            style: protseg_body::Style {
                tempo: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
        ..spec("walk", 64, None)
    })
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.contains("tempo 0"), "{e}");
}
