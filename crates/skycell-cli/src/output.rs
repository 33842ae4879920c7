//! Files: every output is written to a temporary file and renamed, so a crash
//! never leaves a half-written file.

use std::fs;
use std::io::Write;
use std::path::Path;

use anyhow::Context;

/// Writes `bytes` to `path` atomically (temporary file in the same folder,
/// fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically from `fill`, which writes into a buffered
/// writer (no copy of the content in memory): a temporary file in the same
/// folder, fsync, rename, so a crash never leaves a half-written file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let name = path.file_name().and_then(|s| s.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    {
        let f = fs::File::create(&tmp).with_context(|| format!("cannot write {}", tmp.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        fill(&mut w).with_context(|| format!("cannot write {}", tmp.display()))?;
        let f =
            w.into_inner().map_err(|e| e.into_error()).with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
    }
    fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// Writes a figure as `<stem>.svg` and `<stem>.png` in `dir`.
pub fn write_figure(dir: &Path, stem: &str, fig: &skycell::report::figures::Figure) -> anyhow::Result<()> {
    write_atomic(&dir.join(format!("{stem}.svg")), fig.svg.as_bytes())?;
    if fig.style == skycell::report::figures::Style::Paper {
        write_atomic(&dir.join(format!("{stem}.pdf")), &crate::paper::pdf(&fig.svg)?)?;
        return write_atomic(&dir.join(format!("{stem}.png")), &crate::paper::png(&fig.svg)?);
    }
    write_atomic(&dir.join(format!("{stem}.png")), &fig.png)
}

/// Pretty JSON with a final newline.
pub fn json_bytes<T: serde::Serialize>(v: &T) -> Vec<u8> {
    let mut b = serde_json::to_vec_pretty(v).expect("records serialise");
    b.push(b'\n');
    b
}

/// replay.json, replay.html, and flight.gif (the learner's flight if there is
/// one, else the first) with flight-<method>.gif for the others.
pub(crate) fn write_replay(
    sc: &skycell::scenario::Scenario,
    r: &skycell::report::replay::Replay,
    out: &Path,
    side: u32,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(&out.join("replay.json"), &json_bytes(r))?;
    write_atomic(&out.join("replay.html"), skycell::report::replay::html(r).as_bytes())?;
    let learner = skycell::planning::name_of(skycell::planning::Role::Learner);
    let main = r.runs.iter().position(|x| x.method == learner).unwrap_or(0);
    for (i, run) in r.runs.iter().enumerate() {
        let bytes = skycell::report::figures::gif(sc, run, side, 8).map_err(|e| anyhow::anyhow!("gif: {e}"))?;
        let name = if i == main { "flight.gif".to_string() } else { format!("flight-{}.gif", run.method) };
        write_atomic(&out.join(name), &bytes)?;
    }
    Ok(())
}
