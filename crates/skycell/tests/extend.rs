//! Extending skycell from outside the library, as docs/extending.md shows:
//! a planner, an update rule, a channel model and a mobility model (each of
//! the last three with a parameter) written here, registered by one line
//! each and flown through the library's own comparison, environment and
//! trainer.

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use skycell::agent::learner::{LearnerSpec, RuleParams, StepSize, UpdateRule};
use skycell::agent::rules::{self, RegisterError};
use skycell::agent::{QTable, Seen, Transition};
use skycell::channel::{self, Channel, ChannelModel};
use skycell::config::{Config, Section, check};
use skycell::environment::Environment;
use skycell::error::ConfigError;
use skycell::experiments::compare::compare;
use skycell::geometry::ActionMask;
use skycell::mobility::{Area, MobilityModel, UserMotion, UserPaths};
use skycell::planning::{self, Context, Planned, Planner, Role};
use skycell::policy::Policy;
use skycell::registry::Params;
use skycell::rng::SimRng;
use skycell::scenario::Scenario;
use skycell::training::{self, Silent, Trainer};

/// `[learning] clip`: the one key of the rule below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ClipParams {
    clip: f64,
}

impl Default for ClipParams {
    fn default() -> Self {
        ClipParams { clip: 100.0 }
    }
}

impl Section for ClipParams {
    const DOC: &'static str = "The clipped rule's key.";
    const KEYS: &'static [(&'static str, &'static str)] =
        &[("clip", "update = \"clipped-q\": rewards are clipped to [-clip, clip] before the one-step update.")];
}

impl RuleParams for ClipParams {
    fn check(&self) -> Result<(), ConfigError> {
        if self.clip > 0.0 { Ok(()) } else { Err(ConfigError::invalid("[learning] clip", self.clip, "must be > 0")) }
    }
}

/// One-step Q-learning on rewards clipped to [-clip, clip]; counts the
/// rewards it clipped (its state, saved in checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ClippedQ {
    clip: f64,
    clipped: u64,
}

impl UpdateRule for ClippedQ {
    const NAME: &'static str = "clipped-q";
    const ABOUT: &'static str = "one-step Q-learning on rewards clipped to [-clip, clip]";
    type Params = ClipParams;

    fn new(p: &ClipParams, _spec: &LearnerSpec, _start: &QTable) -> Self {
        ClippedQ { clip: p.clip, clipped: 0 }
    }

    fn learn(
        &mut self,
        q: &mut QTable,
        tr: Transition,
        rate: &mut StepSize<'_>,
        gamma: f64,
        _episode_over: bool,
        _rng: &mut SimRng,
    ) {
        let reward = tr.reward.clamp(-self.clip, self.clip);
        self.clipped += u64::from(reward != tr.reward);
        q.update(&Transition { reward, ..tr }, rate.of(tr.state, tr.action), gamma);
    }

    fn memory(_: &ClipParams, _spec: &LearnerSpec, _table_bytes: u64) -> Option<(String, u64)> {
        Some(("clipped-q: its counter".into(), 16))
    }
}

/// `[users] east_mps`: the one key of the mobility model below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct EastParams {
    east_mps: f64,
}

impl Default for EastParams {
    fn default() -> Self {
        EastParams { east_mps: 1.0 }
    }
}

impl Section for EastParams {
    const DOC: &'static str = "The eastward walk's key.";
    const KEYS: &'static [(&'static str, &'static str)] =
        &[("east_mps", "mobility = \"east\": every user's speed towards the east edge, m/s.")];
}

impl Params for EastParams {
    fn check(&self) -> Result<(), ConfigError> {
        check::positive("[users] east_mps", self.east_mps).map(|_| ())
    }
}

/// Every user walks east at `speed_mps`, stopping at the area's edge.
#[derive(Debug)]
struct East {
    speed_mps: f64,
}

impl MobilityModel for East {
    const NAME: &'static str = "east";
    const ABOUT: &'static str = "every user walks east, stopping at the edge";
    type Params = EastParams;
    fn new(p: &EastParams, _c: &Config) -> Result<Self, ConfigError> {
        Ok(East { speed_mps: p.east_mps })
    }
}

/// `[channel] wall_loss_db`: the one key of the channel model below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct WallParams {
    wall_loss_db: f64,
}

impl Default for WallParams {
    fn default() -> Self {
        WallParams { wall_loss_db: 20.0 }
    }
}

