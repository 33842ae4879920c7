//! Pages whose numbers come from artefacts: generated blocks.
//!
//! A page (the README, a guide under `docs/`) marks each block of numbers
//! it quotes as
//!
//! ```text
//! <!-- generated: KIND PATH -->
//! ...
//! <!-- end generated -->
//! ```
//!
//! where PATH is a committed artefact (relative to the repository root) and
//! KIND says what of it the block shows. [`refresh`] rewrites every block
//! from its artefact; a page whose blocks differ from what their artefacts
//! give (a hand edit, a table whose format changed) or whose artefact was
//! written by another version of skycell (a stale artefact) is refused by
//! [`check`], with the page's line and the artefact named. The artefacts'
//! own tables (`compare.md`, `suite.md`, their CSVs) are rendered from their
//! JSON the same way ([`artefact_tables`]), so words can change without re-running.
//!
//! Kinds:
//! - `compare`: the table of a `compare.json` with the line on its
//!   reference (what `compare.md` holds);
//! - `channels`: the optimum and the learner of several `compare.json`
//!   (PATH a comma-separated list), one row each, named by its channel;
//! - `suite-summary`: the summary table of a `suite.json`;
//! - `paper`: the evaluation of a training's `summary.json`;
//! - `bench`: the speed `skycell bench` wrote (JSON), with its CPU;
//! - `step-ratio`: the step against its fading draws, interleaved
//!   (`SKYCELL_BENCH_JSON=FILE cargo bench -p skycell --bench step_ratio`);
//! - `capabilities`: what skycell does beyond the paper, a number from an
//!   artefact each ([`super::capabilities`], PATH the TOML list of rows);
//! - `toml`: a config file in a fenced block;
//! - `file`: a text artefact verbatim.
//!
//! Pure functions on texts: the caller reads the files.

use serde::de::DeserializeOwned;

use crate::experiments::compare::{self, Comparison};
use crate::experiments::suite::{self, SuiteStudy};
use crate::report::Summary;

const BEGIN: &str = "<!-- generated: ";
const END: &str = "<!-- end generated -->";

/// What is wrong with a page or an artefact.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DocsError {
    /// A marker is malformed or unclosed.
    #[error("line {line}: {why}")]
    Marker {
        /// 1-based line of the marker.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// An artefact cannot be read or parsed, or is stale.
    #[error("line {line}: `{path}`: {why}")]
    Artefact {
        /// 1-based line of the block's marker.
        line: usize,
        /// The artefact.
        path: String,
        /// What is wrong.
        why: ArtefactError,
    },
    /// A block differs from what its artefact gives.
    #[error("line {line}: the block from `{path}` ({kind}) differs from what the artefact gives; run `skycell docs`")]
    Differs {
        /// 1-based line of the block's marker.
        line: usize,
        /// The block's kind.
        kind: String,
        /// The artefact.
        path: String,
    },
}

/// What is wrong with an artefact a block is made from (or with a row of a
/// capabilities table).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArtefactError {
    /// It cannot be read.
    #[error("cannot be read: {0}")]
    Read(String),
    /// It is not the JSON or TOML the block expects.
    #[error("not the expected {format}: {why}")]
    Parse {
        /// "JSON", or what the TOML should be.
        format: &'static str,
        /// The parser's words.
        why: String,
    },
    /// It was written by another version of skycell: it may hold numbers
    /// this one no longer gives.
    #[error("written by skycell {written}, this is {}: regenerate it (scripts/reproduce)", crate::VERSION)]
    Stale {
        /// The version it records.
        written: String,
    },
    /// A value the block needs is not in it.
    #[error("no {0}")]
    Missing(String),
    /// The value at a path is not a number.
    #[error("`{0}` is not a number")]
    NotNumber(String),
    /// The block's kind is not one skycell renders.
    #[error(
        "unknown kind `{0}` (compare, channels, suite-summary, leaderboard, paper, bench, step-ratio, toml, file, capabilities)"
    )]
    Kind(String),
    /// A capabilities row's `number` has no `{}` for the value.
    #[error("`number` has no `{{}}` for the value")]
    NoPlaceholder,
    /// What is wrong in one artefact of a list, or in one row of a table.
    #[error("{at}: {why}")]
    In {
        /// The artefact or the row.
        at: String,
        /// What is wrong there.
        why: Box<ArtefactError>,
    },
}

impl ArtefactError {
    /// This error, said of `at`.
    pub fn at(self, at: impl Into<String>) -> Self {
        ArtefactError::In { at: at.into(), why: Box::new(self) }
    }
}

