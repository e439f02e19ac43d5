//! The `edgran` binary: see `edgran --help`.

fn main() -> std::process::ExitCode {
    edgran::cli::main()
}
