//! Build script: the build id that checkpoints carry (see
//! `src/output/checkpoint.rs`). A checkpoint resumes bit for bit only in
//! the build that wrote it, so the id hashes what decides the engine's
//! arithmetic: every source file, the locked dependency versions, the
//! compiler, the target and the profile.

use std::path::Path;

/// FNV-1a, 64 bits: stable across Rust versions (std's hasher is not).
fn fnv(hash: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *hash ^= u64::from(b);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn main() {
    let mut files = Vec::new();
    sources(Path::new("src"), &mut files);
    files.sort();
    files.push("Cargo.lock".into());
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for f in &files {
        fnv(&mut hash, f.to_string_lossy().as_bytes());
        fnv(&mut hash, &std::fs::read(f).unwrap_or_default());
    }
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("-V")
        .output()
        .map(|o| o.stdout)
        .unwrap_or_default();
    fnv(&mut hash, &version);
    for key in ["TARGET", "PROFILE", "OPT_LEVEL"] {
        fnv(&mut hash, std::env::var(key).unwrap_or_default().as_bytes());
    }
    println!("cargo:rustc-env=EDGRAN_BUILD_ID={hash:016x}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.lock");
}
