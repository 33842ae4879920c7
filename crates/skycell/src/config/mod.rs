//! The configuration: one serde section per part of the model, one file
//! each, with `Default` equal to the model's defaults (docs/model.md). Each
//! default and each key's documentation is stated once, in its section's
//! `section!` declaration: rustdoc, `skycell config` and
//! `configs/paper.toml` (checked by a test) all read it from there.
//!
//! A [`Config`] is only data. [`Config::validate`] checks every key and turns
//! it into a [`crate::scenario::Scenario`], the immutable, pre-computed form the
//! simulator runs on ("check once, then never fail").

/// Declares one config section: the struct (a doc comment on every key),
/// its `Default` (the value after each `=`: the model's default) and its
/// [`Section`] documentation, from the same doc comments.
macro_rules! section {
    (
        $(#[doc = $sdoc:literal])+
        $name:ident {
            $( $(#[doc = $doc:literal])+ $field:ident : $ty:ty = $default:expr, )+
        }
        rest $(#[doc = $rdoc:literal])+ $rest:ident : $rty:ty
    ) => {
        $(#[doc = $sdoc])+
        #[derive(Debug, Clone, PartialEq, Serialize)]
        pub struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )+
            $(#[doc = $rdoc])+ #[serde(flatten)] pub $rest: $rty,
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )+ $rest: <$rty>::default() }
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                const FIELDS: &[&str] = &[$(stringify!($field)),+];
                struct Visit;
                impl<'de> serde::de::Visitor<'de> for Visit {
                    type Value = $name;
                    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                        f.write_str("a table of keys")
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<$name, A::Error> {
                        let mut out = $name::default();
                        let seed = $crate::config::KnownKey { fields: FIELDS, rest: <$rty as $crate::config::RestKeys>::keys };
                        while let Some(key) = map.next_key_seed(seed)? {
                            match key.as_str() {
                                $( stringify!($field) => out.$field = map.next_value()?, )+
                                _ => $crate::config::RestKeys::insert(&mut out.$rest, key, map.next_value()?),
                            }
                        }
                        Ok(out)
                    }
                }
                d.deserialize_map(Visit)
            }
        }

        impl $crate::config::Section for $name {
            const DOC: &'static str = concat!($($sdoc),+);
            const KEYS: &'static [(&'static str, &'static str)] = &[ $( (stringify!($field), concat!($($doc),+)), )+ ];
        }
    };
    (
        $(#[doc = $sdoc:literal])+
        $name:ident {
            $( $(#[doc = $doc:literal])+ $(#[serde $sattr:tt])* $field:ident : $ty:ty = $default:expr, )+
        }
    ) => {
        $(#[doc = $sdoc])+
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            $( $(#[doc = $doc])+ $(#[serde $sattr])* pub $field: $ty, )+
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )+ }
            }
        }

        impl $crate::config::Section for $name {
            const DOC: &'static str = concat!($($sdoc),+);
            const KEYS: &'static [(&'static str, &'static str)] = &[ $( (stringify!($field), concat!($($doc),+)), )+ ];
        }
    };
}
pub(crate) use section;

mod abs;
mod allocation;
mod area;
mod channel;
pub mod check;
mod energy;
mod eval;
mod flight;
mod gbs;
mod layers;
mod learning;
mod reward;
mod users;

pub use abs::AbsConfig;
pub use allocation::{AllocationConfig, Interference, Method};
pub use area::AreaConfig;
pub use channel::{ChannelConfig, Fading, MapLosses, ModelKeys};
pub use energy::EnergyConfig;
pub use eval::{AUTO as OPTIMUM_AUTO, EvalConfig};
pub use flight::{Arrival, FlightConfig};
pub use gbs::GbsConfig;
pub use layers::{EXTENDS, FILE_KEYS, lexically_normal};
pub use learning::{LearningConfig, ModelMap, RuleKeys, Schedule, StateKind};
pub use reward::{DistanceUnit, RateOf, RewardConfig};
pub use users::{Association, AssociationRule, Layout, MobilityKeys, PAPER_USERS, Redraw, UsersConfig};

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// The keys a section takes beyond its declared ones (`rest` in its
/// `section!`): the update rules' own `[learning]` keys.
pub(crate) trait RestKeys {
    /// Every such key (the keys a file may hold).
    fn keys() -> Vec<&'static str>;
    /// Takes the value of one of them.
    fn insert(&mut self, key: String, value: toml::Value);
}

/// Reads a key of a section whose extra keys are `rest()`: an unknown key is
/// an error at the key itself (the TOML error then points at its line),
/// naming every known key.
#[derive(Clone, Copy)]
pub(crate) struct KnownKey {
    /// The declared keys.
    pub(crate) fields: &'static [&'static str],
    /// The extra keys.
    pub(crate) rest: fn() -> Vec<&'static str>,
}

impl<'de> serde::de::DeserializeSeed<'de> for KnownKey {
    type Value = String;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<String, D::Error> {
        let key = String::deserialize(d)?;
        let rest = (self.rest)();
        if self.fields.contains(&key.as_str()) || rest.contains(&key.as_str()) {
            return Ok(key);
        }
        let expected: Vec<String> = self.fields.iter().chain(rest.iter()).map(|k| format!("`{k}`")).collect();
        Err(serde::de::Error::custom(format!("unknown field `{key}`, expected one of {}", expected.join(", "))))
    }
}

/// The documentation of a config section and of each of its keys (what
/// `skycell config` prints), from the section's doc comments.
pub trait Section {
    /// The section's one-line description.
    const DOC: &'static str;
    /// Each key with its description, in declaration order.
    const KEYS: &'static [(&'static str, &'static str)];
}

/// The top-level `seed` key's documentation (rustdoc and `skycell config`).
macro_rules! seed_doc {
    () => {
        " The one seed that drives all randomness of training and evaluation (the user layout has its own, `[users] seed`)."
    };
}

/// The complete configuration of one scenario and its training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    #[doc = seed_doc!()]
    pub seed: u64,
    /// The service area and its grid.
    pub area: AreaConfig,
    /// The aerial base stations.
    #[serde(rename = "abs")]
    pub abs: AbsConfig,
    /// The flight window and the arrival rule.
    pub flight: FlightConfig,
    /// The ground users and their association to the ABSs.
    pub users: UsersConfig,
    /// Path loss, fading, sub-channels and noise.
    pub channel: ChannelConfig,
    /// The ground base station that interferes with every user.
    pub gbs: GbsConfig,
    /// The power and sub-channel allocation.
    pub allocation: AllocationConfig,
    /// The weights of the reward.
    pub reward: RewardConfig,
    /// The propulsion power of an ABS.
    pub energy: EnergyConfig,
    /// The Q-learning hyper-parameters.
    pub learning: LearningConfig,
    /// The evaluation of a trained policy.
    pub eval: EvalConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 1,
            area: AreaConfig::default(),
            abs: AbsConfig::default(),
            flight: FlightConfig::default(),
            users: UsersConfig::default(),
            channel: ChannelConfig::default(),
            gbs: GbsConfig::default(),
            allocation: AllocationConfig::default(),
            reward: RewardConfig::default(),
            energy: EnergyConfig::default(),
            learning: LearningConfig::default(),
            eval: EvalConfig::default(),
        }
    }
}

