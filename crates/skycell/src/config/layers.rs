//! Config files that layer, and the file keys of a config.
//!
//! A file may start with `extends = "base.toml"` (relative to that file):
//! the base is read first (it may extend another; a cycle is refused), and
//! the file's keys replace the base's, key by key within a section. A key
//! whose value is a file (`[users] trace`, `[channel] map`) is resolved
//! against the file that names it, so a layer can be used from any folder;
//! [`Config::with_paths_relative_to`] writes them back relative to the folder
//! a run writes its `config.toml` to, so that file re-runs as it is.

use std::path::{Component, Path, PathBuf};

use super::{ALIASES, Config};
use crate::error::ConfigError;

/// The keys whose value names a file: (section, key).
pub const FILE_KEYS: &[(&str, &str)] = &[("users", "trace"), ("channel", "map")];

/// The top-level key that names a config's base file.
pub const EXTENDS: &str = "extends";

/// Longest chain of `extends` followed before it is refused.
const MAX_LAYERS: usize = 64;

impl Config {
    /// Reads a config file with its `extends` chain, then applies
    /// `section.key=value` overrides (a file an override names stays
    /// relative to the working directory).
    pub fn from_file_with_overrides(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        Self::from_table_with_overrides(read_layers(path)?, overrides)
    }

    /// A copy whose file keys ([`FILE_KEYS`]) are relative to `dir`, the
    /// folder a `config.toml` is written to (both taken from the working
    /// directory when relative); absolute paths stay absolute.
    pub fn with_paths_relative_to(&self, dir: &Path) -> Self {
        let mut c = self.clone();
        let cwd = std::env::current_dir().unwrap_or_default();
        let dir = lexically_normal(&cwd.join(dir));
        for path in [&mut c.users.trace, &mut c.channel.map] {
            if !path.is_empty() && Path::new(path.as_str()).is_relative() {
                let target = lexically_normal(&cwd.join(path.as_str()));
                *path = relative(&target, &dir).to_string_lossy().into_owned();
            }
        }
        c
    }
}

/// The merged table of `path` and the files it extends.
fn read_layers(path: &Path) -> Result<toml::Table, ConfigError> {
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut layers: Vec<toml::Table> = Vec::new();
    let mut next = Some((path.to_path_buf(), None::<(PathBuf, String)>));
    while let Some((file, named_by)) = next.take() {
        let refuse = |rule: String| match &named_by {
            Some((by, value)) => {
                ConfigError::File { file: by.display().to_string(), rule: format!("`{EXTENDS}` = \"{value}\": {rule}") }
            }
            None => ConfigError::File { file: file.display().to_string(), rule },
        };
        if file.is_dir() {
            return Err(refuse(format!("{} is a folder, not a config file", file.display())));
        }
        let text =
            std::fs::read_to_string(&file).map_err(|e| refuse(format!("cannot read {}: {e}", file.display())))?;
        let canonical = file.canonicalize().unwrap_or_else(|_| file.clone());
        if seen.contains(&canonical) {
            let chain: Vec<String> = seen.iter().chain([&canonical]).map(|p| p.display().to_string()).collect();
            return Err(refuse(format!("a cycle: {}", chain.join(" -> "))));
        }
        if seen.len() >= MAX_LAYERS {
            return Err(refuse(format!("more than {MAX_LAYERS} files extend one another")));
        }
        seen.push(canonical);
        let (table, base) = layer(&file, &text)?;
        layers.push(table);
        let dir = file.parent().unwrap_or(Path::new(""));
        next = base.map(|b| (lexically_normal(&dir.join(&b)), Some((file.clone(), b))));
    }
    let mut merged = toml::Table::new();
    for layer in layers.into_iter().rev() {
        merge(&mut merged, layer);
    }
    Ok(merged)
}

/// One file's table (its file keys resolved against its folder, its
/// aliases under their current names) and the base it extends.
fn layer(file: &Path, text: &str) -> Result<(toml::Table, Option<String>), ConfigError> {
    let at = |e: ConfigError| match e {
        ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", file.display())),
        other => other,
    };
    let mut table: toml::Table = toml::from_str(text).map_err(|e| at(ConfigError::Parse(super::one_line(&e, text))))?;
    let base = match table.remove(EXTENDS) {
        None => None,
        Some(toml::Value::String(s)) if !s.trim().is_empty() => Some(s),
        Some(v) => {
            return Err(ConfigError::File {
                file: file.display().to_string(),
                rule: format!("`{EXTENDS}` = {v}: must name a config file, as a string"),
            });
        }
    };
    // The file alone, so its errors point at its own lines: `extends` is
    // a top-level key, on a line of its own before the first section.
    let alone: String = if base.is_some() { without_extends(text) } else { text.to_string() };
    Config::from_toml_str(&alone).map_err(at)?;
    let dir = file.parent().unwrap_or(Path::new(""));
    for &(section, key) in FILE_KEYS {
        if let Some(toml::Value::String(p)) = table.get_mut(section).and_then(|s| s.get_mut(key))
            && !p.is_empty()
            && Path::new(p.as_str()).is_relative()
        {
            *p = lexically_normal(&dir.join(p.as_str())).to_string_lossy().into_owned();
        }
    }
    for &(section, new, old) in ALIASES {
        if let Some(toml::Value::Table(s)) = table.get_mut(section)
            && let Some(v) = s.remove(old)
        {
            s.insert(new.to_string(), v);
        }
    }
    Ok((table, base))
}

