//! Depth profiles after a run: the table of bin means, its comparison with the steady
//! uniform layer (thesis eq. 21-23), and its CSV file.

use crate::analytical::UniformLayer;
use crate::plot::{Panel, profile_panels};
use crate::scene::Scene;
use crate::systems::output::ProbeOutput;
use crate::systems::output::depth_profile::{DepthProfileSamples, QUANTITIES};
use crate::systems::stress::jop2006_mu_i::MuIRheology;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One bin's means: height above the bed (m), velocity along x, speed (m/s), pressure, shear
/// stress (Pa), mu and I. A quantity no particle gave is NaN.
#[derive(Clone, Copy, Debug)]
pub struct ProfileRow {
    pub y: f64,
    pub u: f64,
    pub speed: f64,
    pub pressure: f64,
    pub shear_stress: f64,
    pub friction: f64,
    pub inertial_number: f64,
}

/// The probe's mean profile, bins without particles left out, bottom first.
pub fn rows(samples: &DepthProfileSamples) -> Vec<ProfileRow> {
    (0..samples.bins.len())
        .filter(|&b| samples.bins[b].counts[0] > 0)
        .map(|b| {
            let mean = |q: &str| {
                let index = QUANTITIES.iter().position(|n| *n == q).expect("known quantity");
                samples.mean(b, index).unwrap_or(f64::NAN)
            };
            ProfileRow {
                y: mean("y"),
                u: mean("u"),
                speed: mean("speed"),
                pressure: mean("p"),
                shear_stress: mean("tau"),
                friction: mean("mu"),
                inertial_number: mean("I"),
            }
        })
        .collect()
}

/// The uniform layer a probe's profile should approach: the scene's mu(I) material on its
/// slope, with the depth the probe measured. `None` without a mu(I) rheology or samples.
pub fn uniform_layer(scene: &Scene, samples: &DepthProfileSamples) -> Option<UniformLayer> {
    uniform_layer_of_depth(scene, samples.depth()?)
}

/// The uniform layer `depth` (m) deep of the scene's mu(I) material on its slope; `None`
/// without a mu(I) rheology.
pub fn uniform_layer_of_depth(scene: &Scene, depth: f64) -> Option<UniformLayer> {
    Some(UniformLayer {
        depth,
        slope: scene.gravity.slope_deg.to_radians(),
        gravity: scene.gravity.magnitude,
        bulk_density: scene.material.density,
        rheology: MuIRheology::new(&scene.material.rheology, scene.material.density)?,
    })
}

/// How far a profile is from the uniform layer, by the measures of the chute's targets.
#[derive(Clone, Copy, Debug)]
pub struct LayerErrors {
    /// Relative L2 error of u against Bagnold's profile over the lower 80 % of the depth.
    pub velocity_l2: f64,
    /// Largest relative error of p and of tau_xy against eq. 21 below the top two particle
    /// layers (bins whose mean height is below H - 2 DL).
    pub pressure_max: f64,
    pub shear_stress_max: f64,
    /// Largest |mu - tan theta| below the top two layers.
    pub friction_max: f64,
}

/// Compares `rows` with `layer`; `None` if the layer has no steady flow.
pub fn layer_errors(rows: &[ProfileRow], layer: &UniformLayer, dl: f64) -> Option<LayerErrors> {
    layer.inertial_number()?;
    let (mut squared_error, mut squared_exact) = (0.0, 0.0);
    let mut errors = LayerErrors {
        velocity_l2: 0.0,
        pressure_max: 0.0,
        shear_stress_max: 0.0,
        friction_max: 0.0,
    };
    let relative = |value: f64, exact: f64| {
        if value.is_finite() {
            (value - exact).abs() / exact
        } else {
            f64::INFINITY
        }
    };
    for row in rows {
        if row.y < 0.8 * layer.depth {
            let exact = layer.velocity(row.y)?;
            squared_error += (row.u - exact).powi(2);
            squared_exact += exact * exact;
        }
        if row.y < layer.depth - 2.0 * dl {
            errors.pressure_max = errors
                .pressure_max
                .max(relative(row.pressure, layer.pressure(row.y)));
            errors.shear_stress_max = errors
                .shear_stress_max
                .max(relative(row.shear_stress, layer.shear_stress(row.y)));
            let deviation = (row.friction - layer.friction()).abs();
            errors.friction_max = errors.friction_max.max(if deviation.is_finite() {
                deviation
            } else {
                f64::INFINITY
            });
        }
    }
    errors.velocity_l2 = (squared_error / squared_exact).sqrt();
    Some(errors)
}

