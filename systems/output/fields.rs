//! Field images (scene `probes: [Fields(...)]`): the particles coloured by a field at given
//! times, drawn after the run from the recording (`src/export.rs`), which gets a frame at
//! each of the times. Nothing is sampled during the run.

use super::{ProbeBounds, ProbeSpec};
use crate::schedule::Assembly;
use serde::{Deserialize, Serialize};

/// Images of the particles coloured by a field at given times, drawn after the run from
/// the recording, which gets a frame at each of the times (the adaptive step lands on
/// them): one PNG per time and field, `<name>_<field>_<k>.png` (k the time's index), with
/// the field, its unit and the time above, a colour bar (a legend of the regimes and their
/// thresholds for `Regime`) and the walls in grey. The thesis's velocity fields (figure
/// 17) are these at 0.6 .. 3.5 tau_c.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldsSpec {
    /// File stem prefix of the probe's images.
    pub name: String,
    /// Times (s), as for `VerticalSection`; each image shows the first frame at or after
    /// its time.
    pub times: Vec<f64>,
    /// The fields drawn, one image each per time; at least one, each once.
    pub fields: Vec<ParticleField>,
    /// The region drawn, `Some((lower_left, upper_right))` (m). Default: `None`, the box
    /// around every recorded particle, walls included.
    #[serde(default)]
    pub view: Option<((f64, f64), (f64, f64))>,
}

impl ProbeSpec for FieldsSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_times(&self.times)?;
        if self.fields.is_empty() {
            return Err(("fields".into(), "must name one field or more".into()));
        }
        for (f, &drawn) in self.fields.iter().enumerate() {
            let at = format!("fields[{f}]");
            if self.fields[..f].contains(&drawn) {
                return Err((at, format!("{drawn:?} is listed twice (their images would clash)")));
            }
            if drawn == ParticleField::Regime && !bounds.has_regime {
                return Err((
                    at,
                    "the scene has no flow regime: Regime needs the MuI rheology".into(),
                ));
            }
        }
        match self.view {
            Some((lo, hi)) if !([lo.0, lo.1, hi.0, hi.1].iter().all(|v| v.is_finite()) && hi.0 > lo.0 && hi.1 > lo.1) => {
                Err((
                    "view".into(),
                    format!(
                        "must be ((x0, y0), (x1, y1)), finite, with x1 > x0 and y1 > y0, got ({lo:?}, {hi:?})"
                    ),
                ))
            }
            _ => Ok(()),
        }
    }

    /// Drawn after the run: nothing to sample.
    fn install(&self, _: &mut Assembly) {}

    fn frame_times(&self) -> &[f64] {
        &self.times
    }
}

/// A field that a `Fields` probe draws over the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleField {
    /// Speed |u| (m/s).
    Speed,
    /// Pressure p (Pa).
    Pressure,
    /// Flow regime from the friction factor mu = |tau| / p (docs/physics.md, "mu(I) rheology"):
    /// quasi-static, dense or gaseous; mu(I) scenes only.
    Regime,
}

impl ParticleField {
    /// The recorded point field it draws (`src/recording/mod.rs`).
    pub fn point_field(self) -> &'static str {
        match self {
            ParticleField::Speed => "speed",
            ParticleField::Pressure => "pressure",
            ParticleField::Regime => "regime",
        }
    }
}