impl Section for WallParams {
    const DOC: &'static str = "The walled channel's key.";
    const KEYS: &'static [(&'static str, &'static str)] = &[(
        "wall_loss_db",
        "model = \"west-wall\": what a link to a user west of x = 300 m loses beyond free space, dB.",
    )];
}

impl Params for WallParams {
    fn check(&self) -> Result<(), ConfigError> {
        check::non_negative("[channel] wall_loss_db", self.wall_loss_db).map(|_| ())
    }
}

/// Free space, and a wall along x = 300 m: a link to a user west of it
/// loses `wall_loss_db` more. Where the user is decides, not the distance
/// alone: a channel that answers for positions.
#[derive(Debug)]
struct WestWall {
    carrier_hz: f64,
    wall_loss: f64,
}

/// Free-space loss over `d` m at `carrier_hz`, linear.
fn free_space(carrier_hz: f64, d: f64) -> f64 {
    (4.0 * std::f64::consts::PI * carrier_hz * d / 299_792_458.0).powi(2)
}

impl Channel for WestWall {
    fn mean_gain(&self, from: [f64; 3], to: [f64; 2]) -> f64 {
        let d = (from[0] - to[0]).hypot(from[1] - to[1]).hypot(from[2]);
        let wall = if to[0] < 300.0 { self.wall_loss } else { 1.0 };
        1.0 / (free_space(self.carrier_hz, d) * wall)
    }
}

impl ChannelModel for WestWall {
    const NAME: &'static str = "west-wall";
    const ABOUT: &'static str = "free space, and a wall along x = 300 m";
    type Params = WallParams;
    fn new(p: &WallParams, c: &Config) -> Result<Self, ConfigError> {
        Ok(WestWall { carrier_hz: c.channel.carrier_hz, wall_loss: 10f64.powf(p.wall_loss_db / 10.0) })
    }
}

impl UserMotion for East {
    fn fill(&self, _rng: &mut SimRng, dt: f64, area: &Area, out: &mut UserPaths) {
        let k = out.users;
        for t in 1..=out.steps {
            for u in 0..k {
                let p = out.xy[(t - 1) * k + u];
                out.xy[t * k + u] = [(p[0] + self.speed_mps * dt).min(area.max[0]), p[1]];
            }
        }
    }
}

/// Always the lowest-index allowed move.
struct FirstMove;

impl Policy for FirstMove {
    fn act(&self, _j: usize, _cell: usize, _t: usize, _seen: &Seen, mask: ActionMask, _rng: &mut SimRng) -> usize {
        mask.nth(0)
    }
}

struct FirstMovePlanner;

impl Planner for FirstMovePlanner {
    fn name(&self) -> &'static str {
        "first-move"
    }
    fn about(&self) -> &'static str {
        "the lowest-index allowed move, every step"
    }
    fn role(&self) -> Role {
        Role::Baseline
    }
    fn plan<'a>(&self, _ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(FirstMove)
    }
}

fn tiny() -> Arc<Scenario> {
    let mut c = Config::default();
    c.area.grid = 6;
    c.area.x_max = 600.0;
    c.area.y_max = 600.0;
    c.abs.start = vec![[50.0, 50.0], [550.0, 50.0]];
    c.abs.end = vec![[550.0, 550.0], [50.0, 550.0]];
    c.flight.steps = 14;
    c.users.positions = vec![[100.0, 400.0], [500.0, 200.0], [300.0, 300.0], [50.0, 550.0]];
    c.gbs.position = [300.0, 300.0];
    c.eval.flights = 4;
    c.validate().unwrap()
}

/// The tiny scenario as a TOML file with `edits` (`section.key=value`).
fn tiny_set(edits: &[&str]) -> Result<Config, ConfigError> {
    let edits: Vec<String> = edits.iter().map(|e| e.to_string()).collect();
    Config::from_toml_with_overrides(&tiny().config.to_toml_string(), &edits)
}

