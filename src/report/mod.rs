//! `vlnbound report`: a run's analyses as Markdown, CSV, JSON and the paper's figures
//! (SVG and PNG). Every file is written atomically (temporary file, then rename), so an
//! interrupted report never leaves half a file.

mod chart;
mod csv;
mod expect;
mod figures;
mod markdown;
mod sweeps;
mod tables;
mod verdicts;

use std::path::{Path, PathBuf};

use vlnbound_io::{write_atomic, write_json_atomic};

pub use chart::{Chart, Pt, Series, Style};
pub use csv::{arms_csv, buckets_csv, curves_csv, scenes_csv};
pub use expect::expect_block;
pub use figures::figures;
pub use markdown::markdown;
pub use sweeps::{gap_csv, sweep_figures, sweeps_csv};
pub use tables::{paper_tables, table};

use crate::HarnessError;
use crate::analysis::Analysis;
use crate::run::RunDir;

/// The files a report wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    /// The report directory.
    pub dir: PathBuf,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

/// Writes the report of run directory `run` into `<run>/report` (or `out`).
pub fn write_report(run: &Path, out: Option<&Path>) -> Result<ReportFiles, HarnessError> {
    let rd = RunDir { dir: run.to_path_buf() };
    let manifest = rd.read_manifest()?;
    let summary = rd.summary();
    let bytes = std::fs::read(&summary).map_err(|e| HarnessError::RunDir {
        path: run.to_path_buf(),
        message: format!("no summary.json ({e}); is the run finished? (`vlnbound run --resume` finishes it)"),
    })?;
    let mut analysis: Analysis = serde_json::from_slice(&bytes)
        .map_err(|e| HarnessError::RunDir { path: summary.clone(), message: e.to_string() })?;
    fill_planners(&mut analysis, &manifest.experiment);
    let dir = out.map_or_else(|| run.join("report"), Path::to_path_buf);
    std::fs::create_dir_all(&dir).map_err(|e| HarnessError::write(&dir, e))?;
    // A report killed between create and rename left temporaries; those of dead processes go.
    let stale = vlnbound_io::atomic::remove_temporaries_of_dead_processes(&dir)?;
    if stale > 0 {
        tracing::info!(files = stale, "removed temporary files of an interrupted report");
    }
    let mut files = Vec::new();
    let mut figs: Vec<(String, Chart)> = figures(&analysis).into_iter().map(|(s, c)| (s.to_string(), c)).collect();
    figs.extend(sweep_figures(&analysis));
    for (stem, chart) in &figs {
        files.extend(save_atomic(chart, &dir.join(stem))?);
    }
    let fig_names: Vec<&str> = figs.iter().map(|f| f.0.as_str()).collect();
    let text: [(&str, String); 10] = [
        ("expect.md", expect_block(&analysis)),
        ("README.md", markdown(&analysis, &manifest, &fig_names)),
        ("arms.csv", arms_csv(&analysis)),
        ("scenes.csv", scenes_csv(&analysis)),
        ("curves.csv", curves_csv(&analysis)),
        ("buckets.csv", buckets_csv(&analysis)),
        ("sweeps.csv", sweeps_csv(&analysis)),
        ("gap.csv", gap_csv(&analysis)),
        ("pairs.csv", verdicts::pairs_csv(&analysis)),
        ("worlds.csv", verdicts::worlds_csv(&analysis)),
    ];
    for (name, body) in text {
        let p = dir.join(name);
        write_atomic(&p, body.as_bytes())
            .map_err(|e| HarnessError::RunDir { path: p.clone(), message: e.to_string() })?;
        files.push(p);
    }
    let p = dir.join("report.json");
    write_json_atomic(&p, &analysis).map_err(|e| HarnessError::RunDir { path: p.clone(), message: e.to_string() })?;
    files.push(p);
    Ok(ReportFiles { dir, files })
}

/// Fills in the planner labels a summary written before they were recorded lacks, from the
/// run's resolved experiment (what the arms ran).
fn fill_planners(a: &mut Analysis, exp: &crate::config::Experiment) {
    let labels = crate::analysis::planner::arm_planner_labels(exp);
    let label_of = |pick: &dyn Fn(&crate::config::ArmSpec) -> bool| {
        exp.arms.iter().zip(&labels).find(|(s, _)| pick(s)).map(|(_, l)| l.clone()).unwrap_or_default()
    };
    for arm in a.arms.iter_mut().filter(|x| x.planner_label.is_empty()) {
        arm.planner_label = label_of(&|s| s.name == arm.name);
    }
    for c in a.retention.iter_mut().chain(a.drift.iter_mut()).filter(|c| c.planner.is_empty()) {
        c.planner = label_of(&|s| s.base == c.base);
    }
}

/// Renders a chart to temporary files beside `stem`, then renames them into place.
fn save_atomic(chart: &Chart, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    let name = stem.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = stem.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = crate::plot::save(chart, &tmp).map_err(|e| HarnessError::Other(e.to_string()))?;
    let mut out = Vec::new();
    for w in written {
        let ext = w.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
        let target = stem.with_extension(ext);
        std::fs::rename(&w, &target).map_err(|e| HarnessError::write(&target, e))?;
        out.push(target);
    }
    Ok(out)
}
