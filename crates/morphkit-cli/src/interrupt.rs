//! Interruption (Ctrl-C, SIGINT, SIGTERM, SIGHUP): the temporary files of outputs being
//! written are removed, so an interrupted run leaves no `.NAME.PID.N.tmp` behind, and the
//! process exits with 130 (the shell's code for an interrupted command).
//!
//! The `ctrlc` crate runs the handler on a thread of its own, outside the signal context, so
//! it may take locks and touch the file system.

/// Installs the handler. Fails only when another handler is installed already; then
/// temporaries are left to the old behaviour, which is not worth failing the command for.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let _locked = morphkit::atomic_write::remove_temporaries();
        eprintln!("interrupted; removed the partial outputs");
        std::process::exit(130);
    });
}
