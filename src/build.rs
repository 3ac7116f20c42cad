//! Build script: names the git commit the binary is built from (`TALUS_GIT_COMMIT`, with
//! "-dirty" when tracked files differ from it, "unknown" outside a git checkout), so that
//! every recording says which code wrote it.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let output = Command::new("git").args(args).output().ok()?;
    output
        .status
        .success()
        .then(|| String::from_utf8_lossy(&output.stdout).trim().to_string())
}

fn main() {
    let commit = match git(&["rev-parse", "HEAD"]) {
        // Without optional locks git status does not rewrite the index (a refresh of its
        // stat data after an edit), which would make the next cargo command see a changed
        // index below and build talus again.
        Some(commit) => match git(&[
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
        ]) {
            Some(changes) if !changes.is_empty() => format!("{commit}-dirty"),
            _ => commit,
        },
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=TALUS_GIT_COMMIT={commit}");
    // A new commit, a checkout, a staged change or an edited source can change the answer.
    let head_ref = git(&["symbolic-ref", "-q", "HEAD"]);
    for name in ["HEAD", "index"].into_iter().chain(head_ref.as_deref()) {
        if let Some(path) = git(&["rev-parse", "--git-path", name]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    for sources in ["src", "systems", "Cargo.toml"] {
        println!("cargo:rerun-if-changed={sources}");
    }
}
