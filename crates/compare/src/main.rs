//! `compare`: the one command of ebgail-rs (see the crate's library for what it does).

fn main() -> anyhow::Result<()> {
    match compare::cli::run(std::env::args_os()) {
        Err(error) => match error.downcast::<clap::Error>() {
            // Help, version and usage errors print and exit as clap does (status 0 or 2).
            Ok(usage) => usage.exit(),
            Err(error) => Err(error),
        },
        Ok(()) => Ok(()),
    }
}
