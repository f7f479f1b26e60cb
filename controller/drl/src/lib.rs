//! wip
#![allow(missing_docs)]
pub mod actions;
pub mod features;
pub mod sarsa;
pub mod schedule;
pub mod trace;
