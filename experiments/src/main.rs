//! The `afford` command line: a thin shell over [`afford_experiments::cli`].

fn main() {
    std::process::exit(afford_experiments::cli::run(std::env::args_os()));
}