/// What gives an artefact's text from its path.
pub type Read<'a> = dyn Fn(&str) -> Result<String, ArtefactError> + 'a;

fn parse<T: DeserializeOwned>(text: &str) -> Result<T, ArtefactError> {
    serde_json::from_str(text).map_err(|e| ArtefactError::Parse { format: "JSON", why: e.to_string() })
}

/// An artefact that records the version of skycell that wrote it must record
/// this one: an older one may hold numbers the code no longer gives.
pub(super) fn fresh(version: &str) -> Result<(), ArtefactError> {
    if version == crate::VERSION { Ok(()) } else { Err(ArtefactError::Stale { written: version.to_string() }) }
}

/// The `bench` block: `skycell bench`'s JSON as a table (with a map's LoS
/// queries when measured).
fn bench_block(artefact: &str) -> Result<String, ArtefactError> {
    let v: serde_json::Value = parse(artefact)?;
    fresh(v["version"].as_str().unwrap_or("none"))?;
    let rate = v["env_steps_per_s"].as_f64().ok_or(ArtefactError::Missing("env_steps_per_s".into()))?;
    if let Some(los) = v["map_los_per_s"].as_f64() {
        return Ok(format!(
            "| `skycell bench` | threads | env-steps/s | map LoS queries/s | CPU |\n|---|---:|---:|---:|---|\n| building-map scenario, {} env-steps | {} | {} | {} | {} |\n",
            v["env_steps"],
            v["threads"],
            thousands(rate),
            thousands(los),
            v["cpu"].as_str().unwrap_or("unknown")
        ));
    }
    Ok(format!(
        "| `skycell bench` | threads | env-steps/s | CPU |\n|---|---:|---:|---|\n| paper scenario, {} env-steps | {} | {} | {} |\n",
        v["env_steps"],
        v["threads"],
        thousands(rate),
        v["cpu"].as_str().unwrap_or("unknown")
    ))
}

/// The `step-ratio` block: the step against its fading draws, and under
/// other channel models when measured.
fn step_ratio_block(artefact: &str) -> Result<String, ArtefactError> {
    let v: serde_json::Value = parse(artefact)?;
    fresh(v["version"].as_str().unwrap_or("none"))?;
    let f = |k: &str| v[k].as_f64().ok_or(ArtefactError::Missing(k.to_string()));
    // The same step under other channel models, when measured.
    let channels = match (v["uma_over_paper"].as_f64(), v["map_over_paper"].as_f64()) {
        (Some(u), Some(m)) => format!(
            "\n| the same step under `[channel] model` | step / the paper step of its round (median of {} rounds) |\n|---|---:|\n| \"3gpp-uma-av\" | {u:.3} |\n| \"map\" | {m:.3} |\n",
            v["rounds"]
        ),
        _ => String::new(),
    };
    let speeds = match (v["speeds_over_paper"].as_f64(), v["speeds_two_cells_over_paper"].as_f64()) {
        (Some(same), Some(two)) => format!(
            "\n| the same step with `[abs] speeds_mps = [0, 10, 20]` | step / the paper step of its round (median of {} rounds) |\n|---|---:|\n| the paper's flights | {same:.3} |\n| moves of two cells back and forth | {two:.3} |\n",
            v["rounds"]
        ),
        _ => String::new(),
    };
    Ok(format!(
        "| step of the paper scenario | its 480 fading draws | step / draws (median of {} rounds) | 10%-90% of the rounds | vector path | CPU |\n|---:|---:|---:|---|---|---|\n| {:.1} ns | {:.1} ns | **{:.3}** | {:.3}-{:.3} | {} | {} |\n",
        v["rounds"],
        f("step_ns")?,
        f("draws_ns")?,
        f("ratio")?,
        f("ratio_p10")?,
        f("ratio_p90")?,
        v["simd"].as_str().unwrap_or("unknown"),
        v["cpu"].as_str().unwrap_or("unknown")
    ) + &channels
        + &speeds)
}

