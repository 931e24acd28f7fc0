//! The `bimix` command line (the parser and commands live in the library, in `bimix::cli`, so the
//! Python module's `bimix` entry point runs exactly the same code).

fn main() {
    std::process::exit(bimix::cli::main_with(std::env::args_os()));
}
