//! The scene's checks of physical and numerical ranges, run before anything is allocated;
//! each failure names the offending field's path and why.

use super::*;
use crate::systems::output::ProbeBounds;

/// The most frames a run may record (`end_time / output_interval`): a million frames of even
/// a small scene fill a disk, and the adaptive step lands on each frame, so a tiny interval
/// is also a tiny step (at 1e-300 s, a run that never left t = 0).
const MAX_FRAMES: f64 = 1e6;

/// The most time steps a scene may imply (`end_time` over the largest step it can take, see
/// [`Scene::largest_time_step`]): 1e9 steps are days at a millisecond a step, and a step
/// far below the clock's resolution never advances it.
const MAX_STEPS: f64 = 1e9;

/// The most particles a scene may ask for: what fits in memory at a generous 1 kB each.
fn particle_budget() -> usize {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<usize>().ok())
        })
        .map(|kib| kib * 1024)
        .unwrap_or(16 << 30);
    available / 1024
}

impl Scene {
    /// The reference's fields checked that need no file: a named probe that exists, lengths
    /// that are positive.
    fn validate_reference(&self) -> Result<(), (String, String)> {
        match &self.reference {
            None => Ok(()),
            Some(Reference::Bagnold { probe }) => {
                let names: Vec<String> = self
                    .probes
                    .iter()
                    .filter_map(|probe| match probe {
                        Probe::DepthProfile(d) => Some(d.name.clone()),
                        _ => None,
                    })
                    .collect();
                if names.contains(probe) {
                    Ok(())
                } else {
                    Err((
                        "reference.probe".into(),
                        format!(
                            "names no depth-profile probe of the scene: got {probe:?}, they are {names:?}"
                        ),
                    ))
                }
            }
            Some(Reference::SurgeFront {
                column_width,
                origin,
                until_z,
                ..
            }) => {
                if !(column_width.is_finite()
                    && *column_width > 0.0
                    && origin.is_finite()
                    && until_z.is_finite()
                    && *until_z > 0.0)
                {
                    Err((
                        "reference".into(),
                        "column_width and until_z must be > 0 and origin finite".into(),
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Whether a run to `end_time` can finish: at most `MAX_FRAMES` frames and `MAX_STEPS`
    /// steps at the largest step the scene can take. Checked by the scene's validation, and
    /// again for a run that `--until` takes to another end. The offending field and why.
    pub fn check_run_length(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, message: String| Err((field.to_string(), message));
        let frames = self.end_time / self.output_interval;
        if frames > MAX_FRAMES {
            return fail(
                "output_interval",
                format!(
                    "must leave at most {MAX_FRAMES:e} frames over end_time = {} s, got {:e} ({frames:.0e} frames)",
                    self.end_time, self.output_interval
                ),
            );
        }
        let (dt, limit) = self.largest_time_step();
        let steps = self.steps_at(dt);
        if steps.is_nan() || steps > MAX_STEPS {
            return match limit {
                crate::parameters::TimeStepLimit::Fixed => fail(
                    "solver.time_step",
                    format!(
                        "the run takes {steps:.3e} steps of dt = {dt:.3e} s over end_time = {} s, more than the {MAX_STEPS:e} a run may take",
                        self.end_time
                    ),
                ),
                _ => fail(
                    "end_time",
                    format!(
                        "the run takes at least {steps:.3e} steps of at most dt = {dt:.3e} s (the {limit} limit) over end_time = {} s, more than the {MAX_STEPS:e} a run may take",
                        self.end_time
                    ),
                ),
            };
        }
        Ok(())
    }

    /// Checks physical and numerical ranges. Returns the offending field's path and why.
    pub(super) fn validate(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, message: String| Err((field.to_string(), message));
        let finite_positive = |v: f64| v.is_finite() && v > 0.0;
        let dl = self.particle_spacing;
        if !finite_positive(dl) {
            return fail("particle_spacing", format!("must be > 0 m, got {dl}"));
        }
        if !(self.support_ratio.is_finite() && self.support_ratio >= 2.0 && self.support_ratio <= 8.0) {
            return fail(
                "support_ratio",
                format!("r_e / DL must lie in [2, 8], got {}", self.support_ratio),
            );
        }
        if !finite_positive(self.material.density) {
            return fail(
                "material.density",
                format!("must be > 0 kg/m^3, got {}", self.material.density),
            );
        }
        self.material.rheology.check()?;
        let (min, max) = (self.domain.min, self.domain.max);
        if ![min.0, min.1, max.0, max.1].iter().all(|v| v.is_finite()) || max.0 <= min.0 || max.1 <= min.1 {
            return fail("domain", "max must lie above and to the right of min".into());
        }
        if self.periodic_x {
            let cells = (max.0 - min.0) / dl;
            if max.0 - min.0 < 3.0 * (self.support_radius() + 0.5 * dl) {
                return fail(
                    "periodic_x",
                    "a periodic domain must be at least 3 support radii wide".into(),
                );
            }
            if (cells - cells.round()).abs() > 1e-6 || (min.0 / dl - (min.0 / dl).round()).abs() > 1e-6 {
                return fail(
                    "periodic_x",
                    "a periodic domain's x bounds must be multiples of particle_spacing".into(),
                );
            }
        }
        if let Some(x) = self.outlet
            && !(x.is_finite() && x > min.0 && x < max.0)
        {
            return fail("outlet", format!("must lie inside the domain's x range, got {x}"));
        }
        if self.periodic_x && self.outlet.is_some() {
            return fail("outlet", "a periodic domain has no open end".into());
        }
        if !finite_positive(self.gravity.magnitude) || !self.gravity.slope_deg.is_finite() {
            return fail("gravity", "magnitude must be > 0 and slope_deg finite".into());
        }
        if self.gravity.slope_deg.abs() >= 90.0 {
            return fail(
                "gravity.slope_deg",
                format!("must lie in (-90, 90), got {}", self.gravity.slope_deg),
            );
        }
        let s = &self.solver;
        if !(s.courant > 0.0 && s.courant < 1.0) {
            return fail("solver.courant", format!("must lie in (0, 1), got {}", s.courant));
        }
        if !(s.viscous_number > 0.0 && s.viscous_number < 1.0) {
            return fail(
                "solver.viscous_number",
                format!("must lie in (0, 1), got {}", s.viscous_number),
            );
        }
        if !(s.force_number > 0.0 && s.force_number < 1.0) {
            return fail(
                "solver.force_number",
                format!("must lie in (0, 1), got {}", s.force_number),
            );
        }
        if !(s.free_surface_beta > 0.0 && s.free_surface_beta < 1.0) {
            return fail(
                "solver.free_surface_beta",
                format!("beta must lie in (0, 1), got {}", s.free_surface_beta),
            );
        }
        if !(s.tait_exponent >= 1.0 && s.tait_exponent <= 10.0) {
            return fail(
                "solver.tait_exponent",
                format!("gamma must lie in [1, 10], got {}", s.tait_exponent),
            );
        }
        match s.sound_speed {
            SoundSpeed::Auto => {}
            SoundSpeed::FromMaxSpeed(u) if finite_positive(u) => {}
            SoundSpeed::Fixed(c) if finite_positive(c) => {}
            _ => return fail("solver.sound_speed", "must be > 0 m/s".into()),
        }
        let within = |path: &'static str| {
            move |(field, message): (String, String)| match field.is_empty() {
                true => (path.to_string(), message),
                false => (format!("{path}.{field}"), message),
            }
        };
        s.time_step.check().map_err(within("solver.time_step"))?;
        s.density.check().map_err(within("solver.density"))?;
        if s.reorder_every == 0 {
            return fail("solver.reorder_every", "must be at least 1 step".into());
        }
        if let Some(settling) = &s.settling {
            settling.check().map_err(within("solver.settling"))?;
        }
        if let Some(collision) = &s.collision {
            collision.check().map_err(within("solver.collision"))?;
        }
        s.viscous_term.check().map_err(within("solver.viscous_term"))?;
        if !finite_positive(self.end_time) {
            return fail("end_time", format!("must be > 0 s, got {}", self.end_time));
        }
        if !finite_positive(self.output_interval) {
            return fail(
                "output_interval",
                format!("must be > 0 s, got {}", self.output_interval),
            );
        }
        let bounds = ProbeBounds {
            min,
            max,
            dl,
            end_time: self.end_time,
            has_regime: matches!(self.material.rheology, Rheology::MuI(_)),
        };
        for (k, probe) in self.probes.iter().enumerate() {
            let field = |name: &str| format!("probes[{k}].{name}");
            let name = probe.name();
            let safe_name = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !safe_name {
                return fail(
                    &field("name"),
                    format!("must be a file stem of letters, digits, '_' or '-', got {name:?}"),
                );
            }
            if self.probes[..k].iter().any(|other| other.name() == name) {
                return fail(
                    &field("name"),
                    format!("{name:?} is taken by an earlier probe (their files would clash)"),
                );
            }
            probe
                .spec()
                .check(&bounds)
                .map_err(|(name, message)| (field(&name), message))?;
        }
        if self.blocks.is_empty() {
            return fail("blocks", "a scene needs at least one block of material".into());
        }
        let inside = |p: Point| p.0 >= min.0 && p.0 <= max.0 && p.1 >= min.1 && p.1 <= max.1;
        let mut cells = 0.0;
        for (k, block) in self.blocks.iter().enumerate() {
            let field = format!("blocks[{k}]");
            let vertices = block.vertices();
            if vertices.len() < 3 || vertices.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
                return fail(&field, "a block needs at least 3 finite vertices".into());
            }
            if !vertices.iter().all(|&p| inside(p)) {
                return fail(&field, "the block lies (partly) outside the domain".into());
            }
            let area = block.area();
            if area < dl * dl {
                return fail(
                    &field,
                    "the block holds no lattice point (area below DL^2)".into(),
                );
            }
            cells += area / (dl * dl);
        }
        for (k, wall) in self
            .walls
            .iter()
            .chain(self.gates.iter().map(|g| &g.wall))
            .enumerate()
        {
            let field = if k < self.walls.len() {
                format!("walls[{k}]")
            } else {
                format!("gates[{}]", k - self.walls.len())
            };
            if let Wall::Tank { min, max, .. } = wall
                && !(max.0 > min.0 && max.1 > min.1)
            {
                return fail(
                    &field,
                    "a tank's max must lie above and to the right of its min".into(),
                );
            }
            if let Slip::Coulomb { friction } = wall.slip()
                && !(friction.is_finite() && friction >= 0.0)
            {
                return fail(
                    &format!("{field}.slip.friction"),
                    format!("a wall's friction coefficient must be finite and at least 0, got {friction}"),
                );
            }
            let points = wall.polyline().0;
            if points.len() < 2 || points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
                return fail(&field, "a wall needs at least 2 finite points".into());
            }
            let length: f64 = points
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum();
            cells += (length / dl + 2.0 * points.len() as f64) * (self.ghost_layers() + 1) as f64;
        }
        for (k, gate) in self.gates.iter().enumerate() {
            // A release after end_time is legal: the gate stays for the whole run.
            let (name, time) = match gate.release {
                Release::Remove { at } => ("at", at),
                Release::Lift { start, .. } => ("start", start),
            };
            if !(time.is_finite() && time >= 0.0) {
                return fail(
                    &format!("gates[{k}].release.{name}"),
                    format!("must be finite and >= 0 s, got {time}"),
                );
            }
            if let Release::Lift { speed, .. } = gate.release
                && !finite_positive(speed)
            {
                return fail(
                    &format!("gates[{k}].release.speed"),
                    format!("a lift speed must be > 0 m/s, got {speed}"),
                );
            }
        }
        let budget = particle_budget();
        if cells > budget as f64 {
            return fail(
                "particle_spacing",
                format!(
                    "the scene needs about {cells:.3e} particles; this machine's memory holds at most {budget:.3e}"
                ),
            );
        }
        // The neighbour grid covers the domain and a margin of ghost_layers + 2 spacings on
        // each side with cells of side about r_e, one u32 (4 bytes) each, indexed by u32.
        let margin = 2.0 * (self.ghost_layers() + 2) as f64 * dl;
        let re = self.support_radius();
        let grid_cells = ((max.0 - min.0 + margin) / re).max(1.0) * ((max.1 - min.1 + margin) / re).max(1.0);
        let grid_limit = (budget as f64 * 256.0).min(f64::from(u32::MAX - 1));
        if grid_cells > grid_limit {
            return fail(
                "domain",
                format!(
                    "the neighbour grid over the domain needs about {grid_cells:.3e} cells of side r_e; at most {grid_limit:.3e} fit: shrink the domain or enlarge particle_spacing"
                ),
            );
        }
        // Last: the step limits read the resolved solver constants, which need every field
        // above in range.
        self.check_run_length()?;
        self.validate_reference()
    }
}
