//! The `naodrl` command: parses flags and hands each subcommand to the library.

use naodrl::cli::Command;

fn main() -> anyhow::Result<()> {
    let cli = naodrl::cli::parse();
    match cli.command {
        Command::Pack { out } => {
            for path in experiment::pack::pack(&out)? {
                println!("{}", path.display());
            }
            Ok(())
        }
        Command::Simulate(args) => naodrl::simulate::simulate(&args),
        Command::Run(args) => match args.shard {
            Some(shard) => experiment::sweep::run_shard(&args, shard).map(|_| ()),
            None if experiment::ablation::is_ablation(&args.scenario)? => {
                experiment::ablation::run(&args).map(|_| ())
            }
            None => experiment::runner::run_command(&args).map(|_| ()),
        },
        Command::Merge(args) => {
            experiment::sweep::merge_command(&args.shards, &args.out).map(|_| ())
        }
        Command::Slurm(args) => {
            for path in naodrl::slurm::write_scripts(&args)? {
                println!("{}", path.display());
            }
            Ok(())
        }
        Command::Tune(args) => naodrl::tune::tune(&args),
        Command::Rollout(args) => naodrl::rollout::rollout(&args),
        Command::Plot { dir } => {
            let png = experiment::report::plot_dir(&dir)?;
            println!("{}", png.display());
            Ok(())
        }
        Command::ExportSsp {
            scenario,
            scheme,
            out,
        } => naodrl::ssp::export_ssp(&scenario, scheme.as_deref(), &out),
        Command::Bench {
            json,
            steps,
            no_bridge,
        } => naodrl::bench::bench(json, steps, !no_bridge),
        Command::Robot(args) => naodrl::robot::bridge(&args),
        Command::RobotSim(args) => naodrl::robot::robot_sim(&args),
        Command::Record {
            out,
            key,
            duration,
            zenoh_config,
        } => naodrl::robot::record(&out, &key, duration, zenoh_config.as_deref()),
        Command::Msg { direction, kind } => naodrl::robot::msg(&direction, &kind),
    }
}
