//! The validation cases, one file per family of references.

pub mod columns;

use super::Case;

/// Every case, in the report's order.
pub static ALL: &[Case] = &[columns::STARON_A05, columns::STARON_A63, columns::GERRIS_A2];
