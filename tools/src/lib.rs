//! The naodrl tools: the co-simulation master, the experiment runner and their reports.
pub mod report;
