//! One registry for every kind of component that plugs in by name: update
//! rules ([`crate::agent::rules`]), channel models
//! ([`crate::channel::models`]), mobility models
//! ([`crate::mobility::models`]), objectives ([`crate::objective`]) and
//! energy models ([`crate::energy::MODELS`]). Planners are listed as
//! [`crate::planning::PLANNERS`] and found by name the same way.
//!
//! A component is a type with its name (the config value that chooses it),
//! a line about it, its own keys in its section (with their defaults, docs
//! and checks: [`Params`]) and how it is built. The built-in ones are one
//! line each in a `static` [`Registry`]; one written outside the library is
//! added by one call of the kind's `register` ([`Registry::register`])
//! before its config is read. Its keys are then keys of its section: the
//! config reads them, `skycell config` documents them and the component
//! checks them.

use std::fmt::Debug;
use std::sync::{OnceLock, RwLock};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::config::{KeyDocs, Section};
use crate::error::ConfigError;

/// What every registered component tells of itself.
pub trait Component: Sync + Send {
    /// The config value that chooses it.
    fn name(&self) -> &'static str;
    /// What it is, in a few words.
    fn about(&self) -> &'static str;
    /// Its own keys in its section, with their documentation.
    fn keys(&self) -> &[(&'static str, &'static str)];
    /// Whether its keys are declared fields of its section (a built-in's
    /// [`Builtin`]), not keys it brings to the section.
    fn keys_are_fields(&self) -> bool {
        false
    }
    /// The values of the keys it brings, read from `given` (the defaults
    /// for those not given), in the order of [`Component::keys`]; none for
    /// a component whose keys are fields.
    fn values(&self, given: &toml::Table) -> Result<Vec<(&'static str, toml::Value)>, ConfigError>;
}

/// A component's own keys: a struct whose fields are the keys (serde
/// names), whose `Default` is their defaults and whose [`Section::KEYS`]
/// documents each (the config's `section!` declaration gives all three).
pub trait Params:
    Section + Default + Clone + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static
{
    /// Checks the values; an error names the key (`[section] KEY`) and
    /// the value.
    fn check(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// The parameters of a component that has none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}

impl Section for NoParams {
    const DOC: &'static str = "No keys of its own.";
    const KEYS: &'static [(&'static str, &'static str)] = &[];
}

impl Params for NoParams {}

/// The parameters `P` from the keys `given` of `[section]` (defaults for
/// the keys not given; keys that are not `P`'s are ignored). An error names
/// the key and its value.
pub fn params<P: Params>(section: &str, given: &toml::Table) -> Result<P, ConfigError> {
    let own = |keep: &dyn Fn(&str) -> bool| -> toml::Table {
        given.iter().filter(|(k, _)| keep(k)).map(|(k, v)| (k.clone(), v.clone())).collect()
    };
    let mine = own(&|k| P::KEYS.iter().any(|(key, _)| *key == k));
    match toml::Value::Table(mine.clone()).try_into::<P>() {
        Ok(p) => Ok(p),
        Err(e) => {
            // Name the key whose value alone does not parse.
            let culprit =
                mine.iter().find(|(k, _)| toml::Value::Table(own(&|x| x == k.as_str())).try_into::<P>().is_err());
            let (key, value) = culprit.map_or(("?".to_string(), String::new()), |(k, v)| (k.clone(), v.to_string()));
            Err(ConfigError::invalid(format!("[{section}] {key}"), value, e.message().trim().to_string()))
        }
    }
}

/// The values of `P`'s keys in `given`, defaults for those not given, in
/// the order of its keys (what [`Component::values`] gives for a
/// component with [`Params`]).
pub fn values_of<P: Params>(
    section: &str,
    given: &toml::Table,
) -> Result<Vec<(&'static str, toml::Value)>, ConfigError> {
    let table = toml::Table::try_from(params::<P>(section, given)?).expect("a component's keys serialise");
    Ok(P::KEYS.iter().filter_map(|(k, _)| table.get(*k).map(|v| (*k, v.clone()))).collect())
}

/// Declares `Register<M>`, the registration of a component type `M` of the
/// kind `$kind` (a trait with `NAME`, `ABOUT` and `type Params`), whose own
/// keys are keys of `[$section]`: its [`Component`] reads them from `M`.
#[macro_export]
#[doc(hidden)]
macro_rules! register_type {
    ($kind:ident, $section:literal) => {
        /// The registration of the component type `M`.
        pub struct Register<M>(std::marker::PhantomData<fn() -> M>);

        impl<M> Register<M> {
            /// The registration (a constant, for a registry's built-in list).
            pub const NEW: Self = Register(std::marker::PhantomData);
        }

        impl<M: $kind> $crate::registry::Component for Register<M> {
            fn name(&self) -> &'static str {
                M::NAME
            }
            fn about(&self) -> &'static str {
                M::ABOUT
            }
            fn keys(&self) -> &[(&'static str, &'static str)] {
                <M::Params as $crate::config::Section>::KEYS
            }
            fn values(
                &self,
                given: &toml::Table,
            ) -> Result<Vec<(&'static str, toml::Value)>, $crate::error::ConfigError> {
                $crate::registry::values_of::<M::Params>($section, given)
            }
        }
    };
}

/// Declares a kind of model chosen by `[$section] model` whose entries
/// build an `Arc<dyn $model>` (channel and energy models): the registry
/// `MODELS` holding `$builtin`, the entry trait `$entry`, the trait
/// `$typed` a model written as a type implements (its name, its line, its
/// own keys and `new`), `register`, the built-in entries' `BuiltinModel`
/// and `builtin`, and `Models`, the kind whose keys live in the section's
/// `models` (an [`OwnKeys`]; `$field` is the section's field of the
/// config). `$kind` names one ("an energy model").
macro_rules! model_kind {
    (
        kind: $kind:literal,
        section: $section:literal,
        section_type: $sect:ty,
        field: $field:ident,
        model: $model:path,
        entry: $entry:ident,
        typed: $typed:ident,
        builtin: [$($builtin:expr),+ $(,)?] $(,)?
    ) => {
        #[doc = concat!("Every ", $kind, " of `[", $section, "] model`: the built-in ones in the order of the docs, then those [`register`]ed.")]
        pub static MODELS: $crate::registry::Registry<dyn $entry> =
            $crate::registry::Registry::new($kind, $section, &[$($builtin),+]);

        #[doc = concat!("A registered ", $kind, ", as the config and the scenario see it.")]
        pub trait $entry: $crate::registry::Component {
            /// Checks its keys (and what it needs of other sections) and
            /// builds the model of `c`.
            fn build(
                &self,
                c: &$crate::config::Config,
            ) -> Result<std::sync::Arc<dyn $model>, $crate::error::ConfigError>;
        }

        impl std::fmt::Debug for dyn $entry {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}({})", stringify!($entry), self.name())
            }
        }

