//! `selftrig`: a thin command line over the `selftrig` library.

mod args;
mod certify_cmd;
mod codegen_cmd;
mod commands;
mod design_cmds;
mod error;
mod input;
mod lyapunov;
mod plot_cmd;
mod signals;
mod stdout;
mod traffic_cmd;

use clap::Parser;

fn main() {
    let cli = args::Cli::parse();
    if let Err(e) = commands::dispatch(cli.command) {
        stdout::note(&format!("error: {}", e.message()));
        std::process::exit(e.exit_code());
    }
}
