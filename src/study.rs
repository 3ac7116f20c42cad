//! `talus study`: what accuracy costs in time. A scene runs once per value of the varied
//! parameters (`--vary PATH=v1,v2,...`, applied like `--set`; several `--vary` lists of one
//! length vary together, value k of each in run k), each run is measured against the scene's
//! reference (src/reference.rs), and the table of error against wall time is written as CSV,
//! Markdown and a log-log PNG, with each run's probe files in a folder of its own.

use crate::export::csv_field;
use crate::reference::{Measure, run_and_measure};
use crate::runner::{Output, Runner};
use crate::scene::Scene;
use crate::simulation::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One `--vary`: a scene path and its values, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    pub path: String,
    pub values: Vec<String>,
}

impl Variation {
    /// Parses `PATH=v1,v2,...`; commas inside brackets, braces or parentheses belong to a
    /// value (`blocks.0.max=[0.1, 0.2],[0.2, 0.2]`).
    pub fn parse(arg: &str) -> Result<Variation, String> {
        let Some((path, list)) = arg.split_once('=') else {
            return Err(format!("--vary {arg}: expected PATH=v1,v2,..."));
        };
        let (mut values, mut depth, mut current) = (Vec::new(), 0i32, String::new());
        for c in list.chars() {
            match c {
                '[' | '{' | '(' => depth += 1,
                ']' | '}' | ')' => depth -= 1,
                ',' if depth == 0 => {
                    values.push(std::mem::take(&mut current).trim().to_string());
                    continue;
                }
                _ => {}
            }
            current.push(c);
        }
        values.push(current.trim().to_string());
        if values.iter().any(String::is_empty) || path.trim().is_empty() {
            return Err(format!(
                "--vary {arg}: expected PATH=v1,v2,... with no empty value"
            ));
        }
        Ok(Variation {
            path: path.trim().to_string(),
            values,
        })
    }
}

/// One run of a study.
#[derive(Clone, Debug)]
pub struct StudyRun {
    /// The varied values, as `PATH=VALUE` overrides.
    pub overrides: Vec<String>,
    pub particles: usize,
    pub steps: u64,
    /// Wall time of the stepping (s), set-up excluded.
    pub wall_seconds: f64,
    /// The errors against the reference, the primary first.
    pub measures: Vec<Measure>,
}

impl StudyRun {
    /// The run's name in the plot: its value of the first `--vary`, after the last part of
    /// the path, a number to four significant digits (`particle_spacing=0.001933`, not the
    /// override's `particle_spacing=0.0019333333333333333`).
    pub fn label(&self) -> String {
        let Some(first) = self.overrides.first() else {
            return String::new();
        };
        let (path, value) = first.split_once('=').unwrap_or(("", first));
        let name = path.rsplit('.').next().unwrap_or(path);
        let value = match value.parse::<f64>() {
            // Rounded through the exponent form, then printed in the shortest form.
            Ok(v) if v.is_finite() => format!("{v:.3e}").parse::<f64>().unwrap_or(v).to_string(),
            _ => value.to_string(),
        };
        format!("{name}={value}")
    }
}

/// Runs `scene` (read from `scene_path`, with `overrides` applied first) once per value of
/// the `variations`, each with a [`Runner`]; `progress` hears of each run's start and end.
/// With `runs_dir`, run k writes its probes' files (the profiles behind its measures) into
/// `runs_dir/run_k`.
pub fn run_study(
    scene: &Scene,
    scene_path: &Path,
    overrides: &[String],
    variations: &[Variation],
    runs_dir: Option<&Path>,
    mut progress: impl FnMut(&str),
) -> Result<Vec<StudyRun>, String> {
    let Some(count) = variations.first().map(|v| v.values.len()) else {
        return Err("a study needs at least one --vary".into());
    };
    if let Some(v) = variations.iter().find(|v| v.values.len() != count) {
        return Err(format!(
            "--vary {} has {} values and --vary {} has {count}: varied together, they need as many",
            v.path,
            v.values.len(),
            variations[0].path
        ));
    }
    let mut runs = Vec::with_capacity(count);
    for k in 0..count {
        let varied: Vec<String> = variations
            .iter()
            .map(|v| format!("{}={}", v.path, v.values[k]))
            .collect();
        let all: Vec<String> = overrides.iter().chain(&varied).cloned().collect();
        let scene = scene.with_overrides(&all)?;
        let mut sim = Simulation::new(&scene)
            .map_err(|e| format!("{}: {}: {}", varied.join(" "), e.field, e.message))?;
        let (material, wall, ghost) = sim.particle_counts();
        progress(&format!(
            "run {}/{count}: {} ({} particles) ...",
            k + 1,
            varied.join(" "),
            material + wall + ghost
        ));
        let run_dir = runs_dir.map(|dir| dir.join(format!("run_{}", k + 1)));
        let runner = Runner::new(&scene).writing(run_dir.as_deref().map_or(Output::Nothing, Output::Probes));
        let (summary, measures) = run_and_measure(&runner, scene_path, &mut sim)
            .map_err(|e| format!("{}: {e}", varied.join(" ")))?;
        let run = StudyRun {
            overrides: varied,
            particles: material + wall + ghost,
            steps: sim.clock().step,
            wall_seconds: summary.wall_seconds,
            measures,
        };
        progress(&format!(
            "run {}/{count}: {} steps in {:.1} s, {} = {:.4}",
            k + 1,
            run.steps,
            run.wall_seconds,
            run.measures[0].name,
            run.measures[0].value
        ));
        runs.push(run);
    }
    Ok(runs)
}