/// Keys with their documentation.
pub type KeyDocs = &'static [(&'static str, &'static str)];

impl Config {
    /// The learners' state space its keys give (`[area] grid`, `[flight]
    /// steps`, `[learning] state`), without validating the config.
    pub fn state_space(&self) -> crate::agent::StateSpace {
        crate::agent::StateSpace {
            kind: self.learning.state,
            cells: self.area.grid.saturating_mul(self.area.grid).saturating_mul(self.abs.altitudes_m.len().max(1)),
            steps: self.flight.steps,
            sight_radius_m: self.learning.sight_radius_m,
        }
    }
}

/// Every section: its TOML name, description and declared keys, in file
/// order ([`sections`] adds the update rules' keys).
const SECTIONS: &[(&str, &str, KeyDocs)] = &[
    ("area", AreaConfig::DOC, AreaConfig::KEYS),
    ("abs", AbsConfig::DOC, AbsConfig::KEYS),
    ("flight", FlightConfig::DOC, FlightConfig::KEYS),
    ("users", UsersConfig::DOC, UsersConfig::KEYS),
    ("channel", ChannelConfig::DOC, ChannelConfig::KEYS),
    ("gbs", GbsConfig::DOC, GbsConfig::KEYS),
    ("allocation", AllocationConfig::DOC, AllocationConfig::KEYS),
    ("reward", RewardConfig::DOC, RewardConfig::KEYS),
    ("energy", EnergyConfig::DOC, EnergyConfig::KEYS),
    ("learning", LearningConfig::DOC, LearningConfig::KEYS),
    ("eval", EvalConfig::DOC, EvalConfig::KEYS),
];

