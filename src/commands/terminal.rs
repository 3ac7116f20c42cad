//! How a run shows itself on the command line: notes and warnings on standard error, a
//! progress bar (simulated time, dt, steps/s, ETA) on a terminal, or without one (a batch
//! job, a log file) a line at every tenth of the run; with `--profile`, the table of where
//! the time went, system by system, on standard output.

use super::emit;
use crate::runner::Observer;
use crate::simulation::Simulation;
use indicatif::{ProgressBar, ProgressStyle};
use std::time::{Duration, Instant};

/// The command line's [`Observer`].
pub struct Terminal {
    profile: bool,
    /// Set once stepping starts.
    progress: Option<Progress>,
}

/// The progress of the stepping.
struct Progress {
    bar: ProgressBar,
    end_time: f64,
    start_time: f64,
    started: Instant,
    last_draw: Instant,
    steps: u64,
    /// The next tenth of the remaining span that a line tells a log of (no terminal).
    next_line: u32,
}

impl Terminal {
    /// An observer that ends with the profile table if `profile`.
    pub fn new(profile: bool) -> Self {
        Terminal {
            profile,
            progress: None,
        }
    }
}

impl Observer for Terminal {
    fn started(&mut self, sim: &Simulation, end_time: f64) {
        let bar = ProgressBar::new((end_time * 1e3).ceil() as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} t = {msg} [{elapsed_precise} < {eta_precise}]")
                .expect("valid template"),
        );
        self.progress = Some(Progress {
            bar,
            end_time,
            start_time: sim.time(),
            started: Instant::now(),
            last_draw: Instant::now(),
            steps: 0,
            next_line: 1,
        });
    }

    fn stepped(&mut self, sim: &Simulation) {
        let Some(p) = &mut self.progress else {
            return;
        };
        p.steps += 1;
        let tenth = 0.1 * (p.end_time - p.start_time);
        if p.bar.is_hidden() && sim.time() >= p.start_time + p.next_line as f64 * tenth * (1.0 - 1e-12) {
            let elapsed = p.started.elapsed().as_secs_f64();
            let left = elapsed * (p.end_time - sim.time()) / (sim.time() - p.start_time).max(1e-300);
            eprintln!(
                "talus: t = {:.4} / {} s ({}0 %), step {}, {:.0} s elapsed, about {left:.0} s left",
                sim.time(),
                p.end_time,
                p.next_line,
                sim.clock().step,
                elapsed
            );
            p.next_line += 1;
        }
        if p.last_draw.elapsed() > Duration::from_millis(100) {
            p.last_draw = Instant::now();
            let steps_per_second = p.steps as f64 / p.started.elapsed().as_secs_f64();
            p.bar.set_position((sim.time() * 1e3) as u64);
            p.bar.set_message(format!(
                "{:.4} / {} s, dt {:.2e} s, {steps_per_second:.0} steps/s",
                sim.time(),
                p.end_time,
                sim.clock().dt
            ));
        }
    }

    fn warning(&mut self, warning: &str) {
        match &self.progress {
            // A hidden bar (no terminal) drops what it is given to print.
            Some(p) if !p.bar.is_hidden() => p.bar.println(warning),
            _ => eprintln!("{warning}"),
        }
    }

    fn stopped(&mut self) {
        if let Some(p) = &self.progress {
            p.bar.finish_and_clear();
        }
    }

    fn note(&mut self, line: &str) {
        eprintln!("talus: {line}");
    }

    fn finished(&mut self, sim: &Simulation) {
        if self.profile {
            emit(&profile_table(sim));
        }
    }
}

/// The per-system profile of a run, as an aligned table.
fn profile_table(sim: &Simulation) -> String {
    let mut table = format!(
        "{:<12} {:<28} {:>8} {:>10} {:>7} {:>12}\n",
        "stage", "system", "steps", "total s", "share", "ns/particle"
    );
    for row in sim.profile() {
        table += &format!(
            "{:<12} {:<28} {:>8} {:>10.3} {:>6.1}% {:>12.1}\n",
            format!("{:?}", row.stage),
            row.system,
            row.steps,
            row.seconds,
            100.0 * row.share,
            row.ns_per_particle_step
        );
    }
    if let Some(stats) = sim.viscous_solve_stats().filter(|s| s.solves > 0) {
        table += &format!(
            "implicit viscous solve: {} solves, {:.1} CG iterations a solve, {} unconverged\n",
            stats.solves,
            stats.total_iterations as f64 / stats.solves as f64,
            stats.unconverged
        );
    }
    table
}
