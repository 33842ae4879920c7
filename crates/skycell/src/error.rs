//! Typed errors of the library. Every message names the key or field, the
//! value and the rule it breaks.

use thiserror::Error;

/// A configuration that cannot be run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The TOML text does not parse or does not fit the schema (unknown key,
    /// wrong type); the message names the key with line and column.
    #[error("config: {0}")]
    Parse(String),
    /// A config file cannot be read, or the files it `extends` are missing,
    /// a folder or a cycle.
    #[error("config {file}: {rule}")]
    File {
        /// The file, as given or as the file naming it resolves it.
        file: String,
        /// What is wrong, with the key and value where one is to blame.
        rule: String,
    },
    /// A `--set` override is malformed, names an unknown key or gives a
    /// value the key does not take.
    #[error("config override: {}{rule}", item.as_ref().map_or(String::new(), |i| format!("`--set {i}`: ")))]
    Override {
        /// The override at fault (`section.key=value`), when one is.
        item: Option<String>,
        /// What is wrong.
        rule: String,
        /// For an unknown name, the nearest known one: as `rule` shows it
        /// (`count`) and as a whole key (`users.count`).
        suggestion: Option<(String, String)>,
    },
    /// A value is out of range or inconsistent with another.
    #[error("config: `{key}` = {value}: {rule}")]
    Invalid {
        /// The key, as `[section] key` (with an index for list entries).
        key: String,
        /// The offending value, as written.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
}

impl ConfigError {
    /// An out-of-range value.
    pub fn invalid(key: impl Into<String>, value: impl std::fmt::Display, rule: impl Into<String>) -> Self {
        Self::Invalid { key: key.into(), value: value.to_string(), rule: rule.into() }
    }
}

/// An allocation instance that cannot be solved (the `alloc` tool's input).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InstanceError {
    /// A field has the wrong shape or a value that is not allowed.
    #[error("instance: `{field}`: {rule}")]
    Invalid {
        /// The field, with an index where it helps (`gain[2][5]`).
        field: String,
        /// The rule it breaks.
        rule: String,
    },
}

/// A saved policy that does not fit the scenario, or cannot be read.
#[derive(Debug, Error)]
pub enum PolicyError {
    /// The file is not a skycell policy, or is damaged.
    #[error("policy: {0}")]
    Format(String),
    /// The policy was trained for another grid or number of ABSs.
    #[error("policy: {0}")]
    Mismatch(String),
    /// Reading the file failed.
    #[error("policy: {0}")]
    Io(#[from] std::io::Error),
}

/// A value given as text (a size, a time) that does not parse, with the
/// rule it breaks.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("`{value}` {rule}")]
pub struct ValueError {
    /// The text, as given.
    pub value: String,
    /// The rule it breaks.
    pub rule: String,
}

impl ValueError {
    /// `value` breaks `rule`.
    pub fn new(value: &str, rule: impl Into<String>) -> Self {
        ValueError { value: value.to_string(), rule: rule.into() }
    }
}

/// A SUMO floating-car file that cannot be read as users, or a request it
/// cannot seat.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{}{rule}", line.map_or(String::new(), |l| format!("line {l}: ")))]
pub struct SumoError {
    /// The line at fault, where one is.
    pub line: Option<u32>,
    /// What is wrong.
    pub rule: String,
}

/// A stored optimum report (a cache entry) that the scenario does not
/// confirm: what disagrees.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{0}")]
pub struct Disagreement(pub String);