/// A section: its TOML name, description and keys with their documentation.
pub type SectionDocs = (&'static str, &'static str, Vec<(&'static str, String)>);

/// Every section with its keys and their documentation, in file order:
/// `[learning]`, `[channel]` and `[users]` add the own keys of every
/// registered update rule, channel model and mobility model; `update` lists
/// the rules, `model` and `mobility` the models registered from outside the
/// library (their docs name the built-in ones).
pub fn sections() -> Vec<SectionDocs> {
    SECTIONS
        .iter()
        .map(|&(name, doc, keys)| {
            let mut keys: Vec<(&'static str, String)> = keys.iter().map(|&(k, d)| (k, d.to_string())).collect();
            use crate::registry::{Component, Kind};
            let chooser = match name {
                "learning" => Some(("update", crate::agent::rules::Rules::components(), crate::agent::rules::keys())),
                "channel" => {
                    let added = crate::channel::MODELS.added().into_iter().map(|m| m as &dyn Component).collect();
                    Some(("model", added, crate::channel::MODELS.keys()))
                }
                "users" => {
                    let added = crate::mobility::MODELS.added().into_iter().map(|m| m as &dyn Component).collect();
                    Some(("mobility", added, crate::mobility::MODELS.keys()))
                }
                "energy" => {
                    let added = crate::energy::MODELS.added().into_iter().map(|m| m as &dyn Component).collect();
                    Some(("model", added, crate::energy::MODELS.keys()))
                }
                "eval" => {
                    let added = crate::objective::OBJECTIVES.added().into_iter().map(|m| m as &dyn Component).collect();
                    Some(("objective", added, crate::objective::OBJECTIVES.keys()))
                }
                _ => None,
            };
            if let Some((key, entries, own)) = chooser {
                let lead = if name == "learning" { ": " } else { "; registered: " };
                list_choices(&mut keys, key, &entries, lead);
                keys.extend(own.into_iter().map(|(k, d)| (k, d.to_string())));
            }
            (name, doc, keys)
        })
        .collect()
}

/// The doc of the key that chooses a component (`update`, `model`) lists
/// every registered one with its line.
fn list_choices(
    keys: &mut [(&'static str, String)],
    key: &str,
    entries: &[&dyn crate::registry::Component],
    lead: &str,
) {
    if entries.is_empty() {
        return;
    }
    if let Some((_, d)) = keys.iter_mut().find(|(k, _)| *k == key) {
        let each: Vec<String> = entries.iter().map(|e| format!("\"{}\" ({})", e.name(), e.about())).collect();
        *d = format!("{}{lead}{}.", d.trim_end_matches('.'), each.join("; "));
    }
}

/// The documentation of the top-level keys.
pub const TOP_LEVEL_KEYS: &[(&str, &str)] = &[("seed", seed_doc!())];

impl Config {
    /// Parses a TOML document. Unknown keys and wrong types are errors that
    /// name the key, with line and column.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse(one_line(&e, text)))
    }

    /// Parses a TOML document, then applies `section.key=value` overrides
    /// (the value is a TOML value; a bare word is taken as a string).
    pub fn from_toml_with_overrides(text: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        // Parse the file alone first, so its errors point at its own lines.
        Self::from_toml_str(text)?;
        let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(one_line(&e, text)))?;
        Self::from_table_with_overrides(table, overrides)
    }

    /// A parsed TOML table with `section.key=value` overrides applied.
    fn from_table_with_overrides(mut table: toml::Table, overrides: &[String]) -> Result<Self, ConfigError> {
        let base = table.clone();
        for item in overrides {
            apply_override(&mut table, item)?;
        }
        let parse = |t: &toml::Table| -> Result<Config, toml::de::Error> {
            let merged = toml::to_string(t).expect("a TOML table serialises");
            toml::from_str(&merged)
        };
        parse(&table).map_err(|e| {
            // Name the override that breaks the schema (type, variant).
            let culprit = overrides.iter().find(|item| {
                let mut single = base.clone();
                apply_override(&mut single, item).is_ok() && parse(&single).is_err()
            });
            ConfigError::Override { item: culprit.cloned(), rule: describe_toml_error(&e), suggestion: None }
        })
    }

    /// The configuration as a TOML document (what `config.toml` holds).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a Config always serialises to TOML")
    }
}

/// A TOML error on one line: `line L, column C: message`.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg = plain_words(&e.message().trim().replace('\n', " "));
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {col}: {msg}")
        }
        None => msg,
    }
}

