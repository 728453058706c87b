//! `goalfilter`: the command-line tool of goal-oriented shared autonomy.
//!
//! Today it holds one subcommand, `bench tick`, which measures the core's control tick. Later
//! issues add the demo, the evaluation and the dashboard. The binary is the only place that
//! reads clocks, prints and uses `anyhow`; the libraries return typed errors.

mod bench;

use anyhow::Result;
use clap::{Parser, Subcommand};
use goalfilter_core::alloc_counter::CountingAllocator;

// Counting every allocation costs one thread-local increment; it lets `bench tick` prove the tick
// allocates nothing.
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Goal-oriented shared autonomy for teleoperated robot arms: a particle filter over semantic
/// goals ACTION(OBJECT) that blends a little assistance into the human's command when it is sure.
#[derive(Debug, Parser)]
#[command(name = "goalfilter", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Measure parts of goalfilter on this machine and print the figures.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Bench(b) => bench::run(&b),
    }
}
