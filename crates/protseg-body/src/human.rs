//! The kinematic human: 15 rigid links with adult proportions (1.79 m standing; segment
//! lengths after Drillis and Contini's fractions of stature), and its seven motions.
//!
//! Axes: `z` up, `y` forward, `x` to the body's right (right-handed). Units: metres.

use crate::model::{Body, CorruptionSites, Link, Pose, Protrusion};
use crate::motion::{Motion, key};
use crate::shape::Primitive;
use nalgebra::Vector3;

/// The human model at rest: standing, arms hanging 10 degrees away from the body.
pub fn model() -> Body {
    let mut model = Body {
        name: "human",
        links: links(),
        protrusions: Vec::new(),
        apriori: Vec::new(),
        sites: CorruptionSites::default(),
        rest: Pose::zero(15),
    };
    let ids = |names: &[&str]| names.iter().map(|n| model.link(n)).collect::<Vec<_>>();
    let protrusions = vec![
        Protrusion {
            name: "head".into(),
            links: ids(&["head"]),
        },
        Protrusion {
            name: "l_arm".into(),
            links: ids(&["l_upper_arm", "l_forearm", "l_hand"]),
        },
        Protrusion {
            name: "r_arm".into(),
            links: ids(&["r_upper_arm", "r_forearm", "r_hand"]),
        },
        Protrusion {
            name: "l_leg".into(),
            links: ids(&["l_thigh", "l_shin", "l_foot"]),
        },
        Protrusion {
            name: "r_leg".into(),
            links: ids(&["r_thigh", "r_shin", "r_foot"]),
        },
    ];
    let sites = CorruptionSites {
        holes: vec![
            (model.link("l_forearm"), 0.85),
            (model.link("r_forearm"), 0.85),
        ],
        missing: ids(&["head"]),
        fuse: Some((ids(&["l_thigh", "l_shin"]), ids(&["r_thigh", "r_shin"]))),
    };
    let mut rest = Pose::zero(15);
    for arm in ["l_upper_arm", "r_upper_arm"] {
        rest.joints[model.link(arm)] = [0.0, 10.0, 0.0];
    }
    for leg in ["l_thigh", "r_thigh"] {
        rest.joints[model.link(leg)] = [0.0, 2.0, 0.0];
    }
    model.protrusions = protrusions;
    model.sites = sites;
    model.rest = rest;
    model.apriori = apriori();
    model
}

/// The model's 15 links, their joints and shapes: pelvis, chest and head, then each arm
/// (upper arm, forearm, hand) and each leg (thigh, shin, foot), left before right.
fn links() -> Vec<Link> {
    let mut links = vec![
        Link::new(
            "pelvis",
            None,
            [0.0, 0.0, 0.96],
            1.0,
            vec![Primitive::ellipsoid([0.0, 0.0, 0.03], [0.16, 0.11, 0.12])],
        ),
        Link::new(
            "chest",
            Some(0),
            [0.0, 0.0, 0.12],
            1.0,
            vec![
                Primitive::ellipsoid([0.0, 0.0, 0.20], [0.16, 0.105, 0.24]),
                Primitive::capsule([-0.16, 0.0, 0.30], [0.16, 0.0, 0.30], 0.065),
            ],
        ),
        Link::new(
            "head",
            Some(1),
            [0.0, 0.0, 0.38],
            1.0,
            vec![
                Primitive::capsule([0.0, 0.0, -0.02], [0.0, 0.0, 0.12], 0.055),
                Primitive::ellipsoid([0.0, 0.015, 0.225], [0.078, 0.098, 0.115]),
            ],
        ),
    ];
    for (side, sx, mirror) in [("l", -1.0, 1.0), ("r", 1.0, -1.0)] {
        let base = links.len();
        let name = |part: &str| format!("{side}_{part}");
        links.push(Link::new(
            name("upper_arm"),
            Some(1),
            [0.205 * sx, 0.0, 0.30],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.29], 0.045)],
        ));
        links.push(Link::new(
            name("forearm"),
            Some(base),
            [0.0, 0.0, -0.29],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.25], 0.037)],
        ));
        links.push(Link::new(
            name("hand"),
            Some(base + 1),
            [0.0, 0.0, -0.25],
            mirror,
            vec![Primitive::ellipsoid(
                [0.0, 0.0, -0.085],
                [0.02, 0.045, 0.09],
            )],
        ));
    }
    for (side, sx, mirror) in [("l", -1.0, 1.0), ("r", 1.0, -1.0)] {
        let base = links.len();
        let name = |part: &str| format!("{side}_{part}");
        links.push(Link::new(
            name("thigh"),
            Some(0),
            [0.095 * sx, 0.0, 0.0],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.43], 0.068)],
        ));
        links.push(Link::new(
            name("shin"),
            Some(base),
            [0.0, 0.0, -0.43],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.42], 0.047)],
        ));
        links.push(Link::new(
            name("foot"),
            Some(base + 1),
            [0.0, 0.0, -0.42],
            mirror,
            vec![Primitive::ellipsoid(
                [0.0, 0.05, -0.055],
                [0.045, 0.125, 0.038],
            )],
        ));
    }
    links
}