        #[doc = concat!("A model written as a type: its `[", $section, "] model` value, its own keys and how it is built from them.")]
        pub trait $typed: $model + Sized + 'static {
            #[doc = concat!("The `[", $section, "] model` value.")]
            const NAME: &'static str;
            /// What it is, in a few words.
            const ABOUT: &'static str;
            #[doc = concat!("Its own `[", $section, "]` keys ([`crate::registry::NoParams`] for none).")]
            type Params: $crate::registry::Params;

            /// The model from its keys (already checked by
            /// [`crate::registry::Params::check`]); `c` for what it needs
            /// of other sections. An error names the key and the value.
            fn new(params: &Self::Params, c: &$crate::config::Config) -> Result<Self, $crate::error::ConfigError>;
        }

        $crate::register_type!($typed, $section);

        impl<M: $typed> $entry for Register<M> {
            fn build(
                &self,
                c: &$crate::config::Config,
            ) -> Result<std::sync::Arc<dyn $model>, $crate::error::ConfigError> {
                use $crate::registry::Params as _;
                let p = $crate::registry::params::<M::Params>($section, &c.$field.models.0)?;
                p.check()?;
                Ok(std::sync::Arc::new(M::new(&p, c)?))
            }
        }

        #[doc = concat!("Registers the model `M` written outside the library: from then on `[", $section, "] model = M::NAME` builds it and its keys are `[", $section, "]` keys. Registering the same model again is a no-op.")]
        pub fn register<M: $typed>() -> Result<(), $crate::registry::RegisterError> {
            MODELS.register(|| Box::new(Register::<M>::NEW), <$sect as $crate::config::Section>::KEYS)
        }

        /// What builds a built-in model.
        pub type Build =
            fn(&$crate::config::Config) -> Result<std::sync::Arc<dyn $model>, $crate::error::ConfigError>;

        #[doc = concat!("A built-in model: its name, its line, the `[", $section, "]` fields it reads and the function that checks them and builds it.")]
        pub type BuiltinModel = $crate::registry::Builtin<Build>;

        #[doc = concat!("The built-in model `name` reading the `[", $section, "]` fields `own`.")]
        pub(super) const fn builtin(
            name: &'static str,
            about: &'static str,
            own: &'static [&'static str],
            build: Build,
        ) -> BuiltinModel {
            $crate::registry::Builtin::new(name, about, <$sect as $crate::config::Section>::KEYS, own, build)
        }

        impl $entry for BuiltinModel {
            fn build(
                &self,
                c: &$crate::config::Config,
            ) -> Result<std::sync::Arc<dyn $model>, $crate::error::ConfigError> {
                (self.build)(c)
            }
        }

        #[doc = concat!("The models as components, for their keys in `[", $section, "]`.")]
        pub enum Models {}

        impl $crate::registry::Kind for Models {
            fn components() -> Vec<&'static dyn $crate::registry::Component> {
                MODELS.all().into_iter().map(|m| m as &dyn $crate::registry::Component).collect()
            }
        }
    };
}
pub(crate) use model_kind;

