//! `dpbench merge SHARD_DIR... --out DIR`: checks that the shard folders are shards 1..N of one plan
//! with one fingerprint (and that the scenario's files still have it), then writes what `dpbench run`
//! writes: runs, traces and timings in plan order, scores and the report. Nothing is written to the
//! output folder before every check has passed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use polars::prelude::*;

use dpbench::bench::fingerprint::Fingerprint;
use dpbench::bench::shard::{check_coverage, ShardManifest};
use dpbench::bench::{expand, filter, Only, Scenario};
use dpbench::report::read_parquet;

use dpbench::job::{output_dirs, write_scores_and_report, write_tables, Tables};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// The shard folders written by `dpbench run --shard K/N` (every K of one N, any order).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Write results and report into this folder instead of results/<scenario>/ and report/<scenario>/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Load this scenario file instead of the one named in the shards' shard.toml.
    #[arg(long)]
    scenario: Option<PathBuf>,
}

/// One shard's tables, read and checked.
struct ShardTables {
    runs: DataFrame,
    traces: DataFrame,
    timings: DataFrame,
}

fn read_shard(dir: &Path, m: &ShardManifest, plan_seeds: &[u64]) -> anyhow::Result<ShardTables> {
    let read = |name: &str| -> anyhow::Result<DataFrame> {
        let path = dir.join(name);
        anyhow::ensure!(path.is_file(), "shard {}: missing {name}", dir.display());
        read_parquet(&path).with_context(|| format!("shard {}", dir.display()))
    };
    let (runs, traces, timings) = (read("runs.parquet")?, read("traces.parquet")?, read("timings.parquet")?);
    let indices = m.shard().indices(m.plan_len);
    for (name, df) in [("runs.parquet", &runs), ("timings.parquet", &timings)] {
        anyhow::ensure!(
            df.height() == indices.len(),
            "shard {}: {name} has {} rows, expected the shard's {} runs",
            dir.display(),
            df.height(),
            indices.len()
        );
    }
    let seeds = runs
        .column("seed")
        .and_then(|c| c.u64().cloned())
        .map_err(|e| anyhow::anyhow!("shard {}: runs.parquet: {e}", dir.display()))?;
    for (pos, &i) in indices.iter().enumerate() {
        anyhow::ensure!(
            seeds.get(pos) == Some(plan_seeds[i]),
            "shard {}: runs.parquet row {pos} is not plan run {i} (seed differs)",
            dir.display()
        );
    }
    Ok(ShardTables { runs, traces, timings })
}

/// The rows of `frames` (shard k's frame at `k − 1`) in plan order: plan index i is row `i / N` of
/// shard `i mod N + 1`.
fn interleave(frames: &[&DataFrame], plan_len: usize) -> anyhow::Result<DataFrame> {
    let n = frames.len();
    let mut all = frames[0].clone();
    let mut offsets = vec![0usize];
    for f in &frames[1..] {
        offsets.push(all.height());
        all.vstack_mut(f)?;
    }
    let idx: Vec<IdxSize> = (0..plan_len).map(|i| (offsets[i % n] + i / n) as IdxSize).collect();
    let mut out = all.take(&IdxCa::from_vec("idx".into(), idx))?;
    out.rechunk_mut();
    Ok(out)
}

