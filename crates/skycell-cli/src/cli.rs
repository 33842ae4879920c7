//! The command line (clap derive). `--help` is the first documentation
//! users read.

use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, Parser, Subcommand};

/// The planners of `compare --methods`, named and described by their
/// registration ([`skycell::planning::PLANNERS`]).
fn methods() -> PossibleValuesParser {
    PossibleValuesParser::new(
        skycell::planning::PLANNERS.all().into_iter().map(|p| PossibleValue::new(p.name()).help(p.about())),
    )
}

/// A whole number >= 0, with a message that says what is wrong with it
/// (`-5`, `2.5`, `ten`) rather than the Rust type it did not parse into.
pub fn whole<T: std::str::FromStr>(s: &str) -> Result<T, String> {
    let t = s.trim();
    t.parse::<T>().map_err(|_| match t.parse::<f64>() {
        Ok(x) if x < 0.0 => format!("`{t}` is negative: expected a whole number >= 0"),
        Ok(_) => format!("`{t}` is not a whole number: expected a whole number >= 0"),
        Err(_) => format!("`{t}` is not a number: expected a whole number >= 0"),
    })
}

/// A whole number >= 1 (a count), with the message of [`whole`].
pub fn positive<T: std::str::FromStr + PartialEq + Default>(s: &str) -> Result<T, String> {
    let v = whole::<T>(s).map_err(|e| e.replace(">= 0", ">= 1"))?;
    if v == T::default() { Err(format!("`{}` is zero: expected a whole number >= 1", s.trim())) } else { Ok(v) }
}

/// Distinct seeds, in the order given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

/// Most seeds one `A..B` range may hold.
const MAX_SEEDS: u64 = 100_000;

/// Parses `A..B` (inclusive) or `A,B,C` into distinct seeds.
pub fn parse_seeds(s: &str) -> Result<Seeds, String> {
    let bad = || format!("expected a range `A..B` (inclusive) or a list `A,B,C` of integers, got `{s}`");
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let b: u64 = b.trim().trim_start_matches('=').parse().map_err(|_| bad())?;
        if b < a || b - a >= MAX_SEEDS {
            return Err(format!("the range must be ascending and hold at most {MAX_SEEDS} seeds, got `{s}`"));
        }
        (a..=b).collect()
    } else {
        s.split(',').map(|x| x.trim().parse::<u64>().map_err(|_| bad())).collect::<Result<_, _>>()?
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != seeds.len() || seeds.is_empty() {
        return Err(format!("seeds must be distinct and at least one, got `{s}`"));
    }
    Ok(Seeds(seeds))
}

/// Trajectory design for aerial base stations by distributed Q-learning,
/// with joint power and sub-channel allocation (Khamidehi & Sousa).
#[derive(Debug, Parser)]
#[command(name = "skycell", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train the ABSs (the paper scenario by default) and write metrics,
    /// summary, policy and the paper's two figures.
    Train(TrainArgs),
    /// Print the complete default config, commented, ready to edit.
    Config,
    /// Print the link budget as CSV: distance_m,elevation_deg,p_los,path_loss_db.
    Channel(ChannelArgs),
    /// Solve one allocation instance read as JSON from stdin; print JSON.
    Alloc,
    /// Measure the speed of the training loop; print JSON.
    Bench(BenchArgs),
    /// Evaluate a saved policy (greedy flights); write summary.json.
    Eval(EvalArgs),
    /// Put the trained Q-learning flights beside baselines and the true
    /// optimum, on the same fading draws; write a table and figures.
    Compare(CompareArgs),
    /// Train learner variants over seeds and episode budgets; report each as
    /// a percentage of the optimum (table and figure).
    Study(StudyArgs),
    /// Run the jobs (runs x seeds) of a sweep manifest, or one shard of them.
    Sweep(SweepArgs),
    /// Merge sweep folders (from any shards) into one table and figure.
    Aggregate(AggregateArgs),
    /// Replay one evaluation flight step by step: replay.html (open it in a
    /// browser), replay.json and flight.gif.
    Replay(ReplayArgs),
    /// Write the users' paths of a config as a trace CSV
    /// (flight,step,t_s,user,x_m,y_m), the format `[users] trace` reads.
    Trace(TraceArgs),
    /// Score an outside method's moves (actions.csv or .npy) on compare's
    /// evaluation flights, beside the reference (the optimum, or the
    /// clairvoyant flight with users who move), with the paired gap.
    Score(ScoreArgs),
    /// Write one evaluation flight of a train or compare output for an
    /// autopilot (QGroundControl .plan, QGC WPL), a map (KML, GeoJSON), a
    /// network simulator (ns-2 trace for ns-3) or a table (CSV).
    Export(ExportArgs),
    /// Regenerate the numbers of the README and the guides from the
    /// committed artefacts under docs/ (the generated blocks and the
    /// artefacts' own compare.md and suite.md); with --check, change nothing
    /// and fail where a page or table differs or an artefact is stale.
    Docs(DocsArgs),
}

