//! The one configuration of a segmentation run.
//!
//! [`Config`] is the single definition of every option: the `protseg segment` flags come from
//! its clap derive, the `--config FILE.toml` keys from its serde derive (the same kebab-case
//! names), `summary.json` echoes it, `--print-config` prints it as TOML that `--config` reads
//! back unchanged, and its [`Default`] is built from the library's own defaults
//! ([`protseg_track::Options::default`]), so the command line, the file and the library cannot
//! disagree. [`Config::check`] checks it once, before any frame is read, and turns it into the
//! [`Plan`] a run executes: the only way to one, so whatever holds a plan holds options that are
//! valid together. The keys a file may hold beside it, how the command runs rather than what it
//! computes (threads, quiet, and the deprecated `clustering`), are [`Extra`].
//!
//! Precedence: the defaults, then the file, then the flags given on the command line
//! ([`Config::overlay`]).

use protseg_kwise::Clustering;
use protseg_lle::Params;
use protseg_track::{Options, Propagation};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// What can be wrong with a configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Error(pub String);

/// The segmentation method. Each name says what runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// LLE, tips, seeded k-means from the propagated seeds, merge and split.
    LleKmeans,
    /// LLE, tips, the paper's k-wise (hypergraph) clustering from the seeds, merge and split.
    LleKwise,
    /// LLE, tips, k-lines clustering from the seeds, merge and split.
    LleKlines,
    /// The default: lle-kmeans's parts, named by labels carried densely from the previous
    /// frame (per-part ICP, nearest moved voxel), so that ids survive contacts and the seeds'
    /// slips; a part the embedding finds off the body's core, with a tip, becomes a new one.
    #[default]
    LleTransfer,
    /// Time-consistent EM of a 3-D Gaussian mixture, started from lle-kmeans's first frame.
    Em,
    /// Time-consistent ISOMAP with seeded k-means, started from lle-kmeans's first frame.
    Isomap,
    /// Dense label transfer without the embedding (per-part ICP, nearest moved voxel),
    /// started from lle-kmeans's first frame.
    Transfer,
}

impl Method {
    /// Every method, in the order reports list them.
    pub const ALL: [Method; 7] = [
        Method::LleKmeans,
        Method::LleKwise,
        Method::LleKlines,
        Method::LleTransfer,
        Method::Em,
        Method::Isomap,
        Method::Transfer,
    ];

    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::LleKmeans => "lle-kmeans",
            Method::LleKwise => "lle-kwise",
            Method::LleKlines => "lle-klines",
            Method::LleTransfer => "lle-transfer",
            Method::Em => "em",
            Method::Isomap => "isomap",
            Method::Transfer => "transfer",
        }
    }

    /// The clustering in the embedding: that of the method, or, for a competing method, that
    /// of the first frame it starts from.
    pub fn clustering(self) -> Clustering {
        match self {
            Method::LleKwise => Clustering::KWise,
            Method::LleKlines => Clustering::KLines,
            Method::LleKmeans
            | Method::LleTransfer
            | Method::Em
            | Method::Isomap
            | Method::Transfer => Clustering::KMeans,
        }
    }

    /// Whether this is one of our methods (the embedding's), rather than a competing one.
    pub fn is_ours(self) -> bool {
        matches!(
            self,
            Method::LleKmeans | Method::LleKwise | Method::LleKlines | Method::LleTransfer
        )
    }

    /// The method an old `--clustering` value names.
    pub fn from_clustering(name: &str) -> Option<Method> {
        match name {
            "kmeans" => Some(Method::LleKmeans),
            "kwise" => Some(Method::LleKwise),
            "klines" => Some(Method::LleKlines),
            _ => None,
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Neighbours per point: a fixed number, or chosen from the first frame's data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "CountOrWord", try_from = "CountOrWord")]
pub enum Neighbors {
    /// `"auto"`: chosen from the data (docs/method.md 7).
    Auto,
    /// This many.
    Fixed(usize),
}

/// The most voxels segmented per frame: a number, or every voxel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "CountOrWord", try_from = "CountOrWord")]
pub enum MaxPoints {
    /// `"all"`: every voxel.
    All,
    /// At most this many.
    At(usize),
}

/// How a [`Neighbors`] or [`MaxPoints`] is written in files: a number or a word.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
enum CountOrWord {
    Count(i64),
    Word(String),
}

/// A positive count, or `None` for `word`.
fn parse_count(text: &str, word: &str) -> Result<Option<usize>, String> {
    if text == word {
        return Ok(None);
    }
    match text.parse::<usize>() {
        Ok(n) if n > 0 => Ok(Some(n)),
        _ => Err(format!(
            "'{text}' is neither a positive number nor '{word}'"
        )),
    }
}

/// The count a file holds, or `None` for `word`.
fn count_of(value: CountOrWord, word: &str) -> Result<Option<usize>, String> {
    match value {
        CountOrWord::Count(n) if n > 0 => Ok(Some(n as usize)),
        CountOrWord::Count(n) => Err(format!("{n} is neither a positive number nor \"{word}\"")),
        CountOrWord::Word(text) => parse_count(&text, word),
    }
}

fn written(count: Option<usize>, word: &str) -> CountOrWord {
    count.map_or(CountOrWord::Word(word.into()), |n| {
        CountOrWord::Count(n as i64)
    })
}

impl FromStr for Neighbors {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        parse_count(text, "auto").map(Neighbors::from_count)
    }
}

impl FromStr for MaxPoints {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        parse_count(text, "all").map(MaxPoints::from_limit)
    }
}