fn apriori() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let limbs = vec![
        ("head", "head"),
        ("chest", "torso"),
        ("pelvis", "torso"),
        ("l_upper_arm", "l_arm"),
        ("l_forearm", "l_arm"),
        ("l_hand", "l_arm"),
        ("r_upper_arm", "r_arm"),
        ("r_forearm", "r_arm"),
        ("r_hand", "r_arm"),
        ("l_thigh", "l_leg"),
        ("l_shin", "l_leg"),
        ("l_foot", "l_leg"),
        ("r_thigh", "r_leg"),
        ("r_shin", "r_leg"),
        ("r_foot", "r_leg"),
    ];
    let extremities = vec![
        ("head", "head"),
        ("chest", "torso"),
        ("pelvis", "torso"),
        ("l_upper_arm", "torso"),
        ("l_forearm", "l_hand"),
        ("l_hand", "l_hand"),
        ("r_upper_arm", "torso"),
        ("r_forearm", "r_hand"),
        ("r_hand", "r_hand"),
        ("l_thigh", "torso"),
        ("l_shin", "l_foot"),
        ("l_foot", "l_foot"),
        ("r_thigh", "torso"),
        ("r_shin", "r_foot"),
        ("r_foot", "r_foot"),
    ];
    let bulk = limbs
        .iter()
        .map(|&(link, seg)| {
            let segment = match seg {
                "head" | "l_leg" | "r_leg" => seg,
                _ => "bulk",
            };
            (link, segment)
        })
        .collect();
    vec![
        ("limbs", limbs),
        ("extremities", extremities),
        ("bulk", bulk),
    ]
}

/// The human motions: `walk`, `wave`, `clap`, `wake-up`, `jumping-jack`, `surf`,
/// `arm-to-torso`.
pub fn motions(m: &Body) -> Vec<Motion> {
    vec![
        walk(m),
        wave(m),
        clap(m),
        wake_up(m),
        jumping_jack(m),
        surf(m),
        arm_to_torso(m),
        kick(m),
        squat(m),
    ]
}

/// The right leg swings back, kicks forward and up with the knee straight, and comes back;
/// the arms swing against it. Not a committed fixture: one of `cargo xtask actions`' motions.
fn kick(m: &Body) -> Motion {
    let leg = |t: f64, hip: f64, knee: f64, arms: f64| {
        key(m, t, move |p| {
            p.joint("r_thigh", [hip, 2.0, 0.0])
                .joint("r_shin", [knee, 0.0, 0.0])
                .joint("l_upper_arm", [arms, 15.0, 0.0])
                .joint("r_upper_arm", [-arms, 15.0, 0.0]);
        })
    };
    Motion {
        name: "kick",
        frames: 30,
        cyclic: false,
        keys: vec![
            key(m, 0.0, |_| {}),
            leg(0.3, -25.0, -70.0, -20.0),
            leg(0.55, 80.0, -5.0, 35.0),
            leg(0.7, 60.0, -20.0, 25.0),
            key(m, 1.0, |_| {}),
        ],
        velocity: still(),
        grounded: true,
    }
}

/// Down into a deep squat, the arms reaching forward for balance, and up again. Not a
/// committed fixture: one of `cargo xtask actions`' motions.
fn squat(m: &Body) -> Motion {
    let pose = |t: f64, depth: f64| {
        key(m, t, move |p| {
            p.both("thigh", [95.0 * depth, 8.0, 0.0])
                .both("shin", [-120.0 * depth, 0.0, 0.0])
                .both("foot", [25.0 * depth, 0.0, 0.0])
                .joint("chest", [25.0 * depth, 0.0, 0.0])
                .both("upper_arm", [85.0 * depth, 10.0, 0.0]);
        })
    };
    Motion {
        name: "squat",
        frames: 32,
        cyclic: false,
        keys: vec![
            pose(0.0, 0.0),
            pose(0.45, 1.0),
            pose(0.55, 1.0),
            pose(1.0, 0.0),
        ],
        velocity: still(),
        grounded: true,
    }
}