/// The formats of `export --format`, named and described by their
/// registration ([`skycell::export::FORMATS`]).
fn formats() -> PossibleValuesParser {
    PossibleValuesParser::new(skycell::export::FORMATS.iter().map(|f| PossibleValue::new(f.name()).help(f.about())))
}

/// `skycell score`.
#[derive(Debug, Args)]
pub struct ScoreArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The moves: a CSV `flight,step,abs,action` (and optionally `method`,
    /// as compare's actions.csv), or a `.npy` of shape (flights, steps, J),
    /// -1 once an ABS landed; or a flight off the grid: a CSV
    /// `flight,step,abs,x_m,y_m,h_m` of each ABS's position from step 0 (its
    /// start) to its landing (as compare's positions.csv).
    #[arg(long, visible_alias = "positions", value_name = "FILE")]
    pub actions: PathBuf,
    /// With a CSV of several methods: score this one's rows.
    #[arg(long, value_name = "NAME")]
    pub method: Option<String>,
    /// The row's name (default: `--method`, else the file's stem).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Monte-Carlo fading samples per expected rate of the reference.
    #[arg(long, default_value_t = 64, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub samples: usize,
    /// No reference row (and no gap).
    #[arg(long)]
    pub no_reference: bool,
    /// Compute the reference even if the optimum cache has it.
    #[arg(long)]
    pub no_cache: bool,
    /// Output folder: compare's files (compare.json, .md, .csv,
    /// per_flight.csv, actions.csv, config.toml, figures).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// No table on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A `skycell train` or `skycell compare` output folder (its
    /// actions.csv and config.toml).
    #[arg(long, value_name = "DIR")]
    pub from: PathBuf,
    /// The method whose flight to write (default: the folder's only method;
    /// `qlearning` is a train output's learner).
    #[arg(long, value_name = "NAME")]
    pub method: Option<String>,
    /// The evaluation flight.
    #[arg(long, default_value_t = 0, value_parser = whole::<usize>)]
    pub flight: usize,
    /// The format.
    #[arg(long, value_parser = formats())]
    pub format: String,
    /// The file to write. A mission format (qgc-plan, wpl) holds one ABS:
    /// with several ABSs and no `--abs`, one file per ABS, FILE's name with
    /// `-abs<j>` before its extension.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// With a mission format: only this ABS (0-based), into FILE itself.
    #[arg(long, value_name = "J", value_parser = whole::<usize>)]
    pub abs: Option<usize>,
    /// The take-off's clock time, UTC, for the formats that carry clock
    /// times (KML): t = 0 of the flight.
    #[arg(long, value_name = "TIME", default_value = "2000-01-01T00:00:00Z")]
    pub takeoff_utc: String,
    /// Nothing on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell docs`.
#[derive(Debug, Args)]
pub struct DocsArgs {
    /// The repository's root (README.md and docs/).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub root: PathBuf,
    /// Change nothing; exit 1 where a page or an artefact's table differs
    /// from what the artefacts give, or an artefact is stale.
    #[arg(long)]
    pub check: bool,
}

/// `skycell trace`.
#[derive(Debug, Args)]
pub struct TraceArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Flights to write: the paths of evaluation flights 0..N (with
    /// `[users] redraw = "never"` all the same); with --from-sumo, N
    /// consecutive windows of the simulation.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub flights: u64,
    /// Vehicles from SUMO's floating-car output (`sumo --fcd-output`)
    /// instead of the config's users: each flight T steps of the config's
    /// step, K users as seats that one vehicle holds at a time (docs/moving-users.md).
    #[arg(long, value_name = "FILE.xml")]
    pub from_sumo: Option<PathBuf>,
    /// With --from-sumo: the SUMO point "x,y" (metres) that lands on the
    /// area's south-west corner.
    #[arg(long, value_name = "X,Y", default_value = "0,0", requires = "from_sumo")]
    pub sumo_offset: String,
    /// With --from-sumo: the simulation time of flight 0's first step,
    /// seconds (default: the first timestep).
    #[arg(long, value_name = "S", requires = "from_sumo")]
    pub sumo_begin: Option<f64>,
    /// With --from-sumo: users per flight (default: the config's user count).
    #[arg(long, value_name = "K", requires = "from_sumo", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub users: Option<u64>,
    /// The CSV file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `skycell replay`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["policy", "compare"])))]
pub struct ReplayArgs {
    /// A policy written by `skycell train` (policy.json); flown greedily
    /// (its own config unless `--config`).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// A `skycell compare` output folder: every method's recorded path
    /// (evaluation flight 0), on one slider (its config.toml unless `--config`).
    #[arg(long, value_name = "DIR")]
    pub compare: Option<PathBuf>,
    /// The evaluation flight whose fading draws (and, for a policy, tie
    /// breaks) are replayed.
    #[arg(long, default_value_t = 0)]
    pub flight: u64,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Side of the GIF's frames, pixels.
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u32).range(100..=2000))]
    pub gif_side: u32,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Nothing on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Base config under every run's overrides (or `config = "..."` in the
    /// manifest).
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// The manifest: `seeds = [...]` and `[[runs]]` with `name` and `set`.
    #[arg(long, value_name = "FILE")]
    pub manifest: PathBuf,
    /// This shard: runs the jobs whose index % shard-count == shard-index.
    #[arg(long, default_value_t = 0)]
    pub shard_index: usize,
    /// Number of shards.
    #[arg(long, default_value_t = 1)]
    pub shard_count: usize,
    /// Worker threads (default: all cores; RAYON_NUM_THREADS also works).
    #[arg(long, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub threads: Option<usize>,
    /// Output folder: OUT/<run>/seed-<s>/.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Nothing on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell aggregate`.
