//! The `dtilde` command line: inspect, evaluate and audit the derived equations.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match dtilde::cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) if e.use_stderr() => {
            // A usage error is bad input: one line, the first paragraph of clap's message.
            let text = e.render().to_string();
            let head: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            eprintln!("dtilde: {}", head.join(" ").trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        Err(e) => {
            // Help and version go to standard output, with success.
            let _ = e.print();
            return ExitCode::SUCCESS;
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
