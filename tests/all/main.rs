//! The integration tests: one test binary (`cargo test --release --test all`), one module per subject,
//! so the library (and polars) is linked once rather than once per file. A test's full name is
//! `MODULE::TEST`, e.g. `cargo test --release --test all fuzz_inputs::` runs the fuzzer's kinds only.
//!
//! The modules share one process and run in parallel threads: none sets environment variables or the
//! working directory in-process (child processes get theirs through `Command`), and the no-allocation
//! tests count per thread (`common::alloc_count`).

mod common;

#[global_allocator]
static GLOBAL: common::alloc_count::Counting = common::alloc_count::Counting;

mod bench_plan;
mod cli_check;
mod cli_compare;
mod cli_controllers;
mod cli_report;
mod cli_run;
mod cli_shards;
mod cli_simulate;
mod cli_simulate_resets;
mod crash_safety;
mod energy_swingup;
mod entries_import;
mod external_protocol;
mod external_protocol2;
mod external_python_lqr;
mod external_python_sac_lqr;
mod external_resets;
mod file_graph;
mod fuzz_inputs;
mod fuzz_regressions;
mod golden_plant;
mod hardware;
mod icra2025_scenario;
mod lqr;
mod margins;
mod module_graph;
mod policy_no_alloc;
mod policy_sb3;
mod python_client;
mod reset_schedule;
mod rl_benchmark_eval;
mod rl_training;
mod sac_lqr;
mod sac_lqr_shipped;
mod score_intervals;
mod score_published;
mod seeds;
mod sim_episode;
mod sim_imperfections;
mod sim_no_alloc;
mod sim_passive_joint;
mod sim_resets;
mod site;
mod slurm;
mod tvlqr;
mod v3_failures;
mod v3_pipeline;
