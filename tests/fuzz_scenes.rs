//! Fuzzing of the scene loader: mutated scene files (numbers replaced by extreme values,
//! bytes cut, inserted or repeated, names swapped) must give an error or a simulation, never
//! a panic, through parsing, validation, error rendering, set-up and a first step.
//!
//! Bounded here (256 cases, a few seconds); a longer search is
//! `PROPTEST_CASES=20000 cargo test --release --test fuzz_scenes -- --nocapture`. Inputs that
//! once crashed go under `tests/fuzz_regressions/`, replayed with the bad scenes by the first
//! test.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::Config;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use talus::{Scene, Simulation};

/// The scenes mutated: every shipped one and the tests' granular gate.
const SEEDS: [&str; 5] = [
    include_str!("../scenes/dam_break_water.ron"),
    include_str!("../scenes/hydrostatic_water.ron"),
    include_str!("../scenes/chute_periodic.ron"),
    include_str!("../scenes/chute_reservoir.ron"),
    include_str!("data/granular_gate.ron"),
];

/// Values a number in a scene is replaced by.
const EXTREMES: [&str; 20] = [
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "NaN",
    "inf",
    "-inf",
    "4294967296",
    "18446744073709551616",
    "1e20",
    "1e9",
    "1",
    "2.5e-3",
    "0.5",
    "65535",
];

/// How far the inputs got: parsed and validated, built, stepped.
static REACHED: [AtomicUsize; 3] = [AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0)];

/// Loads `text` as the command line would, and builds and steps it when it is small enough to
/// stay fast. Panics only if talus does.
fn exercise(text: &str) {
    let path = Path::new("fuzzed.ron");
    let scene = match Scene::parse(path, text) {
        Ok(scene) => {
            REACHED[0].fetch_add(1, Relaxed);
            scene
        }
        Err(error) => {
            let _ = format!("{:?}", miette::Report::new(error));
            return;
        }
    };
    let (lo, hi) = (scene.domain.min, scene.domain.max);
    let lattice_points = (hi.0 - lo.0) * (hi.1 - lo.1) / scene.particle_spacing.powi(2);
    if lattice_points > 2e5 {
        return;
    }
    match Simulation::new(&scene) {
        Ok(mut sim) => {
            REACHED[1].fetch_add(1, Relaxed);
            if lattice_points < 2e4 {
                REACHED[2].fetch_add(1, Relaxed);
                for _ in 0..2 {
                    if sim.step().is_err() {
                        break;
                    }
                }
            }
        }
        Err(error) => {
            let report = Scene::field_error(path, text, &error.field, error.message);
            let _ = format!("{:?}", miette::Report::new(report));
        }
    }
}

/// One change to a scene's text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the k-th number (modulo their count) by an extreme value.
    Number(usize, &'static str),
    /// Remove `len` bytes at a fraction of the text.
    Cut(f64, usize),
    /// Insert text at a fraction of the text.
    Insert(f64, String),
    /// Repeat the line at a fraction of the text.
    RepeatLine(f64),
    /// Put the j-th word in place of the i-th.
    SwapWord(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), proptest::sample::select(&EXTREMES[..])).prop_map(|(k, v)| Mutation::Number(k, v)),
        1 => (0.0..1.0, 1usize..12).prop_map(|(at, len)| Mutation::Cut(at, len)),
        1 => (0.0..1.0, "[(),:\\[\\]\"a-z0-9. \\n-]{1,6}").prop_map(|(at, s)| Mutation::Insert(at, s)),
        1 => (0.0..1.0).prop_map(Mutation::RepeatLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapWord(i, j)),
    ]
}

/// Byte offset at fraction `at` of `text`, on a char boundary.
fn offset(text: &str, at: f64) -> usize {
    let mut i = ((text.len() as f64) * at) as usize;
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Spans of the maximal runs of bytes matching `is_part`, starting where `starts` holds.
fn spans(text: &str, starts: impl Fn(u8) -> bool, is_part: impl Fn(u8) -> bool) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if starts(bytes[i]) && (i == 0 || !is_part(bytes[i - 1])) {
            let start = i;
            while i < bytes.len() && is_part(bytes[i]) {
                i += 1;
            }
            found.push((start, i));
        } else {
            i += 1;
        }
    }
    found
}