/// `text` with its top-level `extends = ...` line blanked (line numbers kept).
fn without_extends(text: &str) -> String {
    let mut in_section = false;
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        in_section |= t.starts_with('[');
        let is_extends = !in_section && t.strip_prefix(EXTENDS).is_some_and(|rest| rest.trim_start().starts_with('='));
        if is_extends {
            out.push_str(if line.ends_with('\n') { "\n" } else { "" });
        } else {
            out.push_str(line);
        }
    }
    out
}

/// `over`'s keys into `base`: sections key by key, any other value replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// `a/b/../c` as `a/c` (no file system access; a leading `..` stays).
pub fn lexically_normal(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the folder `from` (both absolute and normal).
fn relative(target: &Path, from: &Path) -> PathBuf {
    let (t, f): (Vec<Component>, Vec<Component>) = (target.components().collect(), from.components().collect());
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("skycell-layers-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_layer_replaces_its_base_key_by_key_and_chains() {
        let d = scratch("chain");
        write(&d, "base/a.toml", "seed = 7\n[abs]\np_max_w = 0.5\nd_min_m = 9.0\n[users]\ntrace = \"t.csv\"\n");
        write(&d, "base/b.toml", "extends = \"a.toml\"\n[abs]\np_max_w = 0.3\n");
        let top = write(&d, "c.toml", "# mine\nextends = \"base/b.toml\"\nseed = 3\n[flight]\nsteps = 80\n");
        let c = Config::from_file_with_overrides(&top, &["abs.d_min_m=2.0".into()]).unwrap();
        assert_eq!((c.seed, c.abs.p_max_w, c.abs.d_min_m, c.flight.steps), (3, 0.3, 2.0, 80));
        // The trace named by a.toml is a.toml's neighbour.
        assert_eq!(Path::new(&c.users.trace), lexically_normal(&d.join("base/t.csv")));
        // Everything not named keeps its default.
        assert_eq!(c.area, Config::default().area);
    }

    #[test]
    fn missing_folder_cyclic_and_non_string_bases_are_refused_by_name() {
        let d = scratch("bad");
        let missing = write(&d, "m.toml", "extends = \"nope.toml\"\n");
        let e = Config::from_file_with_overrides(&missing, &[]).unwrap_err().to_string();
        assert!(e.contains("m.toml") && e.contains("`extends` = \"nope.toml\"") && e.contains("cannot read"), "{e}");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let folder = write(&d, "f.toml", "extends = \"sub\"\n");
        let e = Config::from_file_with_overrides(&folder, &[]).unwrap_err().to_string();
        assert!(e.contains("is a folder"), "{e}");
        write(&d, "x.toml", "extends = \"y.toml\"\n");
        let y = write(&d, "y.toml", "extends = \"x.toml\"\n");
        let e = Config::from_file_with_overrides(&y, &[]).unwrap_err().to_string();
        assert!(e.contains("a cycle") && e.contains("x.toml -> ") && e.ends_with("y.toml"), "{e}");
        let own = write(&d, "self.toml", "extends = \"self.toml\"\n");
        assert!(Config::from_file_with_overrides(&own, &[]).unwrap_err().to_string().contains("a cycle"));
        let number = write(&d, "n.toml", "extends = 3\n");
        let e = Config::from_file_with_overrides(&number, &[]).unwrap_err().to_string();
        assert!(e.contains("`extends` = 3: must name a config file"), "{e}");
    }

    #[test]
    fn a_layer_s_own_errors_name_its_file_and_line() {
        let d = scratch("lines");
        write(&d, "a.toml", "[abs]\np_maxw = 1.0\n");
        let b = write(&d, "b.toml", "extends = \"a.toml\"\n[flight]\nstepz = 3\n");
        let e = Config::from_file_with_overrides(&b, &[]).unwrap_err().to_string();
        assert!(e.contains("b.toml: line 3") && e.contains("did you mean `steps`"), "{e}");
        let b = write(&d, "b.toml", "extends = \"a.toml\"\n");
        let e = Config::from_file_with_overrides(&b, &[]).unwrap_err().to_string();
        assert!(e.contains("a.toml: line 2") && e.contains("p_max_w"), "{e}");
        // `extends` inside a section is an unknown key of that section.
        let s = write(&d, "s.toml", "[abs]\nextends = \"a.toml\"\n");
        assert!(Config::from_file_with_overrides(&s, &[]).unwrap_err().to_string().contains("unknown"));
    }

    #[test]
    fn an_alias_in_a_base_gives_way_to_the_current_name_in_a_layer() {
        let d = scratch("alias");
        write(&d, "a.toml", "[abs]\naltitude_m = 150.0\n");
        let b = write(&d, "b.toml", "extends = \"a.toml\"\n[abs]\naltitudes_m = [50.0, 100.0]\n");
        assert_eq!(Config::from_file_with_overrides(&b, &[]).unwrap().abs.altitudes_m, vec![50.0, 100.0]);
        let c = write(&d, "c.toml", "extends = \"b.toml\"\n[abs]\naltitude_m = 200.0\n");
        assert_eq!(Config::from_file_with_overrides(&c, &[]).unwrap().abs.altitudes_m, vec![200.0]);
    }

    #[test]
    fn written_paths_are_relative_to_the_written_file_and_read_back_from_it() {
        let mut c = Config::default();
        c.channel.map = "data/city/map.json".into();
        c.users.trace = "/abs/trace.csv".into();
        let w = c.with_paths_relative_to(Path::new("docs/compare-city"));
        assert_eq!(w.channel.map, "../../data/city/map.json");
        assert_eq!(w.users.trace, "/abs/trace.csv");
        // Read back from the written file's folder, it is the same file.
        let back = lexically_normal(&Path::new("docs/compare-city").join(&w.channel.map));
        assert_eq!(back, Path::new("data/city/map.json"));
    }
}
