//! cdpr-boundary: exact controllable (wrench-closure) workspaces of cable-driven parallel robots.
#![warn(missing_docs)]

pub mod robot;
pub mod kinematics;
pub mod minors;
pub mod closure;
pub mod trace;
pub mod arrangement;
pub mod slice;
pub mod verify;