impl TryFrom<CountOrWord> for Neighbors {
    type Error = String;
    fn try_from(value: CountOrWord) -> Result<Self, String> {
        count_of(value, "auto").map(Neighbors::from_count)
    }
}

impl TryFrom<CountOrWord> for MaxPoints {
    type Error = String;
    fn try_from(value: CountOrWord) -> Result<Self, String> {
        count_of(value, "all").map(MaxPoints::from_limit)
    }
}

impl From<Neighbors> for CountOrWord {
    fn from(n: Neighbors) -> Self {
        written(n.fixed(), "auto")
    }
}

impl From<MaxPoints> for CountOrWord {
    fn from(m: MaxPoints) -> Self {
        written(m.limit(), "all")
    }
}

impl fmt::Display for Neighbors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.fixed() {
            None => f.write_str("auto"),
            Some(k) => write!(f, "{k}"),
        }
    }
}

impl fmt::Display for MaxPoints {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.limit() {
            None => f.write_str("all"),
            Some(n) => write!(f, "{n}"),
        }
    }
}

impl Neighbors {
    /// `Fixed(k)`, or `Auto` for `None`.
    pub fn from_count(k: Option<usize>) -> Self {
        k.map_or(Neighbors::Auto, Neighbors::Fixed)
    }

    /// The fixed count, or `None` to choose k from the data.
    pub fn fixed(self) -> Option<usize> {
        match self {
            Neighbors::Auto => None,
            Neighbors::Fixed(k) => Some(k),
        }
    }
}

impl MaxPoints {
    /// `At(n)`, or `All` for `None`.
    pub fn from_limit(n: Option<usize>) -> Self {
        n.map_or(MaxPoints::All, MaxPoints::At)
    }

    /// The limit, or `None` for every voxel.
    pub fn limit(self) -> Option<usize> {
        match self {
            MaxPoints::All => None,
            MaxPoints::At(n) => Some(n),
        }
    }
}

/// The options of the embedding, with their defaults: `protseg segment`'s and `protseg
/// embed`'s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, clap::Args)]
#[serde(rename_all = "kebab-case", default)]
pub struct LleOptions {
    /// Neighbours per point: a number, or "auto" to choose it from the data.
    ///
    /// "auto" takes the largest of 10, 12, ..., 22 that gives no anomalous neighbourhoods on
    /// the first frame (the paper's section 4.4.1).
    #[arg(long, value_name = "K", default_value_t = LleOptions::default().neighbors)]
    pub neighbors: Neighbors,
    /// Dimension of the embedding (eigenvectors 1..D) unless --eigenvectors is given.
    #[arg(long, value_name = "D", default_value_t = LleOptions::default().dims)]
    pub dims: usize,
    /// Indices of the eigenvectors kept, 1 = the first after the constant one, e.g. 2,3,4.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eigenvectors: Option<Vec<usize>>,
    /// Regularisation of the reconstruction weights (scikit-learn's convention).
    #[arg(long, value_name = "R", default_value_t = LleOptions::default().reg)]
    pub reg: f64,
}

impl Default for LleOptions {
    /// The library's defaults ([`Options::default`]).
    fn default() -> Self {
        let options = Options::default();
        LleOptions {
            neighbors: Neighbors::from_count(options.fixed_k),
            dims: options.lle.eigenvectors.len(),
            eigenvectors: None,
            reg: options.lle.reg,
        }
    }
}