/// A built-in component whose keys are declared fields of its section:
/// its name, its line, the fields it reads and what builds it (`B`: a
/// function, or a table of them, that the kind's entry trait calls).
pub struct Builtin<B: 'static> {
    name: &'static str,
    about: &'static str,
    section: KeyDocs,
    own: &'static [&'static str],
    docs: OnceLock<Vec<(&'static str, &'static str)>>,
    /// What builds it.
    pub build: B,
}

impl<B> Builtin<B> {
    /// The component `name` (`about` it) reading the fields `own` of the
    /// section whose keys are `section`, built by `build`.
    pub const fn new(
        name: &'static str,
        about: &'static str,
        section: KeyDocs,
        own: &'static [&'static str],
        build: B,
    ) -> Self {
        Builtin { name, about, section, own, docs: OnceLock::new(), build }
    }
}

impl<B: Sync + Send> Component for Builtin<B> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn about(&self) -> &'static str {
        self.about
    }
    fn keys(&self) -> &[(&'static str, &'static str)] {
        self.docs.get_or_init(|| self.section.iter().copied().filter(|(k, _)| self.own.contains(k)).collect())
    }
    fn keys_are_fields(&self) -> bool {
        true
    }
    fn values(&self, _given: &toml::Table) -> Result<Vec<(&'static str, toml::Value)>, ConfigError> {
        Ok(Vec::new())
    }
}

