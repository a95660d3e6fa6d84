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
            // Not `print!`, which panics when standard output is closed (`dtilde show … | head`):
            // a reader that has read enough is no error of ours.
            use std::io::Write;
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(out.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    eprintln!("dtilde: cannot write the output: {e}");
                    ExitCode::from(2)
                }
                _ => ExitCode::SUCCESS,
            }
        }
        Err(e) => {
            eprintln!("dtilde: {e}");
            ExitCode::from(2)
        }
    }
}