impl LleOptions {
    /// The eigenvectors kept.
    pub fn selection(&self) -> Vec<usize> {
        self.eigenvectors
            .clone()
            .unwrap_or_else(|| (1..=self.dims).collect())
    }

    /// Checks what the types do not.
    fn check(&self) -> Result<(), Error> {
        let bad = |m: String| Err(Error(m));
        if self.dims == 0 && self.eigenvectors.is_none() {
            return bad("--dims must be at least 1".into());
        }
        if let Some(list) = &self.eigenvectors {
            if list.is_empty() {
                return bad("--eigenvectors is empty: give at least one index".into());
            }
            if list.contains(&0) {
                return bad(
                    "--eigenvectors: 0 is the constant eigenvector; indices start at 1".into(),
                );
            }
            let mut seen = list.clone();
            seen.sort_unstable();
            seen.dedup();
            if seen.len() != list.len() {
                return bad("--eigenvectors: an index is given twice".into());
            }
        }
        if !(self.reg.is_finite() && self.reg > 0.0) {
            return bad(format!("--reg {} must be positive", self.reg));
        }
        let dims = self.selection().into_iter().max().unwrap_or(0);
        if let Some(k) = self.neighbors.fixed().filter(|&k| k <= dims) {
            // A point's weights on k neighbours span at most k - 1 directions, so with k <= d
            // the d bottom eigenvectors of M are not an embedding of the body.
            return bad(format!(
                "--neighbors {k} is too few for an embedding of {dims} dimensions: LLE needs more neighbours than dimensions; give at least {} (auto chooses from the data)",
                dims + 1
            ));
        }
        Ok(())
    }
}

/// Every option of a segmentation run, with its default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, clap::Args)]
#[serde(rename_all = "kebab-case", default)]
pub struct Config {
    /// The method: ours (lle-*) or a competing one (em, isomap, transfer).
    ///
    /// lle-transfer (the default: the parts of lle-kmeans named by dense label transfer from
    /// frame to frame), lle-kmeans (LLE, tips, seeded k-means, merge and split), lle-kwise
    /// (the same with the paper's k-wise clustering), lle-klines, or the competing em
    /// (time-consistent Gaussian mixture in 3-D) and isomap (time-consistent ISOMAP with
    /// seeded k-means), both started from lle-kmeans's first frame, and transfer (dense label
    /// transfer by per-part ICP, no embedding after the first frame).
    #[arg(long, value_name = "NAME", value_enum, default_value_t = Config::default().method)]
    pub method: Method,
    /// The embedding's options, which `protseg embed` shares.
    #[command(flatten)]
    #[serde(flatten)]
    pub lle: LleOptions,
    /// Voxel size for mesh input (input units); refused for point frames.
    #[arg(long, value_name = "SIZE")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<f64>,
    /// Seed of every random choice.
    #[arg(long, value_name = "N", default_value_t = Config::default().seed)]
    pub seed: u64,
    /// Seed propagation: append (the paper's) or extend (out-of-sample extension).
    #[arg(long, value_name = "HOW", value_enum, default_value_t = Config::default().propagation)]
    pub propagation: Propagation,
    /// Consecutive frames a merge or split must be seen in.
    #[arg(long, value_name = "N", default_value_t = Config::default().persistence)]
    pub persistence: usize,
    /// Voxels segmented per frame at most, or "all".
    ///
    /// A frame with more voxels is segmented on a grid sub-sample of at most this many (one
    /// voxel per cell of a coarser grid) and every voxel takes its cell's label.
    #[arg(long, value_name = "N", default_value_t = Config::default().max_points)]
    pub max_points: MaxPoints,
    /// Drop tips that lie on the way to a higher tip (0 keeps every tip).
    ///
    /// A tip is dropped when another tip more than this share of the body's geodesic extent
    /// higher can be reached from it without descending as much: it lies on the way to that
    /// tip (a shoulder while the hands are joined); 0 keeps every tip (0.1 makes the merge and
    /// split of a clap on time).
    #[arg(long, value_name = "S", default_value_t = Config::default().extremity_reach)]
    pub extremity_reach: f64,
    /// Also recover the stick model of every frame.
    ///
    /// Writes DIR/model.json (per cluster id the moment ellipsoid and its main-axis stick; joints between clusters that touch) and the
    /// ellipsoids as meshes, `DIR/ellipsoids/<stem>.obj` and `.ply`.
    #[arg(long)]
    pub model: bool,
}