#[test]
fn a_mobility_model_written_outside_moves_the_users_of_the_environment() {
    skycell::mobility::register::<East>().unwrap();
    let still = tiny();
    let sc = tiny_set(&["users.mobility=\"east\"", "users.east_mps=2.0"]).unwrap().validate().unwrap();
    assert!(sc.motion.moves());
    let mut env = Environment::new(&sc);
    env.reset();
    let dt = sc.step_s;
    for t in 0..=sc.steps {
        for (k, p) in env.user_positions(t).iter().enumerate() {
            let want = (still.users[k][0] + 2.0 * dt * t as f64).min(600.0);
            assert!((p[0] - want).abs() < 1e-9 && p[1] == still.users[k][1], "user {k} after step {t}: {p:?}");
        }
    }
    // The step reads them: the same flight earns other rates than with the
    // users standing still.
    let fly = |sc: &Arc<Scenario>| {
        let planners: Vec<&dyn Planner> = vec![planning::find("direct").unwrap()];
        compare(sc, &planners, 4, 4, None).methods[0].avg_sum_rate.mean
    };
    let (moving, standing) = (fly(&sc), fly(&still));
    assert!(moving.is_finite() && (moving - standing).abs() > 1e-6, "{moving} vs {standing}");
    // `Scenario::with_motion` with the same model is the same scenario.
    let by_hand = still.with_motion(Arc::new(East { speed_mps: 2.0 }));
    assert_eq!(fly(&by_hand), moving);
}

#[test]
fn a_mobility_model_written_outside_trains_is_compared_checked_and_documented() {
    skycell::mobility::register::<East>().unwrap();
    let mut c = tiny_set(&["users.mobility=\"east\"", "users.east_mps=3.0"]).unwrap();
    c.learning.episodes = 40;
    let sc = c.validate().unwrap();
    let run = training::train(&sc, &mut Silent);
    assert!(run.records.iter().all(|r| r.abs.iter().all(|x| x.arrived)));
    // compare's default methods for users who move, the learner among them.
    let names = planning::default_names(&sc.config);
    assert!(names.contains(&"clairvoyant") && names.contains(&"qlearning"), "{names:?}");
    let planners: Vec<&dyn Planner> = names.iter().map(|n| planning::find(n).unwrap()).collect();
    let cmp = compare(&sc, &planners, 4, 4, None);
    assert!(cmp.methods.iter().all(|r| r.avg_sum_rate.mean.is_finite() && r.arrival_rate == 1.0));
    // Its key is checked by its model, whichever model runs.
    let e = tiny_set(&["users.east_mps=-1"]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[users] east_mps") && e.contains("-1") && e.contains("> 0"), "{e}");
    let e = tiny_set(&["users.mobility=\"west\""]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[users] mobility") && e.contains("\"east\"") && e.contains("\"gauss-markov\""), "{e}");
    // `skycell config` documents the model and its key.
    let doc = documented("users", "mobility");
    assert!(doc.ends_with("; registered: \"east\" (every user walks east, stopping at the edge)."), "{doc}");
    assert!(documented("users", "east_mps").contains("towards the east edge"));
    assert!(Config::default().to_annotated_toml().contains("\neast_mps = 1.0\n"));
}

#[test]
fn a_channel_model_written_outside_gives_the_gains_trains_and_is_compared() {
    channel::register::<WestWall>().unwrap();
    let mut c = tiny_set(&["channel.model=\"west-wall\"", "channel.wall_loss_db=30.0"]).unwrap();
    c.learning.episodes = 40;
    let sc = c.validate().unwrap();
    // Every (place, user) gain is the model's, computed here apart.
    let k = sc.users.len();
    for place in 0..sc.grid.places() {
        let (at, h) = (sc.grid.centre(place), sc.grid.height_m(place));
        for (u, p) in sc.users.iter().enumerate() {
            let d = ((at[0] - p[0]).powi(2) + (at[1] - p[1]).powi(2) + h * h).sqrt();
            let want = 1.0 / (free_space(2e9, d) * if p[0] < 300.0 { 1e3 } else { 1.0 });
            let got = sc.abs_gain[place * k + u];
            assert!((got - want).abs() <= 1e-12 * want, "place {place} user {u}: {got} vs {want}");
        }
    }
    let g = sc.config.gbs.position;
    // The GBS's links too (user 1 is east of the wall, user 3 west of it).
    for (u, wall) in [(1, 1.0), (3, 1e3)] {
        let d = ((g[0] - sc.users[u][0]).powi(2) + (g[1] - sc.users[u][1]).powi(2) + 30f64.powi(2)).sqrt();
        let want = 1.0 / (free_space(2e9, d) * wall);
        assert!((sc.gbs_gain[u] - want).abs() <= 1e-12 * want, "GBS to user {u}");
    }
    // It trains and is compared with the optimum.
    let run = training::train(&sc, &mut Silent);
    assert!(run.records.iter().all(|r| r.abs.iter().all(|x| x.arrived)));
    let planners: Vec<&dyn Planner> =
        ["greedy", "qlearning", "optimum"].iter().map(|n| planning::find(n).unwrap()).collect();
    let cmp = compare(&sc, &planners, 4, 4, None);
    let rate = |name: &str| cmp.methods.iter().find(|r| r.name == name).unwrap().avg_sum_rate.mean;
    assert!(cmp.optimum.as_ref().unwrap().proven);
    assert!(rate("optimum") >= rate("greedy") - 1e-9 && rate("greedy") > 0.0);
    // The wall acts: the users behind it earn less than without it.
    let open = tiny_set(&["channel.model=\"west-wall\"", "channel.wall_loss_db=0.0"]).unwrap().validate().unwrap();
    let optimum = |sc: &Arc<Scenario>| {
        compare(sc, &[planning::find("optimum").unwrap()], 4, 4, None).methods[0].avg_sum_rate.mean
    };
    assert!(optimum(&open) > optimum(&sc));
}