/// The study as CSV: one line per run, the varied values, counts, wall time and every measure.
pub fn csv(runs: &[StudyRun]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let mut out = String::new();
    for o in &first.overrides {
        let _ = write!(
            out,
            "{},",
            csv_field(o.split_once('=').map_or(o.as_str(), |(p, _)| p))
        );
    }
    out += "particles,steps,wall_time_s";
    for m in &first.measures {
        let _ = write!(out, ",{}", csv_field(&m.name.replace(' ', "_")));
    }
    out.push('\n');
    for run in runs {
        for o in &run.overrides {
            let _ = write!(out, "{},", csv_field(o.split_once('=').map_or("", |(_, v)| v)));
        }
        let _ = write!(out, "{},{},{:.3}", run.particles, run.steps, run.wall_seconds);
        for m in &run.measures {
            let _ = write!(out, ",{:.6e}", m.value);
        }
        out.push('\n');
    }
    out
}

/// The study as a Markdown table, with what each run cost and bought against the one before.
pub fn markdown(scene_name: &str, runs: &[StudyRun]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let mut out = format!("# Study of {scene_name}\n\n| run | particles | steps | wall time (s) |");
    for m in &first.measures {
        let _ = write!(out, " {} |", m.name);
    }
    out += " time / previous | error / previous |\n|---|---|---|---|";
    out += &"---|".repeat(first.measures.len() + 2);
    out.push('\n');
    for (k, run) in runs.iter().enumerate() {
        let _ = write!(
            out,
            "| {} | {} | {} | {:.1} |",
            run.overrides.join(" "),
            run.particles,
            run.steps,
            run.wall_seconds
        );
        for m in &run.measures {
            let _ = write!(out, " {:.4} |", m.value);
        }
        match k.checked_sub(1).map(|p| &runs[p]) {
            Some(previous) => {
                let _ = write!(
                    out,
                    " {:.2} | {:.2} |",
                    run.wall_seconds / previous.wall_seconds,
                    run.measures[0].value.abs() / previous.measures[0].value.abs()
                );
            }
            None => out += " | |",
        }
        out.push('\n');
    }
    out
}

/// Writes study.csv, study.md and study.png into `dir`; returns their paths.
pub fn write(scene_name: &str, runs: &[StudyRun], dir: &Path) -> Result<Vec<PathBuf>, String> {
    let write_text = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok::<_, String>(path)
    };
    let mut paths = vec![
        write_text("study.csv", csv(runs))?,
        write_text("study.md", markdown(scene_name, runs))?,
    ];
    if let Some(first) = runs.first() {
        let png = dir.join("study.png");
        let points: Vec<(f64, f64, String)> = runs
            .iter()
            .map(|run| (run.wall_seconds, run.measures[0].value.abs(), run.label()))
            .collect();
        crate::plot::error_against_time(
            &png,
            &format!("{scene_name}: {} against wall time", first.measures[0].name),
            first.measures[0].name,
            &points,
        )?;
        paths.push(png);
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(overrides: &[&str]) -> StudyRun {
        StudyRun {
            overrides: overrides.iter().map(|o| o.to_string()).collect(),
            particles: 0,
            steps: 0,
            wall_seconds: 0.0,
            measures: Vec::new(),
        }
    }

    #[test]
    fn labels_name_the_last_part_of_the_path_and_round_numbers_to_four_digits() {
        let label = |overrides: &[&str]| run(overrides).label();
        assert_eq!(
            label(&["particle_spacing=0.0019333333333333333", "domain.max.0=0.03"]),
            "particle_spacing=0.001933"
        );
        assert_eq!(label(&["probes.0.station=0.029"]), "station=0.029");
        assert_eq!(label(&["solver.courant=0.25"]), "courant=0.25");
        assert_eq!(label(&["solver.viscous_term=Explicit"]), "viscous_term=Explicit");
        assert_eq!(
            label(&[r#"solver.viscous_term={"Implicit":{}}"#]),
            r#"viscous_term={"Implicit":{}}"#
        );
        assert_eq!(label(&[]), "");
    }
}
