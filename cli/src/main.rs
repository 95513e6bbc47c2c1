//! The `afford` command line: argument parsing ([`cli`]) and one module per subcommand
//! ([`cmd`]) over the study library `afford_experiments`.

mod args;
mod cli;
mod cmd;

fn main() {
    std::process::exit(cli::run(std::env::args_os()));
}
