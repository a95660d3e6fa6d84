//! The `dtilde` command line: inspect, evaluate and audit the derived equations.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match dtilde::cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => {
            // Help and version go to stdout with success; usage errors are bad input.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match dtilde::cli::run(&args) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("dtilde: {e}");
            ExitCode::from(2)
        }
    }
}
