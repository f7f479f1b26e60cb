//! The handles of the variables the model reads and writes itself: the inputs, the outputs,
//! and the parameters that choose the preset. Every other parameter is a row of the table in
//! `params.rs`, with its value reference there.

use fmi2::{BooleanRef, IntegerRef, RealRef, StringRef};

/// Input: robot-ball distance rho (mm); x for the mountain car.
pub const RHO: RealRef = RealRef(0);
/// Input: ball bearing gamma (deg); xdot for the mountain car.
pub const GAMMA: RealRef = RealRef(1);
/// Input: robot-ball-target angle phi (deg); y for the mountain car.
pub const PHI: RealRef = RealRef(2);
/// Input: ball-target distance psi (mm); ydot for the mountain car.
pub const PSI: RealRef = RealRef(3);
/// Input: reward of agent x.
pub const REWARD_X: RealRef = RealRef(4);
/// Input: reward of agent y.
pub const REWARD_Y: RealRef = RealRef(5);
/// Input: reward of agent theta.
pub const REWARD_THETA: RealRef = RealRef(6);
/// Output: forward speed command (mm/s); fx for the mountain car.
pub const VX: RealRef = RealRef(7);
/// Output: sideways speed command (mm/s); fy for the mountain car.
pub const VY: RealRef = RealRef(8);
/// Output: turn rate command (deg/s).
pub const VTHETA: RealRef = RealRef(9);
/// Output: exploration probability of the current episode.
pub const EPSILON: RealRef = RealRef(10);
/// Output: transfer probability of the current episode.
pub const BETA: RealRef = RealRef(11);
/// Output: completed episodes.
pub const EPISODE: IntegerRef = IntegerRef(0);
/// Output: learning updates made.
pub const UPDATES: IntegerRef = IntegerRef(1);
/// Output: steps rejected for non-finite inputs.
pub const REJECTED: IntegerRef = IntegerRef(2);
/// Input: the plant's episode ended at this step.
pub const DONE: BooleanRef = BooleanRef(0);
/// Input: the episode that `done` ends was truncated (bootstrap), not terminal.
pub const TRUNCATED: BooleanRef = BooleanRef(5);
/// Input: the plant's ball is rolling after a push: no update at this step.
pub const ROLLING: BooleanRef = BooleanRef(8);

/// Parameter: the preset's task (Enumeration of [`nao_plant::Task`]).
pub const TASK: IntegerRef = IntegerRef(20);
/// Parameter: the preset's scheme (Enumeration of [`drl::Scheme`]).
pub const SCHEME: IntegerRef = IntegerRef(21);
/// Parameter: the source of knowledge (Enumeration of [`crate::Source`]).
pub const SOURCE: IntegerRef = IntegerRef(22);

/// Parameter: a whole drl configuration as TOML.
pub const CONFIG: StringRef = StringRef(5);
