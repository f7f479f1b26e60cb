//! Integration tests: one binary, one module per concern.
//!
//! - `authors_learner`: the learner's updates and Q equal the authors' code on their data.
//! - `authors_plant`: the `authors-2d` plant reproduces every row of the authors' simulator.
//! - `cli_numbers`: numeric options take negative values and reach the commands' own checks;
//!   messages quote numbers in their shortest form.
//! - `import`: our importer loads both packed FMUs and steps them like the native models.
//! - `states`: FMU states (get/set, serialize/deserialize) reproduce outputs bit for bit, and a
//!   restore keeps the instance's one telemetry session.
//! - `reference`: the models still produce their checked-in reference trajectories.
//! - `runner`: `--via fmu` equals `--via native`, and the same seed gives the same run.
//! - `simulate`: `naodrl simulate` on the fmi2 fixture: off-grid stop, discard, String outputs.
//! - `resume`: a killed `naodrl run` resumed from its checkpoints ends as the unbroken run;
//!   a resume with another plan is refused.
//! - `shards`: `naodrl run --shard K/N` then `naodrl merge` writes the one-process run's files,
//!   for a scenario and an ablation; missing, doubled, foreign and unfinished shards are
//!   refused, naming the job, and nothing is written.

mod authors_learner;
mod authors_plant;
mod cli_numbers;
mod import;
mod reference;
mod reference_data;
mod resume;
mod runner;
mod shards;
mod simulate;
mod states;
