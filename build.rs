//! Records the commit phorce is built from as `PHORCE_GIT_COMMIT` (for the `git_commit` key
//! of the JSON outputs): the build's own `PHORCE_GIT_COMMIT` if set, else `git rev-parse
//! HEAD` when git and a repository are there; nothing otherwise (the key is then null).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
        .filter(|s| !s.is_empty())
}

fn main() {
    println!("cargo:rerun-if-env-changed=PHORCE_GIT_COMMIT");
    let commit = std::env::var("PHORCE_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
        .or_else(|| {
            // Rebuild when HEAD moves (a worktree's git dir holds its own HEAD).
            if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
                println!("cargo:rerun-if-changed={dir}/HEAD");
                if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
                    println!("cargo:rerun-if-changed={dir}/{r}");
                    if let Some(common) = git(&["rev-parse", "--git-common-dir"]) {
                        println!("cargo:rerun-if-changed={common}/{r}");
                    }
                }
            }
            git(&["rev-parse", "HEAD"])
        });
    if let Some(c) = commit {
        println!("cargo:rustc-env=PHORCE_GIT_COMMIT={c}");
    }
}