#[derive(Debug, Args)]
pub struct AggregateArgs {
    /// Sweep output folders (or single run folders holding run.json).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where aggregate.csv, aggregate.json, aggregate-curves.csv and
    /// aggregate.svg/png go.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Nothing on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// Episode budgets, comma-separated (default: 2000,5000,20000; with
    /// `--suite`, each learner's own `[learning] episodes`).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(1..))]
    pub budgets: Vec<u64>,
    /// Seeds: a range `A..B` (inclusive) or a list `A,B,C`.
    #[arg(long, default_value = "1..10", value_parser = parse_seeds)]
    pub seeds: Seeds,
    /// A layout suite: `[[layouts]]` (name, set, split = "tune" |
    /// "held-out") and `[[learners]]` (name, config, set), e.g.
    /// configs/suite-20.toml. Each layout is the config (`--config`, else the
    /// paper's) with its `set`, then `--set`.
    #[arg(long, value_name = "FILE", conflicts_with = "optimum")]
    pub suite: Option<PathBuf>,
    /// Take the optimum (and greedy) from a `compare.json` of the same
    /// scenario instead of recomputing it.
    #[arg(long, value_name = "FILE")]
    pub optimum: Option<PathBuf>,
    /// Monte-Carlo fading samples per expected rate (optimum, greedy).
    #[arg(long, default_value_t = 64, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub samples: usize,
    /// Compute the optimum even if the optimum cache has it (and do not
    /// store it).
    #[arg(long)]
    pub no_cache: bool,
    /// Output folder (default: runs/<config name>/study/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No table on stdout.
    #[arg(long)]
    pub quiet: bool,
}

