//! A proptest fuzzer over the glTF loader and scene validation, and the replay of the fuzz
//! corpus (`fuzz/corpus/gltf_load`, shared with the cargo-fuzz target in `fuzz/`).
//!
//! Valid seeds (`seeds.rs`, and the Cornell box of `assets/cornell_spheres`) are mutated in
//! their JSON (troublesome numbers, missing keys, wrong types, cyclic children, huge counts
//! and offsets, wrong component types, missing or escaping buffers) and in their bytes (bit
//! flips, truncation, insertions). Every input must load and validate, or be refused with an
//! error naming the file (`bidir::scene::fuzz_oracle`), within a bounded time.
//!
//! `cargo test --release --test fuzz` runs a bounded number of cases (BIDIR_FUZZ_CASES,
//! default 4000); `BIDIR_FUZZ_SECONDS=600 cargo test --release --test fuzz -- --ignored`
//! keeps fuzzing for that long.

mod mutate;
mod regressions;
mod seeds;

use bidir::scene::fuzz_oracle::{Outcome, check_input};
use mutate::{Mutation, apply, mutation};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// No single input may take longer (release build). A hang aborts the run after it.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// The seeds: (name, bytes); the Cornell box reads its external buffer through [`resolve`].
fn all_seeds() -> &'static [(String, Vec<u8>)] {
    static SEEDS: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut s = seeds::seeds();
        let cornell = root().join("assets/cornell_spheres/scene.gltf");
        s.push(("cornell.gltf".into(), std::fs::read(cornell).unwrap()));
        s
    })
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// External URIs: the Cornell box's buffer; everything else is missing.
fn resolve(uri: &str) -> Option<Vec<u8>> {
    static BIN: OnceLock<Vec<u8>> = OnceLock::new();
    (uri == "cornell_spheres.bin").then(|| {
        BIN.get_or_init(|| {
            std::fs::read(root().join("assets/cornell_spheres/cornell_spheres.bin")).unwrap()
        })
        .clone()
    })
}

/// The case being checked, for the watchdog: when it started, and its bytes.
static CURRENT: Mutex<Option<(Instant, String, Vec<u8>)>> = Mutex::new(None);

/// Starts (once) a thread that aborts the process when one case runs past [`CASE_LIMIT`],
/// after saving it to target/fuzz-hang.bin: a hang must fail the run, not stall it.
fn watchdog() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::thread::spawn(|| {
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let cur = CURRENT.lock().unwrap_or_else(|e| e.into_inner());
                if let Some((t, name, bytes)) = cur.as_ref()
                    && t.elapsed() > CASE_LIMIT
                {
                    let out = root().join("target/fuzz-hang.bin");
                    let _ = std::fs::write(&out, bytes);
                    eprintln!(
                        "fuzz case {name} ran {:?}; saved to {}",
                        t.elapsed(),
                        out.display()
                    );
                    std::process::abort();
                }
            }
        });
    });
}

/// Checks one input under the watchdog, and that it finished in time.
fn check_timed(name: &str, bytes: &[u8]) -> Outcome {
    watchdog();
    *CURRENT.lock().unwrap_or_else(|e| e.into_inner()) =
        Some((Instant::now(), name.to_string(), bytes.to_vec()));
    let t = Instant::now();
    let outcome = check_input(name, bytes, &resolve);
    *CURRENT.lock().unwrap_or_else(|e| e.into_inner()) = None;
    assert!(t.elapsed() < CASE_LIMIT, "{name} took {:?}", t.elapsed());
    outcome
}

fn case() -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    (
        0..all_seeds().len(),
        prop::collection::vec(mutation(), 1..5),
    )
}

/// Runs the runner's cases; returns how many loaded and how many were refused.
fn run_cases(runner: &mut TestRunner) -> (u32, u32) {
    let (loaded, refused) = (Cell::new(0), Cell::new(0));
    let result = runner.run(&case(), |(seed, muts)| {
        let (name, bytes) = &all_seeds()[seed];
        let input = apply(bytes, &muts);
        match check_timed(name, &input) {
            Outcome::Loaded(_) => loaded.set(loaded.get() + 1),
            Outcome::Refused(_) => refused.set(refused.get() + 1),
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    (loaded.get(), refused.get())
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

#[test]
fn mutated_scenes_load_or_fail_cleanly() {
    let cases = std::env::var("BIDIR_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4000);
    let t = Instant::now();
    let mut runner = TestRunner::new(config(cases));
    let (loaded, refused) = run_cases(&mut runner);
    println!(
        "{cases} cases in {:.1} s: {loaded} loaded and validated, {refused} refused",
        t.elapsed().as_secs_f64()
    );
    // Both outcomes must be common, or the mutations test only one side.
    assert!(
        loaded > cases / 20 && refused > cases / 4,
        "{loaded} loaded, {refused} refused"
    );
}

/// Fuzzes for BIDIR_FUZZ_SECONDS (default 60), a fresh random seed per round.
#[test]
#[ignore = "long: run with BIDIR_FUZZ_SECONDS=N cargo test --release --test fuzz -- --ignored"]
fn fuzz_for_a_while() {
    let secs: u64 = std::env::var("BIDIR_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let t = Instant::now();
    let (mut total, mut loaded) = (0u64, 0u64);
    while t.elapsed().as_secs() < secs {
        let mut runner = TestRunner::new(Config {
            rng_seed: proptest::test_runner::RngSeed::Random,
            ..config(500)
        });
        let (l, r) = run_cases(&mut runner);
        total += u64::from(l + r);
        loaded += u64::from(l);
    }
    println!(
        "{total} cases in {:.0} s ({loaded} loaded), no failure",
        t.elapsed().as_secs_f64()
    );
}

/// Every file of the corpus (seeds, and inputs cargo-fuzz found interesting) loads or fails
/// cleanly, in time.
#[test]
fn the_fuzz_corpus_replays_cleanly() {
    let dir = root().join("fuzz/corpus/gltf_load");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 5, "the corpus is missing: {}", dir.display());
    let (mut loaded, mut refused) = (0, 0);
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        match check_timed(&name, &std::fs::read(f).unwrap()) {
            Outcome::Loaded(_) => loaded += 1,
            Outcome::Refused(_) => refused += 1,
        }
    }
    println!(
        "corpus: {} files, {loaded} loaded, {refused} refused",
        files.len()
    );
    assert!(loaded > 0);
}

/// The seeds in the corpus are the ones this test builds (rewrite them with
/// BIDIR_WRITE_SEEDS=1 after changing `seeds.rs`).
#[test]
fn the_corpus_holds_the_seeds() {
    let dir = root().join("fuzz/corpus/gltf_load");
    for (name, bytes) in seeds::seeds() {
        let path = dir.join(format!("seed_{name}"));
        if std::env::var_os("BIDIR_WRITE_SEEDS").is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &bytes).unwrap();
        }
        let on_disk = std::fs::read(&path).unwrap_or_default();
        assert!(on_disk == bytes, "{} differs from seeds.rs", path.display());
        let outcome = check_timed(&name, &bytes);
        assert!(matches!(outcome, Outcome::Loaded(_)), "{name}: {outcome:?}");
    }
}
