use clap::Parser;

fn main() {
    let cli = spindle::cli::Cli::parse();
    if let Err(e) = spindle::cli::run(cli) {
        eprintln!("{e}");
        std::process::exit(e.exit_code());
    }
}
