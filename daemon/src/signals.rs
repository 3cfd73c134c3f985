//! Installing a flag-setting signal handler: the one `sigaction` call the shells share (the AHRS
//! driver's stop flag, the plant's stop and cable flags). The handler must only store atomics
//! (async-signal-safe); the shell polls its flags.

/// Installs `handler` for each of `signals`, with `SA_RESTART` and no `SA_SIGINFO`.
pub fn install_handler(
    signals: &[libc::c_int],
    handler: extern "C" fn(libc::c_int),
) -> std::io::Result<()> {
    for &signal in signals {
        // SAFETY: a zeroed sigaction with a plain handler (an `extern "C" fn(c_int)`, as
        // SA_SIGINFO is not set); the callers' handlers only store atomics.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = handler as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}
