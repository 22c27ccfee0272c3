//! A quadruped (a medium-sized dog, 1.3 m from nose to tail): trunk, neck, head, a tail of two
//! links and four legs of three links (17 links), walking.
//!
//! Axes: `z` up, `y` forward, `x` to the animal's right.

use crate::model::{Body, CorruptionSites, Link, Pose, Protrusion};
use crate::motion::{Key, Motion, key};
use crate::shape::Primitive;
use nalgebra::Vector3;

const LEGS: [(&str, f64, f64); 4] = [
    ("lf", -0.085, 0.27),
    ("rf", 0.085, 0.27),
    ("lh", -0.085, -0.28),
    ("rh", 0.085, -0.28),
];

/// The quadruped at rest: standing square.
pub fn model() -> Body {
    let mut links = vec![
        Link::new(
            "trunk",
            None,
            [0.0, 0.0, 0.60],
            1.0,
            vec![Primitive::ellipsoid([0.0; 3], [0.13, 0.40, 0.15])],
        ),
        Link::new(
            "neck",
            Some(0),
            [0.0, 0.32, 0.06],
            1.0,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.12, 0.20], 0.065)],
        ),
        Link::new(
            "head",
            Some(1),
            [0.0, 0.12, 0.20],
            1.0,
            vec![Primitive::ellipsoid([0.0, 0.10, 0.02], [0.07, 0.14, 0.07])],
        ),
        Link::new(
            "tail_1",
            Some(0),
            [0.0, -0.38, 0.06],
            1.0,
            vec![Primitive::capsule([0.0; 3], [0.0, -0.18, 0.06], 0.03)],
        ),
        Link::new(
            "tail_2",
            Some(3),
            [0.0, -0.18, 0.06],
            1.0,
            vec![Primitive::capsule([0.0; 3], [0.0, -0.18, -0.04], 0.022)],
        ),
    ];
    let mut protrusions = vec![
        Protrusion {
            name: "head".into(),
            links: vec![1, 2],
        },
        Protrusion {
            name: "tail".into(),
            links: vec![3, 4],
        },
    ];
    for (name, x, y) in LEGS {
        let first = links.len();
        let mirror = if x < 0.0 { 1.0 } else { -1.0 };
        links.push(Link::new(
            format!("{name}_upper"),
            Some(0),
            [x, y, -0.08],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.22], 0.05)],
        ));
        links.push(Link::new(
            format!("{name}_lower"),
            Some(first),
            [0.0, 0.0, -0.22],
            mirror,
            vec![Primitive::capsule([0.0; 3], [0.0, 0.0, -0.22], 0.032)],
        ));
        links.push(Link::new(
            format!("{name}_paw"),
            Some(first + 1),
            [0.0, 0.0, -0.22],
            mirror,
            vec![Primitive::ellipsoid(
                [0.0, 0.03, -0.02],
                [0.035, 0.055, 0.025],
            )],
        ));
        protrusions.push(Protrusion {
            name: format!("{name}_leg"),
            links: vec![first, first + 1, first + 2],
        });
    }
    let mut model = Body {
        name: "quadruped",
        links,
        protrusions,
        apriori: Vec::new(),
        sites: CorruptionSites::default(),
        rest: Pose::zero(17),
    };
    model.sites = CorruptionSites {
        holes: vec![(model.link("lf_lower"), 0.5), (model.link("rf_lower"), 0.5)],
        missing: vec![model.link("head")],
        fuse: Some((
            vec![model.link("lh_upper"), model.link("lh_lower")],
            vec![model.link("rh_upper"), model.link("rh_lower")],
        )),
    };
    model.apriori = apriori();
    model
}

fn apriori() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut limbs = vec![
        ("trunk", "trunk"),
        ("neck", "head"),
        ("head", "head"),
        ("tail_1", "tail"),
        ("tail_2", "tail"),
    ];
    let mut extremities = vec![
        ("trunk", "trunk"),
        ("neck", "trunk"),
        ("head", "head"),
        ("tail_1", "trunk"),
        ("tail_2", "tail"),
    ];
    let mut bulk = vec![
        ("trunk", "bulk"),
        ("neck", "head"),
        ("head", "head"),
        ("tail_1", "bulk"),
        ("tail_2", "bulk"),
    ];
    let table: [(&'static str, [&'static str; 3]); 4] = [
        ("lf_leg", ["lf_upper", "lf_lower", "lf_paw"]),
        ("rf_leg", ["rf_upper", "rf_lower", "rf_paw"]),
        ("lh_leg", ["lh_upper", "lh_lower", "lh_paw"]),
        ("rh_leg", ["rh_upper", "rh_lower", "rh_paw"]),
    ];
    for (leg, [upper, lower, paw]) in table {
        let hind = leg.contains('h');
        limbs.extend([(upper, leg), (lower, leg), (paw, leg)]);
        extremities.extend([(upper, "trunk"), (lower, leg), (paw, leg)]);
        let b = if hind { leg } else { "bulk" };
        bulk.extend([(upper, b), (lower, b), (paw, b)]);
    }
    vec![
        ("limbs", limbs),
        ("extremities", extremities),
        ("bulk", bulk),
    ]
}

/// The quadruped's motion: `walk`, a lateral-sequence walk (left hind, left fore, right hind,
/// right fore, a quarter cycle apart) at 0.6 m/s with a wagging tail and a nodding head.
pub fn motions(m: &Body) -> Vec<Motion> {
    const KEYS: usize = 8;
    let keys: Vec<Key> = (0..KEYS)
        .map(|k| {
            let t = k as f64 / KEYS as f64;
            key(m, t, |p| {
                for (i, (name, _, _)) in LEGS.iter().enumerate() {
                    let phase = [0.25, 0.75, 0.0, 0.5][i];
                    let angle = std::f64::consts::TAU * (t + phase);
                    let hind = name.ends_with('h');
                    let swing = angle.sin().max(0.0);
                    let knee = if hind { 40.0 } else { -40.0 };
                    p.joint(&format!("{name}_upper"), [22.0 * angle.cos(), 0.0, 0.0])
                        .joint(&format!("{name}_lower"), [knee * swing, 0.0, 0.0])
                        .joint(&format!("{name}_paw"), [-20.0 * swing, 0.0, 0.0]);
                }
                let wag = (std::f64::consts::TAU * 2.0 * t).sin();
                p.joint("tail_1", [0.0, 0.0, 25.0 * wag])
                    .joint("tail_2", [0.0, 0.0, 15.0 * wag])
                    .joint(
                        "neck",
                        [6.0 * (std::f64::consts::TAU * 2.0 * t).cos(), 0.0, 0.0],
                    );
            })
        })
        .collect();
    vec![Motion {
        name: "walk",
        frames: 40,
        cyclic: true,
        keys,
        velocity: Vector3::new(0.0, 0.6 / 25.0, 0.0),
        grounded: true,
    }]
}
