//! `talus check` and `talus bench`: what a scene builds and schedules, what each system reads
//! and writes, and what its steps cost on this machine.

use super::{Failure, build, emit, read_overridden, use_threads};
use crate::schedule::Resources;
use std::path::Path;
use std::time::Instant;

pub fn check(path: &Path, set: &[String]) -> Result<(), Failure> {
    let (path, text, scene) = read_overridden(Some(path), set)?;
    let mut out = Vec::new();
    let mut sim = build(&path, &text, &scene)?;
    let (material, wall, ghost) = sim.particle_counts();
    let p = sim.parameters().clone();
    out.push(format!("scene {}: {}", scene.name, path.display()));
    out.push(format!(
        "particles: {material} material, {wall} wall, {ghost} ghost"
    ));
    out.push(format!(
        "DL = {} m, r_e = {} m, n0 = {:.6}, lambda = {:.6e} m^2 ({:.4} DL^2)",
        p.lattice.dl,
        p.lattice.re,
        p.lattice.n0,
        p.lattice.lambda,
        p.lattice.lambda / (p.lattice.dl * p.lattice.dl)
    ));
    out.push(format!(
        "c0 = {:.3} m/s, rho = {} kg/m^3",
        p.sound_speed, p.density
    ));
    out.extend(sim.take_warnings());
    // Time a few steps to estimate the run.
    let started = Instant::now();
    let probe_steps = 20;
    for _ in 0..probe_steps {
        sim.step().map_err(Failure::Other)?;
    }
    let per_step = started.elapsed().as_secs_f64() / probe_steps as f64;
    out.push("schedule:".to_string());
    for access in sim.data_access() {
        out.push(format!("  {:?}: {}", access.stage, access.system));
        out.push(format!("    reads: {}", listed(&access.reads)));
        out.push(format!("    writes: {}", listed(&access.writes)));
    }
    let clock = sim.clock();
    out.push(format!("dt = {:.3e} s, limited by {}", clock.dt, clock.limit));
    let steps = scene.steps_at(clock.dt);
    out.push(format!(
        "estimate: about {steps:.0} steps, {:.0} s of wall time at {:.2} ms a step (on this machine, now)",
        steps * per_step,
        per_step * 1e3
    ));
    emit(&(out.join("\n") + "\n"));
    Ok(())
}

/// Resources as `talus check` lists them.
fn listed(resources: &Resources) -> String {
    match resources {
        Resources::All => "everything (the whole world, exclusively)".to_string(),
        Resources::Named(names) if names.is_empty() => "nothing".to_string(),
        Resources::Named(names) => names.join(", "),
    }
}

pub fn bench(particles: usize, threads: Option<usize>, steps: usize) -> Result<(), Failure> {
    if particles < 100 || steps == 0 {
        return Err(Failure::Other(format!(
            "--particles must be >= 100 and --steps >= 1, got {particles} and {steps}"
        )));
    }
    use_threads(threads)?;
    let report = crate::bench::run(particles, steps).map_err(Failure::Other)?;
    emit(&report.to_string());
    Ok(())
}