fn still() -> Vector3<f64> {
    Vector3::zeros()
}

/// One gait cycle (two steps), walking forward at 1.25 m/s with counter-swinging arms.
fn walk(m: &Body) -> Motion {
    // (hip flexion, knee flexion, ankle) of the leading and trailing leg at heel strike and
    // at mid-stance, mirrored half a cycle later.
    let strike = |lead: &str, trail: &str, sign: f64| {
        key(m, if sign > 0.0 { 0.0 } else { 0.5 }, |p| {
            p.joint(&format!("{lead}_thigh"), [25.0, 2.0, 0.0])
                .joint(&format!("{lead}_shin"), [-5.0, 0.0, 0.0])
                .joint(&format!("{lead}_foot"), [-10.0, 0.0, 0.0])
                .joint(&format!("{trail}_thigh"), [-15.0, 2.0, 0.0])
                .joint(&format!("{trail}_shin"), [-25.0, 0.0, 0.0])
                .joint(&format!("{trail}_foot"), [15.0, 0.0, 0.0])
                .joint(&format!("{trail}_upper_arm"), [22.0, 10.0, 0.0])
                .joint(&format!("{lead}_upper_arm"), [-22.0, 10.0, 0.0])
                .both("forearm", [20.0, 0.0, 0.0])
                .root([0.0, 0.0, 5.0 * sign])
                .joint("chest", [0.0, 0.0, -4.0 * sign]);
        })
    };
    let mid = |stance: &str, swing: &str, t: f64| {
        key(m, t, |p| {
            p.joint(&format!("{stance}_thigh"), [2.0, 2.0, 0.0])
                .joint(&format!("{stance}_shin"), [-12.0, 0.0, 0.0])
                .joint(&format!("{swing}_thigh"), [18.0, 2.0, 0.0])
                .joint(&format!("{swing}_shin"), [-62.0, 0.0, 0.0])
                .joint(&format!("{swing}_foot"), [-5.0, 0.0, 0.0])
                .both("upper_arm", [0.0, 10.0, 0.0])
                .both("forearm", [25.0, 0.0, 0.0]);
        })
    };
    Motion {
        name: "walk",
        frames: 40,
        cyclic: true,
        keys: vec![
            strike("r", "l", 1.0),
            mid("r", "l", 0.25),
            strike("l", "r", -1.0),
            mid("l", "r", 0.75),
        ],
        velocity: Vector3::new(0.0, 1.25 / 25.0, 0.0),
        grounded: true,
    }
}

/// The right arm rises overhead and waves side to side three times, then comes down.
fn wave(m: &Body) -> Motion {
    let arm = |t: f64, abd: f64, elbow: f64| {
        key(m, t, move |p| {
            p.joint("r_upper_arm", [10.0, abd, 0.0])
                .joint("r_forearm", [elbow, 0.0, 0.0]);
        })
    };
    Motion {
        name: "wave",
        frames: 36,
        cyclic: false,
        keys: vec![
            key(m, 0.0, |_| {}),
            arm(0.18, 150.0, 30.0),
            arm(0.30, 172.0, 10.0),
            arm(0.42, 128.0, 40.0),
            arm(0.54, 172.0, 10.0),
            arm(0.66, 128.0, 40.0),
            arm(0.80, 160.0, 20.0),
            key(m, 1.0, |_| {}),
        ],
        velocity: still(),
        grounded: true,
    }
}

/// Arms reach forward, open wide, and the hands meet in front of the chest for a few frames
/// (the two arms touch: one protrusion fewer), then part again.
fn clap(m: &Body) -> Motion {
    let arms = |t: f64, flex: f64, abd: f64| {
        key(m, t, move |p| {
            p.both("upper_arm", [flex, abd, 0.0])
                .both("forearm", [5.0, 0.0, 0.0]);
        })
    };
    Motion {
        name: "clap",
        frames: 32,
        cyclic: false,
        keys: vec![
            arms(0.0, 10.0, 10.0),
            arms(0.22, 85.0, 35.0),
            arms(0.42, 85.0, -17.0),
            arms(0.58, 85.0, -17.0),
            arms(0.78, 85.0, 35.0),
            arms(1.0, 30.0, 15.0),
        ],
        velocity: still(),
        grounded: true,
    }
}

