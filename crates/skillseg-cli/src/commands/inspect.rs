use std::path::PathBuf;

/// Arguments of `skillseg inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz) to summarise.
    pub file: PathBuf,
}

/// Prints a summary of one demonstration file.
pub fn run(args: Args) -> anyhow::Result<()> {
    // TODO(issue 2): read with skillseg-io and print skillseg_core::summary once they exist.
    anyhow::bail!("{}: inspect is not implemented yet", args.file.display())
}