fn apply(text: &str, mutation: &Mutation) -> String {
    let mut text = text.to_string();
    match mutation {
        Mutation::Number(k, value) => {
            let numbers = spans(
                &text,
                |b| b.is_ascii_digit(),
                |b| b.is_ascii_digit() || b"._eE-+".contains(&b),
            );
            if let Some(&(start, end)) = numbers.get(k % numbers.len().max(1)) {
                text.replace_range(start..end, value);
            }
        }
        Mutation::Cut(at, len) => {
            let start = offset(&text, *at);
            let end = (start + len).min(text.len());
            let end = (end..=text.len())
                .find(|&e| text.is_char_boundary(e))
                .unwrap_or(text.len());
            text.replace_range(start..end, "");
        }
        Mutation::Insert(at, inserted) => text.insert_str(offset(&text, *at), inserted),
        Mutation::RepeatLine(at) => {
            let at = offset(&text, *at);
            let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
            let end = text[at..].find('\n').map_or(text.len(), |i| at + i + 1);
            let line = text[start..end].to_string();
            text.insert_str(start, &line);
        }
        Mutation::SwapWord(i, j) => {
            let words = spans(
                &text,
                |b| b.is_ascii_alphabetic(),
                |b| b.is_ascii_alphanumeric() || b == b'_',
            );
            if !words.is_empty() {
                let (target, source) = (words[i % words.len()], words[j % words.len()]);
                let word = text[source.0..source.1].to_string();
                text.replace_range(target.0..target.1, &word);
            }
        }
    }
    text
}

#[test]
fn known_hard_inputs_never_panic() {
    // The bad scenes of `scene_errors` and every input the fuzzer ever crashed on.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut replayed = 0;
    for folder in ["tests/bad_scenes", "tests/fuzz_regressions"] {
        for entry in std::fs::read_dir(root.join(folder)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "ron") {
                exercise(&String::from_utf8_lossy(&std::fs::read(&path).unwrap()));
                replayed += 1;
            }
        }
    }
    assert!(replayed >= 30, "only {replayed} inputs replayed");
}

proptest! {
    #![proptest_config(Config {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(256),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn mutated_scenes_never_panic(
        seed in 0..SEEDS.len(),
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let text = mutations.iter().fold(SEEDS[seed].to_string(), |text, m| apply(&text, m));
        exercise(&text);
    }
}

#[test]
fn the_mutants_reach_set_up_and_stepping() {
    // A fixed sample of mutants: enough of them must get past the parser to test the rest.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = (0..SEEDS.len(), proptest::collection::vec(mutation(), 1..4));
    let before: Vec<usize> = REACHED.iter().map(|r| r.load(Relaxed)).collect();
    let cases = 200;
    for _ in 0..cases {
        let (seed, mutations) = strategy.new_tree(&mut runner).unwrap().current();
        exercise(
            &mutations
                .iter()
                .fold(SEEDS[seed].to_string(), |text, m| apply(&text, m)),
        );
    }
    let reached: Vec<usize> = REACHED
        .iter()
        .zip(&before)
        .map(|(r, b)| r.load(Relaxed) - b)
        .collect();
    println!(
        "of {cases} mutants: {} parsed and validated, {} built, {} stepped",
        reached[0], reached[1], reached[2]
    );
    assert!(
        reached[0] >= cases / 5 && reached[1] >= cases / 10 && reached[2] >= cases / 20,
        "{reached:?}"
    );
}

/// The values every numeric field of a scene is set to through `--set`: zero, the smallest
/// subnormal, tiny and huge magnitudes, negative ones, u32's largest (for the counts), and
/// NaN and the infinities, which are not JSON: `--set` reads them as strings, which a number
/// field refuses.
const OVERRIDE_VALUES: [&str; 10] = [
    "0",
    "5e-324",
    "1e-300",
    "1e300",
    "-1",
    "-1e300",
    "4294967295",
    "NaN",
    "inf",
    "-inf",
];

/// A case that passes validation and set-up takes at most this many steps...
const CASE_STEPS: u64 = 5;
/// ...and starts no step after this much wall time (set-up included).
const CASE_TIME: Duration = Duration::from_secs(1);
/// A case neither refused nor past its first step (or its budget) by then hangs: the test
/// fails. Generous, as the machine may be shared.
const CASE_HANG: Duration = Duration::from_secs(20);

/// The scenes whose fields are overridden: every shipped one and the tests' granular gate.
fn override_seeds() -> Vec<(String, Scene)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(root.join("scenes"))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "ron"))
        .collect();
    paths.sort();
    paths.push(root.join("tests/data/granular_gate.ron"));
    paths
        .into_iter()
        .map(|path| {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, Scene::load(&path).unwrap())
        })
        .collect()
}

/// The `--set` paths of every number in the scene's JSON tree (the tree `--set` edits), so
/// that a field added to the schema is fuzzed without a change here. Only fields the scene
/// has: an absent option (`null`) has no number to replace.
fn numeric_paths(scene: &Scene) -> Vec<String> {
    fn walk(node: &serde_json::Value, path: &str, found: &mut Vec<String>) {
        let join = |key: &str| match path {
            "" => key.to_string(),
            _ => format!("{path}.{key}"),
        };
        match node {
            serde_json::Value::Number(_) => found.push(path.to_string()),
            serde_json::Value::Array(items) => {
                for (k, item) in items.iter().enumerate() {
                    walk(item, &join(&k.to_string()), found);
                }
            }
            serde_json::Value::Object(map) => {
                for (key, value) in map {
                    walk(value, &join(key), found);
                }
            }
            _ => {}
        }
    }
    let mut found = Vec::new();
    walk(&serde_json::to_value(scene).unwrap(), "", &mut found);
    found
}

