//! Particle storage: one ECS resource per column (structure of arrays).
//!
//! Every column is a `Vec` indexed by particle; all columns of a world have the same length.
//! A column exists in the world only when a scheduled system needs it, so a system's
//! parameters (`Res<Positions>`, `ResMut<Pressures>`, ...) state exactly what it reads and
//! writes. Columns register themselves in [`ColumnRegistry`] so that reordering (for memory
//! locality) and removal (gates) permute every column present, and only those, and so that a
//! checkpoint saves and restores them (`src/checkpoint.rs`).

use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// What a particle is: the flowing material, a wall particle on a boundary, or a ghost
/// (dummy) particle behind a wall that fills the kernel support (docs/physics.md, "Free surface
/// and walls").
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Kind {
    /// Flowing material (water or granular): moved by the predictor and corrector.
    Material = 0,
    /// Boundary particle on a wall line: has a pressure from the equation of state.
    Wall = 1,
    /// Dummy particle behind a wall: copies the pressure of its wall particle.
    Ghost = 2,
}

/// Flow regime of a granular particle from its friction factor mu = |tau| / p
/// (docs/physics.md, "mu(I) rheology").
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Regime {
    /// mu <= mu_s: below yield, solid-like (also where p or |eps| vanish at rest).
    #[default]
    QuasiStatic = 0,
    /// mu_s < mu < mu_2: the dense flow that mu(I) describes.
    Dense = 1,
    /// mu >= mu_2: collisional, dilute (free-surface particles with p = 0 land here).
    Gaseous = 2,
}

/// A symmetric 2x2 tensor, such as the strain rate eps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SymmetricTensor {
    pub xx: f64,
    pub xy: f64,
    pub yy: f64,
}

impl SymmetricTensor {
    /// |a| = sqrt(0.5 a_ij a_ij): for the strain rate of a simple shear u(y), |du/dy|.
    #[inline]
    pub fn norm(&self) -> f64 {
        (0.5 * (self.xx * self.xx + 2.0 * self.xy * self.xy + self.yy * self.yy)).sqrt()
    }
}

/// A particle column: a `Vec` of one field, permuted with all the others.
pub trait Column: Resource + Sized {
    type Item: Copy + Send + Sync + Serialize + DeserializeOwned;
    /// The column's name in a checkpoint.
    const NAME: &'static str;
    fn values(&self) -> &Vec<Self::Item>;
    fn values_mut(&mut self) -> &mut Vec<Self::Item>;
}