#[test]
fn a_channel_model_written_outside_is_checked_and_documented() {
    channel::register::<WestWall>().unwrap();
    let e = tiny_set(&["channel.model=\"west-wall\"", "channel.wall_loss_db=-3"]).unwrap().validate().unwrap_err();
    assert!(e.to_string().contains("[channel] wall_loss_db") && e.to_string().contains("-3"), "{e}");
    // Its key read under another model would be silently ignored: refused.
    let e = tiny_set(&["channel.wall_loss_db=10"]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[channel] wall_loss_db") && e.contains("belongs to model west-wall"), "{e}");
    // And a built-in model's key under it.
    let e = tiny_set(&["channel.model=\"west-wall\"", "channel.los_a=4"]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[channel] los_a") && e.contains("al-hourani"), "{e}");
    let doc = documented("channel", "model");
    assert!(
        doc.contains("registered: ") && doc.contains("\"west-wall\" (free space, and a wall along x = 300 m)"),
        "{doc}"
    );
    assert!(documented("channel", "wall_loss_db").contains("beyond free space, dB."));
    assert!(Config::default().to_annotated_toml().contains("\nwall_loss_db = 20.0\n"));
    // No second model may take its name with other keys, nor a key of `[channel]`.
    assert!(matches!(channel::register::<Thief2>(), Err(RegisterError::Key { key: "los_a", .. })));
}

/// What `skycell config` says of `[section] key`.
fn documented(section: &str, key: &str) -> String {
    let sections = skycell::config::sections();
    let (_, _, keys) = sections.iter().find(|(s, _, _)| *s == section).unwrap();
    keys.iter().find(|(k, _)| *k == key).unwrap_or_else(|| panic!("[{section}] {key} undocumented")).1.clone()
}

/// A channel model that would read the paper's `los_a`.
#[derive(Debug)]
struct Thief2;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct LosA {
    los_a: f64,
}

impl Section for LosA {
    const DOC: &'static str = "";
    const KEYS: &'static [(&'static str, &'static str)] = &[("los_a", "taken")];
}

impl Params for LosA {}

impl Channel for Thief2 {
    fn mean_gain(&self, _from: [f64; 3], _to: [f64; 2]) -> f64 {
        1.0
    }
}

impl ChannelModel for Thief2 {
    const NAME: &'static str = "thief";
    const ABOUT: &'static str = "reads the paper's key";
    type Params = LosA;
    fn new(_: &LosA, _c: &Config) -> Result<Self, ConfigError> {
        Ok(Thief2)
    }
}

#[test]
fn a_planner_written_outside_is_compared_beside_the_built_in_ones() {
    let sc = tiny();
    let planners: Vec<&dyn Planner> = vec![planning::find("direct").unwrap(), &FirstMovePlanner];
    let c = compare(&sc, &planners, 4, 4, None);
    assert_eq!(c.methods.iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["direct", "first-move"]);
    let first = &c.methods[1];
    // Its flights are legal and land (the deadline mask forces them home).
    assert_eq!(first.arrival_rate, 1.0);
    for p in &first.trajectories {
        for w in p.windows(2) {
            assert!(((w[0][0] - w[1][0]).abs() + (w[0][1] - w[1][1]).abs() - 100.0).abs() < 1e-9);
        }
    }
}

/// The one registration line of the rule (idempotent: every test calls it).
fn register() {
    rules::register::<ClippedQ>().unwrap();
}

/// The tiny scenario with 40 episodes as a TOML file, `learning` (TOML
/// lines) set in its `[learning]` section.
fn tiny_with(learning: &str) -> Result<Config, ConfigError> {
    let mut c = tiny().config.clone();
    c.learning.episodes = 40;
    let mut doc: toml::Table = toml::from_str(&c.to_toml_string()).unwrap();
    let extra: toml::Table = toml::from_str(learning).unwrap();
    doc["learning"].as_table_mut().unwrap().extend(extra);
    Config::from_toml_str(&toml::to_string(&doc).unwrap())
}

#[test]
fn an_update_rule_written_outside_trains_with_its_own_key() {
    register();
    // Its key is read from the file and checked by its own rule.
    let c = tiny_with("update = \"clipped-q\"\nclip = 5.0").unwrap();
    assert_eq!(c.learning.params::<ClipParams>().unwrap().clip, 5.0);
    let sc = c.validate().unwrap();
    let a = training::train(&sc, &mut Silent);
    assert!(a.records.iter().all(|r| r.abs.iter().all(|x| x.arrived)));
    // Rewards clipped to 5 keep every value within 5 / (1 - gamma) of q_init = 0
    // (the paper's rewards reach the hundreds: the clip acts).
    let bound = 5.0 / (1.0 - c.learning.gamma) + 1e-9;
    assert!(a.agents.iter().flat_map(|t| t.q.iter()).all(|v| v.abs() <= bound));
    let mut plain = c.clone();
    plain.learning.update = "q".into();
    let p = training::train(&plain.validate().unwrap(), &mut Silent);
    assert!(p.agents.iter().flat_map(|t| t.q.iter()).any(|v| v.abs() > bound), "the clip never acted");
    // A clip no reward reaches is the paper's update, bit for bit.
    let wide = tiny_with("update = \"clipped-q\"\nclip = 1e300").unwrap();
    let w = training::train(&wide.validate().unwrap(), &mut Silent);
    assert_eq!((w.records, w.agents), (p.records, p.agents));
}

#[test]
fn an_update_rule_written_outside_is_checked_documented_estimated_and_saved() {
    register();
    // Its key's value is checked by its rule, named with the value.
    let e = tiny_with("update = \"clipped-q\"\nclip = -1.0").unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[learning] clip") && e.contains("-1") && e.contains("must be > 0"), "{e}");
    let e = tiny_with("clip = \"wide\"").unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[learning] clip") && e.contains("wide"), "{e}");
    // A key no rule declares is still refused, at its line.
    let e = tiny_with("clipp = 5.0").unwrap_err().to_string();
    assert!(e.contains("did you mean `clip`?"), "{e}");
    // `skycell config` documents the rule and its key.
    let text = Config::default().to_annotated_toml();
    assert!(text.contains("\"clipped-q\" (one-step Q-learning on rewards clipped to [-clip, clip])"), "{text}");
    assert!(text.contains("before the one-step update.\nclip = 100.0\n"), "{text}");
    // The memory estimate adds its own line.
    let c = tiny_with("update = \"clipped-q\"").unwrap();
    let est = skycell::memory::training(&c);
    assert!(est.items.iter().any(|i| i.what == "clipped-q: its counter per ABS" && i.bytes == 32), "{est:?}");
    // Its state goes into a checkpoint and comes back.
    let sc = c.validate().unwrap();
    let mut t = Trainer::new(&sc);
    for _ in 0..5 {
        t.run_episode();
    }
    let json = serde_json::to_string(&t.learners).unwrap();
    assert!(json.contains("\"clipped-q\":{\"clip\":100.0,\"clipped\":"), "{json}");
    let back: Vec<skycell::agent::learner::Learner> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, t.learners);
    assert!(back[0].rule.get::<ClippedQ>().unwrap().clipped > 0);
    // A second rule may not take its name or its key.
    assert_eq!(rules::register::<ClippedQ>(), Ok(()));
    assert!(matches!(rules::register::<Thief>(), Err(RegisterError::Key { key: "clip", .. })));
}

/// A rule that would read `clip` too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Thief;

impl UpdateRule for Thief {
    const NAME: &'static str = "thief";
    const ABOUT: &'static str = "reads another rule's key";
    type Params = ClipParams;
    fn new(_: &ClipParams, _spec: &LearnerSpec, _start: &QTable) -> Self {
        Thief
    }
    fn learn(&mut self, _: &mut QTable, _: Transition, _: &mut StepSize<'_>, _: f64, _: bool, _: &mut SimRng) {}
}
