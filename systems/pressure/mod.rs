//! Stages 5 to 7: number density at r* (the summation, or the continuity density, whose pass
//! also sums n* for the surface tag, where the scene asks for it), free-surface tagging, and
//! pressure.
pub mod continuity;
pub mod density;
pub mod equation_of_state;
pub mod free_surface;
pub mod wall_pressure;
