//! `--set PATH=VALUE` overrides give the scene that editing the file would, and refuse bad
//! paths and values with the override named.

use talus::Scene;

const CHUTE: &str = include_str!("../scenes/chute_periodic.ron");

fn chute() -> Scene {
    Scene::parse("chute_periodic.ron".as_ref(), CHUTE).unwrap()
}

fn set(scene: &Scene, overrides: &[&str]) -> Result<Scene, String> {
    scene.with_overrides(&overrides.iter().map(|s| s.to_string()).collect::<Vec<_>>())
}

#[test]
fn overrides_equal_the_edited_file() {
    let base = chute();
    let overridden = set(
        &base,
        &[
            "gravity.slope_deg=19",
            "material.rheology.mu_s=0.4",
            "solver.density=Summation",
            "blocks.0.max=[0.03, 0.02]",
            "name=chute_19",
            r#"solver.sound_speed={"Fixed": 20.0}"#,
        ],
    )
    .unwrap();
    let mut edited = base.clone();
    edited.gravity.slope_deg = 19.0;
    edited.solver.density = talus::scene::NumberDensity::Summation;
    edited.name = "chute_19".into();
    edited.solver.sound_speed = talus::scene::SoundSpeed::Fixed(20.0);
    match &mut edited.material.rheology {
        talus::scene::Rheology::MuI(mu_i) => mu_i.mu_s = 0.4,
        other => panic!("the chute is mu(I), got {other:?}"),
    }
    match &mut edited.blocks[0] {
        talus::scene::Block::Rectangle { max, .. } => *max = (0.03, 0.02),
        other => panic!("the chute's block is a rectangle, got {other:?}"),
    }
    assert_eq!(overridden, edited);
}

/// An option is removed with JSON's `null` or RON's `None`, as the scene file would write it.
#[test]
fn an_option_is_removed_with_none_or_null() {
    let base = chute();
    assert!(base.reference.is_some());
    for none in ["None", "null"] {
        let removed = set(&base, &[&format!("reference={none}")]).unwrap();
        assert_eq!(removed.reference, None, "reference={none}");
    }
}

#[test]
fn an_override_to_the_same_value_changes_no_bit() {
    let base = chute();
    let same = set(&base, &[&format!("particle_spacing={}", base.particle_spacing)]).unwrap();
    assert_eq!(same, base);
    assert_eq!(same.to_ron(), base.to_ron());
}

#[test]
fn bad_overrides_are_refused_with_their_path() {
    let base = chute();
    for (overrides, expected) in [
        (
            &["solver.courant=1.5"][..],
            "--set solver.courant=1.5: solver.courant must lie in (0, 1), got 1.5",
        ),
        (
            &["material.rheology.mu_x=1"],
            "no field `mu_x` here; the fields are grain_diameter, i0, mu_2, mu_s",
        ),
        (&["blocks.3.max=[1, 1]"], "`3` is not an index below 1"),
        (&["solver=3"], "invalid type: integer `3`, expected struct Solver"),
        (&["end_time"], "expected PATH=VALUE"),
        (&["solver.density=Summaton"], "unknown variant `Summaton`"),
        // RON's form of a variant holding a value: the error spells it in JSON.
        (
            &["solver.sound_speed=Fixed(20.0)"],
            r#"(VALUE is JSON: write {"Fixed":20.0}, not Fixed(20.0))"#,
        ),
    ] {
        let error = set(&base, overrides).unwrap_err();
        assert!(error.contains(expected), "{overrides:?}: {error}");
    }
}
