//! Whole fixture sequences: a model in motion, voxelised frame by frame, corrupted, with its
//! ground truth and manifest.

use crate::contact::visible_protrusions;
use crate::corrupt::{self, Corruption, Corruptions};
use crate::grid::LabelGrid;
use crate::model::{Body, Pose};
use crate::motion::{FRAME_RATE, Motion, Style};
use crate::rng::Rng;
use crate::shape::Transform;
use crate::{Error, hand, human, quadruped};
use nalgebra::Vector3;
use protseg_voxel::fixture::{LabelledFrame, Manifest};
use serde_json::json;
use std::collections::BTreeMap;

/// Which grid axis points up in the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Up {
    /// `z` up (the models' own frame).
    #[default]
    Z,
    /// `y` up, as in most mesh formats: `(x, y, z) -> (x, z, -y)`.
    Y,
}

impl Up {
    fn map(self, c: [i32; 3]) -> [i32; 3] {
        match self {
            Up::Z => c,
            Up::Y => [c[0], c[2], -c[1]],
        }
    }

    fn map_f(self, c: Vector3<f64>) -> [f64; 3] {
        match self {
            Up::Z => [c.x, c.y, c.z],
            Up::Y => [c.x, c.z, -c.y],
        }
    }

    fn name(self) -> &'static str {
        match self {
            Up::Z => "z",
            Up::Y => "y",
        }
    }
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// A name from [`FIXTURES`].
    pub fixture: String,
    /// Voxels along the model's largest rest dimension (the standing height of the human).
    pub height: u32,
    /// Number of frames; `None` for the motion's own length (at this [`Spec::every`]).
    pub frames: Option<usize>,
    /// Every how many of the motion's frames one is kept: 1 is the motion's own rate, 2 a
    /// body that moves twice as far between frames.
    pub every: usize,
    /// The motion played backwards: from its last kept frame to its first (a limb that ends
    /// lying on the body starts there and lifts off, a part appearing after the first frame).
    pub reverse: bool,
    /// Keep only a one-voxel shell instead of the solid.
    pub surface: bool,
    /// The up axis of the output.
    pub up: Up,
    /// Seed of every random choice (corruptions); the uncorrupted body is deterministic.
    pub seed: u64,
    /// Corruptions to apply.
    pub corruptions: Corruptions,
    /// Another body, motion or heading than the model's own (the action datasets').
    pub variation: Variation,
}

/// How a generated body and its motion differ from the model's own: the variety of bodies
/// and headings in an action dataset. The default changes nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Another motion of the fixture's model, by name (`kick`, `squat`, `wave`, ...).
    pub motion: Option<String>,
    /// The protrusions' (limbs', head's) lengths, times this.
    pub limbs: f64,
    /// The protrusions' thickness, times this.
    pub girth: f64,
    /// Degrees about the vertical that the body faces (and moves) away from the model's front.
    pub facing: f64,
    /// How this performance of the motion differs from its keyframes.
    pub style: Style,
}

impl Default for Variation {
    fn default() -> Self {
        Variation {
            motion: None,
            limbs: 1.0,
            girth: 1.0,
            facing: 0.0,
            style: Style::default(),
        }
    }
}

/// `model` with its protrusions `limbs` times as long and `girth` times as thick: their
/// shapes scaled about their joints, and the joints below them moved out with them.
fn varied(mut model: Body, limbs: f64, girth: f64) -> Body {
    let in_limbs: Vec<bool> = (0..model.links.len())
        .map(|i| model.protrusions.iter().any(|p| p.links.contains(&i)))
        .collect();
    for i in 0..model.links.len() {
        if model.links[i].parent.is_some_and(|p| in_limbs[p]) {
            model.links[i].offset *= limbs;
        }
        if !in_limbs[i] {
            continue;
        }
        for shape in &mut model.links[i].shapes {
            match shape {
                crate::shape::Primitive::Capsule { a, b, radius } => {
                    *a *= limbs;
                    *b *= limbs;
                    *radius *= girth;
                }
                crate::shape::Primitive::Ellipsoid {
                    centre, semi_axes, ..
                } => {
                    *centre *= limbs;
                    *semi_axes *= girth;
                }
            }
        }
    }
    model
}

