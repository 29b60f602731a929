//! `cargo xtask reproduce [--out DIR] [--check]`: every worked example of the
//! dissertation (3.4.2, 3.5.3, 3.6.2, 3.7.2, 4.4.3, 4.5.3, 5.3.2, 5.4.2) planned by
//! `chaplygin-planners`, integrated by `chaplygin-integrator`, and drawn by the plot
//! module of `chaplygin-cli`:
//!
//! - `DIR/figures/fig-C-K.svg` and `.png`: the dissertation's Figure C.K, same content
//!   and axes (position, direction vectors, controls against time, the path); paths on
//!   a curved surface in 3D over a wire-frame of the surface; `DIR/figures/ex-*.{svg,png}`:
//!   the path of the examples for which the thesis shows none;
//! - `DIR/examples.md`: the table of the examples (controls computed, values printed in
//!   the thesis, terminal errors, errata exercised) and one section per example with
//!   its figures.
//!
//! `DIR` is `docs/` by default. Every number written comes from the run; the output is
//! deterministic (no timestamps, fixed formatting), so `--check` regenerates into a
//! temporary folder and fails if any file under `docs/` differs.

mod examples;

use anyhow::{Context, Result, anyhow, bail};
use chaplygin_cli::plot::{self, Figure};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

use examples::FigureSpec;

/// The workspace root (the parent of `xtask/`).
fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map_or_else(|| manifest.to_path_buf(), Path::to_path_buf)
}

/// `cargo xtask reproduce [--out DIR] [--check]`.
pub(crate) fn command(raw: &[String]) -> Result<()> {
    let mut out = None;
    let mut check_only = false;
    let mut args = raw.iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--check" => check_only = true,
            "--out" => {
                let dir = args.next().ok_or_else(|| anyhow!("--out needs a folder"))?;
                out = Some(PathBuf::from(dir));
            }
            other => bail!(
                "reproduce: unknown argument `{other}` (usage: cargo xtask reproduce [--out DIR] [--check])"
            ),
        }
    }
    let docs = out.unwrap_or_else(|| workspace_root().join("docs"));
    if check_only {
        let report = check(&docs)?;
        eprintln!("{report}");
        Ok(())
    } else {
        let files = generate()?;
        write_all(&docs, &files)?;
        eprintln!("wrote {} files under {}", files.len(), docs.display());
        Ok(())
    }
}

/// One generated file: its path relative to the docs folder, and its bytes.
pub(crate) struct File {
    pub(crate) path: String,
    pub(crate) bytes: Vec<u8>,
}

