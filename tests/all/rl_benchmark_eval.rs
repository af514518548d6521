//! The training's benchmark estimate (`[eval.benchmark]`, docs/training.md, "Selection by the benchmark"):
//! it is the benchmark's own score of the same runs (`dpbench run` of the scenario under the estimate's
//! noise seeds gives the same numbers, bit for bit), bad tables are one error line naming file and key,
//! and a training selecting by it still resumes bit-identically.

use std::path::{Path, PathBuf};

use crate::common;

use common::dpbench_command as dpbench;
use common::{fixture, models, ok, root, tempdir};
use dpbench::bench::seeds::seed_list;

const SCENARIO: &str = "scenarios/sac_estimate_small.toml";

/// The shipped pendubot `train.toml` in `dir` with absolute paths, one nominal evaluation episode, and its
/// `[eval.benchmark]` table replaced by `extra`.
fn config(dir: &Path, extra: &str) -> PathBuf {
    let sac = root().join("controllers/pendubot/sac_lqr");
    let text = std::fs::read_to_string(sac.join("train.toml")).unwrap();
    let cut = text.find("\n[eval.benchmark]\n").expect("the shipped recipe selects by the benchmark");
    let text = text[..cut]
        .replace(
            "model = \"../../../scenarios/models/design_A.0_model_2.0_leaderboard.toml\"",
            &format!("model = {:?}", models::path(models::PENDUBOT_V1)),
        )
        .replace("controller = \"../sac_lqr.toml\"", &format!("controller = {:?}", sac.join("../sac_lqr.toml")))
        .replace("episodes = 4 ", "episodes = 1 ");
    assert!(text.contains("episodes = 1 ") && !text.contains("robust_episodes"));
    let path = dir.join("train.toml");
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

/// `dpbench train-sac --config CFG --evaluate POLICY --out OUT`.
fn evaluate(cfg: &Path, policy: &Path, out: &Path) -> std::process::Output {
    let args = ["train-sac".as_ref(), "--config".as_ref(), cfg.as_os_str(), "--evaluate".as_ref(), policy.as_os_str()];
    dpbench().args(args).arg("--out").arg(out).output().unwrap()
}

fn benchmark_table(scenario: &Path, more: &str) -> String {
    format!("[eval.benchmark]\nscenario = {scenario:?}\n{more}")
}

/// `key = value` of a TOML table as f64.
fn num(t: &toml::Value, key: &str) -> f64 {
    t[key].as_float().unwrap_or_else(|| panic!("`{key}` in {t}"))
}

#[test]
fn the_estimate_is_the_benchmarks_score_of_the_same_runs() {
    let tmp = tempdir();
    let scenario = fixture(SCENARIO);
    let cfg = config(tmp.path(), &benchmark_table(&scenario, "seeds = 2\n"));
    let policy = root().join("controllers/pendubot/sac_lqr/policy.safetensors");
    let out = tmp.path().join("eval");
    let text = ok(&evaluate(&cfg, &policy, &out));
    let got = toml::Value::Table(text.parse().unwrap());
    assert_eq!(text, std::fs::read_to_string(out.join("evaluation.toml")).unwrap());
    let estimate = &got["estimate"];
    assert!(got["cpu_time_s"].as_float().unwrap() > 0.0);

    // the benchmark: `dpbench run --seeds 2` of the same scenario with the estimate's first noise seed (the
    // training seed 1's stream `eval_benchmark` in 63 bits), scored by `dpbench run` itself
    let base = dpbench::seed::stream(1, "eval_benchmark") >> 1;
    assert!(got["evaluation"].as_str().unwrap().contains(&format!("scenario seed {base}")));
    let text = std::fs::read_to_string(&scenario).unwrap();
    assert!(text.contains("seed = 2023\n"));
    let copy = tmp.path().join("sac_estimate_small.toml");
    let root_dir = format!("\"{}/", root().display());
    std::fs::write(&copy, text.replace("seed = 2023\n", &format!("seed = {base}\n")).replace("\"../../../", &root_dir))
        .unwrap();
    let dir = tmp.path().join("run");
    let args = ["--seeds", "2", "--threads", "1", "--no-journal", "--out"];
    ok(&dpbench().arg("run").arg(&copy).args(args).arg(&dir).output().unwrap());
    let df = dpbench::report::read_parquet(&dir.join("seeds.parquet")).unwrap();
    let seed = df.column("seed").unwrap().u64().unwrap();
    let index = df.column("seed_index").unwrap().u32().unwrap();
    let keys = df.column("score").unwrap().str().unwrap();
    let values = df.column("value").unwrap().f64().unwrap();
    let seeds = seed_list(base, 2);
    let mut per_seed: Vec<Vec<(String, f64)>> = vec![Vec::new(); 2];
    for i in 0..df.height() {
        let k = index.get(i).unwrap() as usize;
        assert_eq!(seed.get(i), Some(seeds[k]));
        per_seed[k].push((keys.get(i).unwrap().to_string(), values.get(i).unwrap()));
    }
    let keys =
        ["robustness", "realai", "combined", "model", "measurement_noise", "u_noise", "u_responsiveness", "delay"];
    for key in keys {
        let of = |s: &Vec<(String, f64)>| s.iter().find(|(k, _)| k == key).map(|(_, v)| *v).unwrap();
        let (a, b) = (of(&per_seed[0]), of(&per_seed[1]));
        // the estimate is the seeds' mean as a + ((a − a) + (b − a))/2 (equal values give that value exactly)
        assert_eq!(num(estimate, key), a + (0.0 + (b - a)) / 2.0, "{key}: estimate against dpbench run ({a}, {b})");
    }
    // the default selection is the combined score; the seeds matter to the noise criteria only
    assert_eq!(num(estimate, "selection"), num(estimate, "combined"));
    let of = |i: usize, key: &str| per_seed[i].iter().find(|(k, _)| k == key).unwrap().1;
    assert!(
        ["measurement_noise", "u_noise"].iter().any(|k| of(0, k) != of(1, k)),
        "the fixture's noise levels should make the two seeds differ"
    );
    for key in ["model", "u_responsiveness", "delay", "realai"] {
        assert_eq!(of(0, key), of(1, key), "{key} does not depend on the seed");
        assert_eq!(num(estimate, key), of(0, key), "{key}: the estimate is the benchmark's, bit for bit");
    }
    // the plan's 26 runs, and its 12 noise runs at σ > 0 once more for the second seed
    assert_eq!(estimate["runs"].as_integer(), Some(26 + 12));
}

#[test]
fn a_bad_benchmark_table_is_one_line_naming_file_and_key() {
    let tmp = tempdir();
    let scenario = fixture(SCENARIO);
    let policy = root().join("controllers/pendubot/sac_lqr/policy.safetensors");
    let acrobot_only = fixture("scenarios/seeds_small.toml");
    let v3 = fixture("scenarios/shard_v3.toml");
    for (table, file, key) in [
        (benchmark_table(&tmp.path().join("missing.toml"), ""), "train.toml", "eval.benchmark.scenario"),
        (benchmark_table(&scenario, "seeds = 0\n"), "train.toml", "eval.benchmark.seeds"),
        (benchmark_table(&scenario, "select = \"best\"\n"), "train.toml", "eval.benchmark.select"),
        (benchmark_table(&scenario, "seedz = 2\n"), "train.toml", "eval.benchmark.seedz"),
        ("[eval.benchmark]\nseeds = 2\n".to_string(), "train.toml", "eval.benchmark.scenario"),
        (benchmark_table(&acrobot_only, ""), "seeds_small.toml", "robots"),
        (benchmark_table(&v3, ""), "shard_v3.toml", "criteria"),
    ] {
        let cfg = config(tmp.path(), &table);
        let out = tmp.path().join("o");
        let o = evaluate(&cfg, &policy, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{table}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(file) && err.contains(&format!("`{key}`")), "{table}: {err}");
    }
    // --evaluate with a policy of other sizes (a history policy: a wider input) names the file and the tensor
    let cfg = config(tmp.path(), &benchmark_table(&scenario, ""));
    let other = fixture("python_sac_lqr_history/policy.safetensors");
    let o = evaluate(&cfg, &other, &tmp.path().join("p"));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--evaluate") && err.contains("policy.safetensors") && err.contains("latent_pi.0"), "{err}");
}

/// A tiny training (random 16×16 actor, 3200 steps, an evaluation every 800) that selects by the benchmark
/// estimate: stopped half way and resumed, it writes the same policies and the same evaluation history.
#[test]
fn a_training_selecting_by_the_estimate_resumes_bit_identically() {
    let tmp = tempdir();
    let base = config(tmp.path(), &benchmark_table(&fixture(SCENARIO), "seeds = 2\nselect = \"robustness\"\n"));
    let text = std::fs::read_to_string(&base)
        .unwrap()
        .replace("total_steps = 14000000", "total_steps = 3200")
        .replace("eval_interval = 10000 ", "eval_interval = 50 ")
        .replace("episode_steps = 500 ", "episode_steps = 25 ")
        .replace("learning_starts = 2000", "learning_starts = 500")
        .replace("hidden = [64, 64]", "hidden = [16, 16]")
        .replace("buffer_size = 1000000", "buffer_size = 20000");
    assert!(text.contains("total_steps = 3200") && text.contains("eval_interval = 50 "));
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, &text).unwrap();
    let run = |out: &Path, extra: &[&str]| {
        ok(&dpbench()
            .args(["train-sac", "--config"])
            .arg(&cfg)
            .args(["--seed", "5"])
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap());
    };
    let (full, part) = (tmp.path().join("full"), tmp.path().join("part"));
    run(&full, &[]);
    run(&part, &["--stop-at", "1600"]);
    run(&part, &["--resume"]);
    for file in ["policy.safetensors", "last_policy.safetensors"] {
        assert!(std::fs::read(full.join(file)).unwrap() == std::fs::read(part.join(file)).unwrap(), "{file} differs");
    }
    // progress.csv: the same rows but for the wall and CPU times
    let rows = |dir: &Path| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(dir.join("progress.csv")).unwrap();
        let header: Vec<String> = text.lines().next().unwrap().split(',').map(str::to_string).collect();
        text.lines()
            .map(|l| {
                l.split(',')
                    .zip(&header)
                    .filter(|(_, h)| !["wall_s", "eval_cpu_s"].contains(&h.as_str()))
                    .map(|(c, _)| c.to_string())
                    .collect()
            })
            .collect()
    };
    let (a, b) = (rows(&full), rows(&part));
    assert_eq!(a, b);
    assert_eq!(a.len(), 1 + 4, "an evaluation every 800 steps");
    assert!(a[0].contains(&"est_robustness".to_string()) && a[0].contains(&"est_delay".to_string()), "{:?}", a[0]);
    let prov: toml::Table = std::fs::read_to_string(full.join("provenance.toml")).unwrap().parse().unwrap();
    let best = &prov["best_evaluation"]["estimate"];
    // selected by the estimated robustness: the best evaluation has the highest of the column
    let col = a[0].iter().position(|h| h == "est_robustness").unwrap();
    let highest = a[1..].iter().map(|r| r[col].parse::<f64>().unwrap()).fold(f64::MIN, f64::max);
    assert_eq!(num(best, "robustness"), highest);
    assert_eq!(num(best, "selection"), num(best, "robustness"));
    let how = prov["evaluation"].as_str().unwrap();
    // no randomised episodes (the shipped recipe has none), and the description does not mention them
    assert!(how.contains("sac_estimate_small.toml") && !how.contains("randomised episodes"), "{how}");
    let prov = toml::Value::Table(prov);
    let (eval_cpu, cpu) = (num(&prov, "evaluation_cpu_time_s"), num(&prov, "cpu_time_s"));
    assert!(eval_cpu > 0.0 && eval_cpu <= cpu, "evaluations {eval_cpu} s of {cpu} s");
}