/// `skycell compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// Evaluation flights per method (default: `[eval] flights`).
    #[arg(long, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub flights: Option<usize>,
    /// Methods, comma-separated, in table order (default: direct, hover,
    /// greedy, random, qlearning and, with static users, optimum; with users
    /// who move, stale and clairvoyant).
    #[arg(long, value_delimiter = ',', value_parser = methods())]
    pub methods: Vec<String>,
    /// Monte-Carlo fading samples per expected rate (hover, greedy, optimum).
    #[arg(long, default_value_t = 64, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub samples: usize,
    /// Compute the optimum even if the optimum cache has it (and do not
    /// store it). The cache: $SKYCELL_CACHE_DIR, else
    /// $XDG_CACHE_HOME/skycell/optimum, else ~/.cache/skycell/optimum.
    #[arg(long)]
    pub no_cache: bool,
    /// Use a policy saved by `skycell train` for qlearning instead of training.
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// Train the learner once per seed (`A..B` or `A,B,C`), all evaluated on
    /// the same flights: the spread over training seeds beside the spread
    /// over flights. The table's row is the first seed's.
    #[arg(long, value_name = "SEEDS", conflicts_with = "policy", value_parser = parse_seeds)]
    pub seeds: Option<Seeds>,
    /// Output folder (default: runs/<config name>/compare/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress bar and no table on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Do not write the replay of evaluation flight 0 of every method
    /// (replay.html, replay.json, flight.gif and flight-<method>.gif).
    #[arg(long)]
    pub no_replay: bool,
    /// How the figures are drawn: "screen", or "paper" (no title, serif,
    /// a column wide, with a PDF).
    #[arg(long, value_enum, default_value_t = FigureStyle::Screen)]
    pub style: FigureStyle,
    /// An outside method's moves, scored on the same flights and put in
    /// the table, CSVs, JSON and figures: `NAME=FILE` (as `skycell score`
    /// reads them). Repeatable.
    #[arg(long = "add", value_name = "NAME=FILE")]
    pub add: Vec<String>,
}

/// Where the config comes from.
#[derive(Debug, Args, Clone, Default)]
pub struct ConfigArgs {
    /// A TOML config file (default: the built-in paper scenario).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one value, as `section.key=value` (TOML value syntax). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `--style`: how the figures are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FigureStyle {
    /// Titles, sans-serif, sized for a screen.
    #[default]
    Screen,
    /// For a paper: no title, serif, one column wide (3.5 in; maps of
    /// several panels two, 7 in), a PDF beside the PNG (300 dpi) and SVG.
    Paper,
}

impl From<FigureStyle> for skycell::report::figures::Style {
    fn from(s: FigureStyle) -> Self {
        match s {
            FigureStyle::Screen => Self::Screen,
            FigureStyle::Paper => Self::Paper,
        }
    }
}

/// `--policy-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolicyFormat {
    /// Q values inline in policy.json.
    Json,
    /// Q values in policy.npy.
    Npy,
    /// npy above 64 MiB of Q-tables, else json.
    Auto,
}