/// Declares a column resource with its documentation, `Deref` to its `Vec` and [`Column`].
macro_rules! column {
    ($(#[$doc:meta])* $name:ident, $item:ty) => {
        $(#[$doc])*
        #[derive(Resource, Default, Clone, Debug, PartialEq)]
        pub struct $name(pub Vec<$item>);
        impl Column for $name {
            type Item = $item;
            const NAME: &'static str = stringify!($name);
            fn values(&self) -> &Vec<$item> {
                &self.0
            }
            fn values_mut(&mut self) -> &mut Vec<$item> {
                &mut self.0
            }
        }
        impl std::ops::Deref for $name {
            type Target = Vec<$item>;
            fn deref(&self) -> &Vec<$item> {
                &self.0
            }
        }
        impl std::ops::DerefMut for $name {
            fn deref_mut(&mut self) -> &mut Vec<$item> {
                &mut self.0
            }
        }
    };
}

column!(
    /// Particle positions r (m). During a step: r^k before the predictor, r* after it,
    /// r^{k+1} after the corrector.
    Positions,
    DVec2
);
column!(
    /// Particle velocities u (m/s): u^k, then u* after the predictor, u^{k+1} after the
    /// corrector. Wall and ghost particles hold the wall's velocity (zero, or a gate's).
    Velocities,
    DVec2
);
column!(
    /// Scratch acceleration (m/s^2) of the stage being applied: gravity, stress divergence
    /// and the last pressure acceleration in the predictor, the pressure acceleration's
    /// change in the corrector (all of it with `PressureSplitting::NonIncremental`).
    Accelerations,
    DVec2
);
column!(
    /// The pressure acceleration -grad p / rho (m/s^2) of the last corrector, which the next
    /// predictor applies (`PressureSplitting::Incremental`; exists only with it).
    PressureAccelerations,
    DVec2
);
column!(
    /// What each particle is.
    Kinds,
    Kind
);
column!(
    /// Particle number density n*_i at the predicted positions (eq. 11), dimensionless.
    NumberDensities,
    f64
);
column!(
    /// Number density n_i integrated by the continuity equation (`solver.density:
    /// Continuity`), dimensionless; exists only with that option. It feeds the equation of
    /// state in place of n*.
    ContinuityDensities,
    f64
);
column!(
    /// Positions (m) at which `ContinuityDensities` was last advanced: the previous step's
    /// r*. Exists only with the continuity density.
    ContinuityPositions,
    DVec2
);
column!(
    /// Pressure p (Pa) from the equation of state (eq. 12, Tait form) at n*, or at the
    /// continuity density where the scene asks for it.
    Pressures,
    f64
);
column!(
    /// Free-surface flag (eq. 14): 1 where n*_i < beta n0, else 0.
    FreeSurface,
    u8
);
column!(
    /// Effective dynamic viscosity eta (Pa s) written by the rheology in the stress slot.
    Viscosities,
    f64
);
column!(
    /// Strain-rate tensor eps_ab = du_a/dx_b + du_b/dx_a (1/s) from the velocity at the
    /// start of the step; the deviatoric stress is tau = eta eps.
    StrainRates,
    SymmetricTensor
);
column!(
    /// Friction factor mu = |tau| / p of the granular rheology (0 where p <= 0).
    FrictionFactors,
    f64
);
column!(
    /// Inertial number I = |eps| d / sqrt(p / rho_s) (eq. 17); infinite where p <= 0 < |eps|.
    InertialNumbers,
    f64
);
column!(
    /// Flow regime from the friction factor.
    FlowRegimes,
    Regime
);
column!(
    /// For a ghost particle, the index of the wall particle whose pressure it copies; for
    /// other particles, their own index.
    WallParents,
    u32
);
column!(
    /// For a wall or ghost particle, the vector (m) from it to the nearest point of its wall
    /// line: its distance behind the wall and the wall's normal into the flow. Zero for
    /// material. Translation-invariant, so it stays valid on a moving gate.
    WallOffsets,
    DVec2
);
column!(
    /// The friction coefficient mu_w of a wall or ghost particle's wall (`Slip::friction`:
    /// infinite for no slip, 0 for free slip, finite for Coulomb friction); infinite for
    /// material. Exists only in a scene with a rheology and a wall that is not no-slip.
    WallFrictions,
    f64
);
column!(
    /// A material particle's grip on the walls of Coulomb friction, in [0, 1]: the share of
    /// the no-slip traction they exert (`systems/boundaries/wall_friction.rs`). Exists only in
    /// a scene with a rheology and a wall of finite, positive friction.
    WallGrips,
    f64
);
column!(
    /// Gate a boundary particle belongs to (index into the scene's gates), or `NO_GATE`.
    GateMembers,
    u16
);

/// `GateMembers` value of a particle that belongs to no gate.
pub const NO_GATE: u16 = u16::MAX;

/// What generic code can do with one registered column type.
#[derive(Clone, Copy)]
struct Registered {
    name: &'static str,
    /// Gathers the column by an order (see [`ColumnRegistry::gather_all`]).
    reorder: fn(&mut World, &[u32]),
    /// The column's values, encoded.
    save: fn(&World) -> postcard::Result<Vec<u8>>,
    /// Replaces the column's values by decoded ones; returns their count.
    load: fn(&mut World, &[u8]) -> postcard::Result<usize>,
}

/// The list of column types a world holds, so that generic code can touch all of them.
#[derive(Resource, Default)]
pub struct ColumnRegistry {
    columns: Vec<Registered>,
}

impl ColumnRegistry {
    /// Inserts `column` into the world and registers it for reordering and checkpoints.
    pub fn insert<C: Column>(world: &mut World, column: C) {
        world.insert_resource(column);
        let mut registry = world.get_resource_or_init::<ColumnRegistry>();
        registry.columns.push(Registered {
            name: C::NAME,
            reorder: reorder_column::<C>,
            save: |world| postcard::to_stdvec(world.resource::<C>().values()),
            load: |world, bytes| {
                let values: Vec<C::Item> = postcard::from_bytes(bytes)?;
                let count = values.len();
                world.resource_scope(|_, mut column: Mut<C>| *column.values_mut() = values);
                Ok(count)
            },
        });
    }

    /// Gathers every column by `order` (`new[i] = old[order[i]]`). `order` may be shorter
    /// than the columns: particles not listed are removed. Index-valued columns
    /// ([`WallParents`]) are remapped by the caller.
    pub fn gather_all(world: &mut World, order: &[u32]) {
        // By index, not over a copy of the list: a step must not allocate.
        for k in 0..world.resource::<ColumnRegistry>().columns.len() {
            let reorder = world.resource::<ColumnRegistry>().columns[k].reorder;
            reorder(world, order);
        }
    }

    /// Every column of the world as (name, encoded values), in registration order.
    pub fn save_all(world: &World) -> postcard::Result<Vec<(String, Vec<u8>)>> {
        let registry = world.resource::<ColumnRegistry>();
        registry
            .columns
            .iter()
            .map(|column| Ok((column.name.to_string(), (column.save)(world)?)))
            .collect()
    }

    /// Replaces every column by its saved values. The saved columns must be exactly the
    /// world's, of one length; an error names what does not match.
    pub fn load_all(world: &mut World, saved: &[(String, Vec<u8>)]) -> Result<(), String> {
        let columns = world.resource::<ColumnRegistry>().columns.clone();
        let names = |names: &mut dyn Iterator<Item = &str>| names.collect::<Vec<_>>().join(", ");
        let expected = names(&mut columns.iter().map(|c| c.name));
        let found = names(&mut saved.iter().map(|(name, _)| name.as_str()));
        if expected != found {
            return Err(format!(
                "it holds the columns {found}, and this scene has {expected}"
            ));
        }
        let mut length = None;
        for (column, (_, bytes)) in columns.iter().zip(saved) {
            let count = (column.load)(world, bytes).map_err(|e| format!("column {}: {e}", column.name))?;
            let first = *length.get_or_insert(count);
            if first != count {
                return Err(format!(
                    "column {} holds {count} values, the others {first}",
                    column.name
                ));
            }
        }
        Ok(())
    }
}

fn reorder_column<C: Column>(world: &mut World, order: &[u32]) {
    world.resource_scope(|world, mut column: Mut<C>| {
        let scratch = world
            .get_resource_or_init::<GatherScratch<C::Item>>()
            .into_inner();
        let values = column.values_mut();
        scratch.0.clear();
        scratch.0.extend(order.iter().map(|&k| values[k as usize]));
        std::mem::swap(values, &mut scratch.0);
    });
}

/// Reused buffer for [`ColumnRegistry::gather_all`], one per item type, so that reordering
/// does not allocate after the first time.
#[derive(Resource)]
struct GatherScratch<T: Send + Sync + 'static>(Vec<T>);

impl<T: Send + Sync + 'static> Default for GatherScratch<T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

/// The initial particles of a scene, in a deterministic order.
#[derive(Debug, Default)]
pub struct InitialParticles {
    pub positions: Vec<DVec2>,
    pub kinds: Vec<Kind>,
    /// For ghosts, the index of the wall particle whose pressure they copy; else their own.
    pub wall_parents: Vec<u32>,
    /// Gate index of boundary particles that belong to a gate, else `NO_GATE`.
    pub gate_members: Vec<u16>,
    /// For boundary particles, the vector to the nearest point of their wall line; zero for
    /// material.
    pub wall_offsets: Vec<DVec2>,
    /// The friction coefficient mu_w of each particle's wall (`Slip::friction`: infinite for
    /// a no-slip wall, 0 for a free-slip one); infinite for material.
    pub wall_frictions: Vec<f64>,
}
