//! The `bench-suite` binary: parses the command line ([`bench_suite::args::Cli`]),
//! runs the command ([`bench_suite::commands::run`]) and maps errors to exit
//! codes: 2 for a usage error (clap's, or [`bench_suite::error::Usage`]), 1 for
//! any other, each reported in one line on stderr.

use bench_suite::args::Cli;
use bench_suite::{commands, error, files};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // help on a closed pipe is still a success
                let mut text = e.render().to_string();
                if !text.ends_with('\n') {
                    text.push('\n');
                }
                files::say(&text);
                return ExitCode::SUCCESS;
            }
            eprintln!(
                "bench-suite: {} (see bench-suite --help)",
                worldgen::fsutil::one_line(&pathsearch_cli::usage_message(&e.render().to_string()))
            );
            return ExitCode::from(2);
        }
    };
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench-suite: {}", error::message(&e));
            ExitCode::from(error::exit_code(&e))
        }
    }
}
