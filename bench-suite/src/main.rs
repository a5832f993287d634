//! The `bench-suite` binary: parses the command line ([`bench_suite::args::Cli`]),
//! runs the command ([`bench_suite::commands::run`]) and maps errors to exit
//! codes: 2 for a usage error (clap's, or [`bench_suite::error::Usage`]), 1 for
//! any other, each reported in one line on stderr.

use bench_suite::args::Cli;
use bench_suite::{commands, error, files};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli: Cli =
        match pathsearch_cli::parse_args("bench-suite", &files::say, &worldgen::fsutil::one_line) {
            Ok(cli) => cli,
            Err(status) => return status,
        };
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench-suite: {}", error::message(&e));
            ExitCode::from(error::exit_code(&e))
        }
    }
}
