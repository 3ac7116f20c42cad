//! The validation cases, one file per family of references.

pub mod analytic;
pub mod columns;
pub mod dam_break;
pub mod thesis;

use super::Case;

/// Every case, in the report's order.
pub static ALL: &[Case] = &[
    analytic::HYDROSTATIC,
    analytic::CHUTE,
    columns::STARON_A05,
    columns::STARON_A63,
    columns::GERRIS_A2,
    dam_break::TRIXI,
    dam_break::MARTIN_MOYCE,
    thesis::COLUMN,
    thesis::DAM_BREAK,
    analytic::CHUTE_RESERVOIR,
];