/// Refuses a key of `[section]` (whose values are `now`) that only
/// components of the kind `K` other than `chosen` read, set to another value than its
/// default: it would be silently ignored. `chooser` is the key that chose
/// (`model`).
pub fn foreign_keys<K: Kind, S: Serialize + Default>(
    section: &str,
    chooser: &str,
    now: &S,
    chosen: &dyn Component,
) -> Result<(), ConfigError> {
    let all = K::components();
    let table = |c: &S| serde_json::to_value(c).expect("a section serialises");
    let (now, default) = (table(now), table(&S::default()));
    let own = chosen.keys();
    for (key, _) in all.iter().flat_map(|m| m.keys()) {
        if !own.iter().any(|(k, _)| k == key) && now[key] != default[key] {
            let owners: Vec<&str> =
                all.iter().filter(|m| m.keys().iter().any(|(k, _)| k == key)).map(|m| m.name()).collect();
            return Err(ConfigError::invalid(
                format!("[{section}] {key}"),
                &now[key],
                format!(
                    "belongs to {chooser} {}, not to the chosen {chooser} \"{}\" (remove it or keep its default)",
                    owners.join(" / "),
                    chosen.name()
                ),
            ));
        }
    }
    Ok(())
}

/// Why a component was not registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegisterError {
    /// Another component of the kind answers to the name.
    #[error("{kind} `{name}` is already registered")]
    Name {
        /// The kind ("an update rule", "a channel model").
        kind: &'static str,
        /// The name.
        name: &'static str,
    },
    /// Another component, or the section itself, reads the key.
    #[error("the `[{section}]` key `{key}` of `{component}` is already a key of {owner}")]
    Key {
        /// The section.
        section: &'static str,
        /// The component being registered.
        component: &'static str,
        /// The key.
        key: &'static str,
        /// Who has it: the section itself or another component.
        owner: String,
    },
    /// The component would take a part only one may have, which another
    /// has (a planner's role of the learner or of a reference).
    #[error("`{component}` would be {part}, which `{owner}` already is")]
    Part {
        /// The component being registered.
        component: &'static str,
        /// The part.
        part: &'static str,
        /// Who has it.
        owner: &'static str,
    },
}

/// The components of one kind: the built-in ones, then those added.
pub struct Registry<E: ?Sized + 'static> {
    kind: &'static str,
    section: &'static str,
    builtin: &'static [&'static E],
    added: RwLock<Vec<&'static E>>,
}

impl<E: ?Sized + Component> Registry<E> {
    /// A registry of `kind` ("an update rule") whose keys are keys of
    /// `[section]`, holding `builtin`.
    pub const fn new(kind: &'static str, section: &'static str, builtin: &'static [&'static E]) -> Self {
        Registry { kind, section, builtin, added: RwLock::new(Vec::new()) }
    }

    /// Every component: the built-in ones, then those added.
    pub fn all(&self) -> Vec<&'static E> {
        let added = self.added.read().unwrap_or_else(|e| e.into_inner());
        self.builtin.iter().copied().chain(added.iter().copied()).collect()
    }

    /// The built-in components, in the order of the docs.
    pub fn builtin(&self) -> &'static [&'static E] {
        self.builtin
    }

    /// The component called `name`.
    pub fn find(&self, name: &str) -> Option<&'static E> {
        self.all().into_iter().find(|e| e.name() == name)
    }

    /// Every component's name.
    pub fn names(&self) -> Vec<&'static str> {
        self.all().iter().map(|e| e.name()).collect()
    }

    /// The component `name` chooses as the value of `[section] key`; an
    /// unknown name is refused by the key and the value, with every
    /// registered name.
    pub fn chosen(&self, key: &str, name: &str) -> Result<&'static E, ConfigError> {
        self.find(name).ok_or_else(|| {
            ConfigError::invalid(
                format!("[{}] {key}", self.section),
                format!("\"{name}\""),
                format!("is not {}; choose one of {}", self.kind, self.quoted_names()),
            )
        })
    }

    /// Every name, quoted, for an error's "choose one of".
    pub fn quoted_names(&self) -> String {
        self.names().iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
    }

    /// The components added from outside the library.
    pub fn added(&self) -> Vec<&'static E> {
        self.added.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Adds the entry `make` gives (a component written outside the
    /// library), whose section's own keys are `common`. Refuses a name or a
    /// key another component (or the section) already has; registering the
    /// same component again is a no-op (and leaks nothing).
    pub fn register(&self, make: impl FnOnce() -> Box<E>, common: KeyDocs) -> Result<(), RegisterError> {
        let entry = make();
        let mut added = self.added.write().unwrap_or_else(|e| e.into_inner());
        let existing = self.builtin.iter().chain(added.iter()).find(|e| e.name() == entry.name());
        if let Some(e) = existing {
            return if e.keys() == entry.keys() && e.about() == entry.about() {
                Ok(())
            } else {
                Err(RegisterError::Name { kind: self.kind, name: entry.name() })
            };
        }
        for (key, _) in entry.keys() {
            let own = common.iter().any(|(k, _)| k == key);
            let other = self.builtin.iter().chain(added.iter()).find(|e| e.keys().iter().any(|(k, _)| k == key));
            let owner = match (own, other) {
                (true, _) => format!("[{}] itself", self.section),
                (false, Some(e)) => format!("`{}`", e.name()),
                (false, None) => continue,
            };
            return Err(RegisterError::Key { section: self.section, component: entry.name(), key, owner });
        }
        added.push(Box::leak(entry));
        Ok(())
    }

    /// The section's keys that components bring beyond its declared
    /// fields (those of every component with [`Params`]), documented, in
    /// registration order.
    pub fn keys(&self) -> Vec<(&'static str, &'static str)> {
        self.all().into_iter().filter(|e| brings_keys(*e)).flat_map(|e| e.keys().iter().copied()).collect()
    }
}

