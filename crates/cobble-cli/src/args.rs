//! Argument types shared by several subcommands: clap value enums over
//! `cobble`'s own enums (which stay free of clap).
//!
//! Invariant: the values `--help` lists, and a typo is answered with, are
//! the enum's own `ALL` with its `name` and `summary`.

use cobble::{Method, Quality};

/// Implements clap's `ValueEnum` for a newtype over one of `cobble`'s
/// enums (which stay free of clap): the values and their help come from
/// the enum's own `ALL`, `name` and `summary`, so `--help` lists them and a
/// typo is answered with the list.
macro_rules! value_enum {
    ($arg:ident, $inner:ty) => {
        #[derive(Clone, Copy, Debug)]
        pub struct $arg(pub $inner);

        impl clap::ValueEnum for $arg {
            fn value_variants<'a>() -> &'a [Self] {
                static ALL: std::sync::LazyLock<Vec<$arg>> =
                    std::sync::LazyLock::new(|| <$inner>::ALL.iter().map(|v| $arg(*v)).collect());
                &ALL
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.summary()))
            }
        }

        impl std::fmt::Display for $arg {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.0.name())
            }
        }
    };
}

value_enum!(MethodArg, Method);
value_enum!(QualityArg, Quality);
