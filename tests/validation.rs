//! The quick tier of `talus validate` (src/validation/): every case that has coarse
//! resolutions runs against its reference, and each band holds, but for the bands listed in
//! `NOT_MET`, which the coarse runs do not meet today. A listed band that starts to hold fails
//! the test too, so that the list only shrinks.

use std::sync::OnceLock;
use talus::validation::{self, Options, Run, Tier, report};

/// Bands the quick tier does not meet (case, metric), each with its value when listed:
/// the granular fronts run on, the coarse column's spacing is 3.75 grains (its deposit's
/// depth by volume comes in steps of 1.9 d, so a front one particle deep is short of 2 d),
/// and the coarse water column has not come to rest.
const NOT_MET: &[(&str, &str)] = &[
    // +4.53 % and -22.5 %.
    ("staron_a0.5", "profile RMS / H_inf"),
    ("staron_a0.5", "runout where 2 d deep"),
    // +26.3 %.
    ("gerris_a2", "runout where 1 d deep"),
    // 0.0055.
    ("hydrostatic", "largest speed / sqrt(g H) at the end"),
    // +5.24 %, -17.9 %, -17.9 %.
    ("thesis_column", "surface RMS / H_0 at 0.129 s"),
    ("thesis_column", "front where 2 d deep at 0.621 s"),
    ("thesis_column", "front where 2 d deep at 0.798 s"),
];

fn options(overrides: &[&str]) -> Options {
    Options {
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        workers: 2,
        threads: 1,
    }
}

/// The quick tier's runs, made once for the tests that read them.
fn quick() -> &'static [Run] {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let cases = validation::select(&[]).unwrap();
        validation::run(&cases, Tier::Quick, &options(&[]), &|line| println!("{line}"))
    })
}

/// (case, metric) of every band a run does not meet.
fn not_met(runs: &[Run]) -> Vec<(&'static str, String)> {
    let mut failing = Vec::new();
    for run in runs {
        let measured = run
            .measured
            .as_ref()
            .unwrap_or_else(|e| panic!("{}: {e}", run.case));
        for metric in measured.metrics.iter().filter(|m| m.passes() == Some(false)) {
            failing.push((run.case, metric.name.clone()));
        }
    }
    failing
}

#[test]
fn the_quick_tier_meets_its_bands_but_the_listed_ones() {
    let runs = quick();
    assert!(runs.len() >= 4, "the quick tier runs {} cases", runs.len());
    for run in runs {
        let measured = run.measured.as_ref().unwrap();
        println!("{} at {}: {:?}", run.case, run.resolution, measured.metrics);
    }
    let failing = not_met(runs);
    let unexpected: Vec<_> = (failing.iter())
        .filter(|(case, metric)| !NOT_MET.contains(&(case, metric.as_str())))
        .collect();
    assert!(unexpected.is_empty(), "bands not met: {unexpected:?}");
    let now_met: Vec<_> = (NOT_MET.iter())
        .filter(|(case, metric)| !failing.iter().any(|f| f.0 == *case && f.1 == *metric))
        .collect();
    assert!(
        now_met.is_empty(),
        "bands met now, to take off NOT_MET: {now_met:?}"
    );
}

#[test]
fn the_report_shows_every_case_with_its_plots_and_table() {
    let runs = quick();
    let dir = std::env::temp_dir().join(format!("talus-validation-{}", std::process::id()));
    let path = dir.join("report.md");
    let cases = validation::select(&[]).unwrap();
    let header = report::Header {
        command: "talus validate --quick".into(),
        tier: Tier::Quick,
        wall_time: 1.0,
        workers: 2,
        threads: 1,
    };
    let written = report::write(&path, &cases, runs, &header).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    for run in runs {
        assert!(
            text.contains(&format!("## {}:", run.case)),
            "{} has no section",
            run.case
        );
        let overlay = dir.join("report").join(format!("{}_0.png", run.case));
        assert!(written.contains(&overlay), "{} has no overlay plot", run.case);
    }
    assert!(
        text.contains("| **fail** |"),
        "the report marks the failing bands"
    );
    let csv = std::fs::read_to_string(dir.join("report/results.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    let metrics: usize = runs
        .iter()
        .map(|r| r.measured.as_ref().unwrap().metrics.len())
        .sum();
    assert_eq!(rows, metrics, "results.csv has a row per metric");
    // Metric names hold commas ("layer pressure, worst"): each row must still have the
    // header's fields, read as RFC 4180 reads them.
    let fields = |line: &str| {
        1 + line
            .split('"')
            .step_by(2)
            .map(|s| s.matches(',').count())
            .sum::<usize>()
    };
    let header = fields(csv.lines().next().unwrap());
    for line in csv.lines().skip(1) {
        assert_eq!(
            fields(line),
            header,
            "results.csv row of {} fields: {line}",
            fields(line)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The bands can fail: the glass beads' static friction 10 % above Jop et al.'s (mu_s 0.42005
/// instead of 0.38186) leaves a band unmet that the beads' own meets. On the cheapest case,
/// the a = 0.5 column (3-4 s), measured: the front where the deposit is 1 d deep -19.5 %
/// against -6.0 %, past its 10 % band (on the a = 2 column, 38 s: H_inf +3.50 % against
/// +0.47 %, past its 3 % band).
#[test]
fn a_friction_ten_percent_off_fails_a_band_the_true_one_meets() {
    let cases = validation::select(&["staron_a0.5".into()]).unwrap();
    let off = validation::run(
        &cases,
        Tier::Quick,
        &options(&["material.rheology.mu_s=0.42005"]),
        &|_| {},
    );
    let true_friction: Vec<Run> = quick()
        .iter()
        .filter(|r| r.case == "staron_a0.5")
        .cloned()
        .collect();
    let (off, true_friction) = (not_met(&off), not_met(&true_friction));
    println!("mu_s 0.42005: {off:?}; mu_s 0.38186: {true_friction:?}");
    assert!(
        off.iter().any(|band| !true_friction.contains(band)),
        "every band the beads' friction meets holds at mu_s 0.42005 too"
    );
}