/// Lying on the back, legs together, the body sits up: the trunk pitches by 90 degrees while
/// the hips flex so that the legs stay on the floor.
fn wake_up(m: &Body) -> Motion {
    let pose = |t: f64, pitch: f64, lean: f64, reach: f64| {
        key(m, t, move |p| {
            p.root([pitch, 0.0, 0.0])
                .both("thigh", [90.0 - pitch, -5.0, 0.0])
                .both("shin", [0.0, 5.0, 0.0])
                .both("foot", [20.0, 0.0, 0.0])
                .joint("chest", [lean, 0.0, 0.0])
                .joint("head", [lean * 0.5, 0.0, 0.0])
                .both("upper_arm", [reach, 15.0, 0.0])
                .both("forearm", [reach * 0.5, 0.0, 0.0]);
        })
    };
    Motion {
        name: "wake-up",
        frames: 50,
        cyclic: false,
        keys: vec![
            pose(0.0, 90.0, 0.0, 0.0),
            pose(0.15, 90.0, 0.0, 0.0),
            pose(0.5, 55.0, 10.0, 20.0),
            pose(0.85, 0.0, 25.0, 45.0),
            pose(1.0, 0.0, 25.0, 45.0),
        ],
        velocity: still(),
        grounded: true,
    }
}

/// Two jumping jacks: arms swing from the sides to overhead while the legs spread and the
/// body leaves the ground.
fn jumping_jack(m: &Body) -> Motion {
    let pose = |t: f64, arms: f64, legs: f64, lift: f64| {
        key(m, t, move |p| {
            p.both("upper_arm", [0.0, arms, 0.0])
                .both("thigh", [0.0, legs, 0.0])
                .both("foot", [0.0, -legs, 0.0])
                .shift([0.0, 0.0, lift]);
        })
    };
    let cycle = |offset: f64| {
        vec![
            pose(offset, 10.0, 2.0, 0.0),
            pose(offset + 0.125, 90.0, 12.0, 0.07),
            pose(offset + 0.25, 165.0, 20.0, 0.0),
            pose(offset + 0.375, 90.0, 12.0, 0.07),
        ]
    };
    let mut keys = cycle(0.0);
    keys.extend(cycle(0.5));
    Motion {
        name: "jumping-jack",
        frames: 48,
        cyclic: true,
        keys,
        velocity: still(),
        grounded: true,
    }
}

/// A crouched surfing stance, feet apart front to back, arms out, swaying for balance.
fn surf(m: &Body) -> Motion {
    let pose = |t: f64, sway: f64| {
        key(m, t, move |p| {
            p.root([0.0, 4.0 * sway, 10.0 * sway])
                .joint("l_thigh", [40.0, 12.0, 0.0])
                .joint("l_shin", [-55.0, 0.0, 0.0])
                .joint("l_foot", [10.0, 0.0, 0.0])
                .joint("r_thigh", [-5.0, 14.0, 0.0])
                .joint("r_shin", [-45.0, 0.0, 0.0])
                .joint("r_foot", [40.0, 0.0, 0.0])
                .joint("chest", [25.0, 0.0, -20.0 * sway])
                .joint("head", [-15.0, 0.0, 15.0 * sway])
                .joint("l_upper_arm", [10.0, 80.0 - 15.0 * sway, 0.0])
                .joint("r_upper_arm", [-10.0, 80.0 + 15.0 * sway, 0.0])
                .both("forearm", [20.0, 0.0, 0.0]);
        })
    };
    Motion {
        name: "surf",
        frames: 40,
        cyclic: true,
        keys: vec![
            pose(0.0, 0.0),
            pose(0.25, 1.0),
            pose(0.5, 0.0),
            pose(0.75, -1.0),
        ],
        velocity: still(),
        grounded: true,
    }
}

/// The right arm, held out, comes to rest with the forearm across the belly for several
/// frames (a protrusion disappears into the torso), then leaves again (figure 15f).
fn arm_to_torso(m: &Body) -> Motion {
    let out = |t: f64| {
        key(m, t, |p| {
            p.joint("r_upper_arm", [0.0, 55.0, 0.0])
                .joint("r_forearm", [10.0, 0.0, 0.0]);
        })
    };
    let rest = |t: f64| {
        key(m, t, |p| {
            p.joint("r_upper_arm", [15.0, -2.0, -70.0])
                .joint("r_forearm", [100.0, 0.0, 0.0]);
        })
    };
    Motion {
        name: "arm-to-torso",
        frames: 44,
        cyclic: false,
        keys: vec![
            out(0.0),
            out(0.12),
            rest(0.36),
            rest(0.64),
            out(0.88),
            out(1.0),
        ],
        velocity: still(),
        grounded: true,
    }
}