/// Every file: the figures (SVG and PNG) and `examples.md`.
pub(crate) fn generate() -> Result<Vec<File>> {
    let examples = examples::all()?;
    let figures: Vec<(&FigureSpec, &Figure)> = examples
        .iter()
        .flat_map(|e| e.figures.iter().map(|f| (f, &f.figure)))
        .collect();
    let mut files: Vec<File> = figures
        .par_iter()
        .map(|(spec, figure)| -> Result<Vec<File>> {
            let svg = plot::render_svg(figure).with_context(|| format!("figure {}", spec.stem))?;
            let png = plot::render_png(figure).with_context(|| format!("figure {}", spec.stem))?;
            Ok(vec![
                File {
                    path: format!("figures/{}.svg", spec.stem),
                    bytes: svg.into_bytes(),
                },
                File {
                    path: format!("figures/{}.png", spec.stem),
                    bytes: png,
                },
            ])
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    files.push(File {
        path: "examples.md".to_owned(),
        bytes: examples::markdown(&examples).into_bytes(),
    });
    Ok(files)
}

/// The generated figure files that `dir/figures` holds but this run does not make.
fn stale(dir: &Path, files: &[File]) -> Result<Vec<String>> {
    let figures = dir.join("figures");
    if !figures.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for entry in
        std::fs::read_dir(&figures).with_context(|| format!("reading {}", figures.display()))?
    {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let ours = name.ends_with(".svg") || name.ends_with(".png");
        if ours && !files.iter().any(|f| f.path == format!("figures/{name}")) {
            out.push(format!("figures/{name}"));
        }
    }
    out.sort();
    Ok(out)
}

fn write_all(dir: &Path, files: &[File]) -> Result<()> {
    std::fs::create_dir_all(dir.join("figures"))
        .with_context(|| format!("creating {}", dir.display()))?;
    for name in stale(dir, files)? {
        std::fs::remove_file(dir.join(&name)).with_context(|| format!("removing {name}"))?;
    }
    for f in files {
        let path = dir.join(&f.path);
        std::fs::write(&path, &f.bytes).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Regenerates into a temporary folder and compares with `docs`: `Ok` with a one-line
/// summary if every file is identical, an error listing what differs otherwise (the
/// temporary folder is then kept for inspection).
pub(crate) fn check(docs: &Path) -> Result<String> {
    let files = generate()?;
    let tmp = std::env::temp_dir().join(format!("chaplygin-reproduce-{}", std::process::id()));
    write_all(&tmp, &files)?;
    let mut differ = Vec::new();
    for f in &files {
        match std::fs::read(docs.join(&f.path)) {
            Ok(bytes) if bytes == f.bytes => {}
            Ok(_) => differ.push(format!("{} differs", f.path)),
            Err(_) => differ.push(format!("{} is missing", f.path)),
        }
    }
    for name in stale(docs, &files)? {
        differ.push(format!("{name} is not generated any more"));
    }
    if differ.is_empty() {
        std::fs::remove_dir_all(&tmp).ok();
        Ok(format!(
            "{}: all {} generated files are current",
            docs.display(),
            files.len()
        ))
    } else {
        bail!(
            "{} of {} files under {} are out of date (regenerated into {}); run `cargo xtask reproduce` and commit:\n  {}",
            differ.len(),
            files.len(),
            docs.display(),
            tmp.display(),
            differ.join("\n  ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checked-in figures and `docs/examples.md` are what the code produces now.
    #[test]
    fn checked_in_docs_are_current() -> Result<()> {
        check(&workspace_root().join("docs")).map(|_| ())
    }

    /// Two runs give the same bytes (no timestamps, no unordered iteration).
    #[test]
    fn output_is_deterministic() -> Result<()> {
        let a = examples::all()?;
        let b = examples::all()?;
        assert_eq!(examples::markdown(&a), examples::markdown(&b));
        let (fa, fb) = (&a[6].figures[0].figure, &b[6].figures[0].figure);
        assert_eq!(plot::render_svg(fa)?, plot::render_svg(fb)?);
        assert_eq!(plot::render_png(fa)?, plot::render_png(fb)?);
        Ok(())
    }

    /// Every example reaches its goal and every thesis figure is there.
    #[test]
    fn every_example_and_figure() -> Result<()> {
        let examples = examples::all()?;
        let ids: Vec<&str> = examples.iter().map(|e| e.id).collect();
        assert_eq!(
            ids,
            [
                "3.4.2", "3.5.3", "3.6.2", "3.7.2", "4.4.3", "4.5.3", "5.3.2", "5.4.2"
            ]
        );
        let thesis: Vec<&str> = examples
            .iter()
            .flat_map(|e| e.figures.iter())
            .filter_map(|f| f.number)
            .collect();
        let expected = [
            "3.2", "3.3", "3.4", "3.5", "3.6", "3.7", "3.9", "3.10", "3.11", "3.12", "3.13",
            "3.14", "3.15", "3.16", "4.4", "4.5", "4.6", "4.8", "4.9", "4.10", "5.4", "5.5", "5.6",
            "5.8", "5.9", "5.10", "5.11",
        ];
        let mut sorted = thesis.clone();
        sorted.sort_by(|a, b| {
            let key = |s: &str| {
                let (c, k) = s.split_once('.').unwrap_or((s, "0"));
                (c.parse::<u32>().unwrap_or(0), k.parse::<u32>().unwrap_or(0))
            };
            key(a).cmp(&key(b))
        });
        assert_eq!(sorted, expected);
        for e in &examples {
            // The planners' own goal tolerance (1e-9): every example must meet it.
            assert!(
                e.error < 1e-9 && e.dop853_error < 1e-9,
                "{}: {} / {}",
                e.id,
                e.error,
                e.dop853_error
            );
        }
        Ok(())
    }
}
