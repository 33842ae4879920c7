//! Extending skycell from outside the library, as docs/extending.md shows:
//! a planner, an update rule, a channel model, a mobility model, an
//! objective and an energy model (each of the last five with a parameter)
//! written here, registered by one line each and flown through the
//! library's own comparison, optimum, environment and trainer.

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use skycell::agent::learner::{LearnerSpec, RuleParams, StepSize, UpdateRule};
use skycell::agent::rules::{self, RegisterError};
use skycell::agent::{QTable, Seen, Transition};
use skycell::channel::{self, Channel, ChannelModel};
use skycell::config::{Config, Section, check};
use skycell::energy::{EnergyModel, EnergyModelType};
use skycell::environment::Environment;
use skycell::error::ConfigError;
use skycell::experiments::compare::compare;
use skycell::geometry::ActionMask;
use skycell::mobility::{Area, MobilityModel, UserMotion, UserPaths};
use skycell::objective::{Form, ObjectiveModel, Window};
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
    Config::from_toml_with_overrides(&tiny().config().to_toml_string(), &edits)
}

#[test]
fn a_mobility_model_written_outside_moves_the_users_of_the_environment() {
    skycell::mobility::register::<East>().unwrap();
    let still = tiny();
    let sc = tiny_set(&["users.mobility=\"east\"", "users.east_mps=2.0"]).unwrap().validate().unwrap();
    assert!(sc.motion().moves());
    let mut env = Environment::new(&sc);
    env.reset();
    let dt = sc.step_s();
    for t in 0..=sc.steps() {
        for (k, p) in env.user_positions(t).iter().enumerate() {
            let want = (still.users()[k][0] + 2.0 * dt * t as f64).min(600.0);
            assert!((p[0] - want).abs() < 1e-9 && p[1] == still.users()[k][1], "user {k} after step {t}: {p:?}");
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
    let names = planning::default_names(sc.config());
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
    let k = sc.users().len();
    for place in 0..sc.grid().places() {
        let (at, h) = (sc.grid().centre(place), sc.grid().height_m(place));
        for (u, p) in sc.users().iter().enumerate() {
            let d = ((at[0] - p[0]).powi(2) + (at[1] - p[1]).powi(2) + h * h).sqrt();
            let want = 1.0 / (free_space(2e9, d) * if p[0] < 300.0 { 1e3 } else { 1.0 });
            let got = sc.abs_gain()[place * k + u];
            assert!((got - want).abs() <= 1e-12 * want, "place {place} user {u}: {got} vs {want}");
        }
    }
    let g = sc.config().gbs.position;
    // The GBS's links too (user 1 is east of the wall, user 3 west of it).
    for (u, wall) in [(1, 1.0), (3, 1e3)] {
        let d = ((g[0] - sc.users()[u][0]).powi(2) + (g[1] - sc.users()[u][1]).powi(2) + 30f64.powi(2)).sqrt();
        let want = 1.0 / (free_space(2e9, d) * wall);
        assert!((sc.gbs_gain()[u] - want).abs() <= 1e-12 * want, "GBS to user {u}");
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

/// `[eval] kj_price`: the one key of the objective below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct PriceParams {
    kj_price: f64,
}

impl Default for PriceParams {
    fn default() -> Self {
        PriceParams { kj_price: 0.1 }
    }
}

impl Section for PriceParams {
    const DOC: &'static str = "The net rate's key.";
    const KEYS: &'static [(&'static str, &'static str)] = &[(
        "kj_price",
        "objective = \"net-rate\": what a kJ of propulsion energy costs, in bit/s/Hz of the average sum-rate.",
    )];
}

impl Params for PriceParams {
    fn check(&self) -> Result<(), ConfigError> {
        check::non_negative("[eval] kj_price", self.kj_price).map(|_| ())
    }
}

/// The average sum-rate less `kj_price` per kJ the ABSs spend: (R - T
/// kj_price E / 1000) / T for rates totalling R over T steps and E joules.
struct NetRate;

impl ObjectiveModel for NetRate {
    const NAME: &'static str = "net-rate";
    const ABOUT: &'static str = "the average sum-rate less a price per kJ of propulsion energy";
    const LABEL: &'static str = "net rate";
    const UNIT: &'static str = "bit/s/Hz";
    type Params = PriceParams;
    fn form(p: &PriceParams, _: &Config, w: Window) -> Result<Form, ConfigError> {
        let steps = w.steps as f64;
        Ok(Form::Net { per_joule: steps * p.kj_price / 1000.0, scale: 1.0 / steps })
    }
}

#[test]
fn an_objective_written_outside_is_the_optimum_s_and_ranks_the_comparison() {
    skycell::objective::register::<NetRate>().unwrap();
    // No fading and the best-response coupling: the evaluator's rates are
    // the optimum's expected rates, so no flight can beat its row.
    let base = ["channel.fading=\"none\"", "allocation.interference=\"best-response\""];
    let run = |price: f64| {
        let price = format!("eval.kj_price={price}");
        let mut c = tiny_set(&[base[0], base[1], "eval.objective=\"net-rate\"", &price]).unwrap();
        c.learning.episodes = 40;
        let sc = c.validate().unwrap();
        let learned = training::train(&sc, &mut Silent);
        assert!(learned.records.iter().all(|r| r.abs.iter().all(|x| x.arrived)));
        let names = ["direct", "hover", "greedy", "random", "qlearning", "optimum"];
        let planners: Vec<&dyn Planner> = names.iter().map(|n| planning::find(n).unwrap()).collect();
        compare(&sc, &planners, 4, 4, None)
    };
    let mut last: Option<(f64, f64)> = None;
    for price in [0.0, 0.5, 1.0, 3.0] {
        let cmp = run(price);
        assert_eq!(cmp.objective.name, "net-rate");
        let o = cmp.optimum.as_ref().unwrap();
        assert!(o.proven, "{}", o.note);
        let best = cmp.methods.iter().find(|r| r.name == "optimum").unwrap();
        for r in &cmp.methods {
            // Each row's value, computed here from its sum-rate and energy.
            let (rate, kj) = (r.avg_sum_rate.mean, r.energy_kj.unwrap().mean);
            let want = rate - price * kj;
            let got = r.objective_value.unwrap();
            assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{}: {got} vs {want}", r.name);
            assert!(got <= best.objective_value.unwrap() + 1e-9, "{} beats the optimum at {price}", r.name);
            match r.gap_to_optimum_pct {
                Some(gap) => assert!(gap >= -1e-7 && best.objective_value > Some(0.0), "{} at {price}", r.name),
                None => assert!(best.objective_value <= Some(0.0), "{} at {price}", r.name),
            }
        }
        // The optimum's own value is its plan's, on its samples.
        let e = o.objective.unwrap();
        assert!((e.value - best.objective_value.unwrap()).abs() <= 1e-9 * e.value.abs().max(1.0));
        // A dearer kJ never buys a flight that spends more or earns more.
        let now = (best.avg_sum_rate.mean, best.energy_kj.unwrap().mean);
        if let Some((rate, kj)) = last {
            assert!(now.1 <= kj + 1e-9 && now.0 <= rate + 1e-9, "{now:?} after {last:?}");
        }
        last = Some(now);
    }
    // At 3 bit/s/Hz per kJ the optimum spends less than the sum-rate's.
    let free = tiny_set(&base).unwrap().validate().unwrap();
    let sum_rate = compare(&free, &[planning::find("optimum").unwrap()], 4, 4, None);
    assert!(last.unwrap().1 < sum_rate.methods[0].energy_kj.unwrap().mean);
}

#[test]
fn an_objective_written_outside_is_checked_and_documented() {
    skycell::objective::register::<NetRate>().unwrap();
    let e = tiny_set(&["eval.objective=\"net-rate\"", "eval.kj_price=-1"]).unwrap().validate().unwrap_err();
    assert!(e.to_string().contains("[eval] kj_price") && e.to_string().contains("-1"), "{e}");
    let e = tiny_set(&["eval.objective=\"net-rat\""]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[eval] objective") && e.contains("\"net-rate\"") && e.contains("\"sum-rate\""), "{e}");
    // What its optimum covers: at most two ABSs.
    let three = [
        "abs.start=[[50.0, 50.0], [550.0, 50.0], [50.0, 550.0]]",
        "abs.end=[[550.0, 550.0], [50.0, 550.0], [550.0, 50.0]]",
    ];
    let e = tiny_set(&[three[0], three[1], "eval.objective=\"net-rate\""]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[eval] objective") && e.contains("at most 2 ABSs"), "{e}");
    let doc = documented("eval", "objective");
    assert!(doc.contains("registered: \"net-rate\" (the average sum-rate less a price per kJ"), "{doc}");
    assert!(documented("eval", "kj_price").contains("in bit/s/Hz of the average sum-rate."));
    assert!(Config::default().to_annotated_toml().contains("\nkj_price = 0.1\n"));
}

/// `[energy] drag_w_s2_m2`: the one key of the energy model below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct DragParams {
    drag_w_s2_m2: f64,
}

