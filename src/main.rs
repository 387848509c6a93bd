//! The `hyperstat` binary: parses the command line and calls the library (see `cli`).

#[global_allocator]
static ALLOC: hyperstat::alloc::HugePages = hyperstat::alloc::HugePages;

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
