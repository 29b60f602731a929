//! `cargo xtask reproduce [--out DIR] [--check]`: every worked example of the
//! dissertation (3.4.2, 3.5.3, 3.6.2, 3.7.2, 4.4.3, 4.5.3, 5.3.2, 5.4.2) planned by
//! `chaplygin-planners`, integrated by `chaplygin-integrator`, and drawn by
//! `chaplygin-plot`:
//!
//! - `DIR/figures/fig-C-K.svg` and `.png`: the dissertation's Figure C.K, same content
//!   and axes (position, direction vectors, controls against time, the path); paths on
//!   a curved surface in 3D over a wire-frame of the surface; `DIR/figures/ex-*.{svg,png}`:
//!   the path of the examples for which the thesis shows none;
//! - `DIR/examples.md`: the table of the examples (controls computed, values printed in
//!   the thesis, terminal errors, errata exercised) and one section per example with
//!   its figures;
//! - beyond the thesis: Examples 3.4.2 and 5.4.2 executed rest to rest by the dynamic
//!   extensions (`DIR/figures/ex-3-4-2-rest-*`, `ex-5-4-2-rest-*`) and the ball rolling
//!   under gravity in a bowl with its energy (`ex-ball-gravity-*`), in the last section
//!   of `examples.md`.
//!
//! `DIR` is `docs/` by default. Every number written comes from the run; the output is
//! deterministic (no timestamps, fixed formatting), so `--check` regenerates into a
//! temporary folder and fails if any file under `docs/` differs.

mod dynamics;
mod examples;

use crate::progress::Progress;
use anyhow::{Context, Result, bail};
use chaplygin_plot::{self as plot, Figure};
use indicatif::ProgressBar;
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

/// Every worked example and figure of the dissertation, and examples.md.
///
/// The examples 3.4.2, 3.5.3, 3.6.2, 3.7.2, 4.4.3, 4.5.3, 5.3.2 and 5.4.2 planned,
/// integrated and drawn: DIR/figures/fig-C-K.{svg,png} (the thesis's Figure C.K, same
/// content and axes), DIR/figures/ex-*.{svg,png} (paths the thesis does not draw) and
/// DIR/examples.md (the table of the examples and one section per example); beyond the
/// thesis, 3.4.2 and 5.4.2 rest to rest by the dynamic extensions and the ball under
/// gravity (DIR/figures/ex-*-rest-*, ex-ball-gravity-*). The output is deterministic. A
/// progress bar on stderr counts the figures drawn.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The folder to write into [default: docs/ of the workspace].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write nothing: regenerate into a temporary folder and fail if any file under DIR
    /// differs, is missing or is not generated any more.
    #[arg(long)]
    check: bool,
}

/// `cargo xtask reproduce`.
pub(crate) fn run(args: &Args, progress: Progress) -> Result<()> {
    let docs = args
        .out
        .clone()
        .unwrap_or_else(|| workspace_root().join("docs"));
    let bar = progress.bar(0, "figures")?;
    if args.check {
        let report = check(&docs, &bar)?;
        eprintln!("{report}");
    } else {
        let files = generate(&bar)?;
        write_all(&docs, &files)?;
        eprintln!("wrote {} files under {}", files.len(), docs.display());
    }
    Ok(())
}

/// One generated file: its path relative to the docs folder, and its bytes.
pub(crate) struct File {
    pub(crate) path: String,
    pub(crate) bytes: Vec<u8>,
}

/// Every file: the figures (SVG and PNG) and `examples.md`; `bar` counts the figures
/// drawn.
pub(crate) fn generate(bar: &ProgressBar) -> Result<Vec<File>> {
    bar.set_message("planning and integrating the examples");
    let examples = examples::all()?;
    let dynamics = dynamics::all()?;
    let figures: Vec<(&FigureSpec, &Figure)> = examples
        .iter()
        .flat_map(|e| &e.figures)
        .chain(dynamics.iter().flat_map(|w| &w.figures))
        .map(|f| (f, &f.figure))
        .collect();
    bar.set_message(format!("{} examples; drawing figures", examples.len()));
    bar.set_length(figures.len() as u64);
    let mut files: Vec<File> = figures
        .par_iter()
        .map(|(spec, figure)| -> Result<Vec<File>> {
            let svg = plot::render_svg(figure).with_context(|| format!("figure {}", spec.stem))?;
            let png = plot::render_png(figure).with_context(|| format!("figure {}", spec.stem))?;
            bar.inc(1);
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
        bytes: (examples::markdown(&examples) + &dynamics::markdown(&dynamics)).into_bytes(),
    });
    bar.finish_and_clear();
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
pub(crate) fn check(docs: &Path, bar: &ProgressBar) -> Result<String> {
    let files = generate(bar)?;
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
        check(&workspace_root().join("docs"), &ProgressBar::hidden()).map(|_| ())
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

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        use clap::Parser;
        let argv = ["xtask", "reproduce"].iter().chain(argv);
        match crate::Cli::try_parse_from(argv)?.command {
            crate::Command::Reproduce(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    /// `--out DIR` and `--check`, in either order; docs/ by default.
    #[test]
    fn options() -> Result<()> {
        let args = parse(&[])?;
        assert_eq!((args.out, args.check), (None, false));
        let args = parse(&["--check", "--out", "/tmp/x"])?;
        assert_eq!(
            (args.out, args.check),
            (Some(PathBuf::from("/tmp/x")), true)
        );
        for argv in [&["--out"][..], &["extra"], &["--chek"]] {
            assert_eq!(
                parse(argv).err().map(|e| e.exit_code()),
                Some(2),
                "{argv:?}"
            );
        }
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
