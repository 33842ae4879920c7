//! `skycell docs`: the numbers of the pages from the committed artefacts
//! ([`skycell::report::docs`]). First every `compare.json` and `suite.json`
//! under docs/ renders its own tables (`compare.md`, `suite.md`, their
//! CSVs), then every page (README.md, docs/**/*.md) rewrites its generated
//! blocks. Without `--check` the comparisons' figures are redrawn from their
//! records too.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use skycell::report::docs::{ArtefactError, artefact_tables, check, refresh};

use crate::Failure;
use crate::cli::DocsArgs;
use crate::output::write_atomic;

/// Every file under `dir` (sorted, recursively).
fn files(dir: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| dir.display().to_string())?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for p in entries {
        if p.is_dir() { files(&p, out)? } else { out.push(p) }
    }
    Ok(())
}

pub fn docs(a: DocsArgs) -> Result<(), Failure> {
    let root = &a.root;
    let mut all = Vec::new();
    files(&root.join("docs"), &mut all)?;
    let mut problems = Vec::new();
    let mut written = 0;
    // The artefacts' own tables.
    for json in &all {
        let name = json.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !name.ends_with(".json") {
            continue;
        }
        let text = std::fs::read_to_string(json)?;
        if name == "compare.json" && !a.check {
            redraw_comparison(json, &text)?;
        }
        let rendered = artefact_tables(name, &text).map_err(|e| anyhow!("{}: {e}", json.display()))?;
        for (table, body) in rendered {
            let target = json.with_file_name(table);
            if std::fs::read(&target).ok().as_deref() != Some(body.as_slice()) {
                if a.check {
                    problems.push(format!("{}: differs from what {name} gives; run `skycell docs`", target.display()));
                } else {
                    write_atomic(&target, &body)?;
                    written += 1;
                }
            }
        }
    }
    // The pages.
    let read = |p: &str| std::fs::read_to_string(root.join(p)).map_err(|e| ArtefactError::Read(e.to_string()));
    let pages = std::iter::once(root.join("README.md"))
        .chain(all.iter().filter(|p| p.extension().is_some_and(|e| e == "md")).cloned());
    let mut quoted = 0;
    for page in pages {
        let text = std::fs::read_to_string(&page).with_context(|| page.display().to_string())?;
        if a.check {
            match check(&text, &read) {
                Ok(paths) => quoted += paths.len(),
                Err(e) => problems.push(format!("{}: {e}", page.display())),
            }
        } else {
            let fresh = refresh(&text, &read).map_err(|e| anyhow!("{}: {e}", page.display()))?;
            if fresh != text {
                write_atomic(&page, fresh.as_bytes())?;
                written += 1;
            }
        }
    }
    if !problems.is_empty() {
        return Err(Failure::Runtime(anyhow!("{}", problems.join("\n"))));
    }
    if a.check {
        println!("docs: {quoted} generated blocks agree with their artefacts");
    } else {
        println!("docs: {written} files rewritten");
    }
    Ok(())
}

/// A committed comparison's figures, redrawn from its compare.json and the
/// config.toml beside it (the exact config it ran with; the files it names,
/// a trace or a map, are relative to that config.toml).
fn redraw_comparison(json: &Path, text: &str) -> Result<(), Failure> {
    let dir = json.parent().unwrap_or(Path::new("."));
    let config = dir.join("config.toml");
    if !config.is_file() {
        return Ok(());
    }
    let at = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", dir.display());
    let cfg = skycell::config::Config::from_file_with_overrides(&config, &[]).map_err(|e| at(&e))?;
    let sc = cfg.validate().map_err(|e| at(&e))?;
    let cmp: skycell::experiments::compare::Comparison = serde_json::from_str(text).map_err(|e| at(&e))?;
    super::compare::write_figures(&sc, &cmp, dir, skycell::report::figures::Style::Screen)
}