/// The memory check before a run.
#[derive(Debug, Args, Clone, Default)]
pub struct MemoryArgs {
    /// Print the estimated peak memory (and what drives it) and exit.
    #[arg(long)]
    pub dry_run: bool,
    /// Refuse, before anything runs, a run whose estimated peak memory is
    /// above this (e.g. 8G, 512M; default: the memory available on the
    /// machine).
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

/// `skycell train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// Training episodes (overrides `[learning] episodes`).
    #[arg(long, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub episodes: Option<usize>,
    /// The seed (overrides the top-level `seed`).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub seed: Option<u64>,
    /// Train several independent seeds in parallel: a range `A..B`
    /// (inclusive) or a list `A,B,C`. Writes DIR/seed-<s>/ and an aggregate.
    #[arg(long, value_name = "SEEDS", conflicts_with = "seed", value_parser = parse_seeds)]
    pub seeds: Option<Seeds>,
    /// Worker threads for evaluation and for --seeds (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub threads: Option<usize>,
    /// Output folder (default: runs/<config name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress bar and no report on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Write DIR/checkpoint.json every N episodes (and on Ctrl-C/SIGTERM).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub checkpoint_every: usize,
    /// Continue the interrupted run in DIR with its own config.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["seeds", "seed", "episodes"])]
    pub resume: Option<PathBuf>,
    /// Do not write the replay of evaluation flight 0 (replay.html,
    /// replay.json, flight.gif).
    #[arg(long)]
    pub no_replay: bool,
    /// How policy.json holds the Q-tables: "json" (inline), "npy" (in
    /// policy.npy beside it, float64 of shape (J, states, 4), what
    /// numpy.load reads) or "auto" (npy above 64 MiB of tables).
    #[arg(long, value_enum, default_value_t = PolicyFormat::Auto)]
    pub policy_format: PolicyFormat,
    /// How the figures are drawn: "screen", or "paper" (no title, serif,
    /// a column wide, with a PDF).
    #[arg(long, value_enum, default_value_t = FigureStyle::Screen)]
    pub style: FigureStyle,
}

/// `skycell channel`.
#[derive(Debug, Args)]
pub struct ChannelArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Path-loss model, overriding `[channel] model`: "al-hourani",
    /// "3gpp-uma-av", "3gpp-umi-av" or "3gpp-rma-av".
    #[arg(long)]
    pub model: Option<String>,
    /// Transmitter height, m (default: the lowest of `[abs] altitudes_m`).
    #[arg(long)]
    pub altitude_m: Option<f64>,
    /// Largest horizontal distance, m.
    #[arg(long, default_value_t = 3000.0)]
    pub max_distance_m: f64,
    /// Distance step, m.
    #[arg(long, default_value_t = 100.0)]
    pub step_m: f64,
    /// Print instead the Al-Hourani (a, b) whose LoS probability over
    /// elevation best fits the model's (least squares over every level of
    /// `[abs] altitudes_m`, or `--altitude-m`, and every distance), with the
    /// fit's RMS and largest error.
    #[arg(long)]
    pub fit: bool,
    /// With a building map: write its line-of-sight coverage of an ABS at
    /// `--at` (default: the area's centre) and `--altitude-m` to this PNG
    /// (and an SVG beside it).
    #[arg(long, value_name = "FILE.png")]
    pub coverage: Option<std::path::PathBuf>,
    /// The ABS's position for `--coverage`, "x,y" in metres.
    #[arg(long, value_name = "X,Y")]
    pub at: Option<String>,
    /// With a building map: decide the line of sight of each link of a CSV
    /// with columns `x_m,y_m,h_m,user_x_m,user_y_m` (a transmitter and a
    /// ground user); prints them with a `los` column (1 or 0).
    #[arg(long, value_name = "FILE.csv")]
    pub los_pairs: Option<std::path::PathBuf>,
}

/// `skycell bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Environment steps to time (per thread).
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// Independent trainings run at once, one per thread.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub threads: usize,
}

/// `skycell eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A policy file written by `skycell train` (policy.json).
    #[arg(long, value_name = "FILE")]
    pub policy: PathBuf,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Greedy flights (overrides `[eval] flights`).
    #[arg(long, allow_negative_numbers = true, value_parser = positive::<usize>)]
    pub flights: Option<usize>,
    /// The seed of the evaluation's fading draws (overrides `seed`).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub seed: Option<u64>,
    /// Output folder (default: next to the policy).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}
