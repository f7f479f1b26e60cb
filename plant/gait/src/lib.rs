//! An omnidirectional walking engine for a NAO, of the kind SPL teams run: B-Human's 3D
//! linear-inverted-pendulum walk (Graf & Röfer 2010, B-Human Code Release 2013). A walk command
//! becomes footsteps within NAO's step limits; the centre of mass follows the pendulum in closed
//! form between support changes; the swing foot lifts and places on a smooth path; the torso
//! and the legs follow from the CoM and the feet. Pure numeric code: no I/O, no panics on finite
//! input, and the whole state is a `Copy` value that serializes, so a snapshot continues bit for
//! bit.
//!
//! # Brief overview
//!
//! - [`Gait`]: the engine. [`Gait::standing`] places it, [`Gait::set_target`] sets the
//!   velocity to track, [`Gait::advance`] moves it by any `dt`. It answers with the body
//!   ([`Gait::pose`], [`Gait::velocity`], [`Gait::torso`]), the CoM ([`Gait::com`],
//!   [`Gait::zmp`]), the feet ([`Gait::foot`], [`Gait::foot_velocity`],
//!   [`Gait::footprint`]) and the legs ([`Gait::hip`], [`Gait::knee`], [`Gait::ankle`]);
//!   [`Gait::frame`] gives all of them in one [`Frame`], each computed once.
//! - [`GaitParams`]: step timing, the pendulum, NAO's leg geometry and step limits, each
//!   default with its source; [`GaitParams::validate`] refuses a bad one with a [`GaitError`].
//! - [`Mode`] and [`Side`]: the walk's phase kind and the feet.
//! - The closed forms and the step rules, public for tests and pictures: [`lipm`], [`steps`].
//!
//! # The walk
//!
//! Steps last `step_duration` (single support). At each support change the command is clamped
//! to the step limits and rate limited against the previous step; forward steps go to every
//! foot, sideways and turning ones to the outer foot, which the inner foot then follows. The
//! CoM follows `x'' = (g/z)(x - p)` over a pivot `p` that the engine places (within the support
//! sole while the command changes within its limits) so that the CoM's divergent component
//! `x + Tc x'` ends each step where the following footsteps need it: the CoM cannot drift off
//! for any command sequence, and its mean velocity is the limited command's. A zero command
//! slows to a zero step, then a double-support phase brings the CoM to rest between the feet.
//!
//! # Example
//!
//! ```
//! use gait::{Gait, GaitParams, Side};
//! use nalgebra::Isometry2;
//!
//! let p = GaitParams::default();
//! p.validate().unwrap();
//! let mut g = Gait::standing(Isometry2::identity(), &p);
//! g.set_target([120.0, 0.0, 0.0]); // walk forward at 120 mm/s
//! for _ in 0..2000 {
//!     g.advance(0.005, &p); // 10 s at 200 Hz
//! }
//! let x = g.pose().translation.x;
//! assert!((1050.0..1200.0).contains(&x), "{x}");
//! assert!(g.steps() >= 38);
//! // The swing foot is off the ground mid-step; the support foot is planted.
//! let swing = g.support().other();
//! assert_eq!(g.foot(g.support()).translation.z, 0.0);
//! assert!(g.foot(swing).translation.z >= 0.0);
//!
//! g.set_target([0.0; 3]);
//! while !g.is_standing() {
//!     g.advance(0.005, &p);
//! }
//! let gap = g.footprint(Side::Left).translation.vector - g.footprint(Side::Right).translation.vector;
//! assert!((gap.norm() - 100.0).abs() < 1e-9); // side by side, hip width apart
//! ```
#![deny(missing_docs)]

mod gait;
#[cfg(test)]
mod gait_tests;
mod ik;
pub mod lipm;
mod params;
pub mod steps;
mod swing;

pub use gait::{Frame, Gait, Mode};
pub use params::{GaitError, GaitParams};
pub use steps::Side;