impl Default for Config {
    /// The library's defaults ([`Options::default`]).
    fn default() -> Self {
        let options = Options::default();
        Config {
            method: Method::default(),
            lle: LleOptions::default(),
            voxel_size: None,
            seed: options.cluster.seed,
            propagation: options.propagation,
            persistence: options.persistence,
            max_points: MaxPoints::from_limit(options.max_points),
            extremity_reach: options.extremity_reach,
            model: false,
        }
    }
}

impl Config {
    /// The tracker's options (for a competing method: those of the first frame it starts
    /// from).
    fn tracker_options(&self) -> Options {
        let mut o = Options {
            fixed_k: self.lle.neighbors.fixed(),
            lle: Params {
                eigenvectors: self.lle.selection(),
                reg: self.lle.reg,
                ..Params::default()
            },
            propagation: self.propagation,
            persistence: self.persistence,
            max_points: self.max_points.limit(),
            extremity_reach: self.extremity_reach,
            ..Options::default()
        };
        o.cluster.clustering = self.method.clustering();
        o.cluster.seed = self.seed;
        o
    }

    /// Checks what the types do not, before any work is done, and gives the plan a run
    /// executes.
    pub fn check(&self) -> Result<Plan, Error> {
        let bad = |m: String| Err(Error(m));
        self.lle.check()?;
        if self.max_points.limit().is_some_and(|m| m < 2) {
            return bad("--max-points must be at least 2".into());
        }
        if !(self.extremity_reach.is_finite() && (0.0..1.0).contains(&self.extremity_reach)) {
            return bad(format!(
                "--extremity-reach {} must be at least 0 and below 1",
                self.extremity_reach
            ));
        }
        if let Some(v) = self.voxel_size.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return bad(format!("--voxel-size {v} must be positive"));
        }
        if self.persistence == 0 {
            return bad("--persistence must be at least 1".into());
        }
        Ok(Plan {
            config: self.clone(),
            tracker: self.tracker_options(),
        })
    }

    /// This configuration with the deprecated `--clustering` (`kmeans`, `kwise` or `klines`)
    /// resolved to its `--method`.
    pub fn with_clustering(mut self, clustering: &str) -> Result<Config, Error> {
        let Some(method) = Method::from_clustering(clustering) else {
            return Err(Error(format!(
                "--clustering '{clustering}': expected kmeans, kwise or klines (or, better, --method lle-kmeans, lle-kwise or lle-klines)"
            )));
        };
        if !self.method.is_ours() {
            return Err(Error(format!(
                "--clustering is for our methods; --method {} has its own",
                self.method
            )));
        }
        self.method = method;
        Ok(self)
    }

    /// Every key a configuration file may hold for this struct, kebab-case.
    pub fn keys() -> Vec<String> {
        use clap::Args;
        let command = Config::augment_args(clap::Command::new("protseg"));
        command
            .get_arguments()
            .filter_map(|a| a.get_long().map(str::to_string))
            .collect()
    }

    /// The configuration as TOML, which [`Config::overlay`] reads back unchanged.
    pub fn to_toml(&self) -> Result<String, Error> {
        toml::to_string(self).map_err(|e| Error(format!("cannot write the configuration: {e}")))
    }

    /// `self` with the entries of a configuration `file` laid over it, except the keys for
    /// which `given(key)` says the command line set them (those win). `extra` lists keys the
    /// caller reads itself from the same file; the returned table holds them. An unknown key
    /// is an error that names it and the closest valid key.
    pub fn overlay(
        &self,
        file: &toml::Table,
        extra: &[&str],
        given: &dyn Fn(&str) -> bool,
    ) -> Result<(Config, toml::Table), Error> {
        let keys = Config::keys();
        let mut table = toml::Table::try_from(self)
            .map_err(|e| Error(format!("cannot read the configuration: {e}")))?;
        let mut others = toml::Table::new();
        for (key, value) in file {
            if extra.contains(&key.as_str()) {
                others.insert(key.clone(), value.clone());
                continue;
            }
            if !keys.contains(key) {
                let mut known: Vec<&str> = keys.iter().map(String::as_str).collect();
                known.extend_from_slice(extra);
                return Err(Error(unknown_key(key, &known)));
            }
            if !given(key) {
                table.insert(key.clone(), value.clone());
            }
        }
        let config = Config::deserialize(table).map_err(|e| Error(e.to_string().trim().into()))?;
        Ok((config, others))
    }
}

