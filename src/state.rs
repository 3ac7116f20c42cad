//! The resources that evolve during a run besides the clock and the particle columns (the
//! gates, the departures, the implicit solver's statistics, the probes' samples, the output
//! clock): each is inserted through [`StateRegistry::insert`], which registers it under its
//! type's short name, so that a checkpoint saves and restores every one the scene has
//! (`src/checkpoint.rs`) with no list of types.

use bevy_ecs::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// What generic code can do with one registered state type.
#[derive(Clone)]
struct Registered {
    name: String,
    /// The resource's value, encoded.
    save: fn(&World) -> postcard::Result<Vec<u8>>,
    /// Replaces the resource by a decoded value.
    load: fn(&mut World, &[u8]) -> postcard::Result<()>,
}

/// The list of evolving resources a world holds, in registration order.
#[derive(Resource, Default)]
pub struct StateRegistry {
    states: Vec<Registered>,
}

/// The short name of a state type, as checkpoints list it: the type's path without its
/// modules, generic arguments included (`Probes<Runout>`).
pub fn state_name<R: 'static>() -> String {
    std::any::type_name::<R>()
        .split_inclusive(['<', '>', ','])
        .map(|part| {
            let end = part.trim_end_matches(['<', '>', ',']);
            let tail = &part[end.len()..];
            format!("{}{tail}", end.rsplit("::").next().unwrap_or(end))
        })
        .collect()
}

impl StateRegistry {
    /// Inserts `value` into the world and registers its type for checkpoints (once: inserting
    /// a registered type again replaces the value).
    pub fn insert<R: Resource + Serialize + DeserializeOwned>(world: &mut World, value: R) {
        let registered = world.contains_resource::<R>();
        world.insert_resource(value);
        if registered {
            return;
        }
        world
            .get_resource_or_init::<StateRegistry>()
            .states
            .push(Registered {
                name: state_name::<R>(),
                save: |world| postcard::to_stdvec(world.resource::<R>()),
                load: |world, bytes| {
                    world.insert_resource(postcard::from_bytes::<R>(bytes)?);
                    Ok(())
                },
            });
    }

    /// Every registered state as (name, encoded value), in registration order.
    pub fn save_all(world: &World) -> postcard::Result<Vec<(String, Vec<u8>)>> {
        let Some(registry) = world.get_resource::<StateRegistry>() else {
            return Ok(Vec::new());
        };
        registry
            .states
            .iter()
            .map(|state| Ok((state.name.clone(), (state.save)(world)?)))
            .collect()
    }

    /// Replaces every registered state by its saved value. The saved states must be exactly
    /// the world's, in its order; an error names those that differ.
    pub fn load_all(world: &mut World, saved: &[(String, Vec<u8>)]) -> Result<(), String> {
        let states = world
            .get_resource::<StateRegistry>()
            .map_or(Vec::new(), |r| r.states.clone());
        let expected: Vec<&str> = states.iter().map(|s| s.name.as_str()).collect();
        let found: Vec<&str> = saved.iter().map(|(name, _)| name.as_str()).collect();
        if expected != found {
            let missing: Vec<&str> = expected.iter().filter(|n| !found.contains(n)).copied().collect();
            let extra: Vec<&str> = found.iter().filter(|n| !expected.contains(n)).copied().collect();
            return Err(format!(
                "the scene has the states [{}], the checkpoint [{}] (not in the checkpoint: [{}]; not in the scene: [{}])",
                expected.join(", "),
                found.join(", "),
                missing.join(", "),
                extra.join(", ")
            ));
        }
        for (state, (_, bytes)) in states.iter().zip(saved) {
            (state.load)(world, bytes).map_err(|e| format!("state {}: {e}", state.name))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Count(u64);

    #[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Samples<T>(Vec<T>);

    #[test]
    fn states_save_and_load_by_name_and_mismatches_are_named() {
        assert_eq!(state_name::<Samples<Count>>(), "Samples<Count>");
        let mut world = World::new();
        StateRegistry::insert(&mut world, Count(3));
        StateRegistry::insert(&mut world, Samples(vec![1.5_f64]));
        StateRegistry::insert(&mut world, Count(4));
        let saved = StateRegistry::save_all(&world).unwrap();
        let names: Vec<&str> = saved.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["Count", "Samples<f64>"]);

        let mut fresh = World::new();
        StateRegistry::insert(&mut fresh, Count(0));
        StateRegistry::insert(&mut fresh, Samples(Vec::<f64>::new()));
        StateRegistry::load_all(&mut fresh, &saved).unwrap();
        assert_eq!(*fresh.resource::<Count>(), Count(4));
        assert_eq!(fresh.resource::<Samples<f64>>().0, [1.5]);

        let mut other = World::new();
        StateRegistry::insert(&mut other, Count(0));
        let error = StateRegistry::load_all(&mut other, &saved).unwrap_err();
        assert!(error.contains("not in the scene: [Samples<f64>]"), "{error}");
    }
}