impl Spec {
    /// The default sequence of `fixture`: 200 voxels of height, solid, z up, seed 0.
    pub fn new(fixture: &str) -> Self {
        Spec {
            fixture: fixture.to_string(),
            height: 200,
            frames: None,
            every: 1,
            reverse: false,
            surface: false,
            up: Up::Z,
            seed: 0,
            corruptions: Corruptions::default(),
            variation: Variation::default(),
        }
    }
}

/// The fixture names and the (model, motion) each stands for.
pub const FIXTURES: [(&str, &str, &str); 9] = [
    ("walk", "human", "walk"),
    ("wave", "human", "wave"),
    ("clap", "human", "clap"),
    ("wake-up", "human", "wake-up"),
    ("jumping-jack", "human", "jumping-jack"),
    ("surf", "human", "surf"),
    ("arm-to-torso", "human", "arm-to-torso"),
    ("hand", "hand", "open-close"),
    ("quadruped", "quadruped", "walk"),
];

/// The validation set: sequences that no default is tuned on, unlike the committed fixtures
/// (every motion at 64 voxels of height, z up, the motion's own rate, seed 0). Each changes
/// what the committed ones hold fixed: the height (48 to 160 voxels), the up axis, the frame
/// rate (every 2nd to 4th frame of the motion), the corruptions, with seeds of their own, and
/// the direction of one motion (played backwards, an arm lifts off the torso).
/// `(name, spec)`; the first [`VALIDATION_IN_TESTS`] are small enough for the default test
/// suite.
pub fn validation_set() -> Vec<(String, Spec)> {
    let corruption = |strength: f64| {
        Some(Corruption {
            strength,
            seed: None,
        })
    };
    let case = |fixture: &str, height: u32, up: Up, every: usize, seed: u64| Spec {
        height,
        up,
        every,
        seed,
        ..Spec::new(fixture)
    };
    let mut set = vec![
        case("walk", 96, Up::Y, 2, 11),
        case("wave", 48, Up::Z, 3, 12),
        case("clap", 80, Up::Y, 2, 13),
        case("jumping-jack", 56, Up::Y, 3, 14),
        case("arm-to-torso", 72, Up::Z, 2, 15),
        case("quadruped", 72, Up::Y, 2, 16),
        case("hand", 96, Up::Z, 2, 17),
        case("wake-up", 112, Up::Y, 2, 18),
        case("surf", 128, Up::Z, 3, 19),
        case("walk", 160, Up::Z, 4, 20),
        case("arm-to-torso", 88, Up::Y, 1, 21),
    ];
    // The first half of the motion backwards: the arm starts on the torso and lifts off, a
    // part that appears after the first frame.
    set[10].reverse = true;
    set[10].frames = Some(24);
    set[1].corruptions.noise = corruption(0.05);
    set[4].corruptions.dropout = corruption(0.03);
    set[5].corruptions.clutter = corruption(2.0);
    set[7].corruptions.holes = corruption(1.0);
    set.into_iter()
        .map(|spec| {
            let name = format!(
                "{}-h{}-{}-every{}{}",
                spec.fixture,
                spec.height,
                if spec.up == Up::Y { "yup" } else { "zup" },
                spec.every,
                if spec.reverse { "-reversed" } else { "" }
            );
            (name, spec)
        })
        .collect()
}

/// How many of [`validation_set`]'s sequences the default test suite runs.
pub const VALIDATION_IN_TESTS: usize = 6;

/// The model and motion of a fixture name.
pub fn model_and_motion(fixture: &str) -> Result<(Body, Motion), Error> {
    let (_, model_name, motion_name) = FIXTURES
        .iter()
        .find(|f| f.0 == fixture)
        .ok_or_else(|| Error::UnknownFixture(fixture.to_string()))?;
    let (model, motions) = match *model_name {
        "human" => {
            let m = human::model();
            let ms = human::motions(&m);
            (m, ms)
        }
        "hand" => {
            let m = hand::model();
            let ms = hand::motions(&m);
            (m, ms)
        }
        _ => {
            let m = quadruped::model();
            let ms = quadruped::motions(&m);
            (m, ms)
        }
    };
    let motion = motions
        .into_iter()
        .find(|m| m.name == *motion_name)
        .ok_or_else(|| Error::UnknownFixture(fixture.to_string()))?;
    Ok((model, motion))
}

