//! Names of the crate's option enums, written once: [`named_enum!`] gives an enum its list of
//! values, its name per value, `Display`, `FromStr`, serde's `Deserialize` (scene files) and,
//! with the `clap` feature, `clap::ValueEnum` (the command line), all from one table. So a
//! value is spelled the same in a scene file, on the command line and in every report.

/// The error of parsing a name that no value of the enum has.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{given}'; expected one of: {}", accepted.join(", "))]
pub struct UnknownName {
    /// What was being named, e.g. "backend".
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// Every accepted name.
    pub accepted: Vec<String>,
}

/// `named_enum!(Type, "what it is", [Variant => "name", ...]);` for an enum defined beside it.
///
/// Deserialising an unknown name fails with serde's `unknown variant` message listing the
/// accepted names, exactly as `#[derive(Deserialize)]` with `rename_all = "kebab-case"` did.
macro_rules! named_enum {
    ($ty:ident, $what:literal, [$($variant:ident => $name:literal),+ $(,)?]) => {
        impl $ty {
            /// Every value, in the order reports list them.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];

            /// Every accepted name, in the order of [`Self::ALL`].
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The name used in scene files, on the command line and in reports.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL
                    .into_iter()
                    .find(|v| v.name() == s)
                    .ok_or_else(|| $crate::names::UnknownName {
                        what: $what,
                        given: s.to_string(),
                        accepted: Self::NAMES.iter().map(|n| n.to_string()).collect(),
                    })
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $ty {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(d)?;
                s.parse()
                    .map_err(|_| <D::Error as ::serde::de::Error>::unknown_variant(&s, Self::NAMES))
            }
        }

        #[cfg(feature = "clap")]
        impl ::clap::ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                &Self::ALL
            }
            fn to_possible_value(&self) -> Option<::clap::builder::PossibleValue> {
                Some(::clap::builder::PossibleValue::new(self.name()))
            }
        }
    };
}

pub(crate) use named_enum;
