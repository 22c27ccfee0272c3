//! Fuzzing on the stable toolchain: every reader of `protseg-voxel` fed the committed inputs of
//! `fuzz/seeds/<target>/` and seeded random mutations of them, under `catch_unwind`. A reader
//! must return a value or an error; a panic is a failure, and the input that caused it is
//! what [`run`] returns, to be kept in the corpus (`cargo xtask fuzz` writes it there).
//!
//! `cargo test` replays the corpus and a fixed number of mutations (`tests/tests/fuzz.rs`);
//! `cargo xtask fuzz --minutes N` mutates for as long as asked. The cargo-fuzz targets of
//! `fuzz/` (coverage-guided, nightly only) call the same readers.

use std::path::{Path, PathBuf};

/// A reader under test: bytes in, anything out, panics caught by the caller.
pub type Target = fn(&[u8]);

/// Every reader, by the name of its corpus folder.
pub const TARGETS: [(&str, Target); 7] = [
    ("binvox", |d| {
        if let Ok(grid) = protseg_voxel::binvox::parse(d) {
            for c in grid.cells.iter().take(16) {
                let _ = grid.centre(*c);
            }
        }
    }),
    ("npy", |d| {
        let _ = protseg_voxel::npy::decode(d);
        let _ = protseg_voxel::npy::decode_i32(d);
    }),
    ("obj", |d| {
        let _ = protseg_voxel::obj::parse(d);
    }),
    ("off", |d| {
        let _ = protseg_voxel::off::parse(d);
    }),
    ("ply", |d| {
        let _ = protseg_voxel::ply::parse(d);
    }),
    ("ssd", |d| {
        let _ = protseg_voxel::ssd::parse(d);
    }),
    ("text", |d| {
        let _ = protseg_voxel::text::parse_points(d);
    }),
];

/// The corpus folder of `target`.
pub fn corpus_dir(target: &str) -> PathBuf {
    crate::workspace_root()
        .join("fuzz")
        .join("seeds")
        .join(target)
}

/// The committed inputs of `target`, by file name order.
pub fn corpus(target: &str) -> std::io::Result<Vec<(PathBuf, Vec<u8>)>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(corpus_dir(target))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| std::fs::read(&p).map(|b| (p, b)))
        .collect()
}

/// SplitMix64: a seeded stream, the same on every machine.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn bits(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number below `n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.bits() % n as u64) as usize
        }
    }
}

/// Byte strings that parsers of numbers and headers trip on.
const TOKENS: [&[u8]; 16] = [
    b"0",
    b"-1",
    b"nan",
    b"inf",
    b"1e308",
    b"-1e-320",
    b"99999999999999999999",
    b" ",
    b"\n",
    b"\r\n",
    b"#",
    b"/",
    b"\0",
    b"\xff\xff\xff\x7f",
    b"\x00\x00\x00\x80",
    b"end_header\n",
];

/// One to four random edits of `input`: a byte changed, inserted or removed, a range
/// repeated, removed or truncated, a token inserted, or a splice with `other`.
pub fn mutate(input: &[u8], other: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(out.len() + 1);
        match rng.below(8) {
            0 if !out.is_empty() => {
                let i = rng.below(out.len());
                out[i] ^= 1 << rng.below(8);
            }
            1 => out.insert(at, rng.bits() as u8),
            2 if at < out.len() => {
                let end = (at + 1 + rng.below(16)).min(out.len());
                out.drain(at..end);
            }
            3 if at < out.len() => {
                let end = (at + 1 + rng.below(64)).min(out.len());
                let piece = out[at..end].to_vec();
                for _ in 0..1 + rng.below(8) {
                    out.splice(at..at, piece.iter().copied());
                }
            }
            4 => out.truncate(at),
            5 | 6 => {
                let token = TOKENS[rng.below(TOKENS.len())];
                out.splice(at..at, token.iter().copied());
            }
            _ => {
                let from = rng.below(other.len() + 1);
                out.truncate(at);
                out.extend_from_slice(&other[from..]);
            }
        }
        out.truncate(1 << 16);
    }
    out
}

/// The first input that made `target` panic: a corpus input, or one of `mutations` random
/// mutations of them from `seed`. `None` when none did.
pub fn run(target: Target, corpus: &[Vec<u8>], mutations: usize, seed: u64) -> Option<Vec<u8>> {
    let panics = |input: &[u8]| std::panic::catch_unwind(|| target(input)).is_err();
    if let Some(bad) = corpus.iter().find(|c| panics(c)) {
        return Some(bad.clone());
    }
    let empty = Vec::new();
    let mut rng = Rng(seed);
    for _ in 0..mutations {
        let input = corpus.get(rng.below(corpus.len())).unwrap_or(&empty);
        let other = corpus.get(rng.below(corpus.len())).unwrap_or(&empty);
        let mutated = mutate(input, other, &mut rng);
        if panics(&mutated) {
            return Some(mutated);
        }
    }
    None
}

/// Keeps `input` in `target`'s corpus as `failed-<FNV-1a of the bytes>.bin`; its path.
pub fn keep(target: &str, input: &[u8]) -> std::io::Result<PathBuf> {
    let hash = protseg_voxel::fnv1a(protseg_voxel::FNV1A_START, input);
    let path = corpus_dir(target).join(format!("failed-{hash:016x}.bin"));
    if !Path::new(&path).exists() {
        std::fs::write(&path, input)?;
    }
    Ok(path)
}