/// The block of `kind` from an artefact's text.
pub fn render(kind: &str, path: &str, artefact: &str) -> Result<String, ArtefactError> {
    match kind {
        "compare" => {
            let c: Comparison = parse(artefact)?;
            fresh(&c.version)?;
            Ok(compare::markdown(&c))
        }
        "suite-summary" => {
            let s: SuiteStudy = parse(artefact)?;
            fresh(if s.version.is_empty() { "unrecorded" } else { &s.version })?;
            let machine = if s.cpu.is_empty() { "an unrecorded CPU".to_string() } else { s.cpu.clone() };
            Ok(format!(
                "{}\n(\"train s\": one run's training time, {} runs at once on {machine}.)\n",
                suite::summary_markdown(&s),
                s.threads
            ))
        }
        "paper" => {
            let s: Summary = parse(artefact)?;
            fresh(&s.version)?;
            Ok(paper_lines(&s))
        }
        "bench" => bench_block(artefact),
        "step-ratio" => step_ratio_block(artefact),
        "channels" => {
            let cs: Vec<Comparison> = parse(artefact)?;
            for c in &cs {
                fresh(&c.version)?;
            }
            compare::channels_markdown(&cs)
        }
        "leaderboard" => {
            let studies: Vec<SuiteStudy> = if path.contains(',') { parse(artefact)? } else { vec![parse(artefact)?] };
            let named = path
                .split(',')
                .map(|p| {
                    std::path::Path::new(p)
                        .parent()
                        .and_then(|d| d.file_name())
                        .map_or(p.to_string(), |n| n.to_string_lossy().into_owned())
                })
                .zip(studies)
                .map(|(n, s)| fresh(if s.version.is_empty() { "unrecorded" } else { &s.version }).map(|_| (n, s)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(crate::experiments::leaderboard::markdown(&named))
        }
        "toml" => Ok(format!("```toml\n{artefact}```\n")),
        "file" => Ok(artefact.to_string()),
        other => Err(ArtefactError::Kind(other.to_string())),
    }
}

/// A rate rounded to the thousand, with thousands separators: 612,000.
fn thousands(x: f64) -> String {
    let k = (x / 1000.0).round() as u64;
    let (hi, lo) = (k / 1000, k % 1000);
    if hi > 0 { format!("{hi},{lo:03},000") } else { format!("{lo},000") }
}

/// The evaluation of a training as the README quotes it.
fn paper_lines(s: &Summary) -> String {
    let (e, d) = (&s.eval, &s.baselines.direct);
    format!(
        "| policy | avg sum-rate (bit/s/Hz) | 95% CI | flights | arrival | collisions |\n|---|---:|---:|---:|---:|---:|\n\
         | greedy policy after {} episodes | {:.3} | ± {:.3} | {} | {:.0}% | {} |\n\
         | direct flight | {:.3} | ± {:.3} | {} | {:.0}% | {} |\n",
        s.train.episodes,
        e.avg_sum_rate.mean,
        e.avg_sum_rate.ci95,
        e.flights,
        100.0 * e.arrival_rate,
        e.collisions,
        d.avg_sum_rate.mean,
        d.avg_sum_rate.ci95,
        d.flights,
        100.0 * d.arrival_rate,
        d.collisions,
    )
}

/// One generated block of a page.
struct Block {
    /// 1-based line of the opening marker.
    line: usize,
    kind: String,
    path: String,
    /// Byte range of the block's body (after the opening marker's line,
    /// before the closing marker).
    body: std::ops::Range<usize>,
}

fn blocks(page: &str) -> Result<Vec<Block>, DocsError> {
    let mut out = Vec::new();
    let mut offset = 0;
    let mut open: Option<(usize, String, String, usize)> = None;
    for (i, line) in page.split_inclusive('\n').enumerate() {
        let trimmed = line.trim_end();
        if let Some(rest) = trimmed.strip_prefix(BEGIN) {
            if open.is_some() {
                return Err(DocsError::Marker { line: i + 1, why: "a block opens inside another".into() });
            }
            let spec = rest
                .strip_suffix("-->")
                .ok_or_else(|| DocsError::Marker { line: i + 1, why: "the marker does not end with `-->`".into() })?;
            let mut words = spec.split_whitespace();
            let (Some(kind), Some(path), None) = (words.next(), words.next(), words.next()) else {
                return Err(DocsError::Marker { line: i + 1, why: "expected `<!-- generated: KIND PATH -->`".into() });
            };
            open = Some((i + 1, kind.to_string(), path.to_string(), offset + line.len()));
        } else if trimmed == END {
            let (line_no, kind, path, start) = open
                .take()
                .ok_or_else(|| DocsError::Marker { line: i + 1, why: "a block closes that never opened".into() })?;
            out.push(Block { line: line_no, kind, path, body: start..offset });
        }
        offset += line.len();
    }
    match open {
        Some((line, ..)) => Err(DocsError::Marker { line, why: "the block is never closed".into() }),
        None => Ok(out),
    }
}

/// An artefact's text, or for a comma-separated list of them the JSON
/// array of their texts.
fn read_all(path: &str, read: &Read<'_>) -> Result<String, ArtefactError> {
    if !path.contains(',') {
        return read(path);
    }
    let texts = path.split(',').map(|p| read(p).map_err(|e| e.at(p))).collect::<Result<Vec<_>, _>>()?;
    Ok(format!("[{}]", texts.join(",")))
}

/// The page with every generated block rewritten from its artefact;
/// `read(path)` gives an artefact's text.
pub fn refresh(page: &str, read: &Read<'_>) -> Result<String, DocsError> {
    let mut out = String::with_capacity(page.len());
    let mut last = 0;
    for b in blocks(page)? {
        let art = |why: ArtefactError| DocsError::Artefact { line: b.line, path: b.path.clone(), why };
        let body = if b.kind == "capabilities" {
            let spec = read(&b.path).map_err(art)?;
            super::capabilities::table(&spec, read).map_err(art)?
        } else {
            let text = read_all(&b.path, read).map_err(art)?;
            render(&b.kind, &b.path, &text).map_err(art)?
        };
        out.push_str(&page[last..b.body.start]);
        out.push_str(&body);
        if !body.is_empty() && !body.ends_with('\n') {
            out.push('\n');
        }
        last = b.body.end;
    }
    out.push_str(&page[last..]);
    Ok(out)
}

/// Every block of the page equals what its artefact gives, and every
/// artefact is fresh. The first disagreement, else the artefacts quoted.
pub fn check(page: &str, read: &Read<'_>) -> Result<Vec<String>, DocsError> {
    let fresh_page = refresh(page, read)?;
    let quoted = blocks(page)?;
    if fresh_page != page {
        let now = blocks(&fresh_page)?;
        let differs = quoted
            .iter()
            .zip(&now)
            .find(|(a, b)| page[a.body.clone()] != fresh_page[b.body.clone()])
            .map_or(&quoted[0], |(a, _)| a);
        return Err(DocsError::Differs { line: differs.line, kind: differs.kind.clone(), path: differs.path.clone() });
    }
    Ok(quoted.into_iter().flat_map(|b| b.path.split(',').map(str::to_string).collect::<Vec<_>>()).collect())
}

/// The tables an artefact's JSON renders to, by file name: `compare.json`
/// gives `compare.md` and `compare.csv`, `suite.json` gives `suite.md`,
/// `suite.csv` and `suite-summary.csv` (what `compare` and `study --suite`
/// write beside it, from the same record); other files none.
pub fn artefact_tables(file_name: &str, json: &str) -> Result<Vec<(&'static str, Vec<u8>)>, ArtefactError> {
    match file_name {
        "compare.json" => {
            let c: Comparison = parse(json)?;
            Ok(vec![("compare.md", compare::markdown(&c).into_bytes()), ("compare.csv", compare::csv(&c))])
        }
        "suite.json" => {
            let s: SuiteStudy = parse(json)?;
            Ok(vec![
                ("suite.md", suite::markdown(&s).into_bytes()),
                ("suite.csv", suite::layouts_csv(&s)),
                ("suite-summary.csv", suite::summary_csv(&s)),
            ])
        }
        _ => Ok(Vec::new()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn tiny_comparison() -> String {
        let sc = crate::config::tiny().validate().unwrap();
        let planners: Vec<&dyn crate::planning::Planner> =
            ["direct", "optimum"].iter().map(|n| crate::planning::find(n).unwrap()).collect();
        serde_json::to_string(&compare::compare(&sc, &planners, 4, 4, None)).unwrap()
    }

    fn reader<'a>(files: &'a BTreeMap<&'a str, String>) -> impl Fn(&str) -> Result<String, ArtefactError> + 'a {
        move |p: &str| files.get(p).cloned().ok_or_else(|| ArtefactError::Read(format!("no such artefact {p}")))
    }

    #[test]
    fn a_channels_block_reads_every_listed_comparison_into_one_row_each() {
        let run = |model: &str| {
            let mut c = crate::config::tiny();
            c.channel.model = model.into();
            c.abs.altitudes_m = vec![60.0];
            c.gbs.height_m = 30.0;
            let sc = c.validate().unwrap();
            let planners: Vec<&dyn crate::planning::Planner> =
                ["greedy", "qlearning", "optimum"].iter().map(|n| crate::planning::find(n).unwrap()).collect();
            compare::compare(&sc, &planners, 4, 4, None)
        };
        let (a, b) = (run("al-hourani"), run("3gpp-umi-av"));
        let files = BTreeMap::from([
            ("docs/a/compare.json", serde_json::to_string(&a).unwrap()),
            ("docs/b/compare.json", serde_json::to_string(&b).unwrap()),
        ]);
        let page = "<!-- generated: channels docs/a/compare.json,docs/b/compare.json -->\n<!-- end generated -->\n";
        let fresh_page = refresh(page, &reader(&files)).unwrap();
        let rows: Vec<&str> =
            fresh_page.lines().filter(|l| l.starts_with("| al-hourani") || l.starts_with("| 3gpp")).collect();
        assert_eq!(rows.len(), 2, "{fresh_page}");
        assert!(rows[1].starts_with("| 3gpp-umi-av | "), "{}", rows[1]);
        let dp = format!("{:.3}", b.optimum.as_ref().unwrap().expected_avg_sum_rate);
        assert!(rows[1].contains(&dp), "{} lacks the DP value {dp}", rows[1]);
        assert_eq!(
            check(&fresh_page, &reader(&files)).unwrap(),
            vec!["docs/a/compare.json".to_string(), "docs/b/compare.json".to_string()]
        );
        let files = BTreeMap::from([("docs/a/compare.json", serde_json::to_string(&a).unwrap())]);
        let err = refresh(page, &reader(&files)).unwrap_err().to_string();
        assert!(err.contains("docs/b/compare.json"), "{err}");
    }

    #[test]
    fn a_block_is_rewritten_from_its_artefact_and_a_hand_edit_or_a_stale_artefact_is_refused() {
        let json = tiny_comparison();
        let files = BTreeMap::from([("docs/x/compare.json", json.clone())]);
        let read = reader(&files);
        let page =
            "# Page\n\ntext\n<!-- generated: compare docs/x/compare.json -->\nold\n<!-- end generated -->\nafter\n";
        let fresh_page = refresh(page, &read).unwrap();
        let table = compare::markdown(&serde_json::from_str(&json).unwrap());
        assert_eq!(
            fresh_page,
            format!(
                "# Page\n\ntext\n<!-- generated: compare docs/x/compare.json -->\n{table}<!-- end generated -->\nafter\n"
            )
        );
        assert_eq!(check(&fresh_page, &read).unwrap(), vec!["docs/x/compare.json".to_string()]);
        assert_eq!(refresh(&fresh_page, &read).unwrap(), fresh_page, "refresh is idempotent");
        // One number edited by hand.
        let edited = fresh_page.replacen("| direct | ", "| direct | 1", 1);
        assert_ne!(edited, fresh_page);
        match check(&edited, &read) {
            Err(DocsError::Differs { line: 4, kind, path }) => {
                assert_eq!((kind.as_str(), path.as_str()), ("compare", "docs/x/compare.json"))
            }
            other => panic!("{other:?}"),
        }
        // The artefact written by another version.
        let stale = json.replacen(&format!("\"version\":\"{}\"", crate::VERSION), "\"version\":\"0.0.1\"", 1);
        assert_ne!(stale, json);
        let files = BTreeMap::from([("docs/x/compare.json", stale)]);
        let err = check(&fresh_page, &reader(&files)).unwrap_err().to_string();
        assert!(err.contains("line 4") && err.contains("0.0.1") && err.contains("regenerate"), "{err}");
        // A missing artefact, an unknown kind, an unclosed block.
        let err = check(&fresh_page, &reader(&BTreeMap::new())).unwrap_err().to_string();
        assert!(err.contains("no such artefact"), "{err}");
        let err =
            refresh("<!-- generated: table docs/x/compare.json -->\n<!-- end generated -->\n", &read).unwrap_err();
        assert!(err.to_string().contains("unknown kind `table`"), "{err}");
        let err = refresh("<!-- generated: compare docs/x/compare.json -->\n", &read).unwrap_err();
        assert_eq!(err, DocsError::Marker { line: 1, why: "the block is never closed".into() });
    }

    #[test]
    fn the_compare_block_names_the_reference_and_its_certified_range() {
        let json = tiny_comparison();
        let line = render("compare", "docs/x/compare.json", &json).unwrap();
        let c: Comparison = serde_json::from_str(&json).unwrap();
        let o = c.optimum.unwrap();
        assert!(line.contains("proven optimum"), "{line}");
        assert!(line.contains(&format!("{:.3}", o.expected_avg_sum_rate)), "{line}");
        assert!(line.contains(&format!("{:.3}", o.upper_bound.unwrap())), "{line}");
    }
}