/// A generated sequence: its manifest and its frames (voxels with link ids).
#[derive(Debug, Clone)]
pub struct Generated {
    /// What `manifest.json` holds.
    pub manifest: Manifest,
    /// One frame per manifest stem.
    pub frames: Vec<LabelledFrame>,
}

/// The pose of `motion` at `frame`, moved forward by its velocity and, for grounded motions,
/// dropped so that its lowest point touches the floor.
pub fn placed_pose(model: &Body, motion: &Motion, frame: usize) -> Pose {
    let mut pose = motion.pose_at(frame);
    let lift = pose.root_shift.z;
    pose.root_shift += motion.velocity * frame as f64;
    if motion.grounded {
        pose.root_shift.z = 0.0;
        let (lo, _) = model.bounds(&pose);
        pose.root_shift.z = lift - lo.z;
    }
    pose
}

/// Generates a whole sequence.
pub fn generate(spec: &Spec) -> Result<Generated, Error> {
    check_size(spec)?;
    let (model, motion) = model_and_motion(&spec.fixture)?;
    let v = &spec.variation;
    let mut motion = chosen_motion(&model, motion, v)?;
    check_variation(v)?;
    let st = &v.style;
    let model = varied(model, v.limbs, v.girth);
    if *st != Style::default() {
        motion = motion.styled(&model, st, spec.seed);
    }
    let start = if motion.cyclic {
        (st.phase * motion.frames as f64).round() as usize
    } else {
        0
    };
    let frames = spec.frames.unwrap_or(motion.frames.div_ceil(spec.every));
    if frames == 0 {
        return Err(Error::Spec("a sequence needs at least one frame".into()));
    }
    let voxel_size = model.extent() / spec.height as f64;
    let c = &spec.corruptions;
    let missing_run = c.missing.map(|m| {
        let len = ((m.strength.clamp(0.0, 1.0) * frames as f64).round() as usize).min(frames);
        let start = Rng::keyed(seed_of(spec, &m), &[4]).below((frames - len + 1) as u64) as usize;
        start..start + len
    });
    let margin = if c.clutter.is_some() {
        (spec.height / 8) as i32
    } else {
        2
    };
    let drawing = Drawing {
        spec,
        model: &model,
        motion: &motion,
        start,
        frames,
        voxel_size,
        margin,
        missing_run,
    };

    let mut out = Vec::with_capacity(frames);
    let mut visible = Vec::with_capacity(frames);
    let mut joints = Vec::with_capacity(frames);
    for f in 0..frames {
        let drawn = drawing.frame(f)?;
        visible.push(drawn.visible);
        joints.push(drawn.joints);
        out.push(drawn.frame);
    }

    let manifest = manifest(&drawing, visible, joints);
    Ok(Generated {
        manifest,
        frames: out,
    })
}

/// The checks of `spec`'s height and frame step: an error if either is out of range.
fn check_size(spec: &Spec) -> Result<(), Error> {
    if spec.height < 8 {
        return Err(Error::Spec(format!(
            "height {} is too small: at least 8 voxels are needed to draw a body",
            spec.height
        )));
    }
    if spec.height > 2000 {
        return Err(Error::Spec(format!(
            "height {} is too large (at most 2000 voxels)",
            spec.height
        )));
    }
    if spec.every == 0 {
        return Err(Error::Spec("every must be at least 1".into()));
    }
    Ok(())
}

/// The motion a variation asks for: `motion` (the fixture's own) unless `v` names another of
/// `model`'s motions; an error for a name the model has no motion of.
fn chosen_motion(model: &Body, motion: Motion, v: &Variation) -> Result<Motion, Error> {
    let Some(name) = &v.motion else {
        return Ok(motion);
    };
    let all = match model.name {
        "human" => human::motions(model),
        "hand" => hand::motions(model),
        _ => quadruped::motions(model),
    };
    let known: Vec<&str> = all.iter().map(|m| m.name).collect();
    all.iter().find(|m| m.name == name).cloned().ok_or_else(|| {
        Error::Spec(format!(
            "no motion '{name}' for the {} (motions: {})",
            model.name,
            known.join(", ")
        ))
    })
}

