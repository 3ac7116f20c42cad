//! Enums composed of other modules' parameter types, written in a scene as struct variants.
//!
//! A rheology or a probe declares its parameters as a struct in its own file; the scene's
//! `Rheology` and `Probe` enums hold them as newtype variants, so that adding one is one file
//! and one line in the enum's list. Serde's derive reads a newtype variant as `MuI((mu_s: ..))`
//! in RON; [`struct_variants!`] reads it as the struct variant `MuI(mu_s: ..)` that scene files
//! write, by handing the variant's fields to the inner type's own `Deserialize` (its defaults,
//! its `deny_unknown_fields`). JSON (the tree `--set` edits) is `{"MuI": {..}}` either way.
//! Written out, the variants serialise as newtypes: [`to_ron`] writes RON with the
//! `unwrap_variant_newtypes` extension, whose header makes the file read back as written.

use serde::de::{self, Deserialize, MapAccess, Visitor};
use std::marker::PhantomData;

/// Declares `enum Name: dyn Trait [Unit, ..] { Variant(module::Params), .. }`: unit variants
/// (the list in brackets, documented in the enum's doc) and newtype variants over parameter
/// structs that implement `Trait`, with the struct-variant
/// `Deserialize` described in the module docs, `Serialize`, `Clone`, `Debug` and `PartialEq`,
/// and `Name::params() -> Option<&dyn Trait>`. Each newtype variant's `module` is declared
/// (`pub mod module;`) by the same line, so that a new variant is one file and one line.
#[macro_export]
macro_rules! struct_variants {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident: dyn $trait:path [$($unit:ident),*] {
            $( $(#[$variant_meta:meta])* $variant:ident($module:ident :: $params:ident), )+
        }
    ) => {
        $( pub mod $module; )+
        $crate::struct_variants! { @enum
            $(#[$meta])*
            $vis enum $name: dyn $trait [$($unit),*] {
                $( $(#[$variant_meta])* $variant($module::$params), )+
            }
        }
    };
    // The enum alone, over parameter types declared elsewhere.
    (@enum
        $(#[$meta:meta])*
        $vis:vis enum $name:ident: dyn $trait:path [$($unit:ident),*] {
            $( $(#[$variant_meta:meta])* $variant:ident($params:path), )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize)]
        $vis enum $name {
            $( $unit, )*
            $( $(#[$variant_meta])* $variant($params), )+
        }

        impl $name {
            /// The variants' names, as a scene writes them.
            pub const VARIANTS: &'static [&'static str] =
                &[$(stringify!($unit),)* $(stringify!($variant),)+];

            /// The variant's parameters, through the trait they all implement; `None` for a
            /// unit variant.
            pub fn params(&self) -> Option<&dyn $trait> {
                match self {
                    $( Self::$unit => None, )*
                    $( Self::$variant(params) => Some(params), )+
                }
            }
        }

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                struct EnumVisitor;
                impl<'de> serde::de::Visitor<'de> for EnumVisitor {
                    type Value = $name;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        write!(f, "one of {:?}", $name::VARIANTS)
                    }
                    fn visit_enum<A: serde::de::EnumAccess<'de>>(self, data: A) -> Result<$name, A::Error> {
                        use serde::de::VariantAccess as _;
                        let ($crate::struct_variants::Tag(tag), variant) = data.variant()?;
                        match tag.as_str() {
                            $( stringify!($unit) => variant.unit_variant().map(|()| $name::$unit), )*
                            $( stringify!($variant) => variant
                                .struct_variant(&[], $crate::struct_variants::Fields::<$params>::new())
                                .map($name::$variant), )+
                            other => Err(serde::de::Error::unknown_variant(other, $name::VARIANTS)),
                        }
                    }
                }
                deserializer.deserialize_enum(stringify!($name), $name::VARIANTS, EnumVisitor)
            }
        }
    };
}

/// A variant's name, read as an identifier (RON reads a `String` only from a quoted string).
pub struct Tag(pub String);

impl<'de> Deserialize<'de> for Tag {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Name;
        impl Visitor<'_> for Name {
            type Value = Tag;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a variant's name")
            }
            fn visit_str<E: de::Error>(self, name: &str) -> Result<Tag, E> {
                Ok(Tag(name.to_string()))
            }
        }
        deserializer.deserialize_identifier(Name)
    }
}

/// Reads a struct variant's fields as the parameter struct `T`.
pub struct Fields<T>(PhantomData<T>);

impl<T> Fields<T> {
    pub fn new() -> Self {
        Self(PhantomData)
    }
}

impl<T> Default for Fields<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'de, T: Deserialize<'de>> Visitor<'de> for Fields<T> {
    type Value = T;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("the variant's fields, as `Variant(field: value, ..)`")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(de::value::MapAccessDeserializer::new(map))
    }
}

/// `value` as pretty RON that reads back as written: with the `unwrap_variant_newtypes`
/// header, so that a newtype variant over a struct is the struct variant scene files write.
pub fn to_ron<T: serde::Serialize>(value: &T) -> Result<String, ron::Error> {
    let config =
        ron::ser::PrettyConfig::default().extensions(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    ron::ser::to_string_pretty(value, config)
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    /// A parameter struct with a default and a required field.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Linear {
        #[serde(default)]
        pub slope: f64,
        pub view: Option<((f64, f64), (f64, f64))>,
    }

    /// What every law of the test enum can say.
    trait Describe {
        fn describe(&self) -> String;
    }

    impl Describe for Linear {
        fn describe(&self) -> String {
            format!("slope {}", self.slope)
        }
    }

    crate::struct_variants! { @enum
        enum Law: dyn Describe [Flat] {
            Linear(Linear),
        }
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Holder {
        law: Law,
        outlet: Option<f64>,
    }

    #[test]
    fn struct_variants_read_as_scene_files_write_them_and_round_trip() {
        let read = |text: &str| ron::from_str::<Holder>(text);
        let holder =
            read("(law: Linear(slope: 2.0, view: Some(((0.0, 1.0), (2.0, 3.0)))), outlet: Some(0.5))")
                .expect("a struct variant");
        assert_eq!(
            holder.law,
            Law::Linear(Linear {
                slope: 2.0,
                view: Some(((0.0, 1.0), (2.0, 3.0)))
            })
        );
        assert_eq!(
            read("(law: Linear(view: None), outlet: None)").unwrap().law,
            Law::Linear(Linear {
                slope: 0.0,
                view: None
            })
        );
        assert_eq!(read("(law: Flat, outlet: None)").unwrap().law, Law::Flat);
        assert!(Law::Flat.params().is_none());
        assert_eq!(
            holder.law.params().map(|p| p.describe()).as_deref(),
            Some("slope 2")
        );
        let unknown = read("(law: Linear(view: None, slop: 1.0), outlet: None)").unwrap_err();
        assert!(unknown.to_string().contains("slop"), "{unknown}");
        let variant = read("(law: Curved(), outlet: None)").unwrap_err();
        assert!(variant.to_string().contains("Curved"), "{variant}");
        // Written out and read back, as scene.ron and checkpoints are.
        let text = super::to_ron(&holder).expect("serialises");
        assert!(
            text.contains("Linear(slope: 2.0") || text.contains("Linear(\n"),
            "{text}"
        );
        assert_eq!(read(&text).expect("reads back"), holder);
        // The JSON tree of `--set`.
        let json = serde_json::to_value(&holder).unwrap();
        assert_eq!(json["law"]["Linear"]["slope"], 2.0);
        assert_eq!(serde_json::from_value::<Holder>(json).unwrap(), holder);
    }
}