/// The rows of `df` whose `robot` and `controller` are the given ones (one contiguous block).
fn trace_rows(df: &DataFrame, robot: &str, controller: &str) -> anyhow::Result<Option<DataFrame>> {
    let robots = df.column("robot")?.str()?;
    let controllers = df.column("controller")?.str()?;
    let hit = |i: usize| robots.get(i) == Some(robot) && controllers.get(i) == Some(controller);
    let Some(first) = (0..df.height()).find(|&i| hit(i)) else { return Ok(None) };
    let len = (first..df.height()).take_while(|&i| hit(i)).count();
    let mut block = df.slice(first as i64, len);
    block.rechunk_mut();
    Ok(Some(block))
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let mut manifests = Vec::new();
    for dir in &a.shards {
        manifests.push((dir.clone(), ShardManifest::read(dir)?));
    }
    let shards = check_coverage(manifests)?;
    let first = &shards[0].1;
    let scenario_path = a.scenario.clone().unwrap_or_else(|| PathBuf::from(&first.scenario));
    let scenario = Scenario::load(&scenario_path)
        .with_context(|| format!("merge: loading the scenario of the shards ({})", scenario_path.display()))?;
    let only: Vec<Only> = first
        .only
        .iter()
        .map(|o| o.parse::<Only>().map_err(|e| anyhow::anyhow!("shard {}: only: {e}", shards[0].0.display())))
        .collect::<anyhow::Result<_>>()?;
    let plan = filter(expand(&scenario), &scenario, &only);
    let now = Fingerprint::of(&scenario, &plan, &only)?;
    let changed = first.fingerprint.differences(&now);
    anyhow::ensure!(
        changed.is_empty(),
        "merge: the files differ from those the shards ran with ({}): {}",
        scenario_path.display(),
        changed.join("; ")
    );
    let seeds: Vec<u64> = plan.iter().map(|r| r.seed).collect();
    let tables: Vec<ShardTables> =
        shards.iter().map(|(dir, m)| read_shard(dir, m, &seeds)).collect::<anyhow::Result<_>>()?;
    let runs = interleave(&tables.iter().map(|t| &t.runs).collect::<Vec<_>>(), plan.len())?;
    let timings = interleave(&tables.iter().map(|t| &t.timings).collect::<Vec<_>>(), plan.len())?;
    let n = shards.len();
    let mut traces: Option<DataFrame> = None;
    for (i, spec) in plan.iter().enumerate().filter(|(_, r)| r.keeps_trace()) {
        let entry = &scenario.robots[spec.robot];
        let (robot, controller) = (entry.robot.name(), entry.controllers[spec.controller].name.as_str());
        let block = trace_rows(&tables[i % n].traces, robot, controller)?.with_context(|| {
            format!("shard {}: traces.parquet has no trace of {controller} on the {robot}", shards[i % n].0.display())
        })?;
        match traces.as_mut() {
            None => traces = Some(block),
            Some(all) => {
                all.vstack_mut(&block)?;
            }
        }
    }
    let traces = traces.unwrap_or_else(DataFrame::empty);
    let mut tables = Tables { runs, traces, timings };
    let (results, report) = output_dirs(&scenario.name, &a.out);
    super::stale::clear_dirs(&[&results, &report]);
    write_tables(&mut tables, &results)?;
    write_scores_and_report(&scenario, &tables, &results, &report)?;
    merge_logs(&shards, &results.join("logs"))?;
    let failed = tables.runs.column("failure_reason").map(|c| c.len() - c.null_count()).unwrap_or(0);
    eprintln!(
        "{}: merged {n} shards, {} runs ({failed} failed); results in {}, report in {}",
        scenario.name,
        plan.len(),
        results.display(),
        report.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The shards' submission logs, one file per name, each shard's part under a `==> shard K/N <==` line.
fn merge_logs(shards: &[(PathBuf, ShardManifest)], out: &Path) -> anyhow::Result<()> {
    let mut merged: std::collections::BTreeMap<String, Vec<u8>> = Default::default();
    for (dir, m) in shards {
        let Ok(entries) = std::fs::read_dir(dir.join("logs")) else { continue };
        let mut files: Vec<PathBuf> =
            entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect();
        files.sort();
        for f in files {
            let name = f.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
            let bytes =
                std::fs::read(&f).with_context(|| format!("shard {}: cannot read {}", dir.display(), f.display()))?;
            let text = merged.entry(name).or_default();
            text.extend(format!("==> shard {} <==\n", m.shard()).bytes());
            text.extend(bytes);
        }
    }
    for (name, bytes) in merged {
        dpbench::io::write_atomic(&out.join(name), &bytes)?;
    }
    Ok(())
}
