//! The `gear` binary: the command line lives in the library as [`gear::cli`].

fn main() -> std::process::ExitCode {
    gear::cli::main()
}