impl Default for DragParams {
    fn default() -> Self {
        DragParams { drag_w_s2_m2: 0.5 }
    }
}

impl Section for DragParams {
    const DOC: &'static str = "The quadratic-drag model's key.";
    const KEYS: &'static [(&'static str, &'static str)] =
        &[("drag_w_s2_m2", "model = \"quadratic-drag\": the power's growth with the square of the speed, W s^2/m^2.")];
}

impl Params for DragParams {
    fn check(&self) -> Result<(), ConfigError> {
        check::non_negative("[energy] drag_w_s2_m2", self.drag_w_s2_m2).map(|_| ())
    }
}

/// 150 W hovering plus `drag` V^2 in level flight; a climb also lifts
/// 20 N through its height, a descent hovers.
#[derive(Debug)]
struct QuadraticDrag {
    drag: f64,
}

impl EnergyModel for QuadraticDrag {
    fn power_w(&self, v: f64) -> f64 {
        150.0 + self.drag * v * v
    }
    fn climb_j(&self, dh_m: f64, step_s: f64) -> f64 {
        150.0 * step_s + 20.0 * dh_m
    }
}

impl EnergyModelType for QuadraticDrag {
    const NAME: &'static str = "quadratic-drag";
    const ABOUT: &'static str = "150 W hovering plus a drag growing with the square of the speed";
    type Params = DragParams;
    fn new(p: &DragParams, _: &Config) -> Result<Self, ConfigError> {
        Ok(QuadraticDrag { drag: p.drag_w_s2_m2 })
    }
}

