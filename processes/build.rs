//! Embeds `LEGSERVO_SOURCE_ID`: a hash of the sources the stage binaries
//! are built from (every workspace crate but the root package's own `src/`,
//! the shaders, the manifests and `Cargo.lock`). Each stage sends it in its
//! heartbeat and the supervisor, which links this crate too, refuses a stage
//! built from other sources (a stale binary left by a partial build).

use std::path::{Path, PathBuf};

fn main() {
    let crate_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = crate_dir.parent().unwrap_or(&crate_dir).to_path_buf();
    let mut inputs: Vec<PathBuf> = vec![root.join("Cargo.toml"), root.join("Cargo.lock")];
    let mut dirs: Vec<PathBuf> =
        std::fs::read_dir(&root).map(|entries| entries.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    dirs.sort();
    for dir in dirs.into_iter().filter(|d| d.is_dir()) {
        let is_crate = dir.join("Cargo.toml").is_file() && dir != root;
        if is_crate || dir.file_name().is_some_and(|n| n == "shaders") {
            println!("cargo:rerun-if-changed={}", dir.display());
            collect(&dir, &mut inputs);
        }
    }
    for file in &inputs[..2] {
        println!("cargo:rerun-if-changed={}", file.display());
    }
    inputs[2..].sort();
    // FNV-1a over each file's path (relative to the root) and contents
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for file in &inputs {
        eat(file.strip_prefix(&root).unwrap_or(file).to_string_lossy().as_bytes());
        eat(&[0]);
        eat(&std::fs::read(file).unwrap_or_default());
        eat(&[0]);
    }
    println!("cargo:rustc-env=LEGSERVO_SOURCE_ID={hash:016x}");
}

/// The `.rs`, `.wgsl` and `.toml` files under `dir` (build outputs aside).
fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for path in entries.flatten().map(|e| e.path()) {
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                collect(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs" || e == "wgsl" || e == "toml") {
            out.push(path);
        }
    }
}