/// The message of a TOML error without its source excerpt (the excerpt would
/// show the merged document, not anything the user wrote).
fn describe_toml_error(e: &toml::de::Error) -> String {
    plain_words(&e.message().trim().replace('\n', " "))
}

/// Applies one `section.key=value` (or `key=value` for top-level keys).
fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), ConfigError> {
    let bad =
        |why: &str| ConfigError::Override { item: Some(item.to_string()), rule: why.to_string(), suggestion: None };
    let (path, raw) = item.split_once('=').ok_or_else(|| bad("expected `section.key=value`"))?;
    let path = path.trim();
    let raw = raw.trim();
    let mut keys: Vec<&str> = path.split('.').map(str::trim).collect();
    if keys.iter().any(|k| k.is_empty()) || keys.len() > 2 {
        return Err(bad("the key must be `section.key` or a top-level `key`"));
    }
    // One rule for an older name, in files and here: it is read as the key
    // it became.
    if let [section, key] = keys[..]
        && let Some(&(_, new, _)) = ALIASES.iter().find(|&&(s, _, old)| s == section && old == key)
    {
        keys[1] = new;
    }
    check_known_key(&keys).map_err(|(why, suggestion)| ConfigError::Override {
        item: Some(item.to_string()),
        rule: why,
        suggestion,
    })?;
    let value = parse_value(raw);
    let mut node = table;
    for section in &keys[..keys.len() - 1] {
        let entry = node.entry(section.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry.as_table_mut().ok_or_else(|| bad("that section is not a table"))?;
    }
    let key = keys[keys.len() - 1];
    // A key replaces the older name a file may still use for it.
    for &(section, new, old) in ALIASES {
        if keys.len() == 2 && keys[0] == section && key == new {
            node.remove(old);
        }
    }
    node.insert(key.to_string(), value);
    Ok(())
}

/// (section, key, the older name serde still reads for it).
const ALIASES: &[(&str, &str, &str)] = &[("abs", "altitudes_m", "altitude_m")];

/// Checks a `--set` key against the default configuration's keys, so a typo
/// is named before anything else: what is wrong, and the nearest known name
/// (as the message shows it, and as a whole key).
fn check_known_key(keys: &[&str]) -> Result<(), (String, Option<(String, String)>)> {
    let defaults: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("the default config parses");
    let offer = |shown: &str, whole: String| Some((shown.to_string(), whole));
    match keys {
        [key] => match defaults.get(*key) {
            Some(toml::Value::Table(_)) => Err((format!("`{key}` is a section; name one of its keys"), None)),
            Some(_) => Ok(()),
            None => {
                // A key of some section given without it?
                let home = sections().into_iter().find(|(_, _, keys)| keys.iter().any(|(k, _)| k == key));
                match home {
                    Some((section, _, _)) => {
                        let whole = format!("{section}.{key}");
                        Err((
                            format!("unknown top-level key `{key}`: did you mean `{whole}`?"),
                            offer(&whole, whole.clone()),
                        ))
                    }
                    None => {
                        let near = nearest(key, top_level_names());
                        Err((format!("unknown key `{key}`{}", mean(near)), near.and_then(|n| offer(n, n.to_string()))))
                    }
                }
            }
        },
        [section, key] => match defaults.get(*section) {
            Some(toml::Value::Table(t)) => {
                if t.contains_key(*key) {
                    return Ok(());
                }
                let known: Vec<&str> = t.keys().map(String::as_str).collect();
                let near = nearest(key, known.iter().copied());
                Err((
                    format!("unknown key `{key}` in `[{section}]`{} (known: {})", mean(near), known.join(", ")),
                    near.and_then(|n| offer(n, format!("{section}.{n}"))),
                ))
            }
            _ => {
                let near = nearest(section, SECTIONS.iter().map(|s| s.0));
                Err((
                    format!(
                        "unknown section `[{section}]`{} (sections: {})",
                        mean(near),
                        SECTIONS.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
                    ),
                    near.and_then(|n| offer(n, format!("{n}.{key}"))),
                ))
            }
        },
        _ => Err(("bad key".into(), None)),
    }
}

/// The top-level names: the keys without a section and the sections.
fn top_level_names() -> impl Iterator<Item = &'static str> {
    TOP_LEVEL_KEYS.iter().map(|k| k.0).chain(SECTIONS.iter().map(|s| s.0))
}