/// The profile as CSV: one line per bin with the measured means and, for a mu(I) scene on a
/// slope, the uniform layer's exact values beside them.
pub fn csv(output: &ProbeOutput, samples: &DepthProfileSamples) -> String {
    let depth = samples.depth().unwrap_or(f64::NAN);
    let layer = samples.depth().and_then(output.uniform_layer);
    let g_depth = (output.gravity * depth).sqrt();
    let mut out = format!(
        "# depth profile {:?}: station x = {} m, half-width {} m, {} samples from t = {} s to {} s, measured depth H = {depth:.6} m\n",
        samples.spec.name,
        samples.spec.station,
        samples.spec.half_width,
        samples.samples,
        samples.spec.start,
        samples.spec.end
    );
    out.push_str(
        "y_m,y_over_H,u_m_per_s,speed_m_per_s,U_d,p_Pa,tau_Pa,mu,I,u_exact_m_per_s,p_exact_Pa,tau_exact_Pa,mu_exact\n",
    );
    for row in rows(samples) {
        let exact = |f: &dyn Fn(&UniformLayer) -> Option<f64>| layer.as_ref().and_then(f).unwrap_or(f64::NAN);
        let _ = writeln!(
            out,
            "{:.6},{:.5},{:.6},{:.6},{:.6},{:.4},{:.4},{:.5},{:.5},{:.6},{:.4},{:.4},{:.5}",
            row.y,
            row.y / depth,
            row.u,
            row.speed,
            row.speed / g_depth,
            row.pressure,
            row.shear_stress,
            row.friction,
            row.inertial_number,
            exact(&|l| l.velocity(row.y)),
            exact(&|l| Some(l.pressure(row.y))),
            exact(&|l| Some(l.shear_stress(row.y))),
            exact(&|l| Some(l.friction())),
        );
    }
    out
}

/// The profile as a PNG: U_d, p, tau, mu and I against y / H, with the uniform layer's exact
/// curves for a mu(I) scene on a slope.
pub fn png(output: &ProbeOutput, samples: &DepthProfileSamples, path: &Path) -> Result<(), String> {
    let depth = samples.depth().unwrap_or(f64::NAN);
    let layer = samples.depth().and_then(output.uniform_layer);
    let g_depth = (output.gravity * depth).sqrt();
    let rows = rows(samples);
    let exact_heights: Vec<f64> = (0..=50).map(|k| depth * k as f64 / 50.0).collect();
    let curve = |f: &dyn Fn(&UniformLayer, f64) -> Option<f64>| -> Vec<(f64, f64)> {
        let Some(layer) = &layer else {
            return Vec::new();
        };
        exact_heights
            .iter()
            .filter_map(|&y| f(layer, y).map(|v| (v, y / depth)))
            .collect()
    };
    let points = |f: &dyn Fn(&ProfileRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (f(r), r.y / depth)).collect()
    };
    let panels = [
        Panel {
            label: "U_d = |u| / sqrt(g H)",
            points: points(&|r| r.speed / g_depth),
            curve: curve(&|l, y| l.velocity(y).map(|u| u / g_depth)),
        },
        Panel {
            label: "p (Pa)",
            points: points(&|r| r.pressure),
            curve: curve(&|l, y| Some(l.pressure(y))),
        },
        Panel {
            label: "tau_xy (Pa)",
            points: points(&|r| r.shear_stress),
            curve: curve(&|l, y| Some(l.shear_stress(y))),
        },
        Panel {
            label: "mu = |tau| / p",
            points: points(&|r| r.friction),
            curve: curve(&|l, _| Some(l.friction())),
        },
        Panel {
            label: "I",
            points: points(&|r| r.inertial_number),
            curve: curve(&|l, _| l.inertial_number()),
        },
    ];
    let title = format!(
        "{}: depth profile at x = {} m, t = {}..{} s, H = {:.4} m",
        output.scene_name, samples.spec.station, samples.spec.start, samples.spec.end, depth
    );
    profile_panels(path, &title, "y / H", &panels)
}

/// Writes `<dir>/<name>.csv` and `<dir>/<name>.png`; returns the paths written.
pub fn write(
    output: &ProbeOutput,
    samples: &DepthProfileSamples,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let stem = dir.join(&samples.spec.name);
    let csv_path = stem.with_extension("csv");
    std::fs::write(&csv_path, csv(output, samples))
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    let png_path = stem.with_extension("png");
    png(output, samples, &png_path)?;
    Ok(vec![csv_path, png_path])
}