#[test]
fn an_energy_model_written_outside_prices_every_move_trains_and_is_compared() {
    skycell::energy::register::<QuadraticDrag>().unwrap();
    let levels = ["abs.altitudes_m=[100.0, 150.0]", "energy.model=\"quadratic-drag\"", "energy.drag_w_s2_m2=2.0"];
    let mut c = tiny_set(&levels).unwrap();
    c.learning.episodes = 40;
    let sc = c.validate().unwrap();
    // Every move's energy, computed here: 100 m cells at 10 m/s are 10 s
    // steps; a horizontal move 150 + 2 x 10^2 W for them, up 150 W x 10 s
    // + 20 N x 50 m, down 150 W x 10 s.
    let (flat, up, down) = (3500.0, 2500.0, 1500.0);
    assert_eq!(sc.step_s(), 10.0);
    for place in 0..sc.grid().places() {
        for a in 0..4 {
            assert_eq!(sc.energy().of_move(sc.grid(), place, a), flat, "place {place}, move {a}");
        }
        let (low, high) = (sc.grid().level(place) == 0, sc.grid().level(place) == 1);
        if low {
            assert_eq!(sc.energy().of_move(sc.grid(), place, 4), up);
        }
        if high {
            assert_eq!(sc.energy().of_move(sc.grid(), place, 5), down);
        }
    }
    // It trains with the energy in the reward and is compared: every
    // row's energy is its flights' moves at these prices.
    let run = training::train(&sc, &mut Silent);
    assert!(run.records.iter().all(|r| r.abs.iter().all(|x| x.arrived)));
    let names = ["direct", "greedy", "qlearning", "optimum"];
    let planners: Vec<&dyn Planner> = names.iter().map(|n| planning::find(n).unwrap()).collect();
    let cmp = compare(&sc, &planners, 4, 4, None);
    assert!(cmp.optimum.as_ref().unwrap().proven);
    let direct = cmp.methods.iter().find(|r| r.name == "direct").unwrap();
    // Direct: each ABS crosses 5 + 5 cells of the 6 x 6 grid at its level.
    assert!((direct.energy_kj.unwrap().mean - 2.0 * 10.0 * flat / 1000.0).abs() < 1e-9);
    for r in &cmp.methods {
        let kj = r.energy_kj.unwrap().mean;
        assert!(kj >= 2.0 * 10.0 * flat / 1000.0 - 1e-9, "{}: {kj} kJ is less than the shortest flights'", r.name);
    }
    // Its key is checked and documented; the rotary-wing keys under it,
    // and its key under the rotary-wing model, would be ignored: refused.
    let e = tiny_set(&["energy.model=\"quadratic-drag\"", "energy.drag_w_s2_m2=-1"]).unwrap().validate().unwrap_err();
    assert!(e.to_string().contains("[energy] drag_w_s2_m2") && e.to_string().contains("-1"), "{e}");
    let e = tiny_set(&["energy.model=\"quadratic-drag\"", "energy.weight_n=30"]).unwrap().validate().unwrap_err();
    assert!(e.to_string().contains("[energy] weight_n") && e.to_string().contains("rotary-wing"), "{e}");
    let e = tiny_set(&["energy.drag_w_s2_m2=1"]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[energy] drag_w_s2_m2") && e.contains("belongs to model quadratic-drag"), "{e}");
    let e = tiny_set(&["energy.model=\"fixed-wing\""]).unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("[energy] model") && e.contains("\"rotary-wing\", \"quadratic-drag\""), "{e}");
    let doc = documented("energy", "model");
    assert!(doc.contains("registered: \"quadratic-drag\" (150 W hovering plus"), "{doc}");
    assert!(documented("energy", "drag_w_s2_m2").contains("W s^2/m^2."));
    assert!(Config::default().to_annotated_toml().contains("\ndrag_w_s2_m2 = 0.5\n"));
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
    // Registered by one line, it is found by name and runs by default (a
    // baseline), as the built-in planners do.
    planning::register(FirstMovePlanner).unwrap();
    planning::register(FirstMovePlanner).unwrap();
    assert!(planning::default_names(sc.config()).contains(&"first-move"));
    assert_eq!(planning::names().filter(|n| *n == "first-move").count(), 1);
    assert!(matches!(planning::register(Impostor), Err(RegisterError::Name { name: "direct", .. })));
    // The reference row is the optimum's: a second reference is refused.
    let e = planning::register(SecondReference).unwrap_err();
    assert!(matches!(e, RegisterError::Part { component: "second-reference", owner: "optimum", .. }), "{e}");
    assert!(planning::find("second-reference").is_none());
    let planners: Vec<&dyn Planner> = vec![planning::find("direct").unwrap(), planning::find("first-move").unwrap()];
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

/// A planner that would take a built-in one's name.
struct Impostor;

impl Planner for Impostor {
    fn name(&self) -> &'static str {
        "direct"
    }
    fn about(&self) -> &'static str {
        "not the direct flight"
    }
    fn role(&self) -> Role {
        Role::Baseline
    }
    fn plan<'a>(&self, _ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(FirstMove)
    }
}

/// A planner that would be a second reference of static users.
struct SecondReference;

impl Planner for SecondReference {
    fn name(&self) -> &'static str {
        "second-reference"
    }
    fn about(&self) -> &'static str {
        "not the optimum"
    }
    fn role(&self) -> Role {
        Role::Reference
    }
    fn plan<'a>(&self, _ctx: &mut Context<'a>) -> Planned<'a> {
        Planned::policy(FirstMove)
    }
}

/// The one registration line of the rule (idempotent: every test calls it).
fn register() {
    rules::register::<ClippedQ>().unwrap();
}

/// The tiny scenario with 40 episodes as a TOML file, `learning` (TOML
/// lines) set in its `[learning]` section.
fn tiny_with(learning: &str) -> Result<Config, ConfigError> {
    let mut c = tiny().config().clone();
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