/// The checks of a variation's body (limbs, girth, facing) and style: an error if any is out
/// of range.
fn check_variation(v: &Variation) -> Result<(), Error> {
    if !(v.limbs > 0.2 && v.limbs < 5.0 && v.girth > 0.2 && v.girth < 5.0 && v.facing.is_finite()) {
        return Err(Error::Spec(format!(
            "limbs {} and girth {} must lie between 0.2 and 5, facing {} must be finite",
            v.limbs, v.girth, v.facing
        )));
    }
    let st = &v.style;
    let valid = st.amplitude > 0.0
        && st.amplitude <= 2.0
        && (0.25..=4.0).contains(&st.tempo)
        && (0.0..=1.0).contains(&st.jitter)
        && (0.0..=1.0).contains(&st.phase);
    if !valid {
        return Err(Error::Spec(format!(
            "style: amplitude {} must lie in (0, 2], tempo {} in [0.25, 4], jitter {} and phase {} in [0, 1]",
            st.amplitude, st.tempo, st.jitter, st.phase
        )));
    }
    Ok(())
}

/// The seed of corruption `c`: its own, or the sequence's.
fn seed_of(spec: &Spec, c: &Corruption) -> u64 {
    c.seed.unwrap_or(spec.seed)
}

/// What every frame of a sequence is drawn from: the (varied) model and (styled) motion, and
/// what [`generate`] worked out from the spec.
struct Drawing<'a> {
    spec: &'a Spec,
    model: &'a Body,
    motion: &'a Motion,
    /// The motion's frame the sequence starts at (its phase).
    start: usize,
    /// Number of frames.
    frames: usize,
    voxel_size: f64,
    /// Empty voxels around the body's bounds in each grid.
    margin: i32,
    /// The frames the missing part is absent from.
    missing_run: Option<std::ops::Range<usize>>,
}

/// One drawn frame.
struct Drawn {
    /// Its voxels, in the output's axes.
    frame: LabelledFrame,
    /// How many protrusions are visible.
    visible: u32,
    /// Each link's joint, in voxels and the output's axes.
    joints: Vec<[f64; 3]>,
}

impl Drawing<'_> {
    /// Frame `f` of the sequence: posed, voxelised and corrupted; an error if the corruptions
    /// left no voxels.
    fn frame(&self, f: usize) -> Result<Drawn, Error> {
        let (spec, model) = (self.spec, self.model);
        let pose = self.pose(f);
        let world = model.forward(&pose);
        let prims = model.posed_primitives(&world);
        let (lo, hi) = model.bounds(&pose);
        let mut grid = LabelGrid::covering(lo, hi, self.voxel_size, self.margin);
        for (link, shape) in &prims {
            grid.rasterise(*link, shape);
        }
        self.corrupt(&mut grid, &world, f);
        let visible = visible_protrusions(&grid, model, &world);
        let mut frame = grid.to_frame();
        if frame.points.is_empty() {
            return Err(Error::Spec(format!(
                "frame {f} has no voxels left after the corruptions"
            )));
        }
        for p in &mut frame.points {
            *p = spec.up.map(*p);
        }
        let joints = world
            .iter()
            .map(|t| spec.up.map_f(t.translation / self.voxel_size).map(round3))
            .collect();
        Ok(Drawn {
            frame,
            visible,
            joints,
        })
    }

    /// The pose of frame `f`: the motion's (played backwards for a reversed spec), turned to
    /// the variation's facing.
    fn pose(&self, f: usize) -> Pose {
        let (spec, frames) = (self.spec, self.frames);
        let v = &spec.variation;
        let at = if spec.reverse { frames - 1 - f } else { f };
        let mut pose = placed_pose(self.model, self.motion, self.start + at * spec.every);
        if v.facing != 0.0 {
            let (sin, cos) = v.facing.to_radians().sin_cos();
            let r = pose.root_shift;
            pose.root_shift.x = cos * r.x - sin * r.y;
            pose.root_shift.y = sin * r.x + cos * r.y;
            pose.root_rotation[2] += v.facing;
        }
        pose
    }

    /// Applies to frame `f`'s `grid` (posed by `world`) the fusing, the shell (for a surface
    /// spec) and the other corruptions, in that order.
    fn corrupt(&self, grid: &mut LabelGrid, world: &[Transform], f: usize) {
        let (spec, model) = (self.spec, self.model);
        let c = &spec.corruptions;
        let frame_key = f as u64;
        if let (Some(fu), Some(chains)) = (c.fuse, &model.sites.fuse) {
            corrupt::fuse(grid, model, world, chains, fu.strength);
        }
        if spec.surface {
            grid.keep_surface();
        }
        if let Some(h) = c.holes {
            let mut rng = Rng::keyed(seed_of(spec, &h), &[3, frame_key]);
            for &(link, u) in &model.sites.holes {
                let jitter = 0.1 * (rng.uniform() - 0.5);
                corrupt::cut_hole(grid, model, world, link, u + jitter, h.strength);
            }
        }
        if self.missing_run.as_ref().is_some_and(|r| r.contains(&f)) {
            corrupt::remove_links(grid, &model.sites.missing);
        }
        if let Some(d) = c.dropout {
            corrupt::dropout(
                grid,
                d.strength,
                &mut Rng::keyed(seed_of(spec, &d), &[1, frame_key]),
            );
        }
        if let Some(n) = c.noise {
            corrupt::surface_noise(
                grid,
                n.strength,
                &mut Rng::keyed(seed_of(spec, &n), &[2, frame_key]),
            );
        }
        if let Some(cl) = c.clutter {
            corrupt::clutter(
                grid,
                cl.strength,
                &mut Rng::keyed(seed_of(spec, &cl), &[5, frame_key]),
            );
        }
    }
}

