//! Build script: embeds the git commit dpbench is built from as `DPBENCH_GIT_COMMIT` (for the plan
//! fingerprint of sharded runs, docs/scale.md): the environment variable of that name if set (e.g. a
//! container build outside git), else `git rev-parse HEAD`, else `unknown`.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-env-changed=DPBENCH_GIT_COMMIT");
    let commit = match std::env::var("DPBENCH_GIT_COMMIT") {
        Ok(c) if !c.is_empty() => c,
        _ => git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into()),
    };
    // rebuild when HEAD moves (the files that name the checked-out commit)
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let Some(reference) = git(&["symbolic-ref", "-q", "HEAD"]) {
            let common = git(&["rev-parse", "--git-common-dir"]).unwrap_or(dir);
            println!("cargo:rerun-if-changed={common}/{reference}");
            println!("cargo:rerun-if-changed={common}/packed-refs");
        }
    } else {
        println!("cargo:rerun-if-changed=build.rs");
    }
    println!("cargo:rustc-env=DPBENCH_GIT_COMMIT={commit}");
}
