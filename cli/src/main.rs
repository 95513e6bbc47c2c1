//! The `afford` binary: [`afford_cli::run`] on the process's arguments.

fn main() {
    std::process::exit(afford_cli::run(std::env::args_os()));
}