/// Whether a component brings its own keys ([`Params`]) to its section.
fn brings_keys<E: ?Sized + Component>(e: &E) -> bool {
    !e.keys_are_fields()
}

/// The keys of a section that its components bring (`rest` in its
/// `section!`), as given. Each component reads its own, with its defaults
/// for the keys not given; a key no component declares is refused when the
/// config is read. Two are equal when every component reads the same
/// values from them; they serialise as every component's values.
pub struct OwnKeys<K: Kind>(pub toml::Table, std::marker::PhantomData<fn() -> K>);

impl<K: Kind> Clone for OwnKeys<K> {
    fn clone(&self) -> Self {
        OwnKeys::of(self.0.clone())
    }
}

impl<K: Kind> Default for OwnKeys<K> {
    fn default() -> Self {
        OwnKeys::of(toml::Table::new())
    }
}

/// A kind of component whose keys live in a section ([`OwnKeys`]).
pub trait Kind: 'static {
    /// The kind's entries, seen as components.
    fn components() -> Vec<&'static dyn Component>;
}

impl<K: Kind> OwnKeys<K> {
    /// The keys `table` as given.
    pub fn of(table: toml::Table) -> Self {
        OwnKeys(table, std::marker::PhantomData)
    }

    /// Every component's keys with their values (defaults where not
    /// given), in registration order; a key whose value does not parse as
    /// given.
    fn values(&self) -> Vec<(&'static str, toml::Value)> {
        let mut out = Vec::new();
        for e in K::components() {
            match e.values(&self.0) {
                Ok(v) => out.extend(v),
                Err(_) => out.extend(e.keys().iter().filter_map(|(k, _)| self.0.get(*k).map(|v| (*k, v.clone())))),
            }
        }
        out
    }
}

impl<K: Kind> Debug for OwnKeys<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl<K: Kind> PartialEq for OwnKeys<K> {
    fn eq(&self, other: &Self) -> bool {
        self.values() == other.values()
    }
}

impl<K: Kind> Serialize for OwnKeys<K> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let values = self.values();
        let mut m = s.serialize_map(Some(values.len()))?;
        for (k, v) in &values {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<K: Kind> crate::config::RestKeys for OwnKeys<K> {
    fn keys() -> Vec<&'static str> {
        K::components().into_iter().filter(|e| brings_keys(*e)).flat_map(|e| e.keys().iter().map(|(k, _)| *k)).collect()
    }
    fn insert(&mut self, key: String, value: toml::Value) {
        self.0.insert(key, value);
    }
}
