//! The `dvti` command-line tool.

fn main() -> std::process::ExitCode {
    dvti::cli::main()
}
