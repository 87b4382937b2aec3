//! The `tangle` command line.

use clap::{Parser, Subcommand};
use tangle::bench::{BenchScene, bench_world, time_steps};

#[derive(Parser)]
#[command(name = "tangle", version, about = "DEM engine for entangled staples")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        which: BenchCommand,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Times the step loop on a benchmark scene; the last line is `sphere-steps/s: <number>`.
    Speed {
        /// Scene to run.
        #[arg(long, value_enum, default_value_t = BenchScene::Pluviation)]
        scene: BenchScene,
        /// Number of staples (54 spheres each).
        #[arg(long, default_value_t = 100)]
        staples: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Untimed steps before timing.
        #[arg(long, default_value_t = 200)]
        warmup: u64,
        /// Random seed of the placement.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
}

fn main() {
    let cli = Cli::parse();
    let code = match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("tangle: error: {e:#}");
            1
        }
    };
    std::process::exit(code);
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench {
            which:
                BenchCommand::Speed {
                    scene,
                    staples,
                    steps,
                    warmup,
                    seed,
                    threads,
                },
        } => {
            if let Some(t) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build_global()?;
            }
            let mut world = bench_world(scene, staples, seed)?;
            println!(
                "scene {scene:?}: {staples} staples, {} spheres, {} bonds, dt {:.4e} s, {} threads",
                world.particles.len(),
                world.bonds.len(),
                world.dt,
                rayon::current_num_threads()
            );
            let r = time_steps(&mut world, warmup, steps);
            println!(
                "{} steps in {:.3} s ({:.1} steps/s, {} neighbour rebuilds)",
                r.steps,
                r.seconds,
                r.steps as f64 / r.seconds,
                r.rebuilds
            );
            println!("sphere-steps/s: {:.4e}", r.sphere_steps_per_second());
        }
    }
    Ok(())
}