/// The manifest of a sequence drawn by `d`, with each frame's visible protrusions and joint
/// positions.
fn manifest(d: &Drawing<'_>, visible: Vec<u32>, joints: Vec<Vec<[f64; 3]>>) -> Manifest {
    let (spec, model) = (d.spec, d.model);
    Manifest {
        voxel_size: d.voxel_size,
        frames: (0..d.frames).map(|f| format!("{f:04}")).collect(),
        links: model.links.iter().map(|l| l.name.clone()).collect(),
        apriori: model
            .apriori
            .iter()
            .map(|(name, map)| {
                let map: BTreeMap<String, String> = map
                    .iter()
                    .map(|(l, s)| (l.to_string(), s.to_string()))
                    .collect();
                (name.to_string(), map)
            })
            .collect(),
        visible_protrusions: visible,
        generator: Some(generator_json(spec, model, d.motion, d.frames)),
        up: Some(spec.up.name().to_string()),
        frame_rate: Some(FRAME_RATE),
        parents: model.links.iter().map(|l| l.parent).collect(),
        protrusions: model
            .protrusions
            .iter()
            .map(|p| {
                let names = p
                    .links
                    .iter()
                    .map(|&l| model.links[l].name.clone())
                    .collect();
                (p.name.clone(), names)
            })
            .collect(),
        joints: model.links.iter().map(|l| l.name.clone()).collect(),
        joint_positions: joints,
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn generator_json(spec: &Spec, model: &Body, motion: &Motion, frames: usize) -> serde_json::Value {
    let corruptions: serde_json::Map<String, serde_json::Value> = spec
        .corruptions
        .describe()
        .into_iter()
        .map(|(name, c)| {
            let seed = c.seed.unwrap_or(spec.seed);
            (
                name.to_string(),
                json!({"strength": c.strength, "seed": seed}),
            )
        })
        .collect();
    let mut generator = json!({
        "fixture": spec.fixture,
        "model": model.name,
        "motion": motion.name,
        "height": spec.height,
        "frames": frames,
        "seed": spec.seed,
        "surface": spec.surface,
        "up": spec.up.name(),
        "corruptions": corruptions,
        "version": env!("CARGO_PKG_VERSION"),
    });
    // Only when not the default, so that the committed fixtures' manifests stay as they were.
    if spec.every != 1 {
        generator["every"] = json!(spec.every);
    }
    if spec.reverse {
        generator["reverse"] = json!(true);
    }
    let v = &spec.variation;
    if *v != Variation::default() {
        let s = &v.style;
        generator["variation"] = json!({
            "limbs": v.limbs,
            "girth": v.girth,
            "facing": v.facing,
            "style": {
                "amplitude": s.amplitude,
                "tempo": s.tempo,
                "jitter": s.jitter,
                "mirror": s.mirror,
                "phase": s.phase,
            },
        });
    }
    generator
}
