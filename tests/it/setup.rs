//! The set-up script's libclang detection (`scripts/deps.sh`), against fake library trees: it
//! must find what bindgen loads and nothing else, or a fresh machine's first build fails
//! half-way (or, worse, CI passes on a machine where libclang was installed by hand).

use super::common::root;
use std::path::Path;
use std::process::Command;

/// Runs `deps.sh check-libclang --root <tree>`; whether it found one, and what it printed.
fn detect(tree: &Path) -> (bool, String) {
    let o = Command::new("bash")
        .arg(root().join("scripts/deps.sh"))
        .args(["check-libclang", "--root"])
        .arg(tree)
        // The real system's settings must not leak into a fake tree's verdict.
        .env_remove("LIBCLANG_PATH")
        .output()
        .expect("bash runs the set-up script");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

fn tree(files: &[&str]) -> tempfile::TempDir {
    let t = tempfile::tempdir().unwrap();
    for f in files {
        let p = t.path().join(f.trim_start_matches('/'));
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, b"").unwrap();
    }
    t
}

#[test]
fn only_libclang_cpp_is_reported_missing() {
    // The image's own state: LLVM 14 with the C++ library only.
    let t = tree(&[
        "/usr/lib/llvm-14/lib/libclang-cpp.so.14",
        "/usr/lib/x86_64-linux-gnu/libclang-cpp.so.14",
        "/usr/lib/llvm-14/lib/libLLVM-14.so",
    ]);
    let (found, out) = detect(t.path());
    assert!(!found, "libclang-cpp is not libclang: {out}");
    assert!(out.contains("missing"), "{out}");
    let (found, _) = detect(tree(&[]).path());
    assert!(!found, "an empty tree has no libclang");
}

#[test]
fn the_names_bindgen_loads_are_found() {
    for lib in [
        "/usr/lib/llvm-14/lib/libclang.so.1",
        "/usr/lib/x86_64-linux-gnu/libclang-14.so.1",
        "/usr/lib/llvm-14/lib/libclang.so",
        "/usr/lib/x86_64-linux-gnu/libclang-14.so",
        "/usr/local/lib/libclang.so.18.1",
        "/usr/local/llvm-17/lib/libclang.so",
    ] {
        let t = tree(&["/usr/lib/llvm-14/lib/libclang-cpp.so.14", lib]);
        let (found, out) = detect(t.path());
        assert!(found, "{lib} must be found: {out}");
        assert!(out.contains(lib.rsplit('/').next().unwrap()), "{out}");
    }
}

#[test]
fn the_makefile_installs_through_the_script() {
    let mk = std::fs::read_to_string(root().join("Makefile")).unwrap();
    assert!(mk.contains("scripts/deps.sh install"), "deps target");
    assert!(
        !mk.contains("sh.rustup.rs"),
        "no rustup download: the image ships cargo"
    );
}

#[test]
fn the_book_shows_the_slurm_scripts_the_slurm_test_submits() {
    let readme = std::fs::read_to_string(super::common::root().join("docs/src/sweeps.md")).unwrap();
    for (tag, file) in [
        ("slurm-array", "scripts/slurm/sweep_array.sh"),
        ("slurm-merge", "scripts/slurm/sweep_merge.sh"),
    ] {
        let begin = format!("<!-- {tag}:begin -->\n```sh\n");
        let end = format!("```\n<!-- {tag}:end -->");
        let a = readme
            .find(&begin)
            .unwrap_or_else(|| panic!("docs/src/sweeps.md: no {tag} block"))
            + begin.len();
        let b = a + readme[a..].find(&end).unwrap();
        let script = std::fs::read_to_string(super::common::root().join(file)).unwrap();
        assert_eq!(
            &readme[a..b],
            script,
            "docs/src/sweeps.md's {tag} block is not {file}"
        );
    }
    let test =
        std::fs::read_to_string(super::common::root().join("scripts/slurm_test.sh")).unwrap();
    for s in [
        "scripts/slurm/sweep_array.sh",
        "--dependency=afterok:\"$ARRAY\" scripts/slurm/sweep_merge.sh",
    ] {
        assert!(test.contains(s), "the Slurm test does not submit {s}");
    }
}