/// `: did you mean `NAME`?` for the candidate nearest to `word` (edit
/// distance at most a third of its length, and at least 1), else nothing.
pub(crate) fn did_you_mean<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    mean(nearest(word, candidates))
}

/// The candidate nearest to `word`, edit distance at most a third of its
/// length (and at least 1).
fn nearest<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates.map(|c| (edit_distance(word, c), c)).filter(|&(d, _)| d <= limit).min_by_key(|&(d, _)| d).map(|(_, c)| c)
}

/// `: did you mean `NAME`?`, or nothing.
fn mean(near: Option<&str>) -> String {
    near.map_or(String::new(), |c| format!(": did you mean `{c}`?"))
}

/// Levenshtein distance (insertions, deletions, substitutions), with a
/// swap of two neighbouring characters counted as one edit.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let w = b.len() + 1;
    let mut d: Vec<usize> = vec![0; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 || j == 0 {
                i + j
            } else {
                let sub = d[(i - 1) * w + j - 1] + usize::from(a[i - 1] != b[j - 1]);
                let mut best = sub.min(d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    best = best.min(d[(i - 2) * w + j - 2] + 1);
                }
                best
            };
        }
    }
    d[a.len() * w + b.len()]
}

/// A TOML or serde message in words a user reads: the Rust type names of
/// "expected usize" become the rule, and an unknown field gets the nearest
/// known one.
fn plain_words(msg: &str) -> String {
    let mut out = msg
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected u64", "expected a whole number >= 0")
        .replace("expected u32", "expected a whole number >= 0")
        .replace("expected f64", "expected a number");
    // serde: "unknown field `x`, expected one of `a`, `b`" (or "expected `a`").
    if let Some(rest) = msg.strip_prefix("unknown field `")
        && let (Some(end), Some(list)) = (rest.find('`'), rest.split_once("expected "))
    {
        let known = list.1.split('`').skip(1).step_by(2);
        out = format!("{out}{}", did_you_mean(&rest[..end], known));
    }
    out
}