/// How one override ended.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// `--set` or the set-up refused it.
    Refused,
    /// Built and stepped this many times (the last may have halted the run).
    Stepped(u64),
}

/// What a case's worker says: a step is done, or the case is.
enum Progress {
    Step,
    Done(Outcome),
}

/// Applies `set` to `scene` as `talus run --set` does, then builds, records into `recording`
/// and steps the result within the case's budget.
fn run_override(scene: &Scene, set: &str, recording: &Path, progress: &mpsc::Sender<Progress>) -> Outcome {
    let Ok(scene) = scene.with_overrides(&[set.to_string()]) else {
        return Outcome::Refused;
    };
    let started = Instant::now();
    let Ok(mut sim) = Simulation::new(&scene) else {
        return Outcome::Refused;
    };
    let recorder =
        talus::recording::Recorder::create(recording, &scene.name, &scene.to_ron(), sim.point_fields())
            .expect("the recording can be created");
    sim.start_recording(recorder, scene.output_interval);
    let mut steps = 0;
    while steps < CASE_STEPS && started.elapsed() < CASE_TIME {
        let halted = sim.step().is_err();
        steps += 1;
        let _ = progress.send(Progress::Step);
        if halted {
            break;
        }
    }
    sim.record_final_frame();
    let _ = sim.finish_recording();
    Outcome::Stepped(steps)
}

/// Runs one case in a worker thread; panics (failing the test) if talus panicked in it or
/// it neither was refused nor took a step within [`CASE_HANG`].
fn override_case(scene: &Scene, label: &str, set: &str, recording: &Path) -> Outcome {
    let (send, receive) = mpsc::channel();
    let worker = {
        let (scene, set, recording) = (scene.clone(), set.to_string(), recording.to_path_buf());
        std::thread::spawn(move || {
            let outcome = run_override(&scene, &set, &recording, &send);
            let _ = send.send(Progress::Done(outcome));
        })
    };
    loop {
        match receive.recv_timeout(CASE_HANG) {
            Ok(Progress::Step) => {}
            Ok(Progress::Done(outcome)) => {
                worker.join().unwrap();
                return outcome;
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                // The worker is left running: the test process ends with the failure.
                panic!("{label} --set {set}: neither refused nor stepped within {CASE_HANG:?}: a hang")
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let payload = worker.join().unwrap_err();
                let message = payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                panic!("{label} --set {set}: talus panicked: {message}")
            }
        }
    }
}

/// Wall time (s) the stepped cases of `extreme_overrides_of_every_number_are_refused_or_run`
/// may take together; `TALUS_FUZZ_BUDGET_S=3600` runs them all (some minutes on 2 cores).
fn override_budget() -> Duration {
    let seconds = std::env::var("TALUS_FUZZ_BUDGET_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(25.0);
    Duration::from_secs_f64(seconds)
}

#[test]
fn extreme_overrides_of_every_number_are_refused_or_run() {
    // Every number of every seed scene, set to each extreme value: a case is refused, or it
    // builds, records and takes steps (CASE_STEPS or CASE_TIME, whichever first) without a
    // panic and without hanging. Every case is validated (cheap); the cases that pass are
    // built and stepped in a fixed pseudo-random order until the budget is spent.
    use std::hash::{Hash, Hasher};
    let started = Instant::now();
    let recording = std::env::temp_dir().join(format!("talus-fuzz-overrides-{}.mcap", std::process::id()));
    let seeds = override_seeds();
    let mut cases = Vec::new();
    for (s, (_, scene)) in seeds.iter().enumerate() {
        for path in numeric_paths(scene) {
            for value in OVERRIDE_VALUES {
                cases.push((s, format!("{path}={value}")));
            }
        }
    }
    let key = |case: &(usize, String)| {
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        case.hash(&mut hasher);
        hasher.finish()
    };
    cases.sort_by_key(key);
    let budget = override_budget();
    let (mut refused, mut ran, mut validated, mut steps) = (0, 0, 0, 0);
    for (s, set) in &cases {
        let (label, scene) = &seeds[*s];
        if scene.with_overrides(std::slice::from_ref(set)).is_err() {
            refused += 1;
            continue;
        }
        if started.elapsed() > budget {
            // Past the budget: validated only.
            validated += 1;
            continue;
        }
        match override_case(scene, label, set, &recording) {
            Outcome::Refused => refused += 1,
            Outcome::Stepped(n) => {
                ran += 1;
                steps += n;
            }
        }
    }
    let _ = std::fs::remove_file(&recording);
    println!(
        "{} cases ({} seeds, {} values): {refused} refused, {ran} built and stepped ({steps} steps), {validated} only validated (past the {budget:?} budget), in {:.1} s",
        cases.len(),
        seeds.len(),
        OVERRIDE_VALUES.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(
        cases.len() >= 1000 && ran >= 50,
        "{} cases, {ran} run",
        cases.len()
    );
}
