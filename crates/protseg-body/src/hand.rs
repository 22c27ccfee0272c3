//! A right hand: palm and five fingers of three phalanges (16 links), 19.5 cm long, opening
//! and closing into a fist.
//!
//! Axes: fingers point along `z`, the palm faces `-y`, the thumb is on the `+x` side.

use crate::model::{Body, CorruptionSites, Link, Pose, Protrusion};
use crate::motion::{Motion, key};
use crate::shape::Primitive;
use nalgebra::Vector3;

/// Per finger: name, knuckle position on the palm, phalanx lengths, radii, spread at rest.
struct Finger {
    name: &'static str,
    knuckle: [f64; 3],
    lengths: [f64; 3],
    radii: [f64; 3],
    spread: f64,
}

const FINGERS: [Finger; 5] = [
    Finger {
        name: "thumb",
        knuckle: [0.034, -0.010, 0.028],
        lengths: [0.040, 0.032, 0.026],
        radii: [0.0105, 0.0095, 0.0085],
        spread: 45.0,
    },
    Finger {
        name: "index",
        knuckle: [0.027, 0.0, 0.095],
        lengths: [0.042, 0.025, 0.019],
        radii: [0.0085, 0.0078, 0.0070],
        spread: 8.0,
    },
    Finger {
        name: "middle",
        knuckle: [0.009, 0.0, 0.098],
        lengths: [0.046, 0.029, 0.021],
        radii: [0.0088, 0.0080, 0.0072],
        spread: 0.0,
    },
    Finger {
        name: "ring",
        knuckle: [-0.009, 0.0, 0.095],
        lengths: [0.043, 0.027, 0.020],
        radii: [0.0082, 0.0076, 0.0068],
        spread: -7.0,
    },
    Finger {
        name: "little",
        knuckle: [-0.026, 0.0, 0.088],
        lengths: [0.033, 0.020, 0.018],
        radii: [0.0072, 0.0066, 0.0060],
        spread: -15.0,
    },
];

/// The hand model at rest: open, fingers slightly spread.
pub fn model() -> Body {
    let mut links = vec![Link::new(
        "palm",
        None,
        [0.0; 3],
        1.0,
        vec![Primitive::ellipsoid(
            [0.0, 0.0, 0.05],
            [0.043, 0.016, 0.052],
        )],
    )];
    let mut protrusions = Vec::new();
    let mut rest = Pose::zero(16);
    for f in &FINGERS {
        let first = links.len();
        for k in 0..3 {
            let parent = if k == 0 { 0 } else { links.len() - 1 };
            let offset = if k == 0 {
                f.knuckle
            } else {
                [0.0, 0.0, f.lengths[k - 1]]
            };
            links.push(Link::new(
                format!("{}_{}", f.name, k + 1),
                Some(parent),
                offset,
                1.0,
                vec![Primitive::capsule(
                    [0.0; 3],
                    [0.0, 0.0, f.lengths[k]],
                    f.radii[k],
                )],
            ));
        }
        rest.joints[first] = if f.name == "thumb" {
            [15.0, f.spread, 0.0]
        } else {
            [0.0, f.spread, 0.0]
        };
        protrusions.push(Protrusion {
            name: f.name.into(),
            links: vec![first, first + 1, first + 2],
        });
    }
    let mut model = Body {
        name: "hand",
        links,
        protrusions,
        apriori: Vec::new(),
        sites: CorruptionSites::default(),
        rest,
    };
    model.sites = CorruptionSites {
        holes: vec![(model.link("index_1"), 0.5), (model.link("little_1"), 0.5)],
        missing: vec![
            model.link("thumb_1"),
            model.link("thumb_2"),
            model.link("thumb_3"),
        ],
        fuse: Some((
            vec![model.link("middle_1"), model.link("middle_2")],
            vec![model.link("ring_1"), model.link("ring_2")],
        )),
    };
    model.apriori = apriori();
    model
}

fn apriori() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut limbs = vec![("palm", "palm")];
    let mut extremities = vec![("palm", "palm")];
    let mut bulk = vec![("palm", "palm")];
    let names: [[&'static str; 3]; 5] = [
        ["thumb_1", "thumb_2", "thumb_3"],
        ["index_1", "index_2", "index_3"],
        ["middle_1", "middle_2", "middle_3"],
        ["ring_1", "ring_2", "ring_3"],
        ["little_1", "little_2", "little_3"],
    ];
    for (f, links) in FINGERS.iter().zip(names) {
        for (k, link) in links.into_iter().enumerate() {
            limbs.push((link, f.name));
            extremities.push((link, if k == 0 { "palm" } else { f.name }));
            bulk.push((
                link,
                if f.name == "thumb" {
                    "thumb"
                } else {
                    "fingers"
                },
            ));
        }
    }
    vec![
        ("limbs", limbs),
        ("extremities", extremities),
        ("bulk", bulk),
    ]
}

/// The hand's motion: `open-close`.
pub fn motions(m: &Body) -> Vec<Motion> {
    let pose = |t: f64, closed: f64| {
        key(m, t, move |p| {
            for f in &FINGERS {
                let spread = f.spread * (1.0 - closed);
                if f.name == "thumb" {
                    p.joint("thumb_1", [15.0 + 35.0 * closed, 45.0 - 25.0 * closed, 0.0])
                        .joint("thumb_2", [35.0 * closed, 0.0, 0.0])
                        .joint("thumb_3", [45.0 * closed, 0.0, 0.0]);
                } else {
                    p.joint(&format!("{}_1", f.name), [80.0 * closed, spread, 0.0])
                        .joint(&format!("{}_2", f.name), [95.0 * closed, 0.0, 0.0])
                        .joint(&format!("{}_3", f.name), [60.0 * closed, 0.0, 0.0]);
                }
            }
        })
    };
    vec![Motion {
        name: "open-close",
        frames: 40,
        cyclic: false,
        keys: vec![
            pose(0.0, 0.0),
            pose(0.1, 0.0),
            pose(0.45, 1.0),
            pose(0.6, 1.0),
            pose(0.92, 0.0),
            pose(1.0, 0.0),
        ],
        velocity: Vector3::zeros(),
        grounded: false,
    }]
}