/// A `--set` value: any TOML value, or else the raw text as a string.
fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// A doc text as `# ` comment lines of at most 90 characters.
fn comment(out: &mut String, doc: &str) {
    let mut line = String::from("#");
    for word in doc.split_whitespace() {
        if line.len() + 1 + word.len() > 90 && line.len() > 1 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
}

/// `key = value`, a long list of points one per line.
fn key_value(out: &mut String, key: &str, value: &toml::Value) {
    let text = value.to_string();
    match value.as_array() {
        Some(items) if text.len() > 80 => {
            out.push_str(&format!("{key} = [\n"));
            for item in items {
                out.push_str(&format!("    {item},\n"));
            }
            out.push_str("]\n");
        }
        _ => out.push_str(&format!("{key} = {text}\n")),
    }
}

impl Config {
    /// The configuration as a commented TOML document, ready to edit
    /// (`skycell config`): every key with its documentation, from the
    /// sections' declarations. Parses back to the same `Config`.
    pub fn to_annotated_toml(&self) -> String {
        let table = toml::Table::try_from(self).expect("a Config always serialises to TOML");
        let mut out = String::from(
            "# skycell configuration. Every key is optional: a missing key takes the\n\
             # default shown here (docs/model.md). Override one with\n\
             # `--set section.key=value`.\n\n",
        );
        for (key, doc) in TOP_LEVEL_KEYS {
            comment(&mut out, doc);
            key_value(&mut out, key, &table[*key]);
        }
        for (name, doc, keys) in sections() {
            out.push('\n');
            comment(&mut out, doc);
            out.push_str(&format!("[{name}]\n"));
            let section = table[name].as_table().expect("a section is a table");
            for (key, doc) in &keys {
                comment(&mut out, doc);
                key_value(&mut out, key, &section[*key]);
            }
        }
        out
    }
}

/// The tiny scenario of the library's tests: a 6 x 6 grid of 100 m cells,
/// two ABSs from the lower corners to the upper ones in 14 steps, four
/// users, the GBS in the middle (the CLI tests' `TINY` is the same file).
#[cfg(test)]
pub(crate) fn tiny() -> Config {
    let mut c = Config::default();
    c.area.grid = 6;
    c.area.x_max = 600.0;
    c.area.y_max = 600.0;
    c.abs.start = vec![[50.0, 50.0], [550.0, 50.0]];
    c.abs.end = vec![[550.0, 550.0], [50.0, 550.0]];
    c.flight.steps = 14;
    c.users.positions = vec![[100.0, 400.0], [500.0, 200.0], [300.0, 300.0], [50.0, 550.0]];
    c.gbs.position = [300.0, 300.0];
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annotated_default_parses_back_and_documents_every_key() {
        let text = Config::default().to_annotated_toml();
        assert_eq!(Config::from_toml_str(&text).unwrap(), Config::default());
        let table: toml::Table = toml::from_str(&text).unwrap();
        let sections = sections();
        let documented = |section: &str, key: &str| match sections.iter().find(|(s, _, _)| *s == section) {
            Some((_, _, keys)) => keys.iter().any(|(k, doc)| *k == key && !doc.trim().is_empty()),
            None => false,
        };
        let mut keys = 0;
        for (name, value) in &table {
            match value {
                toml::Value::Table(t) => {
                    for key in t.keys() {
                        assert!(documented(name, key), "no doc for [{name}] {key}");
                        keys += 1;
                    }
                }
                _ => {
                    assert!(TOP_LEVEL_KEYS.iter().any(|(k, _)| k == name), "no doc for {name}");
                    keys += 1;
                }
            }
        }
        // Every key of the document is one of the declared keys, and back.
        let declared = TOP_LEVEL_KEYS.len() + sections.iter().map(|(_, _, k)| k.len()).sum::<usize>();
        assert_eq!(keys, declared);
        assert!(
            text.contains("# Cells per side M (M x M states); a state's position is its cell centre.\ngrid = 30\n")
        );
    }

    #[test]
    fn every_registered_update_rule_is_a_config_value_and_documented() {
        let sections = sections();
        let (_, _, keys) = sections.iter().find(|(s, _, _)| *s == "learning").unwrap();
        let doc = &keys.iter().find(|(k, _)| *k == "update").unwrap().1;
        for rule in crate::agent::rules::RULES.builtin() {
            let c = Config::from_toml_with_overrides("", &[format!("learning.update=\"{}\"", rule.name())]).unwrap();
            assert_eq!(c.learning.update, rule.name());
            assert!(doc.contains(&format!("\"{}\" ({})", rule.name(), rule.about())), "{doc}");
            for (key, _) in rule.keys() {
                assert!(keys.iter().any(|(k, _)| k == key), "[learning] {key} of {} is not documented", rule.name());
            }
        }
    }

    #[test]
    fn the_paper_config_file_equals_the_defaults() {
        let text = include_str!("../../../../configs/paper.toml");
        assert_eq!(Config::from_toml_str(text).unwrap(), Config::default());
        assert_eq!(
            text,
            Config::default().to_annotated_toml(),
            "regenerate with `skycell config > configs/paper.toml`"
        );
    }

    #[test]
    fn the_shipped_configs_are_valid() {
        let learner = Config::from_toml_str(include_str!("../../../../configs/skycell-learner.toml")).unwrap();
        learner.validate().unwrap();
        let l = &learner.learning;
        let m: crate::agent::model::ModelParams = l.params().unwrap();
        assert_eq!(
            (l.update.as_str(), l.state, m.model_map, m.model_window),
            ("model", StateKind::CellTime, ModelMap::CellWindow, 20)
        );
        assert_eq!((l.episodes, l.epsilon, m.bonus, m.model_prior), (3000, 0.0, 1.0, 10.0));
        // Only the learner and the aligned reward differ from the paper scenario.
        let mut same = learner.clone();
        same.learning = LearningConfig::default();
        same.reward.beta_distance = RewardConfig::default().beta_distance;
        same.reward.rate_of = RewardConfig::default().rate_of;
        assert_eq!(same, Config::default());
        assert_eq!(learner.reward.beta_distance, 0.0);
        assert_eq!(learner.reward.rate_of, crate::config::RateOf::Difference);
        // The fast learner: the same with windows of 10 steps, 500 episodes
        // and a bonus of 1.5.
        let fast = Config::from_toml_str(include_str!("../../../../configs/skycell-learner-fast.toml")).unwrap();
        fast.validate().unwrap();
        let mut expect = learner.clone();
        expect.learning.set("model_window", 10);
        expect.learning.episodes = 500;
        expect.learning.set("bonus", 1.5);
        assert_eq!(fast, expect);
        // The best tabular Q-learner.
        let q = Config::from_toml_str(include_str!("../../../../configs/skycell-q.toml")).unwrap();
        q.validate().unwrap();
        assert_eq!(
            (q.learning.update.as_str(), q.learning.state, q.learning.episodes),
            ("q", StateKind::CellTime, 20_000)
        );
        assert_eq!(q.learning.q_init, 5000.0);
        let mut same = q.clone();
        same.learning = LearningConfig::default();
        assert_eq!(same, Config::default());
    }

    #[test]
    fn overrides_apply_and_typos_are_named() {
        let c = Config::from_toml_with_overrides(
            "",
            &["abs.p_max_w=0.1".into(), "flight.arrival=free".into(), "seed=7".into()],
        )
        .unwrap();
        assert_eq!(c.abs.p_max_w, 0.1);
        assert_eq!(c.flight.arrival, Arrival::Free);
        assert_eq!(c.seed, 7);
        let e = Config::from_toml_with_overrides("", &["abs.p_maxw=0.1".into()]).unwrap_err().to_string();
        assert!(e.contains("p_maxw") && e.contains("p_max_w"), "{e}");
        let e = Config::from_toml_with_overrides("", &["abs.p_max_w=big".into()]).unwrap_err().to_string();
        assert!(e.contains("p_max_w") || e.contains("big"), "{e}");
        let e = Config::from_toml_str("[abs]\npmax = 1\n").unwrap_err().to_string();
        assert!(e.contains("pmax") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn the_older_altitude_key_reads_as_one_level_and_an_override_replaces_it() {
        let c = Config::from_toml_str("[abs]\naltitude_m = 150.0\n").unwrap();
        assert_eq!(c.abs.altitudes_m, [150.0]);
        let c =
            Config::from_toml_with_overrides("[abs]\naltitude_m = 150.0\n", &["abs.altitudes_m=[50.0, 100.0]".into()])
                .unwrap();
        assert_eq!(c.abs.altitudes_m, [50.0, 100.0]);
        // One rule in files and in `--set`: the older name is the key it became.
        for file in ["", "[abs]\naltitude_m = 150.0\n", "[abs]\naltitudes_m = [50.0, 100.0]\n"] {
            let c = Config::from_toml_with_overrides(file, &["abs.altitude_m=200.0".into()]).unwrap();
            assert_eq!(c.abs.altitudes_m, [200.0], "{file}");
        }
    }

    #[test]
    fn typos_get_the_nearest_key_or_section_and_numbers_their_rule() {
        let set = |item: &str| Config::from_toml_with_overrides("", &[item.to_string()]).unwrap_err().to_string();
        let e = set("users.cuont=3");
        assert!(e.contains("unknown key `cuont` in `[users]`: did you mean `count`?"), "{e}");
        let e = set("abs.p_maxw=0.1");
        assert!(e.contains("did you mean `p_max_w`?"), "{e}");
        let e = set("learnign.episodes=5");
        assert!(e.contains("unknown section `[learnign]`: did you mean `learning`?"), "{e}");
        assert!(
            e.contains(
                "(sections: area, abs, flight, users, channel, gbs, allocation, reward, energy, learning, eval)"
            ),
            "{e}"
        );
        let e = set("zzz.episodes=5");
        assert!(!e.contains("did you mean") && e.contains("sections: "), "{e}");
        let e = set("episodes=5");
        assert!(e.contains("did you mean `learning.episodes`?"), "{e}");
        let e = set("learning.episodes=-5");
        assert!(e.contains("`--set learning.episodes=-5`") && e.contains("a whole number >= 0"), "{e}");
        assert!(!e.contains("usize"), "{e}");
        // In a file: the line, the nearest key.
        let e = Config::from_toml_str("[learning]\nepisodse = 5\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("did you mean `episodes`?"), "{e}");
        let e = Config::from_toml_str("[learning]\nepisodes = -5\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("a whole number >= 0"), "{e}");
        assert_eq!(edit_distance("cuont", "count"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }
}