/// A checked [`Config`]: what a run executes ([`Config::check`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    config: Config,
    tracker: Options,
}

impl Plan {
    /// The configuration checked, as `summary.json` echoes it.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The tracker's options (for a competing method: those of the first frame it starts
    /// from).
    pub fn tracker(&self) -> &Options {
        &self.tracker
    }
}

/// The keys a configuration file may hold beside [`Config`]'s: how the command runs, not what
/// it computes, so neither checked with it nor echoed in `summary.json`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Extra {
    /// Worker threads.
    pub threads: Option<std::num::NonZeroUsize>,
    /// No progress on standard error.
    pub quiet: Option<bool>,
    /// Deprecated: the clustering of our method (`kmeans`, `kwise` or `klines`), which
    /// `method` names now ([`Config::with_clustering`]).
    pub clustering: Option<String>,
}

impl Extra {
    /// The keys.
    pub const KEYS: [&str; 3] = ["threads", "quiet", "clustering"];

    /// The extra keys of a configuration file, as [`Config::overlay`] returns them.
    pub fn read(table: toml::Table) -> Result<Extra, Error> {
        Extra::deserialize(table).map_err(|e| Error(e.to_string().trim().into()))
    }
}

/// "unknown key `neighbours`; did you mean `neighbors`?"
fn unknown_key(key: &str, known: &[&str]) -> String {
    let closest = known
        .iter()
        .map(|k| (strsim::levenshtein(key, k), *k))
        .min();
    match closest {
        Some((distance, k)) if distance <= key.len().max(3) / 2 + 1 => {
            format!("unknown key `{key}`; did you mean `{k}`?")
        }
        _ => format!("unknown key `{key}`; the keys are {}", known.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap_or_else(|e| panic!("{text}: {e}"))
    }

    #[test]
    fn the_printed_configuration_reads_back_unchanged() {
        let config = Config {
            lle: LleOptions {
                neighbors: Neighbors::Fixed(16),
                eigenvectors: Some(vec![2, 3, 4]),
                ..LleOptions::default()
            },
            method: Method::LleKwise,
            max_points: MaxPoints::All,
            voxel_size: Some(0.01),
            ..Config::default()
        };
        for c in [Config::default(), config] {
            let text = c.to_toml().unwrap_or_default();
            let (back, _) = Config::default()
                .overlay(&table(&text), &[], &|_| false)
                .unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(back, c, "{text}");
        }
    }

    #[test]
    fn the_command_line_wins_over_the_file_and_the_file_over_the_defaults() {
        let cli = Config {
            persistence: 3,
            ..Config::default()
        };
        let file = table("persistence = 5\nreg = 0.01\nneighbors = \"auto\"\nthreads = 2\n");
        let (c, others) = cli
            .overlay(&file, &["threads"], &|k| k == "persistence")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.persistence, 3);
        assert_eq!(c.lle.reg, 0.01);
        assert_eq!(others.get("threads").and_then(|v| v.as_integer()), Some(2));
    }

    #[test]
    fn an_unknown_key_names_the_closest_valid_one() {
        let e = Config::default()
            .overlay(&table("neighbours = 12\n"), &[], &|_| false)
            .err()
            .map(|e| e.0)
            .unwrap_or_default();
        assert_eq!(e, "unknown key `neighbours`; did you mean `neighbors`?");
        let e = Config::default()
            .overlay(&table("colour = 1\n"), &[], &|_| false)
            .err()
            .map(|e| e.0)
            .unwrap_or_default();
        assert!(
            e.starts_with("unknown key `colour`; the keys are method, "),
            "{e}"
        );
    }

    #[test]
    fn counts_or_words_read_as_numbers_or_words() {
        assert_eq!("auto".parse(), Ok(Neighbors::Auto));
        assert_eq!("12".parse(), Ok(Neighbors::Fixed(12)));
        assert!("0".parse::<Neighbors>().is_err());
        assert!("all".parse::<Neighbors>().is_err());
        assert_eq!("all".parse(), Ok(MaxPoints::All));
        let file = table("max-points = 0\n");
        assert!(Config::default().overlay(&file, &[], &|_| false).is_err());
    }

    #[test]
    fn the_defaults_are_the_library_defaults() {
        let c = Config::default();
        assert_eq!(
            c.check().map(|p| p.tracker().clone()),
            Ok(Options::default())
        );
        assert_eq!(c.method, Method::LleTransfer);
    }
}
