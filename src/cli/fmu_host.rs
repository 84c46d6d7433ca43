//! `spindle fmu-host PARENT_PID SHARED_FD` (hidden): the host process of one isolated
//! FMU, started by Spindle itself with its socket on standard input and the memory they
//! share as descriptor `SHARED_FD` (`fmu_import::isolate`).

use super::CliError;

#[derive(clap::Args, Debug)]
pub struct FmuHostArgs {
    /// The process id of the Spindle process that started this host.
    pub parent: u32,
    /// The descriptor of the memory shared with that process.
    pub shared: i32,
}

pub fn run(a: FmuHostArgs) -> Result<(), CliError> {
    // Ctrl-C in a terminal reaches the whole process group: the parent decides how the
    // run ends (it stops at the next call and ends this host), so the host ignores it.
    #[cfg(unix)]
    // SAFETY: SIG_IGN for SIGINT, a valid signal number; no handler code runs.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_IGN);
    }
    match crate::fmu_import::isolate::host::serve(a.parent, a.shared) {
        0 => Ok(()),
        code => std::process::exit(code),
    }
}
